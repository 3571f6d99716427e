// The rocker-bogie configuration kinematics (ROAMS 2.2, 3.5; rovers/rocker_bogie.hcc) as a
// benchmark: given a pose (x, y, heading) on a rough terrain, solve the seven unknowns
// (chassis height, roll, pitch, two rocker and two bogie angles; form (b) adds one rim
// angle per wheel, 13 unknowns) with the engine's own point-phase Newton, at many poses
// along a path, warm-started from the previous pose and cold from the flat configuration.
//
// What is the engine's and what is this driver's:
// - The model: a .hcc file (bench/models/kinematics/) that imports a real vehicle
//   (rovers/rocky7.hcc, ...) as rover `A` with contact form (a) and `B` with form (b), on a
//   terrain, and a `Region box` in which the path stays. It is loaded, checked and
//   instantiated as `hcc run` does it (cli::CheckedProgram, runtime::instantiate); the
//   vehicle's geometry is read from the instance (its parameters, dependent ones included,
//   as the runtime evaluated them) and the terrain's height, dzdx and dzdy are the
//   instance's own native functions with their exact gradients.
// - The equations: built here as expressions in a solver::ExprPool, term for term those of
//   RockerBogie.Contact and the differential (the runtime has no public way to hand out one
//   instant's equations; they live in Engine::Impl). The solver is the engine's: a
//   solver::PointSolver over them must find one coupled Newton block of all the unknowns
//   (checked at start-up), and that block is solved by solver::NewtonBlock with the
//   default NewtonOptions, which is what PointSolver::solve runs for it; NewtonBlock also
//   reports the iterations. Every `--engine-every`-th pose is also solved by PointSolver
//   itself (the results must agree to the last bit).
// - The checks, so that the numbers cannot be nonsense: each solution's contact
//   constraints are evaluated again by independent code (rotation matrices, not the
//   expressions) with the terrain's value function, and must hold to kResidualTolerance;
//   and at `--engine-checks` poses the whole engine runs the model (runtime::Engine,
//   overriding A.x0, A.y0, A.heading0 and B's) and its configuration at t = 0 must match
//   this driver's cold solve to kEngineTolerance.
// - What is counted per pose: Newton failures; solutions with a joint beyond the linkage's
//   limits (a run stops there: "no configuration"); in form (b), solutions with the rim
//   below the terrain somewhere (not the wheel's contact: the equations also hold with the
//   top of a buried wheel tangent to the terrain); and of these, the poses where
//   continuation from the last good pose finds a good configuration (this start missed
//   one). A warm start restarts from the flat configuration only where a run would have
//   stopped (a failure or a joint beyond its limit), so it follows a form (b) branch with
//   the rim below the terrain as the engine would.
//
// usage: kinematics MODEL.hcc [--poses N] [--step DS] [--seed S] [--forms a,b]
//        [--starts warm,cold] [--engine-checks K] [--engine-every M] [--max-iterations N]
//        [--check] [--quiet]
// Prints one table row per (form, start) and RESULT key=value lines, and exits 1 when a
// check fails (a residual, PointSolver against NewtonBlock, the engine against this
// driver). With --check also when a pose has no configuration within the limits, a solve
// took more than N iterations, or no engine check could run. Exit 64 usage, 65 model error,
// 66 an unreadable model.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli/check_command.h"
#include "runtime/engine.h"
#include "runtime/model.h"
#include "runtime/native_registry.h"
#include "solver/expr.h"
#include "solver/newton.h"
#include "solver/point_solver.h"

