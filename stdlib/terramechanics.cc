#include "stdlib/terramechanics.h"

#include <fmt/format.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

namespace hcc::stdlib {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A value with its partial derivatives in (z, s): forward-mode differentiation of the
// quadrature, so the derivatives are exactly those of the computed values.
struct Dual {
  double v = 0, dz = 0, ds = 0;
};
Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.dz + b.dz, a.ds + b.ds}; }
Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.dz - b.dz, a.ds - b.ds}; }
Dual operator*(Dual a, Dual b) {
  return {a.v * b.v, a.dz * b.v + a.v * b.dz, a.ds * b.v + a.v * b.ds};
}
Dual operator*(double k, Dual a) { return {k * a.v, k * a.dz, k * a.ds}; }
Dual operator+(double k, Dual a) { return {k + a.v, a.dz, a.ds}; }
Dual chain(Dual a, double f, double df) { return {f, df * a.dz, df * a.ds}; }
Dual sin(Dual a) { return chain(a, std::sin(a.v), std::cos(a.v)); }
Dual cos(Dual a) { return chain(a, std::cos(a.v), -std::sin(a.v)); }
Dual acos(Dual a) { return chain(a, std::acos(a.v), -1.0 / std::sqrt(1.0 - a.v * a.v)); }
Dual exp(Dual a) {
  const double e = std::exp(a.v);
  return chain(a, e, e);
}
// a^n for a > 0; 0 (with zero derivatives) for a <= 0, where the stress vanishes.
Dual pow(Dual a, double n) {
  if (a.v <= 0) return {};
  const double p = std::pow(a.v, n);
  return chain(a, p, n * p / a.v);
}

// Gauss-Legendre nodes on [0, 1] and their weights, computed once (Newton on P_n from the
// Chebyshev-like first guesses; converges to machine precision in a few steps).
struct GaussRule {
  std::array<double, kGaussOrder> node{}, weight{};
  GaussRule() {
    constexpr int n = kGaussOrder;
    for (int i = 0; i < n; ++i) {
      double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
      double dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = x;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (x * p1 - p0) / (x * x - 1);
        const double dx = p1 / dp;
        x -= dx;
        if (std::fabs(dx) < 1e-16) break;
      }
      node[static_cast<size_t>(i)] = 0.5 * (1 + x);
      weight[static_cast<size_t>(i)] =
          1.0 / ((1 - x * x) * dp * dp);  // 2 / ((1-x^2) P'^2), halved for [0, 1]
    }
  }
};

const GaussRule& gauss() {
  static const GaussRule rule;
  return rule;
}

// Janosi-Hanamoto 1 - exp(-j/K), extended as an odd function for j < 0 (a braked wheel's
// rear, where the soil shears backwards) so the shear stays bounded; C1 at j = 0.
Dual janosi(Dual j, double K) {
  if (j.v >= 0) return 1.0 + (-1.0) * exp((-1.0 / K) * j);
  return (-1.0) * (1.0 + (-1.0) * exp((1.0 / K) * j));
}

}  // namespace

std::span<const Soil> soil_sets() {
  static const std::vector<Soil> sets = [] {
    const double deg = kPi / 180;
    std::vector<Soil> v;
    v.push_back({"mars_chrono", 1.4e3, 0.82e6, 1.0, 170, 35 * deg, 0.0178, 0.43, 0.32,
                 "Project Chrono demo_ROBOT_Curiosity_SCM.cpp (model values, grade B); "
                 "c1, c2 from Wong & Reece 1967"});
    v.push_back({"lete_sand", 102e3, 5301e3, 0.793, 1300, 31.1 * deg, 0.012, 0.43, 0.32,
                 "LETE sand, Chrono SynSCMTerrainAgent.h InitializeParametersAsHard (B)"});
    v.push_back({"chrono_soft", 0, 0.2e6, 1.1, 0, 30 * deg, 0.01, 0.43, 0.32,
                 "Chrono SynSCMTerrainAgent.h soft (B)"});
    v.push_back({"chrono_mid", 0, 2e6, 1.1, 0, 30 * deg, 0.01, 0.43, 0.32,
                 "Chrono SynSCMTerrainAgent.h mid (B)"});
    v.push_back({"toyoura_ishigami", 1.37e3, 8.14e5, 1.0, 800, 37.2 * deg, 0.025, 0.40, 0.15,
                 "Ishigami et al. 2007 (JFR) as in nealseegmiller/wmrde wgcParams.m (B); "
                 "K: Jia's isotropic alternative"});
    v.push_back({"melanz_example", 0, 2.54e5, 1.387, 139.28, 34.74 * deg, 5.15e-4, 0.43, 0.32,
                 "github.com/melanz/wheel-soil example (B): k_eq as kphi, kc = 0"});
    return v;
  }();
  return sets;
}

