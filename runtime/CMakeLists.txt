# hcc_runtime: instantiation, scheduling, the native registry. Uses lang and solver.
add_library(hcc_runtime STATIC
  native_registry.cc model.cc evaluator.cc engine.cc agents.cc instant_solver.cc point_phase.cc
  dormant.cc
  events.cc mode_builder.cc interval_runner.cc csv_recorder.cc
  initial_values.cc)
target_include_directories(hcc_runtime PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_runtime PUBLIC hcc_lang hcc_solver)
hcc_warnings(hcc_runtime)