namespace {

using hcc::solver::ExprId;
using hcc::solver::ExprPool;
using hcc::solver::Op;
using Clock = std::chrono::steady_clock;

/// A solution's contact constraints and differential, evaluated again independently, must
/// hold to this (m for the heights, dimensionless for form (b)'s tangency): Newton stops at
/// max |F| <= 1e-12 or at a step below 1e-10 relative, so 1e-9 leaves room for rounding only.
constexpr double kResidualTolerance = 1e-9;
/// The engine's configuration at t = 0 and this driver's cold solve start from different
/// guesses (the engine from all zeros); a regular root is the same to rounding times the
/// Jacobian's condition, far below this (m, rad).
constexpr double kEngineTolerance = 1e-8;
/// Two solves of the same pose (warm and cold) that end further apart than this (m, rad)
/// found different configurations (counted, not an error).
constexpr double kSameConfiguration = 1e-6;
/// PointSolver and NewtonBlock on the same pose from the same start: the same iteration on
/// the equations in another order (BLT), so the same root to rounding (m, rad).
constexpr double kSameSolve = 1e-10;
/// A pose without a usable configuration is retried by continuation from the last pose
/// that had one, if it is at most kRescueReach poses back, in kRescueSteps steps.
constexpr size_t kRescueReach = 10;
constexpr int kRescueSteps = 16;
/// Form (b)'s rim is sampled at this many points per wheel (every 5 degrees) for
/// rim_below_terrain, and a solution whose rim is below the terrain by more than
/// kRimTolerance (m) is not the wheel's contact (between two samples near the tangent
/// point the rim is above the terrain; the samples need no finer spacing to see a wheel
/// sunk into a rock or turned upside down, which are centimetres).
constexpr int kRimSamples = 72;
constexpr double kRimTolerance = 1e-6;
/// The largest --step (m): the path's curvature is redrawn every metre, and a pose further
/// than that from the last is not what a warm start means.
constexpr double kMaxStep = 1.0;
/// As `hcc run`'s --max-errors default: the model's diagnostics printed at most.
constexpr int kMaxErrors = 20;
/// The most poses one run takes: each keeps its solution (13 doubles) for the checks after
/// the timing, twice (warm and cold), so 1,000,000 poses take about 210 MB.
constexpr long kMaxPoses = 1'000'000;

// ---- the vehicle, read from the instantiated model ----

struct Wheel {
  const char* name;
  double side;     // +1 left, -1 right
  double lateral;  // chassis-frame y of the hub (m)
  double nominal_x;
  bool on_bogie;
};

struct Vehicle {
  std::string path;  // "A"
  double wheel_radius = 0, front_x = 0, middle_x = 0, rear_x = 0, hub_z = 0, track = 0,
         track_middle = 0, rocker_x = 0, rocker_z = 0, bogie_x = 0, bogie_z = 0;
  double rocker_limit = 0, bogie_limit = 0;
  bool bogie_at_front = false;
  bool free_contact = false;
  std::array<Wheel, 6> wheels{};
  // the terrain's functions (height, dzdx, dzdy), the model's own natives
  const hcc::runtime::NativeFunction* height = nullptr;
  const hcc::runtime::NativeFunction* dzdx = nullptr;
  const hcc::runtime::NativeFunction* dzdy = nullptr;
  std::string terrain_path;
};

struct Region {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
};

[[noreturn]] void fail(int code, const std::string& msg) {
  std::fprintf(stderr, "kinematics: %s\n", msg.c_str());
  std::exit(code);
}

hcc::runtime::Instance* find_instance(const hcc::runtime::Model& m, const std::string& path) {
  for (const auto& in : m.instances) {
    if (in->path == path) return in.get();
  }
  return nullptr;
}

const hcc::runtime::Binding& member(const hcc::runtime::Model& m, const hcc::runtime::Instance& in,
                                    const std::string& name) {
  int slot = m.member_slot(in.cls, name);
  if (slot < 0 || static_cast<size_t>(slot) >= in.members.size()) {
    fail(65, fmt::format("object '{}' has no member '{}'", in.path, name));
  }
  return in.members[static_cast<size_t>(slot)];
}

double constant(const hcc::runtime::Model& m, const hcc::runtime::Instance& in,
                const std::string& name) {
  const auto& b = member(m, in, name);
  if (b.kind != hcc::runtime::Binding::kConst) {
    fail(65, fmt::format("'{}.{}' is not a constant parameter", in.path, name));
  }
  return b.value;
}

Vehicle read_vehicle(const hcc::runtime::Model& m, const std::string& path) {
  const hcc::runtime::Instance* in = find_instance(m, path);
  if (!in || !in->cls) fail(65, fmt::format("the model has no rover '{}'", path));
  Vehicle v;
  v.path = path;
  auto c = [&](const char* n) { return constant(m, *in, n); };
  v.wheel_radius = c("wheel_radius");
  v.front_x = c("front_x");
  v.middle_x = c("middle_x");
  v.rear_x = c("rear_x");
  v.hub_z = c("hub_z");
  v.track = c("track");
  v.track_middle = c("track_middle");
  v.rocker_x = c("rocker_x");
  v.rocker_z = c("rocker_z");
  v.bogie_x = c("bogie_x");
  v.bogie_z = c("bogie_z");
  v.rocker_limit = c("rocker_limit");
  v.bogie_limit = c("bogie_limit");
  v.bogie_at_front = c("bogie_at_front") != 0.0;
  v.free_contact = c("free_contact") != 0.0;
  // as RockerBogie's RBWheel declarations
  const bool f = v.bogie_at_front;
  v.wheels = {Wheel{"FL", 1, v.track / 2, v.front_x, f},
              Wheel{"FR", -1, -v.track / 2, v.front_x, f},
              Wheel{"ML", 1, v.track_middle / 2, v.middle_x, true},
              Wheel{"MR", -1, -v.track_middle / 2, v.middle_x, true},
              Wheel{"RL", 1, v.track / 2, v.rear_x, !f},
              Wheel{"RR", -1, -v.track / 2, v.rear_x, !f}};
  const auto& t = member(m, *in, "terrain");
  if (t.kind != hcc::runtime::Binding::kObject || !t.object || !t.object->native) {
    fail(65, fmt::format("'{}.terrain' is not a native terrain (DemTerrain, GeneratedTerrain...)",
                         path));
  }
  v.terrain_path = t.object->path;
  v.height = t.object->native->function("height");
  v.dzdx = t.object->native->function("dzdx");
  v.dzdy = t.object->native->function("dzdy");
  if (!v.height || !v.dzdx || !v.dzdy) fail(65, "the terrain lacks height, dzdx or dzdy");
  return v;
}

Region read_region(const hcc::runtime::Model& m) {
  const hcc::runtime::Instance* in = find_instance(m, "box");
  if (!in || !in->cls) fail(65, "the model has no `Region box` (where the path stays)");
  Region r{constant(m, *in, "x_min"), constant(m, *in, "x_max"), constant(m, *in, "y_min"),
           constant(m, *in, "y_max")};
  if (!(r.x_min < r.x_max && r.y_min < r.y_max)) fail(65, "box: empty region");
  return r;
}

// ---- the equations, as RockerBogie.Contact writes them ----

// Unknown slots: 0 z, 1 roll, 2 pitch, 3 rocker_l, 4 rocker_r, 5 bogie_l, 6 bogie_r, and in
// form (b) 7 + w the rim angle u of wheel w (FL FR ML MR RL RR). Parameters: 0 x, 1 y,
// 2 heading.
constexpr int kZ = 0, kRoll = 1, kPitch = 2, kRockerL = 3, kRockerR = 4, kBogieL = 5, kBogieR = 6,
              kU0 = 7;

struct System {
  ExprPool pool;
  std::vector<ExprId> equations;
  std::vector<int> unknowns;
};

std::unique_ptr<System> build_system(const Vehicle& v) {
  auto s = std::make_unique<System>();
  ExprPool& p = s->pool;
  auto k = [&](double c) { return p.constant(c); };
  auto add = [&](ExprId a, ExprId b) { return p.add(a, b); };
  auto sub = [&](ExprId a, ExprId b) { return p.sub(a, b); };
  auto mul = [&](ExprId a, ExprId b) { return p.mul(a, b); };
  auto sin = [&](ExprId a) { return p.unary(Op::kSin, a); };
  auto cos = [&](ExprId a) { return p.unary(Op::kCos, a); };
  auto reg = [&](const std::string& name, const hcc::runtime::NativeFunction* f) {
    return p.register_function(hcc::solver::NativeFunction{v.terrain_path + "." + name,
                                                           static_cast<int>(f->arity()), f->value,
                                                           f->gradient, f->pieces});
  };
  const int fh = reg("height", v.height), fdx = reg("dzdx", v.dzdx), fdy = reg("dzdy", v.dzdy);
  auto call = [&](int f, ExprId a, ExprId b) {
    std::array<ExprId, 2> args{a, b};
    return p.call(f, args);
  };
  const ExprId x = p.param(0), y = p.param(1), heading = p.param(2);
  const ExprId z = p.var(kZ), roll = p.var(kRoll), pitch = p.var(kPitch);
  const ExprId rl = p.var(kRockerL), rr = p.var(kRockerR), bl = p.var(kBogieL), br = p.var(kBogieR);
  // the chassis axes f = R e1, l = R e2, k = R e3
  const ExprId ch = cos(heading), sh = sin(heading);
  const ExprId cp = cos(pitch), sp = sin(pitch), cr = cos(roll), sr = sin(roll);
  const std::array<ExprId, 3> F{mul(cp, ch), mul(cp, sh), p.neg(sp)};
  const std::array<ExprId, 3> L{sub(mul(mul(sr, sp), ch), mul(cr, sh)),
                                add(mul(mul(sr, sp), sh), mul(cr, ch)), mul(sr, cp)};
  const std::array<ExprId, 3> K{add(mul(mul(cr, sp), ch), mul(sr, sh)),
                                sub(mul(mul(cr, sp), sh), mul(sr, ch)), mul(cr, cp)};
  const std::array<ExprId, 3> O{x, y, z};
  // rot_x, rot_z: the rotation by a about e2 of (dx, dz)
  auto rot_x = [&](ExprId a, ExprId dx, ExprId dz) {
    return add(mul(dx, cos(a)), mul(dz, sin(a)));
  };
  auto rot_z = [&](ExprId a, ExprId dx, ExprId dz) {
    return add(p.neg(mul(dx, sin(a))), mul(dz, cos(a)));
  };
  auto rocker_px = [&](ExprId rho, ExprId px, ExprId pz) {
    return add(k(v.rocker_x), rot_x(rho, sub(px, k(v.rocker_x)), sub(pz, k(v.rocker_z))));
  };
  auto rocker_pz = [&](ExprId rho, ExprId px, ExprId pz) {
    return add(k(v.rocker_z), rot_z(rho, sub(px, k(v.rocker_x)), sub(pz, k(v.rocker_z))));
  };

  s->equations.push_back(add(rl, rr));  // rocker_l = -rocker_r
  for (int w = 0; w < 6; ++w) {
    const Wheel& wh = v.wheels[static_cast<size_t>(w)];
    const ExprId rho = wh.side > 0 ? rl : rr, beta = wh.side > 0 ? bl : br;
    const ExprId nx = k(wh.nominal_x), hz = k(v.hub_z);
    ExprId bx, bz;
    if (wh.on_bogie) {
      const ExprId rb = add(rho, beta);
      bx = add(rocker_px(rho, k(v.bogie_x), k(v.bogie_z)),
               rot_x(rb, sub(nx, k(v.bogie_x)), sub(hz, k(v.bogie_z))));
      bz = add(rocker_pz(rho, k(v.bogie_x), k(v.bogie_z)),
               rot_z(rb, sub(nx, k(v.bogie_x)), sub(hz, k(v.bogie_z))));
    } else {
      bx = rocker_px(rho, nx, hz);
      bz = rocker_pz(rho, nx, hz);
    }
    std::array<ExprId, 3> hub;
    for (int i = 0; i < 3; ++i) {
      const auto ii = static_cast<size_t>(i);
      hub[ii] = add(add(add(O[ii], mul(bx, F[ii])), mul(k(wh.lateral), L[ii])), mul(bz, K[ii]));
    }
    if (!v.free_contact) {
      // (a): w_z - r_w = h(w_x, w_y)
      s->equations.push_back(sub(sub(hub[2], k(v.wheel_radius)), call(fh, hub[0], hub[1])));
    } else {
      // (b): S = hub + r (sin u f - cos u k); S_z = h(S_x, S_y);
      // cos u (T . f) + sin u (T . k) = 0 with T = (-dz/dx, -dz/dy, 1) at S
      const ExprId u = p.var(kU0 + w), su = sin(u), cu = cos(u);
      std::array<ExprId, 3> S;
      for (int i = 0; i < 3; ++i) {
        const auto ii = static_cast<size_t>(i);
        S[ii] = add(hub[ii], mul(k(v.wheel_radius), sub(mul(su, F[ii]), mul(cu, K[ii]))));
      }
      s->equations.push_back(sub(S[2], call(fh, S[0], S[1])));
      const ExprId gx = call(fdx, S[0], S[1]), gy = call(fdy, S[0], S[1]);
      auto tdot = [&](const std::array<ExprId, 3>& a) {
        return add(sub(p.neg(mul(gx, a[0])), mul(gy, a[1])), a[2]);
      };
      s->equations.push_back(add(mul(cu, tdot(F)), mul(su, tdot(K))));
    }
  }
  const int n = v.free_contact ? 13 : 7;
  for (int i = 0; i < n; ++i) s->unknowns.push_back(i);
  return s;
}

// ---- the independent check: the constraints by rotation matrices ----

struct Residuals {
  double max_abs = 0;  // the largest |constraint|
  bool finite = true;
};

// The chassis rotation R = Rz(heading) Ry(pitch) Rx(roll) (columns f, l, k) and the six
// hubs in the world, computed with matrices (not the expressions the solver uses).
struct Placed {
  double R[3][3] = {};
  double hub[6][3] = {};
};

Placed place(const Vehicle& v, double x, double y, double heading, const double* q) {
  const double ch = std::cos(heading), sh = std::sin(heading);
  const double cp = std::cos(q[kPitch]), sp = std::sin(q[kPitch]);
  const double cr = std::cos(q[kRoll]), sr = std::sin(q[kRoll]);
  const double Rz[3][3] = {{ch, -sh, 0}, {sh, ch, 0}, {0, 0, 1}};
  const double Ry[3][3] = {{cp, 0, sp}, {0, 1, 0}, {-sp, 0, cp}};
  const double Rx[3][3] = {{1, 0, 0}, {0, cr, -sr}, {0, sr, cr}};
  Placed out;
  double T[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int m = 0; m < 3; ++m) T[i][j] += Rz[i][m] * Ry[m][j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int m = 0; m < 3; ++m) out.R[i][j] += T[i][m] * Rx[m][j];
  // a link's offset (dx, dz) in a side's x-z plane turned by a about e2 (a > 0: the front
  // end down), as the template's rot_x, rot_z
  auto turn = [](double a, double dx, double dz, double* ox, double* oz) {
    *ox = dx * std::cos(a) + dz * std::sin(a);
    *oz = -dx * std::sin(a) + dz * std::cos(a);
  };
  for (int w = 0; w < 6; ++w) {
    const Wheel& wh = v.wheels[static_cast<size_t>(w)];
    const double rho = wh.side > 0 ? q[kRockerL] : q[kRockerR];
    const double beta = wh.side > 0 ? q[kBogieL] : q[kBogieR];
    double bx, bz, ox, oz;
    if (wh.on_bogie) {
      turn(rho, v.bogie_x - v.rocker_x, v.bogie_z - v.rocker_z, &ox, &oz);
      const double px = v.rocker_x + ox, pz = v.rocker_z + oz;  // the bogie pivot
      turn(rho + beta, wh.nominal_x - v.bogie_x, v.hub_z - v.bogie_z, &ox, &oz);
      bx = px + ox;
      bz = pz + oz;
    } else {
      turn(rho, wh.nominal_x - v.rocker_x, v.hub_z - v.rocker_z, &ox, &oz);
      bx = v.rocker_x + ox;
      bz = v.rocker_z + oz;
    }
    const double b[3] = {bx, wh.lateral, bz};
    double* hub = out.hub[w];
    hub[0] = x;
    hub[1] = y;
    hub[2] = q[kZ];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) hub[i] += out.R[i][j] * b[j];
  }
  return out;
}