const Soil* find_soil(const std::string& name) {
  for (const Soil& s : soil_sets()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

WheelSoilForces wheel_soil_forces(const Soil& soil, const Wheel& wheel, double z, double s) {
  const double r = wheel.radius, b = wheel.width;
  const double mfrac = soil.c1 + soil.c2 * s;
  if (!(z > 0 && z < kMaxSinkageRatio * r && s >= kMinSlip && s <= kMaxSlip && mfrac >= 0 &&
        mfrac <= 1)) {
    return {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  }
  const Dual zd{z, 1, 0}, sd{s, 0, 1};
  const Dual th1 = acos(1.0 + (-1.0 / r) * zd);     // entry angle
  const Dual thm = (soil.c1 + soil.c2 * sd) * th1;  // angle of maximum stress
  const Dual front = th1 - thm;                     // width of the front segment
  const Dual cos1 = cos(th1), sin1 = sin(th1);
  const double k = soil.kc / b + soil.kphi;
  const double kr = k * std::pow(r, soil.n);
  const double tanphi = std::tan(soil.phi);
  const Dual one_minus_s = 1.0 + (-1.0) * sd;

  // Both segments use theta_e = theta_1 - front u^2 in the normal stress: on the front
  // segment theta = theta_e; on the rear one theta = theta_m u^2, which Wong-Reece's sigma_2
  // maps to the same theta_e. The u^2 substitution removes the (theta_1 - theta)^n and
  // theta^n behaviour at the two ends (the weight 2 u du), so Gauss-Legendre converges fast.
  Dual iw, idp, it;  // integrals of sigma cos + tau sin, tau cos - sigma sin, tau
  const GaussRule& g = gauss();
  for (size_t i = 0; i < g.node.size(); ++i) {
    const double u = g.node[i];
    const Dual th_e = th1 - (u * u) * front;
    const Dual sigma = kr * pow(cos(th_e) - cos1, soil.n);
    const Dual strength = soil.c + tanphi * sigma;
    for (int seg = 0; seg < 2; ++seg) {
      const Dual th = seg == 0 ? th_e : (u * u) * thm;
      const Dual len = seg == 0 ? front : thm;
      const Dual sin_th = sin(th), cos_th = cos(th);
      const Dual j = r * ((th1 - th) - one_minus_s * (sin1 - sin_th));
      const Dual tau = strength * janosi(j, soil.K);
      const Dual w = (2 * u * g.weight[i]) * len;
      iw = iw + w * (sigma * cos_th + tau * sin_th);
      idp = idp + w * (tau * cos_th - sigma * sin_th);
      it = it + w * tau;
    }
  }
  const Dual load = (r * b) * iw, drawbar = (r * b) * idp, torque = (r * r * b) * it;
  return {load.v,     drawbar.v,  torque.v,  load.dz,  load.ds,
          drawbar.dz, drawbar.ds, torque.dz, torque.ds};
}

double bekker_sinkage(const Soil& soil, const Wheel& wheel, double w, double* dz_dw) {
  const double n = soil.n;
  const double denom = (3 - n) * (soil.kc + wheel.width * soil.kphi) * std::sqrt(2 * wheel.radius);
  if (!(w >= 0 && n < 3 && denom > 0)) {
    if (dz_dw) *dz_dw = kNaN;
    return kNaN;
  }
  const double e = 2 / (2 * n + 1);
  const double z = std::pow(3 * w / denom, e);
  if (dz_dw) *dz_dw = w > 0 ? e * z / w : (e < 1 ? kNaN : 0.0);
  return z;
}

namespace {

// Cache slots per thread (one per object up to this many objects alive, then shared by
// id modulo): 256 covers a few rovers' wheels, each with a balance and a limit wheel.
constexpr std::size_t kCacheEntries = 256;

// One WheelSoil object: its soil and wheel, and the last (z, s) it computed, since a model
// calls load, drawbar and torque at the same point one after the other.
class WheelSoilObject : public runtime::NativeObject {
 public:
  WheelSoilObject(Soil soil, Wheel wheel)
      : state_(std::make_shared<State>(State{std::move(soil), wheel})) {
    auto st = state_;
    auto two = [st](std::string name, int which) {
      runtime::NativeFunction f;
      f.decl.name = std::move(name);
      f.decl.params = {{"z", lang::TypeKind::kReal, false}, {"s", lang::TypeKind::kReal, false}};
      f.decl.result = lang::TypeKind::kReal;
      f.value = [st, which](const double* a) {
        const WheelSoilForces& r = st->at(a[0], a[1]);
        return which == 0 ? r.load : (which == 1 ? r.drawbar : r.torque);
      };
      f.gradient = [st, which](const double* a, double* g) {
        const WheelSoilForces& r = st->at(a[0], a[1]);
        g[0] = which == 0 ? r.load_dz : (which == 1 ? r.drawbar_dz : r.torque_dz);
        g[1] = which == 0 ? r.load_ds : (which == 1 ? r.drawbar_ds : r.torque_ds);
      };
      return f;
    };
    load_ = two("load", 0);
    drawbar_ = two("drawbar", 1);
    torque_ = two("torque", 2);
    sinkage_.decl.name = "bekker_sinkage";
    sinkage_.decl.params = {{"w", lang::TypeKind::kReal, false}};
    sinkage_.decl.result = lang::TypeKind::kReal;
    sinkage_.value = [st](const double* a) { return bekker_sinkage(st->soil, st->wheel, a[0]); };
    sinkage_.gradient = [st](const double* a, double* g) {
      bekker_sinkage(st->soil, st->wheel, a[0], &g[0]);
    };
  }

  const runtime::NativeFunction* function(const std::string& name) const override {
    if (name == "load") return &load_;
    if (name == "drawbar") return &drawbar_;
    if (name == "torque") return &torque_;
    if (name == "bekker_sinkage") return &sinkage_;
    return nullptr;
  }

 private:
  struct State {
    Soil soil;
    Wheel wheel;
    std::uint64_t id = next_id();  // never reused, unlike an address
    // A small cache per thread of the last points computed, keyed by object id, so
    // objects and threads never share an entry: the engine evaluates load, drawbar and
    // torque (and their gradients) of many wheels at the same points, interleaved.
    const WheelSoilForces& at(double z, double s) const {
      struct Entry {
        std::uint64_t id = 0;
        double z = 0, s = 0;
        WheelSoilForces f;
      };
      thread_local std::array<Entry, kCacheEntries> cache{};
      Entry& e = cache[id % kCacheEntries];
      if (e.id != id || e.z != z || e.s != s) {
        e.f = wheel_soil_forces(soil, wheel, z, s);
        e.id = id;
        e.z = z;
        e.s = s;
      }
      return e.f;
    }
    static std::uint64_t next_id() {
      static std::atomic<std::uint64_t> counter{1};
      return counter++;
    }
  };
  std::shared_ptr<const State> state_;
  runtime::NativeFunction load_, drawbar_, torque_, sinkage_;
};

lang::NativeParam real_param(const char* name) { return {name, lang::TypeKind::kReal, true}; }

std::string soil_names() {
  std::string out;
  for (const Soil& s : soil_sets()) out += (out.empty() ? "" : ", ") + ("\"" + s.name + "\"");
  return out;
}

}  // namespace

void register_terramechanics(runtime::NativeRegistry& registry) {
  runtime::NativeClass c;
  c.decl.name = "WheelSoil";
  c.decl.params = {{"soil", lang::TypeKind::kString, true},
                   real_param("radius"),
                   real_param("width"),
                   real_param("kc"),
                   real_param("kphi"),
                   real_param("n"),
                   real_param("cohesion"),
                   real_param("phi_deg"),
                   real_param("K"),
                   real_param("c1"),
                   real_param("c2")};
  auto zs = std::vector<lang::NativeParam>{{"z", lang::TypeKind::kReal, false},
                                           {"s", lang::TypeKind::kReal, false}};
  c.decl.functions = {{"load", zs, lang::TypeKind::kReal, "normal load W (N) at sinkage z, slip s"},
                      {"drawbar", zs, lang::TypeKind::kReal, "drawbar pull DP (N)"},
                      {"torque", zs, lang::TypeKind::kReal, "driving torque T (N m)"},
                      {"bekker_sinkage",
                       {{"w", lang::TypeKind::kReal, false}},
                       lang::TypeKind::kReal,
                       "Bekker's closed-form sinkage (m) under load w (N)"}};
  c.decl.doc = "a rigid wheel on a Bekker / Wong-Reece soil (docs/rovers/terramechanics.md)";
  c.make = [](const runtime::NativeArgs& a) -> std::shared_ptr<runtime::NativeObject> {
    auto str = a.strings.find("soil");
    const std::string name = str == a.strings.end() ? "mars_chrono" : str->second;
    const Soil* set = find_soil(name);
    if (!set) {
      throw std::runtime_error(
          fmt::format("WheelSoil: no soil set \"{}\" (the sets are {})", name, soil_names()));
    }
    Soil soil = *set;
    auto num = [&](const char* key, double def) {
      auto it = a.numbers.find(key);
      return it == a.numbers.end() ? def : it->second;
    };
    Wheel wheel{num("radius", 0.25), num("width", 0.40)};
    soil.kc = num("kc", soil.kc);
    soil.kphi = num("kphi", soil.kphi);
    soil.n = num("n", soil.n);
    soil.c = num("cohesion", soil.c);
    soil.phi = num("phi_deg", soil.phi * 180 / kPi) * kPi / 180;
    soil.K = num("K", soil.K);
    soil.c1 = num("c1", soil.c1);
    soil.c2 = num("c2", soil.c2);
    auto check = [](bool ok, const char* what, double v) {
      if (!ok) throw std::runtime_error(fmt::format("WheelSoil: {}, not {}", what, v));
    };
    check(wheel.radius > 0 && std::isfinite(wheel.radius), "radius must be > 0 (m)", wheel.radius);
    check(wheel.width > 0 && std::isfinite(wheel.width), "width must be > 0 (m)", wheel.width);
    check(soil.n > 0 && soil.n < 3, "n must be in (0, 3)", soil.n);
    check(soil.kc >= 0 && std::isfinite(soil.kc), "kc must be >= 0", soil.kc);
    check(soil.kphi >= 0 && std::isfinite(soil.kphi), "kphi must be >= 0", soil.kphi);
    check(soil.kc + soil.kphi > 0, "kc + kphi must be > 0", soil.kc + soil.kphi);
    check(soil.c >= 0 && std::isfinite(soil.c), "cohesion must be >= 0 (Pa)", soil.c);
    check(soil.phi >= 0 && soil.phi < kPi / 2, "phi_deg must be in [0, 90)", soil.phi * 180 / kPi);
    check(soil.K > 0 && std::isfinite(soil.K), "K must be > 0 (m)", soil.K);
    check(soil.c1 >= 0 && soil.c1 <= 1, "c1 must be in [0, 1]", soil.c1);
    check(std::isfinite(soil.c2), "c2 must be finite", soil.c2);
    return std::make_shared<WheelSoilObject>(std::move(soil), wheel);
  };
  registry.add_class(std::move(c));
}

}  // namespace hcc::stdlib
