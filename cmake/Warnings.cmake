# Strict warnings for the project's own targets (never for generated parser code).
function(hcc_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
    -Wold-style-cast -Woverloaded-virtual -Wimplicit-fallthrough -Wpedantic)
  if(HCC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