Residuals check_solution(const Vehicle& v, double x, double y, double heading, const double* q) {
  const Placed pl = place(v, x, y, heading, q);
  Residuals res;
  auto note = [&](double r) {
    if (!std::isfinite(r)) res.finite = false;
    res.max_abs = std::max(res.max_abs, std::fabs(r));
  };
  note(q[kRockerL] + q[kRockerR]);
  for (int w = 0; w < 6; ++w) {
    const double* hub = pl.hub[w];
    if (!v.free_contact) {
      const double args[2] = {hub[0], hub[1]};
      note(hub[2] - v.wheel_radius - v.height->value(args));
    } else {
      const double u = q[kU0 + w];
      double S[3], tangent[3];
      for (int i = 0; i < 3; ++i) {
        S[i] = hub[i] + v.wheel_radius * (std::sin(u) * pl.R[i][0] - std::cos(u) * pl.R[i][2]);
        tangent[i] = std::cos(u) * pl.R[i][0] + std::sin(u) * pl.R[i][2];
      }
      const double args[2] = {S[0], S[1]};
      note(S[2] - v.height->value(args));
      const double normal[3] = {-v.dzdx->value(args), -v.dzdy->value(args), 1.0};
      note(normal[0] * tangent[0] + normal[1] * tangent[1] + normal[2] * tangent[2]);
    }
  }
  return res;
}

