#include "lang/parser.h"

#include <fmt/format.h>

#include "lang/parse_context.h"
#include "parser.tab.hh"

namespace hcc::lang {

void* scanner_create(ParseContext& ctx, const std::string& text, void** buffer);
void scanner_destroy(void* scanner, void* buffer);

std::string nesting_too_deep_message() {
  return fmt::format(
      "nesting too deep: more than {} levels of expressions or agents (split it up with "
      "intermediate variables)",
      kMaxTreeDepth);
}

Program parse(const SourceManager& sources, int file, Diagnostics& diags) {
  ParseContext ctx(sources, diags, file);
  void* buffer = nullptr;
  ctx.scanner = scanner_create(ctx, sources.text(file), &buffer);
  yy::BisonParser parser(ctx);
  int rc = 1;
  try {
    rc = parser.parse();
  } catch (const std::bad_alloc&) {
    diags.error({file, {1, 1}, {1, 1}}, "out of memory while parsing");
  }
  scanner_destroy(ctx.scanner, buffer);
  if (rc != 0 && !diags.has_errors()) {
    diags.error({file, ctx.pos, ctx.pos}, "could not parse this file");
  }
  if (ctx.fatal) ctx.program.items.clear();
  return std::move(ctx.program);
}

}  // namespace hcc::lang
