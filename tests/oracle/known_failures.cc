#include "tests/oracle/known_failures.h"

#include "tests/oracle/generator.h"

namespace hcc::oracle {

// Each repro runs with `hcc run FILE --until 4 --dt 0.25 --out -`. The `engine` text is
// what the engine did when the entry was written; every entry now passes alone
// (oracle/alone/<name>, 2000 models in CI), and the features combined still fail (for
// example `oracle --seed 61 --count 1 --features all`: the engine misses an instant).
const std::vector<KnownFailure>& known_failures() {
  static const std::vector<KnownFailure> v = {
      {kSawtooth, "var c = 0;\nalways c' = 1,\nalways if c >= 0.5 then c = 0\n",
       "resets c at t = 0.5 only; c then grows to 3.5",
       "a reset at every t = 0.5 k (c a sawtooth between 0 and 0.5)", true},
      {kSelfReset,
       "var x = 0.5;\ndiscrete int n = 0;\nalways x' = 0.25,\n"
       "every x > 1.125 do { x = 0.875, n = prev(n) + 1 }\n",
       "fires at t = 2.5 only (n = 1 at t = 4, x = 1.25)",
       "fires at t = 2.5 and 3.5 (x falls back below 1.125, then rises through it again)", true},
      {kBoolTell, "var x = 0;\nvar bool f;\nalways x' = 1,\nalways f = (x > 0.5)\n",
       "f stays 0 (x > 0.5 is not a root function; nothing makes an instant)",
       "f = 1 from t = 0.5 on (a bool tell's comparison is a root function)", true},
      {kNameClash,
       "class A { var v = 0; always v' = 1 }\nclass B { var v; always v = 2 * time }\n"
       "A a;\nB b;\n",
       "b.v stays 0 (b.v is taken for a state because a.v has a derivative)",
       "b.v = 2 * time (continuity is a property of each variable, not of a member name)", true},
      {kEdgeAfter,
       "var y = 1;\ndiscrete int n = 0;\nalways y' = -1,\nwait 0.5 do y = 0,\n"
       "every y < 0 do n = prev(n) + 1\n",
       "n stays 0 (y < 0 turns true right after the instant at 0.5; no root follows)",
       "n = 1 from t = 0.5 (a rising edge right after an instant fires at that time)", true},
      {kAbortWait,
       "var x = 0;\nalways x' = 1,\n"
       "do { wait 1 do print(\"not printed\") } watching x >= 0.25\n",
       "a point phase (two CSV rows) at t = 1, with nothing due",
       "no instant at t = 1: the wait was dropped at t = 0.25", true},
      {kModeSwitch,
       "var x = 0;\ndiscrete int m = 0;\nalways if m == 0 then x' = 1,\n"
       "always if m == 1 then x' = -1,\nwhen x >= 0.5 do m = 1\n",
       "exit 70 at t = 0.5: over-determined, 2 equations for x' (the ask m == 0 fired "
       "before the when set m = 1)",
       "m = 1 at t = 0.5, then x falls (asks judged on the instant's solution)", true},
      {kExactBoundary,
       "var x = 0;\ndiscrete int n = 0;\nalways x' = -2,\nwhen time > 0.25 do x = 1.375,\n"
       "when x >= 1.375 do n = 1\n",
       "n stays 0 (x >= 1.375 is judged by x's direction although x was reset onto 1.375)",
       "n = 1 at t = 0.25 (x = 1.375 satisfies x >= 1.375; the direction rule is for the "
       "comparison whose root fired)",
       true},
      {kSimultaneous,
       "var x = -1, v;\ndiscrete int n = 0;\nalways { x' = 1, v = 0.5 * time + 1 },\n"
       "do { every x >= 0.25 do n = prev(n) + 1 } watching v > 1.625\n",
       "n stays 0 (at t = 1.25 x is 6e-17 short of 0.25; only v's root is taken)",
       "n = 1 at t = 1.25: both roots are one instant (rare in generated models: 1 in the "
       "first 1000, seed 276)",
       true},
      {kDefaultOrder,
       "var p, q;\ndiscrete int m = 0;\nalways if p >= 0.5 then q = 1 else q = 2,\n"
       "always if m == 1 then p = 0 else p = 1\n",
       "exit 70 at t = 0: paradox (q's default fires first, p undetermined; with the two "
       "lines swapped the run gives p = 1, q = 1)",
       "p = 1, q = 1 in either order (the paradox-free order of the defaults)", true},
  };
  return v;
}

}  // namespace hcc::oracle
