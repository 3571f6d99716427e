// A function evaluated outside its domain (a terrain query off the map, say).
//
// Thrown by native functions. Inside an integrator's trial step it is recoverable: the
// step is only a guess, so IDA is told to retry with a smaller one (IntervalSolver). Only
// when the integrator cannot get past it, or at a converged state, is it an error of the
// run, and then its message says what was evaluated where.
#pragma once

#include <stdexcept>

namespace hcc::solver {

class DomainError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hcc::solver
