// `hcc run FILE --until T ...`: check, instantiate and simulate a model, writing the CSV
// (and the events log) as the run goes. Exit 0, 64 usage, 65 model error, 70 run failure
// (the output up to the failure is kept).
#pragma once

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace hcc::cli {

struct RunOptions {
  std::string file;
  double until = 0.0;
  double dt = 0.0;  // 0: until / 100
  std::string out;  // "-" for standard output; empty: FILE's stem + ".csv"
  std::string events;
  std::vector<std::string> record;
  std::vector<std::string> params;  // path=value
  std::vector<std::string> include_dirs;
  double rtol = 1e-6;
  double atol = 1e-8;
  int zeno_points = 50;
  double zeno_window = 1e-8;
  int max_errors = 20;
  bool stats = false;
};

int run_model(const RunOptions& options, std::ostream& out, std::ostream& err);

}  // namespace hcc::cli
