# The libFuzzer target (clang only): configure with -DHCC_FUZZ=ON and clang/clang++.
add_executable(fuzz_check fuzz_check.cc)
target_link_libraries(fuzz_check PRIVATE hcc_lang)
target_link_options(fuzz_check PRIVATE -fsanitize=fuzzer)
