// Numbers on the command line. Every numeric option of every subcommand, and the value of
// `--param path=value`, is read by one strict parser: plain decimal notation only
// (`2`, `-0.5`, `1e-3`), no hexadecimal (`0x10`), no `inf` or `nan`, and nothing that
// overflows (`1e999`) or underflows to zero or a subnormal (`1e-999`). strtod and
// CLI11 accept all of those; a model value that silently became 16, infinity or 0 is
// worse than a usage error. The range rules of each option (positive, at most ...) are
// checked by the subcommand, which can say the rule.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace hcc::cli {

/// The value of `text` when it is a finite decimal number that a double holds (normal or
/// zero); otherwise nullopt and, if `why` is given, the reason ("not a decimal number",
/// "too large for a double", ...).
std::optional<double> parse_decimal(std::string_view text, std::string* why = nullptr);

/// A CLI11 check for a floating-point option: `parse_decimal` must accept the text.
CLI::Validator decimal_number();
/// A CLI11 check for an integer option: optional sign and decimal digits only.
CLI::Validator whole_number();

}  // namespace hcc::cli
