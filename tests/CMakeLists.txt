find_package(GTest REQUIRED)
include(GoogleTest)

add_subdirectory(conformance)
add_subdirectory(unit/lang)
add_subdirectory(unit/stdlib)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/unit/solver/CMakeLists.txt)
  add_subdirectory(unit/solver)
endif()
