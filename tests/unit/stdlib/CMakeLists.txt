add_executable(stdlib_tests math_functions_test.cc terramechanics_test.cc)
target_link_libraries(stdlib_tests PRIVATE hcc_stdlib GTest::gtest_main)
hcc_warnings(stdlib_tests)
gtest_discover_tests(stdlib_tests TEST_PREFIX "unit/stdlib/" DISCOVERY_TIMEOUT 60)
