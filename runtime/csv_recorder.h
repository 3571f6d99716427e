// The run's output files: a CSV of the recorded variables and an optional events log.
//
// Rows are written as they come (streamed, never held), so a run that fails keeps
// everything up to the failure. CSV: `time,<dotted paths>`; a row at every output step
// and two rows at each point phase (the left limit, then the new value); bools as 0/1;
// numbers in the shortest form that reads back as the same double (`0.03`, not
// `0.029999999999999999`; std::to_chars, fixed or exponent notation, whichever is
// shorter), never `-0`. Each row (and each events line) is formatted into one buffer,
// reused from row to row, and written with one call, so an output that stops mid-run ends
// in whole rows.
#pragma once

#include <fstream>
#include <iosfwd>
#include <string>
#include <vector>

#include "runtime/engine.h"

namespace hcc::runtime {

class CsvRecorder : public Recorder {
 public:
  /// `patterns`: glob patterns (`*`, `?`) over dotted paths; empty records every variable.
  CsvRecorder(std::ostream& csv, std::ostream* events, std::vector<std::string> patterns);
  void begin(const Model& model) override;
  void row(double t, const Model& model, bool left_limit) override;
  void event(double t, const std::string& cause, const std::vector<int>& changed,
             const Model& model) override;
  void end() override;
  /// The number of recorded columns (after `begin`).
  size_t columns() const { return columns_.size(); }
  /// The patterns that matched no variable of the model (after `begin`).
  const std::vector<std::string>& unmatched() const { return unmatched_; }

 private:
  std::ostream& csv_;
  std::ostream* events_;
  std::vector<std::string> patterns_;
  std::vector<int> columns_;
  std::vector<std::string> unmatched_;
  std::string buf_;  // the row being formatted (its capacity kept between rows)
  double last_t_ = -1.0;
  bool last_left_ = false;
};

/// Appends `v` in the shortest form that strtod reads back as the same double (`0.03`,
/// `1e-07`, `15`, `1.5e+300`, `5e-324`); -0 as `0`, infinities as `inf` / `-inf`, NaN as
/// `nan`.
void append_number(std::string& out, double v);

/// True when `path` matches the glob `pattern` (`*` any run, `?` one character).
bool glob_match(const std::string& pattern, const std::string& path);

}  // namespace hcc::runtime