// Form (b): how far the terrain rises above the rim anywhere (m, > 0: the rim passes below
// the terrain), sampled at kRimSamples points of each wheel's circle. At the wheel's real
// contact the rim touches the terrain and stays above it; the equations of form (b) also
// hold where the rim is tangent to the terrain elsewhere (the top of a wheel under the
// ground, u near pi; or a tangent point the wheel has rolled past while the rim already
// meets a rock further on), so a converged solution is checked for this.
double rim_below_terrain(const Vehicle& v, double x, double y, double heading, const double* q) {
  const Placed pl = place(v, x, y, heading, q);
  double worst = -std::numeric_limits<double>::infinity();
  for (int w = 0; w < 6; ++w) {
    for (int k = 0; k < kRimSamples; ++k) {
      const double u = 2 * std::numbers::pi * k / kRimSamples;
      double S[3];
      for (int i = 0; i < 3; ++i) {
        S[i] =
            pl.hub[w][i] + v.wheel_radius * (std::sin(u) * pl.R[i][0] - std::cos(u) * pl.R[i][2]);
      }
      const double args[2] = {S[0], S[1]};
      worst = std::max(worst, v.height->value(args) - S[2]);
    }
  }
  return worst;
}

// ---- the path: a smooth random drive that stays in the region ----

struct Pose {
  double x, y, heading;
};

