#include "tests/conformance/expectations.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <sstream>

namespace hcc::conformance {

namespace {

std::string trim(std::string s) {
  size_t b = s.find_first_not_of(" \t\r");
  size_t e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::string base_name(const std::string& p) { return std::filesystem::path(p).filename().string(); }

}  // namespace

Expectations parse_expectations(const std::string& text) {
  Expectations x;
  static const std::regex diag(
      R"(//\s*expect (error|warning)(?: in ([^\s:]+))?(?: line (\d+))?(?::\s?(.*))?$)");
  static const std::regex output(R"(//\s*expect: ?(.*)$)");
  static const std::regex runtime(R"(//\s*expect runtime error: ?(.*)$)");
  static const std::regex exit_re(R"(//\s*expect exit: *(\d+))");
  static const std::regex args_re(R"(//\s*args: *(.*)$)");
  static const std::regex no_warnings(R"(//\s*expect no warnings\s*$)");
  static const std::regex other_output(R"(//\s*expect other output\b)");
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::smatch m;
    if (std::regex_search(line, m, runtime)) {
      x.runtime_errors.push_back(trim(m[1]));
    } else if (std::regex_search(line, m, diag)) {
      ExpectedDiagnostic d;
      d.severity = m[1];
      d.file = m[2];
      d.line = m[3].matched ? std::stoi(m[3]) : n;
      d.text = m[4].matched ? trim(m[4]) : "";
      x.diagnostics.push_back(d);
    } else if (std::regex_search(line, m, output)) {
      x.output.push_back(m[1]);
    } else if (std::regex_search(line, m, exit_re)) {
      x.exit_code = std::stoi(m[1]);
    } else if (std::regex_search(line, m, no_warnings)) {
      x.no_warnings = true;
    } else if (std::regex_search(line, m, other_output)) {
      x.other_output = true;
    } else if (std::regex_search(line, m, args_re)) {
      std::istringstream words(m[1].str());
      std::string w;
      while (words >> w) x.args.push_back(w);
    }
  }
  if (x.args.empty()) x.args.push_back("check");
  return x;
}

std::vector<ReportedDiagnostic> parse_diagnostics(const std::string& err) {
  std::vector<ReportedDiagnostic> v;
  static const std::regex re(R"(^(.+):(\d+):(\d+): (error|warning|note): (.*)$)");
  std::istringstream in(err);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, re)) {
      v.push_back({m[1], std::stoi(m[2]), std::stoi(m[3]), m[4], m[5]});
    }
  }
  return v;
}

std::vector<std::string> compare(const Expectations& want, const std::string& case_file,
                                 int exit_code, const std::string& out, const std::string& err,
                                 bool any_order) {
  std::vector<std::string> problems;
  auto reported = parse_diagnostics(err);
  std::vector<bool> used(reported.size(), false);
  std::string self = base_name(case_file);
  bool any_error = false;
  for (const auto& d : want.diagnostics) {
    if (d.severity == "error") any_error = true;
    std::string file = d.file.empty() ? self : d.file;
    bool found = false;
    for (size_t i = 0; i < reported.size(); ++i) {
      const auto& r = reported[i];
      if (used[i] || r.severity != d.severity || r.line != d.line || base_name(r.file) != file) {
        continue;
      }
      if (r.message.find(d.text) == std::string::npos) continue;
      used[i] = true;
      found = true;
      break;
    }
    if (!found) {
      problems.push_back(
          fmt::format("missing {} at {}:{}: \"{}\"", d.severity, file, d.line, d.text));
    }
  }
  for (size_t i = 0; i < reported.size(); ++i) {
    const auto& r = reported[i];
    if (used[i] || r.severity == "note") continue;
    // A run error is printed as a located diagnostic; `expect runtime error` covers it.
    if (!want.runtime_errors.empty()) continue;
    if (r.severity == "warning" && !want.no_warnings) continue;  // need not be listed
    problems.push_back(fmt::format("unexpected {} at {}:{}:{}: {}", r.severity, r.file, r.line,
                                   r.column, r.message));
  }
  for (const auto& text : want.runtime_errors) {
    if (err.find(text) == std::string::npos) {
      problems.push_back(fmt::format("stderr does not contain \"{}\"", text));
    }
  }
  // Expected output lines must appear in order, as whole lines.
  std::istringstream in(out);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  if (any_order) {
    std::vector<bool> taken(lines.size(), false);
    for (const auto& w : want.output) {
      size_t k = 0;
      while (k < lines.size() && (taken[k] || lines[k] != w)) ++k;
      if (k == lines.size()) {
        problems.push_back(fmt::format("output has no line \"{}\" (in any order)", w));
        continue;
      }
      taken[k] = true;
    }
  } else {
    size_t pos = 0;
    for (const auto& w : want.output) {
      while (pos < lines.size() && lines[pos] != w) ++pos;
      if (pos == lines.size()) {
        problems.push_back(fmt::format("output has no line \"{}\" (in order)", w));
        break;
      }
      ++pos;
    }
  }
  // A case that names its output names all of it: a line it does not name (a `print("wrong: ...")`
  // that fired, an event printed twice) fails it.
  if (problems.empty() && !want.output.empty() && !want.other_output &&
      lines.size() > want.output.size()) {
    std::vector<std::string> expected_lines = want.output;
    std::string extra;
    for (const auto& l : lines) {
      auto it = std::find(expected_lines.begin(), expected_lines.end(), l);
      if (it != expected_lines.end()) {
        expected_lines.erase(it);
      } else if (extra.empty()) {
        extra = l;
      }
    }
    problems.push_back(
        fmt::format("output has {} line(s) the case does not expect, the first "
                    "\"{}\"",
                    lines.size() - want.output.size(), extra));
  }
  int expected_exit = want.exit_code;
  if (expected_exit < 0) expected_exit = any_error ? 65 : (!want.runtime_errors.empty() ? 70 : 0);
  if (exit_code != expected_exit) {
    problems.push_back(fmt::format("exit code {}, expected {}", exit_code, expected_exit));
  }
  return problems;
}

}  // namespace hcc::conformance
