// The features the engine is known to get wrong today: the one place that lists them.
//
// The CI case runs every other feature (ci_features()); each entry here has a disabled
// ctest case (oracle/known_failing/<name>) that runs the oracle with the feature added.
// An entry that passes alone (passes_alone) is run in CI by itself on top of the others
// (oracle/alone/<name>) and is left out of `ci` only because the features combined still
// fail (the disabled case oracle/known_failing/all). When a fix lands, delete its entry:
// the CI case then covers it.
#pragma once

#include <cstdint>
#include <vector>

namespace hcc::oracle {

struct KnownFailure {
  uint32_t feature;   // a Feature bit (generator.h)
  const char* repro;  // a minimal model (hcc run --until 2 --dt 0.25)
  const char* engine_does;
  const char* expected;  // what docs/semantics.md says
  bool passes_alone = false;
};

const std::vector<KnownFailure>& known_failures();

}  // namespace hcc::oracle
