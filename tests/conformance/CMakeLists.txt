# The conformance harness: every .hcc under tests/language/ and examples/ is one ctest
# case, run through `hcc` and compared with its inline expectations.
add_library(hcc_conformance STATIC expectations.cc)
target_include_directories(hcc_conformance PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_conformance PUBLIC fmt::fmt)
hcc_warnings(hcc_conformance)

add_executable(conformance_runner conformance_runner.cc)
target_link_libraries(conformance_runner PRIVATE hcc_conformance)
hcc_warnings(conformance_runner)

# Sanitizer builds run hcc 20-50x slower: allow more time per case there.
if(HCC_SANITIZE)
  set(HCC_CASE_TIMEOUT 900)
else()
  set(HCC_CASE_TIMEOUT 60)
endif()

function(hcc_add_conformance_cases dir prefix)
  file(GLOB_RECURSE cases CONFIGURE_DEPENDS RELATIVE ${dir} ${dir}/*.hcc)
  foreach(c ${cases})
    # Files in a folder named `lib` are imported by other cases, not run on their own.
    if(c MATCHES "(^|/)lib/")
      continue()
    endif()
    add_test(NAME ${prefix}/${c}
             COMMAND conformance_runner $<TARGET_FILE:hcc> ${dir}/${c} ${HCC_CASE_TIMEOUT}
             WORKING_DIRECTORY ${dir})
    math(EXPR limit "${HCC_CASE_TIMEOUT} + 60")
    set_tests_properties(${prefix}/${c} PROPERTIES TIMEOUT ${limit} LABELS conformance)
  endforeach()
endfunction()

hcc_add_conformance_cases(${CMAKE_SOURCE_DIR}/tests/language language)
hcc_add_conformance_cases(${CMAKE_SOURCE_DIR}/examples examples)
hcc_add_conformance_cases(${CMAKE_SOURCE_DIR}/rovers rovers)
