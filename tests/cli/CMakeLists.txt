# The command-line tests: one ctest case per `case_*` function of cli_tests.sh, each run
# against the built hcc in a temporary folder (bash and coreutils only).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh case_lines REGEX "^case_[a-z0-9_]+\\(\\)")
# A hang guard, not a time limit: the sanitizer build is Debug (-O0) and runs 15 to 20
# times slower (route_soil: 5 s in release, 83 s under ASan+UBSan on an idle machine, past
# 120 s beside another test on two cores).
if(HCC_SANITIZE)
  set(hcc_cli_timeout 600)
else()
  set(hcc_cli_timeout 120)
endif()
foreach(line ${case_lines})
  string(REGEX REPLACE "^case_([a-z0-9_]+)\\(\\).*" "\\1" name "${line}")
  add_test(NAME cli/${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh $<TARGET_FILE:hcc> ${name})
  set_tests_properties(cli/${name} PROPERTIES TIMEOUT ${hcc_cli_timeout} LABELS cli)
endforeach()
