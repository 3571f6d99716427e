#include "lang/diagnostics.h"

#include <fmt/format.h>

#include <algorithm>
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
  if (warnings_ >= max_errors_) {  // a generated model could warn a million times
    ++suppressed_warnings_;
    return nullptr;
  }
  ++warnings_;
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

// The length of the well-formed UTF-8 sequence at `s[i]` (RFC 3629: no overlong forms, no
// surrogates, nothing past U+10FFFF), or 0 if the bytes there are not one.
size_t utf8_length(std::string_view s, size_t i) {
  auto at = [&](size_t k) { return k < s.size() ? static_cast<unsigned char>(s[k]) : 0u; };
  unsigned c = at(i);
  auto cont = [](unsigned b) { return b >= 0x80 && b <= 0xBF; };
  if (c >= 0xC2 && c <= 0xDF) return cont(at(i + 1)) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    unsigned lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
    return at(i + 1) >= lo && at(i + 1) <= hi && cont(at(i + 2)) ? 3 : 0;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    unsigned lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
    return at(i + 1) >= lo && at(i + 1) <= hi && cont(at(i + 2)) && cont(at(i + 3)) ? 4 : 0;
  }
  return 0;
}

}  // namespace

std::string terminal_safe(std::string_view text, std::vector<int>* widths) {
  std::string s;
  s.reserve(text.size());
  if (widths != nullptr) widths->assign(text.size(), 0);
  for (size_t i = 0; i < text.size();) {
    auto u = static_cast<unsigned char>(text[i]);
    size_t n = u < 0x80 ? 1 : utf8_length(text, i);
    if (u == '\t' || (u >= 0x20 && u < 0x7f) || n > 1) {
      s.append(text.substr(i, n));  // printable ASCII, a tab, or a whole UTF-8 character
      if (widths != nullptr) (*widths)[i] = 1;
      i += n;
      continue;
    }
    s += fmt::format("\\x{:02X}", u);  // a control byte or a byte of broken UTF-8
    if (widths != nullptr) (*widths)[i] = 4;
    ++i;
  }
  return s;
}

namespace {}  // namespace

std::string Diagnostics::render(const Diagnostic& d) const {
  std::string out;
  auto one = [&](const Diagnostic& x) {
    if (!x.range.valid()) {
      out += fmt::format("hcc: {}: {}\n", severity_name(x.severity), x.message);
      return;
    }
    const auto& r = x.range;
    out += fmt::format("{}:{}:{}: {}: {}\n", sources_.name(r.file), r.begin.line, r.begin.column,
                       severity_name(x.severity), terminal_safe(x.message));
    std::string_view raw = sources_.line_text(r.file, r.begin.line);
    if (raw.size() > 400) return;  // a minified or binary line: the location is enough
    std::vector<int> widths;       // display cells of each byte of the line
    std::string line = terminal_safe(raw, &widths);
    out += "  " + line + "\n";
    std::string caret(2, ' ');
    auto begin = static_cast<size_t>(std::max(r.begin.column, 1) - 1);  // byte offsets
    size_t end = r.end.line == r.begin.line ? static_cast<size_t>(std::max(r.end.column, 1) - 1)
                                            : raw.size();
    for (size_t i = 0; i < begin && i < raw.size(); ++i) {
      caret.append(static_cast<size_t>(widths[i]), raw[i] == '\t' ? '\t' : ' ');
    }
    caret.push_back('^');
    int tildes = -1;  // the caret stands for the first cell
    for (size_t i = begin; i < end && i < raw.size(); ++i) tildes += widths[i];
    if (end > raw.size()) tildes += static_cast<int>(end - std::max(begin, raw.size()));
    if (tildes > 0) caret.append(static_cast<size_t>(tildes), '~');
    out += caret + "\n";
  };
  one(d);
  for (const auto& n : d.notes) one(n);
  return out;
}

void Diagnostics::print(std::ostream& out) const {
  for (const auto& d : diags_) out << render(d);
  if (suppressed_warnings_ > 0) {
    out << fmt::format("hcc: note: {} more warning{} not shown (limit {}; see --max-errors)\n",
                       suppressed_warnings_, suppressed_warnings_ == 1 ? "" : "s", max_errors_);
  }
  if (suppressed_ > 0) {
    out << fmt::format("hcc: note: {} more error{} not shown (limit {}; see --max-errors)\n",
                       suppressed_, suppressed_ == 1 ? "" : "s", max_errors_);
  }
}

}  // namespace hcc::lang