// Portable uniform doubles in [0, 1) (std::uniform_real_distribution differs between
// standard libraries; the path must be the same everywhere).
struct Rng {
  std::uint64_t s;
  double next() {
    s += 0x9E3779B97F4A7C15ull;  // splitmix64
    std::uint64_t zz = s;
    zz = (zz ^ (zz >> 30)) * 0xBF58476D1CE4E5B9ull;
    zz = (zz ^ (zz >> 27)) * 0x94D049BB133111EBull;
    zz ^= zz >> 31;
    return static_cast<double>(zz >> 11) * 0x1.0p-53;
  }
};

std::vector<Pose> make_path(const Region& r, long n, double ds, std::uint64_t seed) {
  Rng rng{seed};
  std::vector<Pose> path;
  path.reserve(static_cast<size_t>(n));
  const double cx = 0.5 * (r.x_min + r.x_max), cy = 0.5 * (r.y_min + r.y_max);
  Pose q{cx, cy, 2 * std::numbers::pi * rng.next()};
  double curvature = 0;  // 1/m, redrawn every metre
  double next_draw = 0, travelled = 0;
  const double margin = 0.1 * std::min(r.x_max - r.x_min, r.y_max - r.y_min);
  for (long i = 0; i < n; ++i) {
    path.push_back(q);
    if (travelled >= next_draw) {
      curvature = (rng.next() - 0.5) * 1.0;  // radius >= 1 m
      next_draw = travelled + 1.0;
    }
    // near the region's edge, turn toward its centre
    if (q.x < r.x_min + margin || q.x > r.x_max - margin || q.y < r.y_min + margin ||
        q.y > r.y_max - margin) {
      const double want = std::atan2(cy - q.y, cx - q.x);
      const double err = std::remainder(want - q.heading, 2 * std::numbers::pi);
      curvature = std::clamp(2.0 * err, -1.0, 1.0);
    }
    q.heading = std::remainder(q.heading + curvature * ds, 2 * std::numbers::pi);
    q.x = std::clamp(q.x + ds * std::cos(q.heading), r.x_min, r.x_max);
    q.y = std::clamp(q.y + ds * std::sin(q.heading), r.y_min, r.y_max);
    travelled += ds;
  }
  return path;
}

// the flat configuration at the pose: every angle 0, the chassis at its nominal height over
// the terrain below its reference point
void flat_start(const Vehicle& v, const Pose& q, double* y) {
  const double args[2] = {q.x, q.y};
  std::fill(y, y + 13, 0.0);
  y[kZ] = v.height->value(args) + v.wheel_radius - v.hub_z;
}

// ---- the engine, on the model itself ----

// The first row at t = 0 that is not a left limit (the values the creation instant solved)
// of the listed variables.
class FirstRow : public hcc::runtime::Recorder {
 public:
  explicit FirstRow(std::vector<std::string> paths) : paths_(std::move(paths)) {}
  void begin(const hcc::runtime::Model& m) override {
    for (const auto& p : paths_) {
      int idx = -1;
      for (size_t i = 0; i < m.vars.size(); ++i) {
        if (m.vars[i].path == p) idx = static_cast<int>(i);
      }
      if (idx < 0) fail(65, fmt::format("the model has no variable '{}'", p));
      index_.push_back(idx);
    }
  }
  void row(double t, const hcc::runtime::Model& m, bool left_limit) override {
    if (got_ || t != 0.0 || left_limit) return;
    for (int i : index_) values_.push_back(m.vars[static_cast<size_t>(i)].value);
    got_ = true;
  }
  void event(double, const std::string&, const std::vector<int>&,
             const hcc::runtime::Model&) override {}
  const std::vector<double>& values() const { return values_; }
  bool got() const { return got_; }

 private:
  std::vector<std::string> paths_;
  std::vector<int> index_;
  std::vector<double> values_;
  bool got_ = false;
};

const char* const kUnknownNames[13] = {"z",       "roll",    "pitch", "rocker_l", "rocker_r",
                                       "bogie_l", "bogie_r", "FL.u",  "FR.u",     "ML.u",
                                       "MR.u",    "RL.u",    "RR.u"};

// Runs the engine on the model with rover `rover` placed at q; returns its unknowns at
// t = 0, or nullopt (after saying why) if the run failed.
std::optional<std::vector<double>> engine_solve(hcc::cli::CheckedProgram& prog,
                                                const std::string& rover, int n, const Pose& q) {
  std::map<std::string, double> over;
  for (const char* r : {"A", "B"}) {
    over[fmt::format("{}.x0", r)] = q.x;
    over[fmt::format("{}.y0", r)] = q.y;
    over[fmt::format("{}.heading0", r)] = q.heading;
  }
  std::vector<std::string> paths;
  for (int i = 0; i < n; ++i) paths.push_back(rover + "." + kUnknownNames[i]);
  try {
    hcc::runtime::Model model =
        hcc::runtime::instantiate(prog.comp, prog.checked, over, &prog.registry);
    hcc::runtime::EngineOptions eo;
    eo.t_end = 1e-3;  // the creation instant and one short interval (nothing moves)
    eo.dt = 1e-3;
    FirstRow rec(paths);
    std::ostringstream printed;
    hcc::runtime::Engine engine(model, prog.registry, eo, rec, printed);
    engine.run();
    if (!rec.got()) return std::nullopt;
    return rec.values();
  } catch (const hcc::runtime::RunError& e) {
    std::fprintf(stderr, "kinematics: the engine failed at (%.6f, %.6f, %.6f): %s\n", q.x, q.y,
                 q.heading, e.what());
    return std::nullopt;
  }
}

// ---- one benchmark run ----

