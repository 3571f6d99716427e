# hcc: the driver, the only target that links every layer.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(Threads REQUIRED)
add_library(hcc_cli STATIC check_command.cc run_command.cc progress_recorder.cc plot_command.cc
  terrain_image.cc number_option.cc output_file.cc run_guard.cc)
target_include_directories(hcc_cli PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_cli PUBLIC hcc_stdlib hcc_runtime hcc_lang CLI11::CLI11 fmt::fmt
  PkgConfig::CAIRO Threads::Threads)
target_compile_definitions(hcc_cli PRIVATE HCC_LIBRARY_DIR="${HCC_SOURCE_LIBRARY_DIR}")
hcc_warnings(hcc_cli)

add_executable(hcc main.cc)
target_link_libraries(hcc PRIVATE hcc_cli)
# jemalloc for the engine's many small containers: a rover's run spent ~40% of its
# instructions in glibc's malloc and free (docs/dependencies.md, docs/performance.md).
if(HCC_ALLOCATOR STREQUAL "jemalloc" AND NOT HCC_SANITIZE)
  pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)
  target_link_libraries(hcc PRIVATE PkgConfig::JEMALLOC)
endif()
target_compile_definitions(hcc PRIVATE HCC_VERSION="${PROJECT_VERSION}")
hcc_warnings(hcc)
