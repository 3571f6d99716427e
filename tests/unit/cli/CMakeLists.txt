add_executable(cli_tests number_option_test.cc output_file_test.cc terrain_image_test.cc)
target_link_libraries(cli_tests PRIVATE hcc_cli GTest::gtest_main)
hcc_warnings(cli_tests)
gtest_discover_tests(cli_tests TEST_PREFIX "unit/cli/" DISCOVERY_TIMEOUT 60)
