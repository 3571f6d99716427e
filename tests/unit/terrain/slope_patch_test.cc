// Slope patches: a plane plus a C1 ramp (the "small slope in the right half" of the
// Marsokhod paper's Figure 7), checked against the closed-form profile.
#include "stdlib/terrain.h"

#include <gtest/gtest.h>

#include <cmath>

namespace hcc::stdlib {
namespace {

// The paper's set-up: flat ground, a slope of 0.2 for x > 5, blended over 1 m.
constexpr double kStart = 5.0, kSlope = 0.2, kBlend = 1.0;
Terrain figure7() { return Terrain(SlopePatch::right_half(kStart, kSlope, kBlend)); }

TEST(TerrainSlopePatch, ClosedFormProfile) {
  Terrain t = figure7();
  EXPECT_EQ(t.height(0.0, 3.0), 0.0);
  EXPECT_EQ(t.height(kStart - kBlend / 2, -1.0), 0.0);
  // Inside the blend: z = s (u + w/2)^2 / (2 w), u = x - start.
  for (double u : {-0.5, -0.25, 0.0, 0.1, 0.49}) {
    const double v = u + kBlend / 2;
    EXPECT_NEAR(t.height(kStart + u, 7.0), kSlope * v * v / (2 * kBlend), 1e-15) << u;
  }
  // Beyond the blend the ramp is exactly s (x - start).
  for (double x : {5.5, 6.0, 10.0, 100.0}) {
    EXPECT_NEAR(t.height(x, 0.0), kSlope * (x - kStart), 1e-13) << x;
    double gx, gy;
    t.gradient(x, 0.0, &gx, &gy);
    EXPECT_EQ(gx, kSlope);
    EXPECT_EQ(gy, 0.0);
  }
  EXPECT_EQ(t.describe(),
            "flat plane z = 0 with a ramp of slope 0.2 where 1 x + 0 y > 5 (blend 1 m)");
}

// Height and gradient are continuous across the edge and both ends of the blend: the
// one-sided values a hair apart differ by no more than the slope times the gap.
TEST(TerrainSlopePatch, HeightAndGradientContinuousAcrossEdge) {
  Terrain t = figure7();
  const double eps = 1e-9;
  for (double edge : {kStart - kBlend / 2, kStart, kStart + kBlend / 2}) {
    const TerrainSample a = t.sample(edge - eps, 0.0), b = t.sample(edge + eps, 0.0);
    EXPECT_NEAR(a.z, b.z, 2 * eps * kSlope + 1e-15) << edge;
    EXPECT_NEAR(a.dzdx, b.dzdx, 2 * eps * kSlope / kBlend + 1e-15) << edge;
  }
  // Without a blend the height is still continuous; the gradient jumps from 0 to s.
  Terrain sharp(SlopePatch::right_half(kStart, kSlope, 0.0));
  EXPECT_NEAR(sharp.height(kStart - eps, 0.0), sharp.height(kStart + eps, 0.0),
              2 * eps * kSlope + 1e-15);
  EXPECT_EQ(sharp.sample(kStart - eps, 0.0).dzdx, 0.0);
  EXPECT_EQ(sharp.sample(kStart + eps, 0.0).dzdx, kSlope);
}

// A general patch (tilted base, oblique direction, a band that levels off): the gradient
// agrees with central differences everywhere, including inside both blends and exactly
// at their ends. h = 1e-6: the truncation error is at most s h / w (the second derivative
// jumps at a blend end) plus rounding ~ 1e-10, so 1e-6 is a safe bound.
TEST(TerrainSlopePatch, GradientMatchesFiniteDifferencesEverywhere) {
  SlopePatch p;
  p.base = Plane{0.5, 0.03, -0.02};
  p.dir_x = 3.0;
  p.dir_y = 4.0;  // normalised to (0.6, 0.8)
  p.start = 2.0;
  p.slope = 0.3;
  p.blend = 0.8;
  p.length = 3.0;
  Terrain t(p);
  const double h = 1e-6;
  int checked = 0;
  for (double u = -1.5; u <= 5.5; u += 0.05) {  // along the direction, across both blends
    for (double v : {-2.0, 0.0, 1.5}) {         // across it
      const double x = 0.6 * (u + 2.0) - 0.8 * v, y = 0.8 * (u + 2.0) + 0.6 * v;
      double gx, gy;
      t.gradient(x, y, &gx, &gy);
      const double fx = (t.height(x + h, y) - t.height(x - h, y)) / (2 * h);
      const double fy = (t.height(x, y + h) - t.height(x, y - h)) / (2 * h);
      EXPECT_NEAR(gx, fx, 1e-6) << "u=" << u << " v=" << v;
      EXPECT_NEAR(gy, fy, 1e-6) << "u=" << u << " v=" << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
  // The band levels off at slope * length above the base plane.
  const double x = 0.6 * 20.0, y = 0.8 * 20.0;
  EXPECT_NEAR(t.height(x, y), 0.5 + 0.03 * x - 0.02 * y + 0.3 * 3.0, 1e-13);
}

// Distance along the surface of the straight line y = 1 from x = 0 to x = 10 (crossing
// the blend): flat part, the blend, where dz/dx = s t for t = (u + w/2)/w in [0, 1], and
// the ramp:
//   L = (start - w/2) + w/2 (sqrt(1 + s^2) + asinh(s) / s) + (10 - start - w/2) sqrt(1 + s^2).
// The surface polyline through 200000 height samples converges to it as O(n^-2).
TEST(TerrainSlopePatch, SurfaceDistanceOfStraightLineIsAnalytic) {
  Terrain t = figure7();
  const double a = 0.0, b = 10.0, s = kSlope, w = kBlend;
  const double k = std::sqrt(1 + s * s);
  const double analytic =
      (kStart - w / 2 - a) + w / 2 * (k + std::asinh(s) / s) + (b - kStart - w / 2) * k;
  const int n = 200000;
  double length = 0.0, x_prev = a, z_prev = t.height(a, 1.0);
  for (int i = 1; i <= n; ++i) {
    const double x = a + (b - a) * i / n, z = t.height(x, 1.0);
    length += std::hypot(x - x_prev, z - z_prev);
    x_prev = x;
    z_prev = z;
  }
  EXPECT_NEAR(length, analytic, 1e-9);
}

TEST(TerrainSlopePatch, BadParametersAreErrors) {
  SlopePatch p = SlopePatch::right_half(0.0, 0.1, 0.5);
  p.dir_x = 0.0;
  p.dir_y = 0.0;
  EXPECT_THROW(Terrain{p}, TerrainError);
  p = SlopePatch::right_half(0.0, 0.1, -1.0);
  EXPECT_THROW(Terrain{p}, TerrainError);
  p = SlopePatch::right_half(0.0, 0.1, 0.5);
  p.length = 0.0;
  EXPECT_THROW(Terrain{p}, TerrainError);
}

}  // namespace
}  // namespace hcc::stdlib
