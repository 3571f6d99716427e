// Quasi-static rigid wheel on deformable soil (Bekker pressure-sinkage, Wong-Reece stress
// distributions, Mohr-Coulomb strength and Janosi-Hanamoto shear), integrated over the
// contact angle: normal load W, drawbar pull DP and driving torque T of a wheel at sinkage z
// and slip s, with their exact partial derivatives in z and s (the derivatives of the
// quadrature that gives the values, so Newton and IDA see a consistent Jacobian).
//
// The equations, parameters, soil sets and their sources are in docs/rovers/terramechanics.md.
// Models reach it through the native class WheelSoil (register_terramechanics):
//
//   WheelSoil ws(soil = "mars_chrono", radius = 0.25, width = 0.40);
//   ws.load(z, s), ws.drawbar(z, s), ws.torque(z, s), ws.bekker_sinkage(w)
#pragma once

#include <span>
#include <string>

#include "runtime/native_registry.h"

namespace hcc::stdlib {

/// A soil in the Bekker form p = (kc / b + kphi) z^n, with Mohr-Coulomb strength
/// c + sigma tan(phi), Janosi-Hanamoto shear modulus K and the Wong-Reece coefficients
/// of the angle of maximum stress theta_m = (c1 + c2 s) theta_1.
struct Soil {
  std::string name;
  double kc = 0;     // cohesive modulus, N / m^(n+1)
  double kphi = 0;   // frictional modulus, N / m^(n+2)
  double n = 1;      // sinkage exponent
  double c = 0;      // cohesion, Pa
  double phi = 0;    // internal friction angle, rad
  double K = 0.01;   // shear deformation modulus, m
  double c1 = 0.43;  // theta_m = (c1 + c2 s) theta_1 (Wong & Reece 1967)
  double c2 = 0.32;
  std::string source;  // where the values come from (docs/rovers/terramechanics.md)
};

/// The named soil sets (rover-facts section 4.2), in a fixed order.
std::span<const Soil> soil_sets();
/// The set `name`, or null.
const Soil* find_soil(const std::string& name);

struct Wheel {
  double radius = 0.25;  // m
  double width = 0.40;   // m
};

/// W, DP and T with d/dz and d/ds of each.
struct WheelSoilForces {
  double load = 0, drawbar = 0, torque = 0;  // N, N, N m
  double load_dz = 0, load_ds = 0;
  double drawbar_dz = 0, drawbar_ds = 0;
  double torque_dz = 0, torque_ds = 0;
};

/// Gauss-Legendre points per segment of the contact angle (two segments: theta_2..theta_m
/// and theta_m..theta_1, split where the normal stress has its kink). 24 points with the
/// change of variable theta = theta_1 - (theta_1 - theta_m) u^2 (and theta_m u^2 behind),
/// which smooths the stress's power-law ends (terramechanics.cc), keep W, DP and T of a
/// driven wheel (s >= 0) within 1e-6 of W of a 6,000-interval Simpson reference, for every
/// soil set on wheels of 0.09-0.63 m radius and z / r up to 0.45; a braked wheel (s < 0),
/// whose shear changes sign inside the contact in a layer of width ~K, within 1e-3 of W
/// (tests/unit/stdlib/terramechanics_test.cc).
inline constexpr int kGaussOrder = 24;

/// The sinkage must be in (0, kMaxSinkageRatio * radius), so theta_1 < 90 degrees: past
/// that the front of the wheel would be below its axle and cos(theta) in the load changes
/// sign (the Wong-Reece distributions were fitted to theta_1 well below 45 degrees).
inline constexpr double kMaxSinkageRatio = 1.0;

/// The slip must be in [kMinSlip, kMaxSlip]: driven (s > 0) and braked (s < 0) wheels;
/// Newton may step past 1 on its way, so up to 1.5 is accepted (theta_m stays inside the
/// contact for the coefficients of every soil set: 0 <= c1 + c2 s <= 1, checked too).
inline constexpr double kMinSlip = -1.0;
inline constexpr double kMaxSlip = 1.5;

/// The forces at sinkage z (m) and slip s. Off the domain above every value and derivative
/// is NaN (not an exception): the engine's Newton backs off from a NaN trial step, and a
/// NaN at a converged state is a run error ("non-finite value") naming the equation.
WheelSoilForces wheel_soil_forces(const Soil& soil, const Wheel& wheel, double z, double s);

/// Bekker's closed-form sinkage of a rigid wheel under load w (small sinkage, no shear):
/// z0 = [3 w / ((3 - n)(kc + b kphi) sqrt(D))]^(2 / (2n + 1)), D = 2 r. `dz_dw` gets dz0/dw.
double bekker_sinkage(const Soil& soil, const Wheel& wheel, double w, double* dz_dw = nullptr);

/// Registers the native class WheelSoil.
void register_terramechanics(runtime::NativeRegistry& registry);

}  // namespace hcc::stdlib
