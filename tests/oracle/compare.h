// Compares two trajectories the way a user reads a run's CSV.
//
// Rows are grouped by time (rows closer than kGroupTime belong to one group): a grid step
// is a group of one row, a point phase a group of two (left limit, new value), several
// point phases at one time one larger group. Groups are compared in order: their times,
// and the values of their first row (the left limit) and their last row (the value the
// run goes on from); how many point phases one time took is not compared. Columns are
// matched by name. Print lines are compared as a multiset (the order of prints within one
// instant is the order of execution, which the fixed point does not fix), numbers within
// the tolerance.
#pragma once

#include <string>

#include "tests/oracle/reference.h"

namespace hcc::oracle {

constexpr double kGroupTime = 1e-9;

/// Empty when equal within `tol` (absolute plus relative), else the first difference.
std::string compare(const Trajectory& expected, const Trajectory& got, double tol);

}  // namespace hcc::oracle
