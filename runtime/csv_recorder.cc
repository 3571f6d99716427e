#include "runtime/csv_recorder.h"

#include <charconv>
#include <cmath>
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

// The longest shortest form of a double: sign, 17 digits, point, `e-308` (24), with room.
constexpr size_t kNumberChars = 32;

void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";  // the sign of a NaN means nothing to a reader
    return;
  }
  char tmp[kNumberChars];
  // `+ 0.0` turns -0 into 0 (a solver's -0 is noise to a reader).
  auto r = std::to_chars(tmp, tmp + sizeof tmp, v + 0.0);
  out.append(tmp, r.ptr);
}

CsvRecorder::CsvRecorder(std::ostream& csv, std::ostream* events, std::vector<std::string> patterns)
    : csv_(csv), events_(events), patterns_(std::move(patterns)) {}

namespace {

void write(std::ostream& os, const std::string& b) {
  os.write(b.data(), static_cast<std::streamsize>(b.size()));
}

}  // namespace

void CsvRecorder::begin(const Model& model) {
  buf_ = "time";
  std::vector<bool> matched(patterns_.size(), false);
  for (size_t i = 0; i < model.vars.size(); ++i) {
    const Variable& v = model.vars[i];
    if (v.local) continue;
    bool keep = patterns_.empty();
    for (size_t k = 0; k < patterns_.size(); ++k) {
      if (glob_match(patterns_[k], v.path)) keep = matched[k] = true;
    }
    if (!keep) continue;
    columns_.push_back(static_cast<int>(i));
    buf_ += ',';
    buf_ += v.path;
  }
  buf_ += '\n';
  write(csv_, buf_);
  for (size_t k = 0; k < patterns_.size(); ++k) {
    if (!matched[k]) unmatched_.push_back(patterns_[k]);
  }
  if (events_) *events_ << "time,cause,changed\n";
}

void CsvRecorder::row(double t, const Model& model, bool left_limit) {
  // At t = 0 there is no left limit to show: the first row is the initial state.
  if (left_limit && last_t_ < 0) return;
  // A step row exactly at a point's time is the same as the point's left-limit row.
  if (!left_limit && last_t_ == t && !last_left_) return;
  buf_.clear();
  append_number(buf_, t);
  for (int i : columns_) {
    buf_ += ',';
    append_number(buf_, model.vars[static_cast<size_t>(i)].value);
  }
  buf_ += '\n';
  write(csv_, buf_);
  last_t_ = t;
  last_left_ = left_limit;
}

void CsvRecorder::event(double t, const std::string& cause, const std::vector<int>& changed,
                        const Model& model) {
  if (!events_) return;
  std::string list;
  for (int i : changed) {
    const Variable& v = model.vars[static_cast<size_t>(i)];
    // Only real changes: not 0 -> -0, not NaN -> NaN.
    if (v.left == v.value || (std::isnan(v.left) && std::isnan(v.value))) continue;
    if (!list.empty()) list += "; ";
    list += v.path;
    list += ": ";
    append_number(list, v.left);
    list += " -> ";
    append_number(list, v.value);
  }
  std::string c = cause;
  while (!c.empty() && c.back() == ' ') c.pop_back();
  std::string b;
  append_number(b, t);
  b += ",\"";
  b += c;
  b += "\",\"";
  b += list;
  b += "\"\n";
  write(*events_, b);
}

void CsvRecorder::end() {
  csv_.flush();
  if (events_) events_->flush();
}

}  // namespace hcc::runtime
