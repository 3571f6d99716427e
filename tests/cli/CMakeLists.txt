# The command-line tests: one ctest case per `case_*` function of cli_tests.sh, each run
# against the built hcc in a temporary folder (bash and coreutils only).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh case_lines REGEX "^case_[a-z0-9_]+\\(\\)")
# A hang guard, not a time limit: the sanitizer build is Debug (-O0) and runs 15 to 20
# times slower (route_soil: 5 s in release, 83 s under ASan+UBSan on an idle machine, past
# 120 s beside another test on two cores; it runs in the normal build only, below).
if(HCC_SANITIZE)
  set(hcc_cli_timeout 600)
else()
  set(hcc_cli_timeout 120)
endif()
# Cases run in the normal build only: route_soil runs examples/rocker_bogie/route_soil.hcc
# and route_soil_dem.hcc, which the sanitizer build runs already as conformance cases; the
# case adds checks of the CSV's numbers, which the sanitizers do not change (it took 113 s
# of the sanitizer suite's ~560 s on two cores).
set(hcc_cli_normal_build_only route_soil)
foreach(line ${case_lines})
  string(REGEX REPLACE "^case_([a-z0-9_]+)\\(\\).*" "\\1" name "${line}")
  if(HCC_SANITIZE AND name IN_LIST hcc_cli_normal_build_only)
    continue()
  endif()
  add_test(NAME cli/${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh $<TARGET_FILE:hcc> ${name})
  set_tests_properties(cli/${name} PROPERTIES TIMEOUT ${hcc_cli_timeout} LABELS cli)
endforeach()
