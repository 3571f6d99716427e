// The random model generator of the oracle, with one feature flag per pattern.
//
// A model is drawn from a seed and a feature set; the same pair always gives the same
// model. Features only widen the choice (a model may use fewer than are enabled). The
// generator does not try to avoid ill-posed models: the reference rejects them and the
// driver draws again from a derived seed, so the accepted models stay an unbiased sample.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tests/oracle/model.h"

namespace hcc::oracle {

enum Feature : uint32_t {
  kModes = 1u << 0,           // rates chosen by `always if m == k then x' = c` over a discrete int
  kIfElse = 1u << 1,          // rates by `always if m == 1 then x' = a else x' = b` (a default)
  kUnless = 1u << 2,          // rates by `always unless m == 1 then x' = b, always if m == 1 ...`
  kCmpGuard = 1u << 3,        // rates by `always if y >= a then x' = c0 else x' = c1`
  kWhen = 1u << 4,            // `when x >= a do { resets, mode changes }`
  kEvery = 1u << 5,           // `every x >= a do { n = prev(n) + 1, ... }`
  kWait = 1u << 6,            // `wait d do { ... }`
  kWatching = 1u << 7,        // `do always x' = c watching g`, `do every g do A watching h`
  kPrint = 1u << 8,           // `print("tag", time, x)` in watcher bodies
  kTimeGuard = 1u << 9,       // guards on `time`
  kMultiObj = 1u << 10,       // several objects of one class, with parameter overrides
  kTwoClass = 1u << 11,       // two classes that share member names (both states)
  kAlg = 1u << 12,            // an algebraic `always v = 2 * time + c`, guards on it
  kNameClash = 1u << 13,      // `v` a state in one class and algebraic in the other
  kSawtooth = 1u << 14,       // `always if x >= a then x = b` (a reset under always)
  kBoolTell = 1u << 15,       // `always f = (x > a)` and `when f do ...`
  kEdgeAfter = 1u << 16,      // resets that land exactly on a guard's boundary (edges right after)
  kSimultaneous = 1u << 17,   // a wait and a root at the same time
  kSelfReset = 1u << 18,      // a when/every body resets the variable its own guard reads
  kModeSwitch = 1u << 19,     // a when/every body changes the mode that rate asks read
  kAbortWait = 1u << 20,      // `do wait d do A watching g`: g may abort the wait
  kExactBoundary = 1u << 21,  // a guard exactly on its boundary, not at its own root
  kDefaultOrder = 1u << 22,   // chained defaults: p's default decides q's guard
  kDiscBool = 1u << 23,       // `discrete bool b`: rates by `if b then ... else ...`, tells
};

struct FeatureInfo {
  Feature bit;
  const char* name;
  const char* what;
};

/// Every feature, in bit order.
const std::vector<FeatureInfo>& all_features();

/// Parses "all", "ci", "none" or a comma list of names, each optionally prefixed by
/// '+' (add) or '-' (remove), applied left to right ("ci,+sawtooth"). False on an unknown
/// name (then `error` says which).
bool parse_features(const std::string& text, uint32_t& out, std::string& error);

/// The comma list of the features in `f`.
std::string feature_names(uint32_t f);

/// The features the CI case enables: all but the known failures (known_failures.h).
uint32_t ci_features();

/// A random model of the class in model.h using (some of) the features in `f`.
Model generate(uint64_t seed, uint32_t f);

}  // namespace hcc::oracle
