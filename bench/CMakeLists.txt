# Benchmarks: hand-written SUNDIALS IDA baselines (bench/baseline; of the project only its
# serial N_Vector, hcc_fast_vector, which the engine uses too) and
# microbenchmarks of the solver's compiled tapes. CI builds these and runs only their smoke
# tests (the kinematics driver's and bench/run's, below); `bench/run BUILD_DIR` runs them
# (see docs/performance.md).

set(HCC_BENCH_SUNDIALS
  SUNDIALS::ida_shared
  SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared
  SUNDIALS::sunlinsoldense_shared)

foreach(name robertson bouncing_ball spring_chain)
  add_executable(bench_${name} baseline/${name}.cc)
  target_link_libraries(bench_${name} PRIVATE hcc_fast_vector ${HCC_BENCH_SUNDIALS})
  set_target_properties(bench_${name} PROPERTIES
    OUTPUT_NAME ${name} RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/baseline)
  hcc_warnings(bench_${name})
endforeach()
target_link_libraries(bench_spring_chain PRIVATE
  SUNDIALS::sunmatrixsparse_shared SUNDIALS::sunlinsolklu_shared)

# The solver layer alone on the same problems (IntervalSolver: tapes + IDA), and the tape
# hot loop against hand-written C++ (Google Benchmark, when installed).
add_executable(bench_solver_layer solver_layer.cc)
target_link_libraries(bench_solver_layer PRIVATE hcc_solver)
set_target_properties(bench_solver_layer PROPERTIES OUTPUT_NAME solver_layer)
hcc_warnings(bench_solver_layer)

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(bench_tape tape_bench.cc)
  target_link_libraries(bench_tape PRIVATE hcc_solver benchmark::benchmark)
  set_target_properties(bench_tape PROPERTIES OUTPUT_NAME tape_bench)
  hcc_warnings(bench_tape)
else()
  message(STATUS "Google Benchmark not found: bench/tape_bench.cc is not built")
endif()

# The terrain benchmark (stdlib), defined beside this file by the terrain work.
if(benchmark_FOUND AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/terrain.cmake")
  include(terrain.cmake)
endif()

# The rocker-bogie configuration kinematics (bench/kinematics.cc): solves per second and
# Newton iterations on rough terrain, with the engine's point solver on a real vehicle
# model (bench/models/kinematics); `bench/kinematics_run BUILD_DIR` runs it, and a CI smoke
# test (below) checks its residuals and iteration counts.
add_executable(bench_kinematics kinematics.cc)
target_link_libraries(bench_kinematics PRIVATE hcc_cli)
set_target_properties(bench_kinematics PROPERTIES OUTPUT_NAME kinematics)
hcc_warnings(bench_kinematics)
# Its CI smoke tests (no timing asserted): 300 poses 2 cm apart on each of three models
# (Sojourner: the bogie at the front), both contact forms, warm and cold: every residual
# within 1e-9, PointSolver = NewtonBlock, the engine's own solve of the model equal at 3
# poses, a configuration within the linkage's limits (form (b): with no rim below the
# terrain) at every pose (these paths have one everywhere), and no solve over 8 Newton
# iterations (ROAMS' "few iterations"; measured: at most 5).
if(HCC_BUILD_TESTS)
  foreach(terrain rocky7_bumps rocky7_craters sojourner_craters)
    add_test(NAME bench/kinematics_${terrain}
             COMMAND bench_kinematics ${CMAKE_CURRENT_SOURCE_DIR}/models/kinematics/${terrain}.hcc
                     --poses 300 --engine-checks 3 --engine-every 10 --max-iterations 8
                     --check --quiet)
    set_tests_properties(bench/kinematics_${terrain} PROPERTIES TIMEOUT 120 LABELS bench)
  endforeach()
endif()

# The smoke test of bench/run: `bench/run BUILD_DIR --quick` (a few seconds, tiny cases)
# must print one well-formed table (run_quick_test.sh); its timings are never asserted.
if(HCC_BUILD_TESTS)
  add_test(NAME bench/run_quick
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_quick_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(bench/run_quick PROPERTIES TIMEOUT 120 LABELS bench)
endif()
