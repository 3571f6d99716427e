# hcc_stdlib: native functions and classes for models. Uses runtime and solver.
# GDAL is confined to terrain_gdal.cc (one translation unit).
find_package(GDAL REQUIRED)
add_library(hcc_stdlib STATIC math_functions.cc register.cc
  terrain.cc terrain_grid.cc terrain_generator.cc terrain_gdal.cc terrain_natives.cc)
target_include_directories(hcc_stdlib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_stdlib PUBLIC hcc_runtime hcc_solver fmt::fmt PRIVATE GDAL::GDAL)
hcc_warnings(hcc_stdlib)
