# The fuzz targets' entry points, built two ways:
# - with -DHCC_FUZZ=ON (clang): libFuzzer executables fuzz_check (front end) and fuzz_run
#   (front end + instantiation + engine + natives), run by scripts/test and scripts/fuzz;
# - in the normal build: the same entry points with replay_main.cc, run by ctest over the
#   kept findings in regressions/, so a fixed crash stays fixed (and, in the sanitizer
#   build, a fixed sanitizer report).
set(HCC_FUZZ_REGRESSIONS ${CMAKE_CURRENT_SOURCE_DIR}/regressions)

function(hcc_fuzz_target name)
  if(HCC_FUZZ)
    add_executable(${name} ${name}.cc)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name}_replay ${name}.cc replay_main.cc)
    hcc_warnings(${name}_replay)
    set(name ${name}_replay)
  endif()
  target_compile_definitions(${name} PRIVATE HCC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

hcc_fuzz_target(fuzz_check hcc_lang)
hcc_fuzz_target(fuzz_run hcc_stdlib hcc_runtime hcc_lang)

if(NOT HCC_FUZZ)
  foreach(target fuzz_check fuzz_run)
    add_test(NAME fuzz/${target}/regressions
             COMMAND ${target}_replay ${HCC_FUZZ_REGRESSIONS})
    set_tests_properties(fuzz/${target}/regressions PROPERTIES LABELS fuzz TIMEOUT 600)
  endforeach()
endif()
