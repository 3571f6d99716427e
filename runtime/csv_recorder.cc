#include "runtime/csv_recorder.h"

#include <fmt/format.h>

#include <ostream>

namespace hcc::runtime {

bool glob_match(const std::string& pattern, const std::string& path) {
  // Iterative matcher with backtracking to the last '*'.
  size_t p = 0, s = 0, star = std::string::npos, mark = 0;
  while (s < path.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == path[s])) {
      ++p;
      ++s;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = s;
    } else if (star != std::string::npos) {
      p = star + 1;
      s = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

CsvRecorder::CsvRecorder(std::ostream& csv, std::ostream* events, std::vector<std::string> patterns)
    : csv_(csv), events_(events), patterns_(std::move(patterns)) {}

void CsvRecorder::begin(const Model& model) {
  csv_ << "time";
  for (size_t i = 0; i < model.vars.size(); ++i) {
    const Variable& v = model.vars[i];
    if (v.local) continue;
    bool keep = patterns_.empty();
    for (const auto& p : patterns_) keep = keep || glob_match(p, v.path);
    if (!keep) continue;
    columns_.push_back(static_cast<int>(i));
    csv_ << "," << v.path;
  }
  csv_ << "\n";
  if (events_) *events_ << "time,cause,changed\n";
}

void CsvRecorder::row(double t, const Model& model, bool left_limit) {
  // At t = 0 there is no left limit to show: the first row is the initial state.
  if (left_limit && last_t_ < 0) return;
  // A step row exactly at a point's time is the same as the point's left-limit row.
  if (!left_limit && last_t_ == t && !last_left_) return;
  csv_ << fmt::format("{:.17g}", t);
  // `+ 0.0` turns -0 into 0 (a solver's -0 is noise to a reader).
  for (int i : columns_)
    csv_ << fmt::format(",{:.17g}", model.vars[static_cast<size_t>(i)].value + 0.0);
  csv_ << "\n";
  last_t_ = t;
  last_left_ = left_limit;
}

void CsvRecorder::event(double t, const std::string& cause, const std::vector<int>& changed,
                        const Model& model) {
  if (!events_) return;
  std::string list;
  for (int i : changed) {
    const Variable& v = model.vars[static_cast<size_t>(i)];
    list +=
        fmt::format("{}{}: {:.10g} -> {:.10g}", list.empty() ? "" : "; ", v.path, v.left, v.value);
  }
  std::string c = cause;
  while (!c.empty() && c.back() == ' ') c.pop_back();
  *events_ << fmt::format("{:.17g},\"{}\",\"{}\"\n", t, c, list);
}

void CsvRecorder::end() {
  csv_.flush();
  if (events_) events_->flush();
}

}  // namespace hcc::runtime
