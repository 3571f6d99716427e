// The seeded crater-and-rock generator: determinism and physical sanity.
#include "stdlib/terrain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace hcc::stdlib {
namespace {

GeneratorParams small(uint64_t seed) {
  GeneratorParams p;
  p.seed = seed;
  p.size = 40.0;
  p.cell = 0.2;
  p.crater_count = 8;
  p.rock_count = 60;
  return p;
}

TEST(TerrainGenerator, SameSeedGivesIdenticalHeights) {
  const Terrain a = Terrain::generate(small(42)), b = Terrain::generate(small(42));
  ASSERT_NE(a.grid(), b.grid());                        // two separate builds
  EXPECT_EQ(a.grid()->heights(), b.grid()->heights());  // bit for bit
  EXPECT_EQ(a.describe(), b.describe());
}

TEST(TerrainGenerator, DifferentSeedGivesDifferentTerrain) {
  const Terrain a = Terrain::generate(small(42)), b = Terrain::generate(small(43));
  EXPECT_NE(a.grid()->heights(), b.grid()->heights());
  size_t differing = 0;
  for (size_t k = 0; k < a.grid()->heights().size(); ++k) {
    differing += a.grid()->heights()[k] != b.grid()->heights()[k];
  }
  EXPECT_GT(differing, a.grid()->heights().size() / 10);
}

// The first draws of std::mt19937_64 are fixed by the C++ standard, and the uniforms are
// derived from them by bit arithmetic, so the first crater is the same on every machine:
// with the default seed 5489 the first output is 14514284786278117030, whose top 53
// bits / 2^53 = 0.786820... gives x = 40 * that.
TEST(TerrainGenerator, FeaturesFollowTheStandardEngine) {
  GeneratorParams p = small(5489);
  const GeneratedFeatures f = generate_features(p);
  ASSERT_EQ(f.craters.size(), 8u);
  ASSERT_EQ(f.rocks.size(), 60u);
  std::mt19937_64 rng(5489);
  const uint64_t first = rng();
  EXPECT_EQ(first, 14514284786278117030ull);
  EXPECT_EQ(f.craters[0].x, 40.0 * (static_cast<double>(first >> 11) * 0x1.0p-53));
  EXPECT_NEAR(f.craters[0].x, 31.4728, 1e-4);
  for (const Crater& c : f.craters) {
    EXPECT_GE(c.radius, p.crater_radius_min);
    EXPECT_LE(c.radius, p.crater_radius_max);
    EXPECT_DOUBLE_EQ(c.depth, 0.2 * 2 * c.radius);
    EXPECT_DOUBLE_EQ(c.rim, 0.2 * c.depth);
  }
}

// One crater, no rocks: the centre is `depth` below the surroundings, the rim `rim` above
// them, and the ground is back to the base height three radii out.
TEST(TerrainGenerator, CraterCentreBelowRim) {
  GeneratorParams p = small(7);
  p.crater_count = 1;
  p.rock_count = 0;
  p.crater_radius_min = p.crater_radius_max = 4.0;
  p.base_height = 10.0;
  const GeneratedFeatures f = generate_features(p);
  const Crater& c = f.craters[0];
  EXPECT_DOUBLE_EQ(feature_height(f, 10.0, c.x, c.y), 10.0 - c.depth);
  EXPECT_DOUBLE_EQ(feature_height(f, 10.0, c.x + c.radius, c.y), 10.0 + c.rim);
  EXPECT_DOUBLE_EQ(feature_height(f, 10.0, c.x, c.y + 3.0 * c.radius), 10.0);

  // On the sampled grid (0.2 m cells) the interpolant follows the profile. The rim is a
  // crest where the slope drops from 2 (depth + rim) / R = 0.96 to -3 rim / R / (26/27)
  // = -0.25, so bilinear interpolation can cut it by up to (slope jump) x (cell diagonal)
  // / 4 = 1.21 x 0.283 / 4 = 0.086 m; elsewhere the error is ~1e-3 m.
  const Terrain t = Terrain::generate(p);
  const Bounds b = t.bounds();
  auto inside = [&](double x, double y) { return b.contains(x, y); };
  ASSERT_TRUE(inside(c.x, c.y));
  const double centre = t.height(c.x, c.y);
  EXPECT_NEAR(centre, 10.0 - c.depth, 0.005);
  for (double angle = 0.0; angle < 6.28; angle += 0.5) {
    const double x = c.x + c.radius * std::cos(angle), y = c.y + c.radius * std::sin(angle);
    if (!inside(x, y)) continue;
    EXPECT_GT(t.height(x, y), centre + c.depth) << angle;  // rim above the surroundings
    EXPECT_NEAR(t.height(x, y), feature_height(f, 10.0, x, y), 0.09) << angle;
  }
}

// The grid holds the exact profiles at its nodes.
TEST(TerrainGenerator, GridNodesMatchFeatureProfiles) {
  const GeneratorParams p = small(99);
  const GeneratedFeatures f = generate_features(p);
  const Terrain t = Terrain::generate(p);
  const Grid& g = *t.grid();
  EXPECT_EQ(g.nx(), 201u);
  EXPECT_EQ(g.dx(), 0.2);
  for (size_t j = 0; j < g.ny(); j += 7) {
    for (size_t i = 0; i < g.nx(); i += 5) {
      const double x = static_cast<double>(i) * 0.2, y = static_cast<double>(j) * 0.2;
      EXPECT_NEAR(g.node(i, j), feature_height(f, 0.0, x, y), 1e-12) << i << "," << j;
    }
  }
}

TEST(TerrainGenerator, RocksStandAboveTheGround) {
  GeneratorParams p = small(5);
  p.crater_count = 0;
  p.rock_count = 1;
  p.rock_radius_min = p.rock_radius_max = 0.4;
  const GeneratedFeatures f = generate_features(p);
  const Rock& k = f.rocks[0];
  EXPECT_DOUBLE_EQ(feature_height(f, 0.0, k.x, k.y), 0.6 * 0.4);
  EXPECT_EQ(feature_height(f, 0.0, k.x + 0.41, k.y), 0.0);
}

TEST(TerrainGenerator, BadParametersAreErrors) {
  GeneratorParams p = small(1);
  p.cell = 0.0;
  EXPECT_THROW(Terrain::generate(p), TerrainError);
  p = small(1);
  p.crater_radius_min = 5.0;
  p.crater_radius_max = 2.0;
  EXPECT_THROW(Terrain::generate(p), TerrainError);
  p = small(1);
  p.rock_count = -1;
  EXPECT_THROW(Terrain::generate(p), TerrainError);
}

}  // namespace
}  // namespace hcc::stdlib
