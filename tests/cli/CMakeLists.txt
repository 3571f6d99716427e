# The command-line tests: one ctest case per `case_*` function of cli_tests.sh, each run
# against the built hcc in a temporary folder (bash and coreutils only).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh case_lines REGEX "^case_[a-z0-9_]+\\(\\)")
foreach(line ${case_lines})
  string(REGEX REPLACE "^case_([a-z0-9_]+)\\(\\).*" "\\1" name "${line}")
  add_test(NAME cli/${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.sh $<TARGET_FILE:hcc> ${name})
  set_tests_properties(cli/${name} PROPERTIES TIMEOUT 120 LABELS cli)
endforeach()
