// The wheel-soil native against values computed independently of it: a separate
// high-resolution quadrature of the rover-facts section 4.1 formulas (composite Simpson on
// theta itself, no change of variable, no shared code), closed forms in limits, finite
// differences for the derivatives, and the stand-in table of rover-facts section 4.3
// (computed there by Simpson and bisection, not published).
#include "stdlib/terramechanics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "runtime/native_registry.h"

namespace hcc::stdlib {
namespace {

constexpr double kPi = std::numbers::pi;

struct Ref {
  double load, drawbar, torque;
};

// Wong-Reece by composite Simpson, `m` intervals on each of [0, theta_m] and
// [theta_m, theta_1], written from the formulas as printed (sigma_1, sigma_2, j, tau).
Ref reference(const Soil& so, double r, double b, double z, double s, int m = 6000) {
  const double th1 = std::acos(1 - z / r);
  const double thm = (so.c1 + so.c2 * s) * th1;
  const double k = so.kc / b + so.kphi;
  auto sigma = [&](double th) {
    double arg = th >= thm ? std::cos(th) - std::cos(th1)
                           : std::cos(th1 - th * (th1 - thm) / thm) - std::cos(th1);
    return arg <= 0 ? 0.0 : k * std::pow(r, so.n) * std::pow(arg, so.n);
  };
  auto tau = [&](double th) {
    double j = r * ((th1 - th) - (1 - s) * (std::sin(th1) - std::sin(th)));
    double shear = j >= 0 ? 1 - std::exp(-j / so.K) : -(1 - std::exp(j / so.K));
    return (so.c + sigma(th) * std::tan(so.phi)) * shear;
  };
  Ref out{0, 0, 0};
  auto simpson = [&](double lo, double hi) {
    if (hi <= lo) return;
    const double h = (hi - lo) / m;
    for (int i = 0; i <= m; ++i) {
      const double th = lo + i * h;
      const double w = (i == 0 || i == m ? 1.0 : (i % 2 ? 4.0 : 2.0)) * h / 3;
      const double sg = sigma(th), t = tau(th);
      out.load += w * r * b * (sg * std::cos(th) + t * std::sin(th));
      out.drawbar += w * r * b * (t * std::cos(th) - sg * std::sin(th));
      out.torque += w * r * r * b * t;
    }
  };
  simpson(0, thm);
  simpson(thm, th1);
  return out;
}

// The sinkage at which the native carries load w at slip s (bisection: independent of the
// engine's Newton).
double sinkage_for(const Soil& so, const Wheel& wh, double w, double s) {
  double lo = 1e-9, hi = 0.9 * wh.radius;
  for (int i = 0; i < 200; ++i) {
    double mid = 0.5 * (lo + hi);
    (wheel_soil_forces(so, wh, mid, s).load < w ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Wheels from the sets' own sources and the rover-facts rovers: Ishigami's 0.09 m, Melanz's
// 0.13 m, Curiosity's 0.25 m, and Wong & Reece's 24.7 in (0.627 m).
const Wheel kWheels[] = {{0.09, 0.11}, {0.13, 0.16}, {0.25, 0.40}, {0.627, 0.152}};

TEST(Terramechanics, MatchesIndependentQuadrature) {
  for (const Soil& so : soil_sets()) {
    for (const Wheel& wh : kWheels) {
      for (double zr : {0.02, 0.08, 0.2, 0.45}) {
        for (double s : {-0.3, -0.05, 0.0, 0.05, 0.3, 0.7, 1.0}) {
          const double z = zr * wh.radius;
          const WheelSoilForces f = wheel_soil_forces(so, wh, z, s);
          const Ref ref = reference(so, wh.radius, wh.width, z, s);
          // Driving (s >= 0): j >= 0 over the whole contact and the rule meets 1e-6 of W.
          // Braked (s < 0): the shear changes sign inside the contact, a layer of width ~K
          // that the 24 points resolve less well: 1e-3 of W (the worst: the melanz set,
          // K = 0.5 mm; terramechanics.h).
          const double scale = std::abs(ref.load) * (s >= 0 ? 1.0 : 1000.0);
          EXPECT_NEAR(f.load, ref.load, 1e-6 * scale)
              << so.name << " r " << wh.radius << " z/r " << zr << " s " << s;
          EXPECT_NEAR(f.drawbar, ref.drawbar, 1e-6 * scale) << so.name << " s " << s;
          EXPECT_NEAR(f.torque, ref.torque, 1e-6 * scale * wh.radius) << so.name << " s " << s;
        }
      }
    }
  }
}

// No shear (c = 0, phi = 0) and theta_m = 0 (c1 = c2 = 0): the pure Bekker wheel, where the
// integrals have closed forms. DP = -r b int sigma sin = -b k z^(n+1) / (n + 1) exactly
// (r sin(theta) d theta = dz'), for every n; for n = 1 also
// W = b k r^2 (theta_1 / 2 - sin(2 theta_1) / 4).
TEST(Terramechanics, PureBekkerClosedForms) {
  for (const Soil& base : soil_sets()) {
    Soil so = base;
    so.c = 0;
    so.phi = 0;
    so.c1 = 0;
    so.c2 = 0;
    const Wheel wh{0.25, 0.40};
    const double k = so.kc / wh.width + so.kphi;
    for (double z : {0.001, 0.01, 0.05, 0.12}) {
      const WheelSoilForces f = wheel_soil_forces(so, wh, z, 0.3);
      const double rc = wh.width * k * std::pow(z, so.n + 1) / (so.n + 1);
      EXPECT_NEAR(f.drawbar, -rc, 1e-7 * rc) << so.name << " z " << z;
      EXPECT_NEAR(f.torque, 0.0, 1e-12);
      if (so.n == 1.0) {
        const double th1 = std::acos(1 - z / wh.radius);
        const double w = wh.width * k * wh.radius * wh.radius * (th1 / 2 - std::sin(2 * th1) / 4);
        EXPECT_NEAR(f.load, w, 1e-7 * w) << so.name << " z " << z;
      }
    }
  }
}

// Bekker's small-sinkage closed form z0(W) (exact for the parabola x^2 = D z that
// approximates the rim when n = 1) approaches the integrated wheel as z / r -> 0: the
// relative difference shrinks with z / r.
TEST(Terramechanics, BekkerSinkageIsTheSmallAngleLimit) {
  Soil so = *find_soil("mars_chrono");
  so.c = 0;
  so.phi = 0;
  so.c1 = 0;
  so.c2 = 0;
  const Wheel wh{0.25, 0.40};
  double last = 1.0;
  for (double zr : {0.1, 0.01, 0.001}) {
    const double z = zr * wh.radius;
    const double w = wheel_soil_forces(so, wh, z, 0.0).load;
    const double rel = std::abs(bekker_sinkage(so, wh, w) / z - 1);
    EXPECT_LT(rel, zr) << "z/r " << zr;
    EXPECT_LT(rel, last);
    last = rel;
  }
}

// rover-facts 4.3's closed-form figures for the Curiosity wheel on the Chrono Mars soil:
// z0 = 23.40 mm and Rc = b k z0^(n+1) / (n + 1) = 90.19 N at W = 555.9 N.
TEST(Terramechanics, BekkerFiguresOfRoverFacts) {
  const Soil& so = *find_soil("mars_chrono");
  const Wheel wh{0.25, 0.40};
  double dz = 0;
  const double z0 = bekker_sinkage(so, wh, 555.9, &dz);
  EXPECT_NEAR(z0 * 1e3, 23.40, 0.005);
  const double k = so.kc / wh.width + so.kphi;
  // The table's 90.19 N is b k z0^2 / 2 of the rounded z0 = 23.40 mm (90.190 N); the
  // unrounded z0 gives 90.199 N.
  EXPECT_NEAR(wh.width * k * z0 * z0 / 2, 90.19, 0.01);
  const double h = 1e-3;
  EXPECT_NEAR(dz, (bekker_sinkage(so, wh, 555.9 + h) - bekker_sinkage(so, wh, 555.9 - h)) / (2 * h),
              1e-10);
}

// The stand-in table of rover-facts 4.3 (computed there with Simpson, 400 intervals per
// segment, and bisection on theta_1; not a published curve): the native at the same load
// gives the same z, DP and T to the table's rounding, and theta_1 within 0.01 degree (the
// table's 29.06 at s = 0.3 is 0.005 degree off the 29.0652 that its own z = 31.48 mm gives).
TEST(Terramechanics, RoverFactsStandInTable) {
  const Soil& so = *find_soil("mars_chrono");
  const Wheel wh{0.25, 0.40};
  struct Row {
    double s, th1_deg, z_mm, dp, t;
  };
  const Row rows[] = {{0.05, 28.37, 30.02, -6.3, 31.6},  {0.10, 28.46, 30.20, 28.8, 40.6},
                      {0.20, 28.71, 30.74, 78.1, 53.5},  {0.30, 29.06, 31.48, 108.7, 62.0},
                      {0.40, 29.50, 32.42, 127.6, 67.8}, {0.50, 30.03, 33.56, 138.5, 71.7},
                      {0.60, 30.65, 34.93, 144.0, 74.4}, {0.80, 32.23, 38.52, 143.9, 77.7}};
  for (const Row& row : rows) {
    const double z = sinkage_for(so, wh, 555.9, row.s);
    const WheelSoilForces f = wheel_soil_forces(so, wh, z, row.s);
    EXPECT_NEAR(std::acos(1 - z / wh.radius) * 180 / kPi, row.th1_deg, 0.01) << row.s;
    EXPECT_NEAR(z * 1e3, row.z_mm, 0.0051) << row.s;
    EXPECT_NEAR(f.drawbar, row.dp, 0.051) << row.s;
    EXPECT_NEAR(f.torque, row.t, 0.051) << row.s;
  }
}

// DP = 0 where the thrust r b int tau cos equals the compaction resistance r b int sigma
// sin: the slip found on the native and on the independent quadrature agree.
TEST(Terramechanics, ZeroDrawbarWhereThrustEqualsResistance) {
  const Soil& so = *find_soil("mars_chrono");
  const Wheel wh{0.25, 0.40};
  const double w = 555.9;
  auto bisect = [](auto f) {
    double lo = 0.0, hi = 0.3;
    for (int i = 0; i < 60; ++i) {
      double mid = 0.5 * (lo + hi);
      (f(mid) < 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  const double s_native = bisect(
      [&](double s) { return wheel_soil_forces(so, wh, sinkage_for(so, wh, w, s), s).drawbar; });
  const double s_ref = bisect([&](double s) {
    const double z = sinkage_for(so, wh, w, s);
    return reference(so, wh.radius, wh.width, z, s, 4000).drawbar;
  });
  EXPECT_NEAR(s_native, s_ref, 1e-6);
  EXPECT_GT(s_native, 0.05);  // the table: DP < 0 at s = 0.05, > 0 at 0.10
  EXPECT_LT(s_native, 0.10);
  // Both are where the thrust balances the compaction resistance, which the same soil
  // without shear strength (c = 0, phi = 0) shows alone: DP = -Rc < 0 there.
  Soil no_shear = so;
  no_shear.c = 0;
  no_shear.phi = 0;
  const double z = sinkage_for(so, wh, w, s_ref);
  EXPECT_LT(reference(no_shear, wh.radius, wh.width, z, s_ref, 4000).drawbar, -50.0);
}

TEST(Terramechanics, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> zr(0.01, 0.5), sl(-0.5, 1.0);
  for (const Soil& so : soil_sets()) {
    for (const Wheel& wh : kWheels) {
      for (int trial = 0; trial < 20; ++trial) {
        const double z = zr(rng) * wh.radius, s = sl(rng);
        const WheelSoilForces f = wheel_soil_forces(so, wh, z, s);
        const double hz = 1e-7 * wh.radius, hs = 1e-6;
        const WheelSoilForces zp = wheel_soil_forces(so, wh, z + hz, s);
        const WheelSoilForces zm = wheel_soil_forces(so, wh, z - hz, s);
        const WheelSoilForces sp = wheel_soil_forces(so, wh, z, s + hs);
        const WheelSoilForces sm = wheel_soil_forces(so, wh, z, s - hs);
        auto near = [&](double exact, double plus, double minus, double h, const char* what) {
          const double fd = (plus - minus) / (2 * h);
          EXPECT_NEAR(exact, fd, 1e-5 * (std::abs(fd) + f.load / wh.radius))
              << so.name << " " << what << " z " << z << " s " << s;
        };
        near(f.load_dz, zp.load, zm.load, hz, "dW/dz");
        near(f.drawbar_dz, zp.drawbar, zm.drawbar, hz, "dDP/dz");
        near(f.torque_dz, zp.torque, zm.torque, hz, "dT/dz");
        near(f.load_ds, sp.load, sm.load, hs, "dW/ds");
        near(f.drawbar_ds, sp.drawbar, sm.drawbar, hs, "dDP/ds");
        near(f.torque_ds, sp.torque, sm.torque, hs, "dT/ds");
      }
    }
  }
}

TEST(Terramechanics, OffTheDomainIsNaN) {
  const Soil& so = *find_soil("mars_chrono");
  const Wheel wh{0.25, 0.40};
  EXPECT_TRUE(std::isnan(wheel_soil_forces(so, wh, 0.0, 0.1).load));
  EXPECT_TRUE(std::isnan(wheel_soil_forces(so, wh, -0.01, 0.1).drawbar));
  EXPECT_TRUE(std::isnan(wheel_soil_forces(so, wh, 0.25, 0.1).torque));
  EXPECT_TRUE(std::isnan(wheel_soil_forces(so, wh, 0.01, 2.0).load_dz));
  EXPECT_TRUE(std::isnan(bekker_sinkage(so, wh, -1.0)));
}

// The native class: functions through the registry with their gradients, overrides of a
// set's values, and readable errors for a bad set name or value.
TEST(Terramechanics, NativeClass) {
  runtime::NativeRegistry reg;
  register_terramechanics(reg);
  const runtime::NativeClass* c = reg.find_class("WheelSoil");
  ASSERT_NE(c, nullptr);
  runtime::NativeArgs args;
  args.strings["soil"] = "lete_sand";
  args.numbers["radius"] = 0.13;
  args.numbers["width"] = 0.16;
  auto obj = c->make(args);
  const runtime::NativeFunction* dp = obj->function("drawbar");
  ASSERT_NE(dp, nullptr);
  const double a[2] = {0.01, 0.2};
  double g[2];
  dp->gradient(a, g);
  const WheelSoilForces f = wheel_soil_forces(*find_soil("lete_sand"), {0.13, 0.16}, 0.01, 0.2);
  EXPECT_EQ(dp->value(a), f.drawbar);
  EXPECT_EQ(g[0], f.drawbar_dz);
  EXPECT_EQ(g[1], f.drawbar_ds);
  EXPECT_EQ(obj->function("nope"), nullptr);

  args.numbers["cohesion"] = 0;
  args.numbers["phi_deg"] = 0;
  auto frictionless = c->make(args);
  EXPECT_NEAR(frictionless->function("torque")->value(a), 0.0, 1e-12);

  runtime::NativeArgs bad;
  bad.strings["soil"] = "cheese";
  try {
    c->make(bad);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no soil set \"cheese\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"mars_chrono\""), std::string::npos) << e.what();
  }
  runtime::NativeArgs neg;
  neg.numbers["radius"] = -1;
  EXPECT_THROW(c->make(neg), std::runtime_error);
}

}  // namespace
}  // namespace hcc::stdlib
