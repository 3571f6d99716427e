#include "cli/number_option.h"

#include <gtest/gtest.h>

#include <string>

namespace hcc::cli {
namespace {

TEST(ParseDecimal, PlainDecimalNumbers) {
  EXPECT_EQ(parse_decimal("2"), 2.0);
  EXPECT_EQ(parse_decimal("-0.5"), -0.5);
  EXPECT_EQ(parse_decimal("+.25"), 0.25);
  EXPECT_EQ(parse_decimal("3."), 3.0);
  EXPECT_EQ(parse_decimal("1e-3"), 0.001);
  EXPECT_EQ(parse_decimal("2.5E+2"), 250.0);
  EXPECT_EQ(parse_decimal("0"), 0.0);
  EXPECT_EQ(parse_decimal("0.000e5"), 0.0);        // zero written with an exponent is zero
  EXPECT_EQ(parse_decimal("1e308"), 1e308);        // the largest decade a double holds
  EXPECT_EQ(parse_decimal("2.3e-308"), 2.3e-308);  // still a normal double
}

TEST(ParseDecimal, RejectsWhatStrtodWouldBend) {
  for (const char* s : {"", "-", ".", "e5", "1e", "1e+", "0x10", "0X1p3", "inf", "-inf", "nan",
                        "NaN", "infinity", "1,5", " 1", "1 ", "2x", "--1", "1e5.5"}) {
    std::string why;
    EXPECT_FALSE(parse_decimal(s, &why)) << s;
    EXPECT_NE(why.find("not a decimal number"), std::string::npos) << s;
  }
  std::string why;
  EXPECT_FALSE(parse_decimal("1e999", &why));
  EXPECT_EQ(why, "too large for a double");
  EXPECT_FALSE(parse_decimal("-1e309", &why));
  EXPECT_EQ(why, "too large for a double");
  EXPECT_FALSE(parse_decimal("1e-999", &why));
  EXPECT_NE(why.find("too small"), std::string::npos);
  EXPECT_FALSE(parse_decimal("1e-310", &why));  // a subnormal
  EXPECT_NE(why.find("too small"), std::string::npos);
}

TEST(Validators, DecimalAndWholeNumbers) {
  auto dec = decimal_number();
  auto whole = whole_number();
  std::string s = "1e-3";
  EXPECT_EQ(dec(s), "");
  s = "0x10";
  EXPECT_NE(dec(s), "");
  s = "-42";
  EXPECT_EQ(whole(s), "");
  for (const char* bad : {"1.0", "1e3", "0x10", "", "+", "1234567890123456789"}) {
    s = bad;
    EXPECT_NE(whole(s), "") << bad;
  }
}

}  // namespace
}  // namespace hcc::cli
