# Unit tests of hcc_solver. One executable per concept; each registers its cases with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)

function(hcc_solver_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE hcc_solver GTest::gtest_main)
  hcc_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "unit;solver")
endfunction()

hcc_solver_test(expr_test)
hcc_solver_test(derivative_test)
hcc_solver_test(tape_test)
hcc_solver_test(structure_test)
hcc_solver_test(id_map_test)
hcc_solver_test(newton_test)
hcc_solver_test(ida_solver_test)
hcc_solver_test(index_check_test)
hcc_solver_test(switches_test)
hcc_solver_test(initialization_test)

# The project's N_Vector against SUNDIALS' packaged serial vector (and IDA with each).
add_executable(fast_vector_test fast_vector_test.cc)
target_link_libraries(fast_vector_test PRIVATE hcc_fast_vector GTest::gtest_main
  SUNDIALS::nvecserial_shared SUNDIALS::ida_shared SUNDIALS::sunmatrixdense_shared
  SUNDIALS::sunlinsoldense_shared)
hcc_warnings(fast_vector_test)
gtest_discover_tests(fast_vector_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "unit;solver")
hcc_solver_test(index_reduction_test)
