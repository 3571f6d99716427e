// The generated oracle: draws models, runs the engine and the reference on each, and
// compares; then runs each model again with its agents and objects shuffled and compares
// the engine with itself.
//
//   oracle [--seed S] [--count N] [--features LIST] [--no-shuffle] [--print] [--tol T]
//
// Model i uses seed S + i; `oracle --seed S --features LIST` reproduces model S alone
// (with --print it shows the text). Exit 0 when every model agrees, 1 on a mismatch, 64
// on a usage error.
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>

#include "tests/oracle/compare.h"
#include "tests/oracle/engine_run.h"
#include "tests/oracle/generator.h"
#include "tests/oracle/known_failures.h"
#include "tests/oracle/reference.h"

namespace {

using namespace hcc::oracle;

// Draws per model before giving up: most rejections are coincidences of event times.
constexpr int kMaxAttempts = 200;
// Values are exact dyadics; the engine's only error is its root location (~1e-12 s).
constexpr double kTolerance = 1e-7;
// The engine against itself on a shuffled model: the same computation in another order.
constexpr double kShuffleTolerance = 1e-9;
// Failures shown in full (the rest are counted, with their seeds).
constexpr int kMaxShown = 1;

uint64_t mix(uint64_t x) {  // splitmix64
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

int usage(const std::string& why) {
  std::cerr << "oracle: " << why << "\n"
            << "usage: oracle [--seed S] [--count N] [--features LIST] [--no-shuffle] "
               "[--print] [--tol T] [--list-features]\n";
  return 64;
}

}  // namespace

int main(int argc, char** argv) {
  uint64_t seed = 1;
  long count = 1;
  uint32_t features = ci_features();
  std::string feature_text = "ci";
  bool shuffle = true;
  bool print = false;
  double tol = kTolerance;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) return "";
      return argv[++i];
    };
    if (a == "--seed") {
      seed = std::strtoull(value().c_str(), nullptr, 10);
    } else if (a == "--count") {
      count = std::strtol(value().c_str(), nullptr, 10);
      if (const char* env = std::getenv("HCC_ORACLE_COUNT")) count = std::strtol(env, nullptr, 10);
    } else if (a == "--features") {
      feature_text = value();
      std::string err;
      if (!parse_features(feature_text, features, err)) return usage(err);
    } else if (a == "--no-shuffle") {
      shuffle = false;
    } else if (a == "--print") {
      print = true;
    } else if (a == "--tol") {
      tol = std::strtod(value().c_str(), nullptr);
    } else if (a == "--expect-known-failing") {
      // The build's list of disabled cases (CMakeLists.txt) must be known_failures()'s.
      std::string want = value(), have;
      for (const auto& k : known_failures()) {
        have += (have.empty() ? "" : ",") + feature_names(k.feature);
      }
      if (want == have) return 0;
      std::cerr << "oracle: tests/oracle/CMakeLists.txt lists known failures '" << want
                << "' but known_failures.cc has '" << have << "'\n";
      return 1;
    } else if (a == "--list-features") {
      for (const auto& f : all_features()) {
        bool known = false;
        for (const auto& k : known_failures()) known = known || k.feature == f.bit;
        std::cout << fmt::format("{:14} {}{}\n", f.name, f.what, known ? "  [known failing]" : "");
      }
      for (const auto& k : known_failures()) {
        std::cout << fmt::format("\nknown failing: {}\n{}engine:   {}\nexpected: {}\n",
                                 feature_names(k.feature), k.repro, k.engine_does, k.expected);
      }
      return 0;
    } else {
      return usage("unknown argument '" + a + "'");
    }
  }
  if (count < 1) return usage("--count must be at least 1");
  auto start = std::chrono::steady_clock::now();
  long accepted = 0, failures = 0, rejected = 0, gave_up = 0, shuffle_failures = 0;
  std::map<std::string, long> reasons;
  std::vector<uint64_t> failing;
  for (long i = 0; i < count; ++i) {
    uint64_t s = seed + static_cast<uint64_t>(i);
    Model model;
    RefResult ref;
    int attempt = 0;
    for (; attempt < kMaxAttempts; ++attempt) {
      model = generate(mix(s * uint64_t{1000003} + static_cast<uint64_t>(attempt)), features);
      RefOptions ro;
      ro.edge_after = (features & kEdgeAfter) != 0;
      ro.simultaneous = (features & kSimultaneous) != 0;
      ro.exact_boundary = (features & (kExactBoundary | kEdgeAfter)) != 0;
      ro.reset_at_root = (features & (kSelfReset | kSawtooth)) != 0;
      ro.default_search = (features & kDefaultOrder) != 0;
      ref = simulate(model, ro);
      if (ref.accepted) break;
      ++rejected;
      ++reasons[ref.reject_reason];
    }
    if (!ref.accepted) {
      ++gave_up;
      continue;
    }
    ++accepted;
    std::string text = print_model(model);
    if (print) std::cout << "// seed " << s << " (attempt " << attempt << ")\n" << text;
    auto eng = run_engine(text, model.until, model.dt);
    std::string diff;
    if (!eng.ok) {
      diff = "the engine failed: " + eng.error + "\n";
    } else {
      diff = compare(ref.traj, eng.traj, tol);
    }
    std::string shuffled_text;
    // The differential check runs whatever the reference said: order dependence is a
    // failure of its own.
    if (shuffle) {
      shuffled_text = print_model(shuffled(model, mix(s)));
      auto eng2 = run_engine(shuffled_text, model.until, model.dt);
      std::string d2;
      if (eng.ok != eng2.ok) {
        d2 = eng.ok ? "the engine failed on the shuffled model only: " + eng2.error + "\n"
                    : "the engine failed on the original model only\n";
      } else if (eng.ok) {
        d2 = compare(eng.traj, eng2.traj, kShuffleTolerance);
      }
      if (!d2.empty()) {
        ++shuffle_failures;
        diff += "the shuffled model differs from the original (engine vs engine):\n" + d2;
      }
      if (!diff.empty()) diff += "shuffled model:\n" + shuffled_text;
    }
    if (!diff.empty()) {
      ++failures;
      failing.push_back(s);
      if (failures <= kMaxShown) {
        std::cout << fmt::format("MISMATCH seed {} (attempt {}), features {}\n", s, attempt,
                                 feature_names(features));
        std::cout << "model:\n" << text << diff;
        std::cout << fmt::format("reproduce: oracle --seed {} --features {} --print\n", s,
                                 feature_names(features));
      }
    }
  }
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << fmt::format(
      "oracle: {} models ({} draws rejected by the reference, {} seeds without an accepted "
      "model), {} mismatches ({} between the original and the shuffled model), features {}, "
      "{:.1f} s\n",
      accepted, rejected, gave_up, failures, shuffle_failures, feature_names(features), secs);
  if (!failing.empty()) {
    std::cout << "failing seeds:";
    for (size_t i = 0; i < failing.size() && i < 20; ++i) std::cout << " " << failing[i];
    std::cout << (failing.size() > 20 ? " ...\n" : "\n");
  }
  if (std::getenv("HCC_ORACLE_REASONS")) {
    for (const auto& [r, n] : reasons) std::cout << fmt::format("  rejected {:6}  {}\n", n, r);
  }
  return failures ? 1 : 0;
}