// Within the linkage's limits. A joint angle is taken modulo 2 pi first: Newton from a far
// start can land on the same physical configuration with a bogie turned by -2 pi + 0.01.
bool within_limits(const Vehicle& v, const double* q) {
  auto a = [](double x) { return std::fabs(std::remainder(x, 2 * std::numbers::pi)); };
  return a(q[kRockerL]) <= v.rocker_limit && a(q[kBogieL]) <= v.bogie_limit &&
         a(q[kBogieR]) <= v.bogie_limit;
}

// Continuation from a configuration `from` (within the limits) at pose a to pose b, in
// kRescueSteps equal steps of x, y and heading (the short way round), each warm-started
// from the last: true when it ends converged within the limits, and in form (b) with no
// rim below the terrain (a configuration exists at b, on the branch of a's).
bool rescue(hcc::solver::NewtonBlock& newton, const Vehicle& v, const Pose& a, const Pose& b,
            const double* from) {
  double y[13];
  std::copy(from, from + 13, y);
  const double yp[13] = {};
  const double dh = std::remainder(b.heading - a.heading, 2 * std::numbers::pi);
  for (int k = 1; k <= kRescueSteps; ++k) {
    const double f = static_cast<double>(k) / kRescueSteps;
    const double params[3] = {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.heading + f * dh};
    try {
      if (!newton.solve(y, yp, params, 0.0).ok() || !within_limits(v, y)) return false;
    } catch (const std::exception&) {
      return false;
    }
  }
  return !v.free_contact || rim_below_terrain(v, b.x, b.y, b.heading, y) <= kRimTolerance;
}

struct Stats {
  long poses = 0, converged = 0, newton_failures = 0, beyond_limits = 0, residual_failures = 0;
  long rim_below = 0;  // form (b): converged within the limits, the rim below the terrain
  long missed = 0;     // none of these from this start, but continuation found one
  long point_solver_checks = 0;
  long iterations = 0;
  int max_iterations = 0;
  std::map<int, long> histogram;  // iterations -> solves
  double wall_s = 0, cpu_s = 0, worst_residual = 0;
  std::string first_failure, first_missed;
};

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Options {
  std::string model;
  long poses = 2000;
  double step = 0.02;
  std::uint64_t seed = 1;
  std::vector<char> forms{'a', 'b'};
  std::vector<std::string> starts{"warm", "cold"};
  int engine_checks = 3;
  long engine_every = 100;
  int max_iterations = 0;  // with --check: the most iterations a solve may take (0: any)
  bool check = false;
  bool quiet = false;
};

}  // namespace

