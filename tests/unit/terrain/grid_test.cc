// Grids: bilinear interpolation, its exact gradient, cell-edge convention, map bounds.
#include "stdlib/terrain.h"
#include "tests/unit/terrain/test_grids.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace hcc::stdlib {
namespace {

using testing::sampled;
using testing::unit;

// Bilinear interpolation reproduces any plane: height and gradient to rounding (1e-12
// relative to heights of ~10 m).
TEST(TerrainGrid, ReproducesPlaneExactly) {
  auto plane = [](double x, double y) { return 3.0 + 0.17 * x - 0.05 * y; };
  Terrain t(sampled(21, 11, -5.0, 2.0, 0.5, 0.75, plane), Interpolation::kBilinear);
  std::mt19937_64 rng(7);
  for (int k = 0; k < 2000; ++k) {
    const double x = -5.0 + 10.0 * unit(rng), y = 2.0 + 7.5 * unit(rng);
    const TerrainSample s = t.sample(x, y);
    EXPECT_NEAR(s.z, plane(x, y), 1e-12);
    EXPECT_NEAR(s.dzdx, 0.17, 1e-12);
    EXPECT_NEAR(s.dzdy, -0.05, 1e-12);
  }
}

// ... and any bilinear function a + b x + c y + d x y, whose gradient is (b + d y, c + d x).
TEST(TerrainGrid, ReproducesBilinearFunctionExactly) {
  auto f = [](double x, double y) { return 1.0 + 0.3 * x - 0.2 * y + 0.04 * x * y; };
  Terrain t(sampled(11, 16, 0.0, -3.0, 1.0, 0.4, f), Interpolation::kBilinear);
  std::mt19937_64 rng(11);
  for (int k = 0; k < 2000; ++k) {
    const double x = 10.0 * unit(rng), y = -3.0 + 6.0 * unit(rng);
    const TerrainSample s = t.sample(x, y);
    EXPECT_NEAR(s.z, f(x, y), 1e-12);
    EXPECT_NEAR(s.dzdx, 0.3 + 0.04 * y, 1e-12);
    EXPECT_NEAR(s.dzdy, -0.2 + 0.04 * x, 1e-12);
  }
  // Nodes themselves, including the far corner, return the stored heights.
  EXPECT_NEAR(t.height(10.0, 3.0), f(10.0, 3.0), 1e-12);
  EXPECT_NEAR(t.height(0.0, -3.0), f(0.0, -3.0), 1e-15);
}

// For a general surface the gradient is the derivative of the interpolant: central
// differences (h = 1e-6) agree to 1e-7 at points at least 1e-3 cell from a cell edge
// (inside a cell the interpolant is bilinear, so the difference quotient is exact up to
// rounding ~ 1e-10 / h).
TEST(TerrainGrid, GradientMatchesFiniteDifferencesAwayFromCellEdges) {
  auto f = [](double x, double y) { return std::sin(0.7 * x) * std::cos(0.4 * y) + 0.1 * x; };
  Terrain t(sampled(41, 31, 0.0, 0.0, 0.25, 0.25, f), Interpolation::kBilinear);
  std::mt19937_64 rng(3);
  const double h = 1e-6;
  int checked = 0;
  while (checked < 2000) {
    const double x = 10.0 * unit(rng), y = 7.5 * unit(rng);
    const double cx = x / 0.25 - std::floor(x / 0.25), cy = y / 0.25 - std::floor(y / 0.25);
    if (cx < 1e-3 || cx > 1 - 1e-3 || cy < 1e-3 || cy > 1 - 1e-3) continue;
    double gx, gy;
    t.gradient(x, y, &gx, &gy);
    EXPECT_NEAR(gx, (t.height(x + h, y) - t.height(x - h, y)) / (2 * h), 1e-7);
    EXPECT_NEAR(gy, (t.height(x, y + h) - t.height(x, y - h)) / (2 * h), 1e-7);
    ++checked;
  }
}

// On a cell edge the height is continuous and the gradient is the one-sided derivative
// from the +x side, except on the last column (only the cell below exists).
TEST(TerrainGrid, CellEdgeGradientConvention) {
  auto vee = [](double x, double) { return std::abs(x - 2.0); };  // kink at the node x = 2
  Terrain t(sampled(5, 3, 0.0, 0.0, 1.0, 1.0, vee), Interpolation::kBilinear);
  EXPECT_EQ(t.height(2.0, 0.5), 0.0);
  EXPECT_EQ(t.sample(2.0, 0.5).dzdx, 1.0);   // from the cell [2, 3]
  EXPECT_EQ(t.sample(1.5, 0.5).dzdx, -1.0);  // inside the cell [1, 2]
  EXPECT_EQ(t.sample(4.0, 0.5).dzdx, 1.0);   // last column: the cell [3, 4]
  EXPECT_EQ(t.sample(0.0, 2.0).dzdx, -1.0);  // top row uses the row below; corner fine
}

TEST(TerrainGrid, OutOfMapQueryNamesPointAndBounds) {
  Terrain t(sampled(11, 11, 0.0, 0.0, 1.0, 1.0, [](double, double) { return 0.0; }));
  try {
    t.height(12.5, -3.0);
    FAIL() << "expected OutsideMapError";
  } catch (const OutsideMapError& e) {
    EXPECT_STREQ(e.what(),
                 "terrain query at (12.5, -3) is outside the map: x in [0, 10], y in [0, 10]");
  }
  double gx, gy;
  EXPECT_THROW(t.gradient(-1e-9, 5.0, &gx, &gy), OutsideMapError);
  EXPECT_THROW(t.height(5.0, 10.000001), OutsideMapError);
  EXPECT_THROW(t.height(std::numeric_limits<double>::quiet_NaN(), 5.0), OutsideMapError);
  EXPECT_NO_THROW(t.height(10.0, 10.0));  // the bounds are closed
  EXPECT_NO_THROW(t.height(0.0, 0.0));
}

TEST(TerrainGrid, BadGridsAreErrors) {
  EXPECT_THROW(Grid(1, 5, 0, 0, 1, 1, std::vector<double>(5)), TerrainError);
  EXPECT_THROW(Grid(3, 3, 0, 0, 1, 1, std::vector<double>(8)), TerrainError);
  EXPECT_THROW(Grid(2, 2, 0, 0, 0.0, 1, std::vector<double>(4)), TerrainError);
  EXPECT_THROW(Grid(2, 2, 0, 0, 1, -1, std::vector<double>(4)), TerrainError);
  std::vector<double> z(4, 0.0);
  z[3] = std::numeric_limits<double>::quiet_NaN();
  try {
    Grid(2, 2, 10, 20, 0.5, 0.5, z, "dem.tif");
    FAIL() << "expected TerrainError";
  } catch (const TerrainError& e) {
    EXPECT_STREQ(e.what(),
                 "terrain grid (dem.tif) height at node (1, 1), point (10.5, 20.5), is nan");
  }
}

TEST(TerrainGrid, DescribeAndCheapCopies) {
  Terrain t(sampled(3, 4, 1.0, 2.0, 0.5, 2.0, [](double, double) { return 0.0; }),
            Interpolation::kBilinear);
  EXPECT_EQ(t.describe(),
            "grid 3 x 4 nodes (bilinear), cell 0.5 x 2 m, x in [1, 2], y in [2, 8], from test");
  Terrain copy = t;
  EXPECT_EQ(copy.grid(), t.grid());  // shares the heights
  const Bounds b = t.bounds();
  EXPECT_EQ(b.x_min, 1.0);
  EXPECT_EQ(b.x_max, 2.0);
  EXPECT_EQ(b.y_min, 2.0);
  EXPECT_EQ(b.y_max, 8.0);
}

}  // namespace
}  // namespace hcc::stdlib

