// Runs a model text through the library (loader, checker, instantiate, Engine) in-process
// and keeps its CSV rows and print output as a Trajectory, for the oracle's comparisons.
#pragma once

#include <string>

#include "tests/oracle/reference.h"

namespace hcc::oracle {

struct EngineResult {
  bool ok = false;
  std::string error;  // a check or run error
  Trajectory traj;
};

EngineResult run_engine(const std::string& text, double until, double dt);

}  // namespace hcc::oracle
