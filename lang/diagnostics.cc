#include "lang/diagnostics.h"

#include <fmt/format.h>

#include <ostream>

namespace hcc::lang {

Diagnostic* Diagnostics::error(SourceRange range, std::string message) {
  ++errors_;
  if (errors_ > max_errors_) {
    ++suppressed_;
    return nullptr;
  }
  diags_.push_back({Severity::kError, range, std::move(message), {}});
  return &diags_.back();
}

Diagnostic* Diagnostics::warning(SourceRange range, std::string message) {
  if (errors_ >= max_errors_) return nullptr;
  diags_.push_back({Severity::kWarning, range, std::move(message), {}});
  return &diags_.back();
}

namespace {

struct WarningInfo {
  Warning w;
  const char* name;
};
constexpr WarningInfo kWarnings[] = {
    {Warning::kAskAtCreation, "ask-at-creation"},
    {Warning::kResetWithoutPrev, "reset-without-prev"},
    {Warning::kOverdetermined, "overdetermined"},
};

}  // namespace

const char* warning_name(Warning w) {
  for (const auto& i : kWarnings) {
    if (i.w == w) return i.name;
  }
  return "?";
}

std::optional<Warning> warning_by_name(std::string_view name) {
  for (const auto& i : kWarnings) {
    if (name == i.name) return i.w;
  }
  return std::nullopt;
}

std::string warning_names() {
  std::string s;
  for (const auto& i : kWarnings) {
    if (!s.empty()) s += ", ";
    s += i.name;
  }
  return s;
}

Diagnostic* Diagnostics::warning(Warning w, SourceRange range, std::string message) {
  if (disabled_.count(w)) return nullptr;
  if (range.valid() && allowed_.count({range.file, range.begin.line, w})) {
    return nullptr;
  }
  return warning(range, fmt::format("{} [-W{}]", message, warning_name(w)));
}

void Diagnostics::note(Diagnostic* d, SourceRange range, std::string message) {
  if (d == nullptr) return;
  d->notes.push_back({Severity::kNote, range, std::move(message), {}});
}

namespace {

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::kError:
      return "error";
    case Severity::kWarning:
      return "warning";
    case Severity::kNote:
      return "note";
  }
  return "error";
}

// Non-printable bytes in a source line would garble the terminal; show them as '?'.
std::string printable(std::string_view line) {
  std::string s;
  s.reserve(line.size());
  for (char c : line) {
    auto u = static_cast<unsigned char>(c);
    s.push_back((u == '\t' || (u >= 0x20 && u != 0x7f)) ? c : '?');
  }
  return s;
}

}  // namespace

std::string Diagnostics::render(const Diagnostic& d) const {
  std::string out;
  auto one = [&](const Diagnostic& x) {
    if (!x.range.valid()) {
      out += fmt::format("hcc: {}: {}\n", severity_name(x.severity), x.message);
      return;
    }
    const auto& r = x.range;
    out += fmt::format("{}:{}:{}: {}: {}\n", sources_.name(r.file), r.begin.line, r.begin.column,
                       severity_name(x.severity), x.message);
    std::string line = printable(sources_.line_text(r.file, r.begin.line));
    if (line.size() > 400) return;  // a minified or binary line: the location is enough
    out += "  " + line + "\n";
    std::string caret(2, ' ');
    for (int i = 1; i < r.begin.column && static_cast<size_t>(i) <= line.size(); ++i) {
      caret.push_back(line[static_cast<size_t>(i - 1)] == '\t' ? '\t' : ' ');
    }
    caret.push_back('^');
    int end_col = (r.end.line == r.begin.line) ? r.end.column : static_cast<int>(line.size()) + 1;
    for (int i = r.begin.column + 1; i < end_col; ++i) caret.push_back('~');
    out += caret + "\n";
  };
  one(d);
  for (const auto& n : d.notes) one(n);
  return out;
}

void Diagnostics::print(std::ostream& out) const {
  for (const auto& d : diags_) out << render(d);
  if (suppressed_ > 0) {
    out << fmt::format("hcc: note: {} more error{} not shown (limit {}; see --max-errors)\n",
                       suppressed_, suppressed_ == 1 ? "" : "s", max_errors_);
  }
}

}  // namespace hcc::lang