int run_benchmark(int argc, char** argv) {
  Options o;
  auto usage = [] {
    fail(64,
         "usage: kinematics MODEL.hcc [--poses N] [--step DS] [--seed S] [--forms a,b] "
         "[--starts warm,cold] [--engine-checks K] [--engine-every M] [--max-iterations N] "
         "[--check] [--quiet]");
  };
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage();
      return argv[++i];
    };
    try {
      if (a == "--poses") {
        o.poses = std::stol(value());
      } else if (a == "--step") {
        o.step = std::stod(value());
      } else if (a == "--seed") {
        o.seed = std::stoull(value());
      } else if (a == "--forms") {
        o.forms.clear();
        for (char c : value()) {
          if (c == 'a' || c == 'b')
            o.forms.push_back(c);
          else if (c != ',')
            usage();
        }
      } else if (a == "--starts") {
        o.starts.clear();
        std::stringstream ss(value());
        for (std::string w; std::getline(ss, w, ',');) {
          if (w != "warm" && w != "cold") usage();
          o.starts.push_back(w);
        }
      } else if (a == "--engine-checks") {
        o.engine_checks = std::stoi(value());
      } else if (a == "--engine-every") {
        o.engine_every = std::stol(value());
      } else if (a == "--max-iterations") {
        o.max_iterations = std::stoi(value());
      } else if (a == "--check") {
        o.check = true;
      } else if (a == "--quiet") {
        o.quiet = true;
      } else if (!a.empty() && a[0] != '-' && o.model.empty()) {
        o.model = a;
      } else {
        usage();
      }
    } catch (const std::exception&) {
      usage();
    }
  }
  if (o.model.empty() || o.poses < 1 || o.poses > kMaxPoses ||
      !(o.step > 0 && o.step <= kMaxStep) || o.engine_checks < 0 || o.engine_every < 1 ||
      o.max_iterations < 0 || o.forms.empty() || o.starts.empty()) {
    usage();
  }

  hcc::cli::CheckedProgram prog(kMaxErrors);
  if (!prog.load(o.model, {}, std::cerr)) return 66;
  if (prog.print_diagnostics(o.model, std::cerr)) return 65;
  hcc::runtime::Model model;
  try {
    model = hcc::runtime::instantiate(prog.comp, prog.checked, {}, &prog.registry);
  } catch (const hcc::runtime::RunError& e) {
    fail(65, e.what());
  }
  const Region region = read_region(model);
  const std::vector<Pose> path = make_path(region, o.poses, o.step, o.seed);
  bool ok = true;

  std::printf(
      "| form | start | poses | solves/s (CPU) | us/solve (CPU) | mean iterations | "
      "max iterations | Newton failures | beyond linkage limits | rim below terrain | "
      "missed | none found | largest residual |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (char form : o.forms) {
    const std::string rover = form == 'a' ? "A" : "B";
    const Vehicle v = read_vehicle(model, rover);
    if (v.free_contact != (form == 'b')) {
      fail(65, fmt::format("rover {} must have free_contact = {}", rover, form == 'b'));
    }
    auto sys = build_system(v);
    const int n = static_cast<int>(sys->unknowns.size());
    hcc::solver::PointSolver point(sys->pool, sys->equations, sys->unknowns);
    if (point.num_blocks() != 1 || point.is_explicit(0) ||
        point.structure().blocks[0].size() != static_cast<size_t>(n)) {
      fail(70, fmt::format("form ({}): the point solver split the system into {} blocks; this "
                           "driver assumes one Newton block of all {} unknowns",
                           form, point.num_blocks(), n));
    }
    hcc::solver::NewtonBlock newton(sys->pool, sys->equations, sys->unknowns);
    const double yp[13] = {};
    // The independent check must see a wrong configuration: solve the first pose, then move
    // each unknown in turn by 1e-6 (m, rad); every move must break a constraint by more
    // than kResidualTolerance.
    {
      double y0[13];
      flat_start(v, path[0], y0);
      const double params[3] = {path[0].x, path[0].y, path[0].heading};
      if (newton.solve(y0, yp, params, 0.0).ok()) {
        for (int j = 0; j < n; ++j) {
          double yy[13];
          std::copy(y0, y0 + 13, yy);
          yy[j] += 1e-6;
          if (check_solution(v, path[0].x, path[0].y, path[0].heading, yy).max_abs <=
              kResidualTolerance) {
            fail(70, fmt::format("form ({}): the residual check does not see {} moved by 1e-6",
                                 form, kUnknownNames[j]));
          }
        }
      }
    }
    std::vector<double> warm_solutions;

    for (const std::string& start : o.starts) {
      Stats st;
      st.poses = o.poses;
      const auto np = static_cast<size_t>(o.poses);
      std::vector<double> sol(np * 13);
      std::vector<int> iters(np);
      std::vector<char> converged(np), usable(np);
      std::vector<std::string> why(np);
      double y[13];
      const double c0 = cpu_now();
      const auto t0 = Clock::now();
      for (size_t i = 0; i < np; ++i) {
        const Pose& q = path[i];
        const double params[3] = {q.x, q.y, q.heading};
        // warm: from the previous pose's configuration; from the flat one at the first
        // pose and after a pose without a configuration (where a run would have stopped)
        if (start == "cold" || i == 0 || !usable[i - 1]) flat_start(v, q, y);
        hcc::solver::NewtonResult r;
        try {
          r = newton.solve(y, yp, params, 0.0);
        } catch (const std::exception& e) {  // a terrain query off the map
          r.failure = hcc::solver::NewtonFailure::kNonFinite;
          why[i] = e.what();
        }
        std::copy(y, y + 13, sol.begin() + static_cast<std::ptrdiff_t>(i * 13));
        iters[i] = r.iterations;
        converged[i] = r.ok();
        usable[i] = r.ok() && within_limits(v, y);
        if (!r.ok() && why[i].empty()) why[i] = r.message();
      }
      st.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
      st.cpu_s = cpu_now() - c0;

      // After the timing: the checks of every pose.
      long differ = 0;
      long last_physical = -1;
      for (size_t i = 0; i < np; ++i) {
        const Pose& q = path[i];
        const double* s = sol.data() + i * 13;
        if (converged[i]) {
          ++st.converged;
          st.iterations += iters[i];
          st.max_iterations = std::max(st.max_iterations, iters[i]);
          ++st.histogram[iters[i]];
          Residuals res = check_solution(v, q.x, q.y, q.heading, s);
          if (res.finite) st.worst_residual = std::max(st.worst_residual, res.max_abs);
          if (!res.finite || res.max_abs > kResidualTolerance) {
            ++st.residual_failures;
            std::fprintf(stderr,
                         "kinematics: form (%c) %s pose %zu: Newton converged but a constraint "
                         "is off by %g\n",
                         form, start.c_str(), i, res.max_abs);
          }
        } else {
          ++st.newton_failures;
          if (st.first_failure.empty()) {
            st.first_failure =
                fmt::format("pose {} (x = {:.17g}, y = {:.17g}, heading = {:.17g}): {}", i, q.x,
                            q.y, q.heading, why[i]);
          }
        }
        if (converged[i] && !usable[i]) ++st.beyond_limits;
        bool physical = usable[i];
        if (physical && v.free_contact &&
            rim_below_terrain(v, q.x, q.y, q.heading, s) > kRimTolerance) {
          ++st.rim_below;
          physical = false;
        }
        if (!physical) {
          // Is there a configuration within the limits that this start missed? Continuation
          // from the last pose that had one, in kRescueSteps steps of the pose.
          bool found = false;
          if (last_physical >= 0 && i - static_cast<size_t>(last_physical) <= kRescueReach) {
            found = rescue(newton, v, path[static_cast<size_t>(last_physical)], q,
                           sol.data() + static_cast<size_t>(last_physical) * 13);
          }
          if (found) {
            ++st.missed;
            if (st.first_missed.empty()) {
              st.first_missed = fmt::format(
                  "pose {} (x = {:.17g}, y = {:.17g}, heading = {:.17g}) from {}: {}", i, q.x, q.y,
                  q.heading,
                  start == "cold" || i == 0 || !usable[i - 1] ? "the flat configuration"
                                                              : "the previous pose's configuration",
                  !converged[i] ? fmt::format("Newton failed after {} iterations", iters[i])
                  : !usable[i]  ? fmt::format("converged beyond the linkage limits (rocker_l "
                                               "{:.4f}, bogie_l {:.4f}, bogie_r {:.4f})",
                                              s[kRockerL], s[kBogieL], s[kBogieR])
                                : "converged with a rim below the terrain");
            }
          }
        } else {
          last_physical = static_cast<long>(i);
        }
        if (start == "cold" && !warm_solutions.empty() && converged[i]) {
          const double* w = warm_solutions.data() + i * 13;
          for (int j = 0; j < n; ++j) {
            if (std::fabs(w[j] - s[j]) > kSameConfiguration) {
              ++differ;
              break;
            }
          }
        }
        // The point solver itself on a sample of the poses, from the same start: the same
        // Newton on the same equations (in its BLT order, so equal to rounding).
        if (i % static_cast<size_t>(o.engine_every) == 0 && converged[i]) {
          double yy[13];
          if (start == "cold" || i == 0 || !usable[i - 1]) {
            flat_start(v, q, yy);
          } else {
            std::copy(s - 13, s, yy);
          }
          const double params[3] = {q.x, q.y, q.heading};
          auto pr = point.solve(yy, yp, params, 0.0);
          double d = 0;
          for (int j = 0; j < n; ++j) d = std::max(d, std::fabs(yy[j] - s[j]));
          ++st.point_solver_checks;
          if (!pr.ok() || d > kSameSolve) {
            ++st.residual_failures;
            std::fprintf(stderr,
                         "kinematics: form (%c) %s pose %zu: PointSolver and NewtonBlock differ "
                         "by %g\n",
                         form, start.c_str(), i, pr.ok() ? d : -1.0);
          }
        }
      }
      if (start == "warm") warm_solutions = sol;

      const double npd = static_cast<double>(st.poses);
      const double mean =
          st.converged ? static_cast<double>(st.iterations) / static_cast<double>(st.converged) : 0;
      const long none = st.newton_failures + st.beyond_limits + st.rim_below - st.missed;
      const std::string rim = v.free_contact ? std::to_string(st.rim_below) : "-";
      std::printf(
          "| (%c) | %s | %ld | %.0f | %.2f | %.2f | %d | %ld | %ld | %s | %ld | %ld | %.1e |\n",
          form, start.c_str(), st.poses, npd / st.cpu_s, 1e6 * st.cpu_s / npd, mean,
          st.max_iterations, st.newton_failures, st.beyond_limits, rim.c_str(), st.missed, none,
          st.worst_residual);
      std::string hist;
      for (auto [it, count] : st.histogram) hist += fmt::format("{}:{},", it, count);
      if (!hist.empty()) hist.pop_back();
      std::printf(
          "RESULT form=%c start=%s unknowns=%d poses=%ld step_m=%g wall_s=%.6f cpu_s=%.6f "
          "wall_solves_per_s=%.1f cpu_us_per_solve=%.3f mean_iterations=%.3f max_iterations=%d "
          "newton_failures=%ld beyond_limits=%ld rim_below=%ld missed=%ld no_configuration=%ld "
          "residual_failures=%ld worst_residual=%.3e point_solver_checks=%ld cold_differs=%ld "
          "iterations_histogram=%s\n",
          form, start.c_str(), n, st.poses, o.step, st.wall_s, st.cpu_s, npd / st.wall_s,
          1e6 * st.cpu_s / npd, mean, st.max_iterations, st.newton_failures, st.beyond_limits,
          st.rim_below, st.missed, none, st.residual_failures, st.worst_residual,
          st.point_solver_checks, differ, hist.c_str());
      if (!st.first_failure.empty() && !o.quiet) {
        std::printf("first Newton failure, form (%c) %s: %s\n", form, start.c_str(),
                    st.first_failure.c_str());
      }
      if (!st.first_missed.empty() && !o.quiet) {
        std::printf("first missed configuration, form (%c) %s: %s\n", form, start.c_str(),
                    st.first_missed.c_str());
      }
      if (st.residual_failures > 0) ok = false;
      if (o.check && (st.newton_failures > 0 || st.beyond_limits > 0 || st.rim_below > 0)) {
        ok = false;
      }
      if (o.check && o.max_iterations > 0 && st.max_iterations > o.max_iterations) {
        std::fprintf(stderr, "kinematics: form (%c) %s: a solve took %d iterations (at most %d)\n",
                     form, start.c_str(), st.max_iterations, o.max_iterations);
        ok = false;
      }
    }

    // The engine on the model at a few poses: its configuration at t = 0 against a cold
    // solve here (the engine starts from 0, this driver from the flat configuration).
    long engine_ok = 0, engine_failed = 0;
    double engine_worst = 0;
    for (int c = 0; c < o.engine_checks; ++c) {
      const long i = o.poses * c / std::max(1, o.engine_checks);
      const Pose& q = path[static_cast<size_t>(i)];
      double yy[13];
      flat_start(v, q, yy);
      const double params[3] = {q.x, q.y, q.heading};
      auto pr = point.solve(yy, yp, params, 0.0);
      if (!pr.ok() || std::fabs(yy[kRockerL]) > v.rocker_limit ||
          std::fabs(yy[kBogieL]) > v.bogie_limit || std::fabs(yy[kBogieR]) > v.bogie_limit) {
        continue;  // no configuration here: the engine would stop (tested elsewhere)
      }
      auto e = engine_solve(prog, rover, n, q);
      double d = 0;
      if (e) {
        for (int j = 0; j < n; ++j)
          d = std::max(d, std::fabs((*e)[static_cast<size_t>(j)] - yy[j]));
      }
      if (!e || d > kEngineTolerance) {
        ++engine_failed;
        std::fprintf(stderr,
                     "kinematics: form (%c) pose %ld (%.6f, %.6f, %.6f): the engine's "
                     "configuration differs by %g\n",
                     form, i, q.x, q.y, q.heading, e ? d : -1.0);
      } else {
        ++engine_ok;
      }
      engine_worst = std::max(engine_worst, d);
    }
    std::printf("RESULT form=%c engine_checks=%ld engine_mismatches=%ld engine_worst_diff=%.3e\n",
                form, engine_ok, engine_failed, engine_worst);
    if (engine_failed > 0) ok = false;
    if (o.check && o.engine_checks > 0 && engine_ok == 0) ok = false;
  }
  return ok ? 0 : 1;
}

int main(int argc, char** argv) {
  try {
    return run_benchmark(argc, argv);
  } catch (const std::exception& e) {
    // e.g. a terrain query off the map: the model's `box` reaches beyond its terrain
    fail(70, e.what());
  }
}
