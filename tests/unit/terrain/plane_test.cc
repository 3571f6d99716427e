// Planes: the default terrain, flat and tilted planes (height and gradient exact).
#include "stdlib/terrain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace hcc::stdlib {
namespace {

TEST(TerrainPlane, DefaultIsFlatZero) {
  Terrain t;
  EXPECT_EQ(t.height(3.0, -7.0), 0.0);
  double gx = 1.0, gy = 1.0;
  t.gradient(1e6, -1e6, &gx, &gy);
  EXPECT_EQ(gx, 0.0);
  EXPECT_EQ(gy, 0.0);
  EXPECT_EQ(t.describe(), "flat plane z = 0");
  EXPECT_TRUE(std::isinf(t.bounds().x_max));
  EXPECT_EQ(t.grid(), nullptr);
}

TEST(TerrainPlane, FlatAtHeight) {
  Terrain t = Terrain::flat(2.5);
  EXPECT_EQ(t.height(-40.0, 12.0), 2.5);
  EXPECT_EQ(t.describe(), "flat plane z = 2.5");
}

// Dyadic coefficients and points: the plane's arithmetic is exact, so compare with ==.
TEST(TerrainPlane, TiltedHeightAndGradientExact) {
  Terrain t = Terrain::plane(1.0, 0.125, -0.25);
  for (double x : {-8.0, 0.0, 0.5, 16.0}) {
    for (double y : {-4.0, 0.0, 2.25, 32.0}) {
      EXPECT_EQ(t.height(x, y), 1.0 + 0.125 * x - 0.25 * y);
      double gx, gy;
      t.gradient(x, y, &gx, &gy);
      EXPECT_EQ(gx, 0.125);
      EXPECT_EQ(gy, -0.25);
      const TerrainSample s = t.sample(x, y);
      EXPECT_EQ(s.z, t.height(x, y));
      EXPECT_EQ(s.dzdx, gx);
      EXPECT_EQ(s.dzdy, gy);
    }
  }
  EXPECT_EQ(t.describe(), "plane z = 1 + 0.125 x + -0.25 y");
}

TEST(TerrainPlane, NonFiniteQueryIsAnError) {
  Terrain t;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  try {
    t.height(nan, 1.0);
    FAIL() << "expected TerrainError";
  } catch (const TerrainError& e) {
    EXPECT_STREQ(e.what(), "terrain query at (nan, 1) is not a finite point");
  }
  EXPECT_THROW(t.height(0.0, std::numeric_limits<double>::infinity()), TerrainError);
}

}  // namespace
}  // namespace hcc::stdlib