namespace hcc::stdlib {
namespace {

// The cells an integrator works on one at a time (solver::NativePieces).
Grid ThreeByThree() {
  // Nodes at x, y in {0, 1, 2} (cells of 1 m); heights h = |x - 1| + 2 y at the nodes.
  std::vector<double> h;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) h.push_back(std::abs(i - 1.0) + 2.0 * j);
  return Grid(3, 3, 0.0, 0.0, 1.0, 1.0, h);
}

TEST(TerrainGridCells, InsideACellTheCellIsTheOneContainingThePoint) {
  Grid g = ThreeByThree();
  EXPECT_EQ(g.cell_at(0.5, 0.5, 0, 0), (std::pair<size_t, size_t>{0, 0}));
  EXPECT_EQ(g.cell_at(1.5, 0.25, -1, -1), (std::pair<size_t, size_t>{1, 0}));
  EXPECT_EQ(g.cell_at(1.5, 1.75, 0, 0), (std::pair<size_t, size_t>{1, 1}));
}

TEST(TerrainGridCells, OnAnEdgeTheCellIsTheOneThePointMovesInto) {
  Grid g = ThreeByThree();
  EXPECT_EQ(g.cell_at(1.0, 0.5, 1.0, 0.0).first, 1u);   // moving east: the east cell
  EXPECT_EQ(g.cell_at(1.0, 0.5, -1.0, 0.0).first, 0u);  // moving west: the west cell
  EXPECT_EQ(g.cell_at(1.0, 0.5, 0.0, 0.0).first, 1u);   // at rest: the +x cell (as sample)
  EXPECT_EQ(g.cell_at(0.5, 1.0, 0.0, -2.0).second, 0u);
  EXPECT_EQ(g.cell_at(0.5, 1.0, 0.0, 2.0).second, 1u);
  // The map's edges belong to the outer cells, whichever way the point moves.
  EXPECT_EQ(g.cell_at(0.0, 0.5, -1.0, 0.0).first, 0u);
  EXPECT_EQ(g.cell_at(2.0, 0.5, 1.0, 0.0).first, 1u);
  EXPECT_THROW(g.cell_at(2.0 + 1e-12, 0.5, 0.0, 0.0), OutsideMapError);
}

TEST(TerrainGridCells, TheCellAgreesWithItsEdgesToTheLastBit) {
  // A cell size whose multiples are not exact: the scaled coordinate and the edge
  // x0 + i dx can round apart, and the cell must follow the edge comparison.
  Grid g(11, 2, 0.1, 0.0, 0.1, 1.0, std::vector<double>(22, 0.0));
  for (size_t i = 1; i < 10; ++i) {
    double e = g.edge_x(i);
    EXPECT_EQ(g.cell_at(e, 0.5, 1.0, 0.0).first, i) << i;
    EXPECT_EQ(g.cell_at(e, 0.5, -1.0, 0.0).first, i - 1) << i;
    EXPECT_EQ(g.cell_at(std::nextafter(e, 0.0), 0.5, 1.0, 0.0).first, i - 1) << i;
    EXPECT_EQ(g.cell_at(std::nextafter(e, 2.0), 0.5, -1.0, 0.0).first, i) << i;
  }
}

TEST(TerrainGridCells, ACellsInterpolantExtendsBeyondItAsOnePolynomial) {
  Grid g = ThreeByThree();
  // Cell (0, 0) holds h = 1 - x + 2 y (from its four nodes); beyond it the same plane,
  // where the grid's own interpolant turns to x - 1 + 2 y.
  double dxy = -1.0;
  TerrainSample in = g.cell_sample(0, 0, 0.25, 0.5, &dxy);
  EXPECT_DOUBLE_EQ(in.z, 1.75);
  EXPECT_DOUBLE_EQ(in.dzdx, -1.0);
  EXPECT_DOUBLE_EQ(in.dzdy, 2.0);
  EXPECT_DOUBLE_EQ(dxy, 0.0);
  TerrainSample out = g.cell_sample(0, 0, 1.5, 0.5, nullptr);
  EXPECT_DOUBLE_EQ(out.z, 0.5);
  EXPECT_DOUBLE_EQ(g.sample(1.5, 0.5).z, 1.5);
  // Inside a cell it is the grid's sample, bit for bit.
  for (double x : {0.1, 0.9, 1.3}) {
    for (double y : {0.2, 1.7}) {
      auto [i, j] = g.cell_at(x, y, 0, 0);
      TerrainSample a = g.cell_sample(i, j, x, y, nullptr), b = g.sample(x, y);
      EXPECT_EQ(a.z, b.z);
      EXPECT_EQ(a.dzdx, b.dzdx);
      EXPECT_EQ(a.dzdy, b.dzdy);
    }
  }
  // A twisted cell (h = x y on the unit square) has d2z/dxdy = 1.
  Grid twist(2, 2, 0.0, 0.0, 1.0, 1.0, {0.0, 0.0, 0.0, 1.0});
  twist.cell_sample(0, 0, 0.3, 0.6, &dxy);
  EXPECT_DOUBLE_EQ(dxy, 1.0);
}

}  // namespace
}  // namespace hcc::stdlib

// The order of continuity a model reads through `continuity()` (rovers/ground.hcc): a
// bilinear grid is C0 (its gradient jumps at cell edges), the bicubic spline and planes C2,
// a ramp C1 (its blend).
namespace hcc::stdlib {
namespace {
TEST(TerrainContinuity, BilinearGridIsC0SplineAndPlanesC2RampC1) {
  auto f = [](double x, double y) { return 0.1 * x * x - 0.2 * y; };
  EXPECT_EQ(Terrain(testing::sampled(5, 5, 0, 0, 1, 1, f), Interpolation::kBilinear).continuity(),
            0);
  EXPECT_EQ(Terrain(testing::sampled(5, 5, 0, 0, 1, 1, f), Interpolation::kBicubic).continuity(),
            2);
  EXPECT_EQ(Terrain::flat(1.0).continuity(), 2);
  EXPECT_EQ(Terrain::plane(0.0, 0.1, 0.2).continuity(), 2);
  EXPECT_EQ(Terrain(SlopePatch::right_half(0.0, 0.1, 0.5)).continuity(), 1);
}
}  // namespace
}  // namespace hcc::stdlib
