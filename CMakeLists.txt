cmake_minimum_required(VERSION 3.25)
project(HybridCC VERSION 0.1.0 LANGUAGES C CXX)

# One library per layer; dependencies go one way (DESIGN.md):
#   lang, solver (independent) <- runtime <- stdlib <- cli
# A layer only links the layers below it, so a wrong-way include fails to build.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(HCC_WERROR "Treat warnings as errors" OFF)
option(HCC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HCC_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(HCC_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(HCC_BUILD_TESTS "Build the tests" ON)
# The allocator the hcc executable links (docs/dependencies.md): jemalloc, or the C
# library's. The sanitizer build always keeps the C library's (ASan replaces malloc).
set(HCC_ALLOCATOR "jemalloc" CACHE STRING "Allocator of the hcc executable: jemalloc or system")
set_property(CACHE HCC_ALLOCATOR PROPERTY STRINGS jemalloc system)
if(NOT HCC_ALLOCATOR MATCHES "^(jemalloc|system)$")
  message(FATAL_ERROR "HCC_ALLOCATOR must be jemalloc or system, not '${HCC_ALLOCATOR}'")
endif()

include(cmake/Warnings.cmake)
include(cmake/Sanitizers.cmake)

find_package(BISON 3.8 REQUIRED)
find_package(FLEX 2.6 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(SUNDIALS REQUIRED)
find_package(nlohmann_json REQUIRED)

# Where `import "rovers/..."` finds the library when run from the source tree.
set(HCC_SOURCE_LIBRARY_DIR "${CMAKE_SOURCE_DIR}")

if(HCC_FUZZ)
  # The fuzz build: every layer a model's text reaches (front end, instantiation, engine,
  # solver, natives) instrumented for coverage and checked by ASan and UBSan. No CLI, no
  # tests: only the libFuzzer targets in tests/fuzz/.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(lang)
  add_subdirectory(solver)
  add_subdirectory(runtime)
  add_subdirectory(stdlib)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(lang)
add_subdirectory(solver)
add_subdirectory(runtime)
add_subdirectory(stdlib)
add_subdirectory(cli)

if(HCC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(HCC_BUILD_BENCH AND EXISTS "${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
