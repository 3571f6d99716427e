# hcc_lang: lexer, parser, AST, checker, diagnostics. Knows nothing of the solver.
bison_target(hcc_parser parser.yy ${CMAKE_CURRENT_BINARY_DIR}/parser.tab.cc
             DEFINES_FILE ${CMAKE_CURRENT_BINARY_DIR}/parser.tab.hh
             COMPILE_FLAGS "-Wall -Werror=conflicts-sr -Werror=conflicts-rr -Werror=other")
flex_target(hcc_lexer lexer.ll ${CMAKE_CURRENT_BINARY_DIR}/lexer.yy.cc)
add_flex_bison_dependency(hcc_lexer hcc_parser)

# Generated code is compiled without the project's strict warnings.
add_library(hcc_lang_generated OBJECT ${BISON_hcc_parser_OUTPUTS} ${FLEX_hcc_lexer_OUTPUTS})
target_include_directories(hcc_lang_generated PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(hcc_lang_generated PUBLIC fmt::fmt)
set_target_properties(hcc_lang_generated PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(hcc_lang STATIC
  source.cc
  diagnostics.cc
  ast.cc
  ast_builder.cc
  ast_dump.cc
  parser.cc
  types.cc
  builtins.cc
  arguments.cc
  loader.cc
  checker.cc
  $<TARGET_OBJECTS:hcc_lang_generated>)
target_include_directories(hcc_lang PUBLIC ${CMAKE_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(hcc_lang PUBLIC fmt::fmt)
hcc_warnings(hcc_lang)
