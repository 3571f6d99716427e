# ASan + UBSan for every target when HCC_SANITIZE is on. UBSan aborts on the first error so
# a test cannot pass with undefined behaviour in it.
if(HCC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
