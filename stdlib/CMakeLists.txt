# hcc_stdlib: native functions and classes for models. Uses runtime and solver.
add_library(hcc_stdlib STATIC math_functions.cc register.cc)
target_include_directories(hcc_stdlib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_stdlib PUBLIC hcc_runtime hcc_solver)
hcc_warnings(hcc_stdlib)
