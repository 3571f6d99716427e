#include "cli/number_option.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace hcc::cli {

namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// [+-]? (D+ (. D*)? | . D+) ([eE] [+-]? D+)?  -- the whole text, nothing else.
bool decimal_syntax(std::string_view s, bool& nonzero_digit) {
  size_t i = 0, n = s.size();
  nonzero_digit = false;
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  size_t digits = 0;
  for (; i < n && is_digit(s[i]); ++i, ++digits) nonzero_digit = nonzero_digit || s[i] != '0';
  if (i < n && s[i] == '.') {
    ++i;
    for (; i < n && is_digit(s[i]); ++i, ++digits) nonzero_digit = nonzero_digit || s[i] != '0';
  }
  if (digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    size_t exp_digits = 0;
    for (; i < n && is_digit(s[i]); ++i) ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == n;
}

}  // namespace

std::optional<double> parse_decimal(std::string_view text, std::string* why) {
  auto fail = [&](const char* reason) -> std::optional<double> {
    if (why) *why = reason;
    return std::nullopt;
  };
  bool nonzero = false;
  if (!decimal_syntax(text, nonzero)) {
    return fail("not a decimal number (digits, an optional point and exponent, e.g. 2.5e-3)");
  }
  std::string s(text);
  errno = 0;
  double v = std::strtod(s.c_str(), nullptr);
  if (std::isinf(v) || (errno == ERANGE && std::abs(v) >= 1.0)) {
    return fail("too large for a double");
  }
  if ((nonzero && v == 0.0) || std::fpclassify(v) == FP_SUBNORMAL) {
    return fail("too small for a double (it would underflow to 0 or lose precision)");
  }
  return v;
}

CLI::Validator decimal_number() {
  return CLI::Validator(
      [](std::string& s) {
        std::string why;
        return parse_decimal(s, &why) ? std::string() : "'" + s + "' is " + why;
      },
      "NUMBER", "decimal_number");
}

CLI::Validator whole_number() {
  return CLI::Validator(
      [](std::string& s) {
        size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
        bool ok = i < s.size() && s.size() - i <= 18;
        for (size_t k = i; ok && k < s.size(); ++k) ok = is_digit(s[k]);
        return ok ? std::string() : "'" + s + "' is not a whole number (decimal digits only)";
      },
      "INT", "whole_number");
}

}  // namespace hcc::cli
