# hcc_stdlib: native functions and classes for models. Uses runtime and solver.
# GDAL is confined to terrain_gdal.cc, built as a plugin that Terrain::from_file loads
# with dlopen on first use (GDAL's ~100 shared libraries would slow every start).
find_package(GDAL REQUIRED)

add_library(hcc_terrain_gdal MODULE terrain_gdal.cc terrain.cc terrain_grid.cc
  terrain_spline.cc terrain_generator.cc)
target_include_directories(hcc_terrain_gdal PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_terrain_gdal PRIVATE fmt::fmt GDAL::GDAL)
hcc_warnings(hcc_terrain_gdal)

add_library(hcc_stdlib STATIC math_functions.cc register.cc
  terrain.cc terrain_grid.cc terrain_spline.cc terrain_generator.cc terrain_dem_loader.cc
  terrain_natives.cc terramechanics.cc)
target_include_directories(hcc_stdlib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_stdlib PUBLIC hcc_runtime hcc_solver fmt::fmt PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(hcc_stdlib PRIVATE
  HCC_TERRAIN_GDAL_PLUGIN="$<TARGET_FILE:hcc_terrain_gdal>")
add_dependencies(hcc_stdlib hcc_terrain_gdal)
hcc_warnings(hcc_stdlib)
