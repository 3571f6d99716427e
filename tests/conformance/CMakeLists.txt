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

# Every model that runs, again with its agents permuted (hcc run --agent-order): a model's
# result must not depend on the order of its agents, so the same checked outputs must come
# out. Two seeds for the examples and rover tests (their checks are analytic), one for the
# language cases. Not in the sanitizer build (the plain cases cover memory errors there).
function(hcc_add_permuted_cases dir prefix seeds)
  file(GLOB_RECURSE cases CONFIGURE_DEPENDS RELATIVE ${dir} ${dir}/*.hcc)
  foreach(c ${cases})
    if(c MATCHES "(^|/)lib/")
      continue()
    endif()
    file(STRINGS ${dir}/${c} run_line REGEX "^// args: run ")
    # A case that chooses its own order (a regression at one seed) runs only as written.
    if(NOT run_line OR run_line MATCHES "--agent-order")
      continue()
    endif()
    foreach(seed ${seeds})
      add_test(NAME ${prefix}/${c}@order${seed}
               COMMAND conformance_runner $<TARGET_FILE:hcc> ${dir}/${c} ${HCC_CASE_TIMEOUT} ${seed}
               WORKING_DIRECTORY ${dir})
      math(EXPR limit "${HCC_CASE_TIMEOUT} + 60")
      set_tests_properties(${prefix}/${c}@order${seed} PROPERTIES TIMEOUT ${limit}
                           LABELS "conformance;agent-order")
    endforeach()
  endforeach()
endfunction()

if(NOT HCC_SANITIZE)
  hcc_add_permuted_cases(${CMAKE_SOURCE_DIR}/examples examples "1;2")
  hcc_add_permuted_cases(${CMAKE_SOURCE_DIR}/rovers rovers "1;2")
  hcc_add_permuted_cases(${CMAKE_SOURCE_DIR}/tests/language language "3")
endif()

# The harness checks itself: an unexpected printed line must fail a case (WILL_FAIL), and
# `expect other output` lets one pass.
foreach(c unexpected_line_fails other_output_allowed)
  add_test(NAME conformance-selftest/${c}
           COMMAND conformance_runner $<TARGET_FILE:hcc>
                   ${CMAKE_CURRENT_SOURCE_DIR}/selftest/${c}.hcc ${HCC_CASE_TIMEOUT}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/selftest)
  set_tests_properties(conformance-selftest/${c} PROPERTIES LABELS conformance)
endforeach()
set_tests_properties(conformance-selftest/unexpected_line_fails PROPERTIES WILL_FAIL TRUE)
