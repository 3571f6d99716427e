#include "lang/diagnostics.h"

#include <gtest/gtest.h>

#include <sstream>

namespace hcc::lang {
namespace {

TEST(Diagnostics, RendersLocationSourceLineAndCaret) {
  SourceManager sources;
  int f = sources.add("rover.hcc", "class A {\n  x = foo + 1\n}\n");
  Diagnostics diags(sources);
  auto* d = diags.error({f, {2, 7}, {2, 10}}, "unknown name 'foo'");
  Diagnostics::note(d, {f, {1, 7}, {1, 8}}, "in class 'A'");
  EXPECT_EQ(diags.render(*d),
            "rover.hcc:2:7: error: unknown name 'foo'\n"
            "    x = foo + 1\n"
            "        ^~~\n"
            "rover.hcc:1:7: note: in class 'A'\n"
            "  class A {\n"
            "        ^\n");
}

TEST(Diagnostics, TabsKeepTheCaretAligned) {
  SourceManager sources;
  int f = sources.add("t.hcc", "\tx = y\n");
  Diagnostics diags(sources);
  auto* d = diags.error({f, {1, 6}, {1, 7}}, "m");
  EXPECT_EQ(diags.render(*d), "t.hcc:1:6: error: m\n  \tx = y\n  \t    ^\n");
}

TEST(Diagnostics, NamedWarningsSayTheirNameAndCanBeSilenced) {
  SourceManager sources;
  int f = sources.add("t.hcc", "a\nb\nc\n");
  Diagnostics diags(sources);
  auto* d = diags.warning(Warning::kResetWithoutPrev, {f, {1, 1}, {1, 2}}, "m");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->message, "m [-Wreset-without-prev]");
  EXPECT_EQ(d->severity, Severity::kWarning);
  diags.allow(f, 2, Warning::kResetWithoutPrev);
  EXPECT_EQ(diags.warning(Warning::kResetWithoutPrev, {f, {2, 1}, {2, 2}}, "m"), nullptr);
  EXPECT_NE(diags.warning(Warning::kOverdetermined, {f, {2, 1}, {2, 2}}, "m"), nullptr);
  EXPECT_NE(diags.warning(Warning::kResetWithoutPrev, {f, {3, 1}, {3, 2}}, "m"), nullptr);
  diags.disable(Warning::kOverdetermined);
  EXPECT_EQ(diags.warning(Warning::kOverdetermined, {f, {3, 1}, {3, 2}}, "m"), nullptr);
  EXPECT_FALSE(diags.has_errors());
}

TEST(Diagnostics, WarningNamesRoundTrip) {
  for (Warning w :
       {Warning::kAskAtCreation, Warning::kResetWithoutPrev, Warning::kOverdetermined}) {
    EXPECT_EQ(warning_by_name(warning_name(w)), w);
    EXPECT_NE(warning_names().find(warning_name(w)), std::string::npos);
  }
  EXPECT_FALSE(warning_by_name("no-overdetermined").has_value());
  EXPECT_FALSE(warning_by_name("").has_value());
}

TEST(Diagnostics, CapsTheNumberOfErrorsAndSaysSo) {
  SourceManager sources;
  int f = sources.add("t.hcc", "x\n");
  Diagnostics diags(sources, 3);
  for (int i = 0; i < 5; ++i) diags.error({f, {1, 1}, {1, 2}}, "e");
  EXPECT_EQ(diags.error_count(), 5);
  EXPECT_EQ(diags.all().size(), 3u);
  EXPECT_TRUE(diags.at_limit());
  std::ostringstream out;
  diags.print(out);
  EXPECT_NE(out.str().find("2 more errors not shown (limit 3"), std::string::npos);
}

TEST(Diagnostics, CapsWarningsToo) {
  SourceManager sources;
  int f = sources.add("t.hcc", "x\n");
  Diagnostics diags(sources, 3);
  for (int i = 0; i < 10; ++i) diags.warning({f, {1, 1}, {1, 2}}, "w");
  EXPECT_EQ(diags.all().size(), 3u);
  EXPECT_FALSE(diags.has_errors());
  std::ostringstream out;
  diags.print(out);
  EXPECT_NE(out.str().find("hcc: note: 7 more warnings not shown (limit 3"), std::string::npos);
}

TEST(Diagnostics, NonPrintableBytesAreEscaped) {
  SourceManager sources;
  int f = sources.add("t.hcc", std::string("a\x01"
                                           "b\n",
                                           4));
  Diagnostics diags(sources);
  auto* d = diags.error({f, {1, 2}, {1, 3}}, "m");
  // The caret covers the four cells of the escape.
  EXPECT_EQ(diags.render(*d), "t.hcc:1:2: error: m\n  a\\x01b\n   ^~~~\n");
}

TEST(Diagnostics, InvalidUtf8IsEscapedAndValidUtf8Kept) {
  SourceManager sources;
  // "x = \xFF caf\xC3\xA9 y": a stray byte, then a valid two-byte e-acute, then y at col 13.
  int f = sources.add("t.hcc", "x = \xFF caf\xC3\xA9 y\n");
  Diagnostics diags(sources);
  auto* d = diags.error({f, {1, 13}, {1, 14}}, "bad \xC3(");
  // Each byte of the source line and message is either kept (ASCII, whole UTF-8) or shown
  // as \xNN; the caret counts four cells for an escape and one for a character.
  EXPECT_EQ(diags.render(*d),
            "t.hcc:1:13: error: bad \\xC3(\n"
            "  x = \\xFF caf\xC3\xA9 y\n"
            "                ^\n");  // 2 + len("x = ") + 4 + len(" caf") + 1 + 1 = 16
}

TEST(Diagnostics, TerminalSafeRejectsOverlongAndSurrogates) {
  // Independent facts of RFC 3629: C0 80 is an overlong NUL, ED A0 80 a surrogate, F4 90 80
  // 80 beyond U+10FFFF; E2 82 AC is the euro sign.
  EXPECT_EQ(terminal_safe("\xC0\x80"), "\\xC0\\x80");
  EXPECT_EQ(terminal_safe("\xED\xA0\x80"), "\\xED\\xA0\\x80");
  EXPECT_EQ(terminal_safe("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");
  EXPECT_EQ(terminal_safe("\xE2\x82\xAC"), "\xE2\x82\xAC");
  EXPECT_EQ(terminal_safe("a\tb\x1b[31m"), "a\tb\\x1B[31m");
}

}  // namespace
}  // namespace hcc::lang
