# Terrain benchmark: height + gradient queries per second on a 1000 x 1000 grid.
# Included from bench/CMakeLists.txt (include(terrain.cmake)); paths are relative to this
# file so it works from any including directory.
find_package(benchmark REQUIRED)
add_executable(terrain_bench ${CMAKE_CURRENT_LIST_DIR}/terrain_bench.cc)
target_link_libraries(terrain_bench PRIVATE hcc_stdlib benchmark::benchmark)
hcc_warnings(terrain_bench)
