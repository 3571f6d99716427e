// Terrain: the ground height z(x, y) under a rover, with its exact gradient.
//
// A `Terrain` is a small immutable value holding one of three sources: a `Plane` (flat
// is the default), a `SlopePatch` (a plane plus a ramp over a half-plane or a band, the
// slope "in the right half" of the Marsokhod paper's Figure 7), or a `Grid` of heights
// with bilinear interpolation. DEM files (read through GDAL, terrain_gdal.cc) and the
// seeded crater-and-rock generator (terrain_generator.cc) both produce a `Grid`.
//
// Every source gives the height and the exact gradient of the function it evaluates, so
// Newton and IDA get exact Jacobians: the ramp's edge is a C1 quadratic blend, and the
// grid's gradient is the exact piecewise derivative of the bilinear interpolant. The grid
// evaluation is inline in this header because it is the hot path (millions of queries
// per second); a copy of a `Terrain` shares its grid instead of copying the heights.
//
// Coordinates and heights are in metres; x east, y north, z up. A query outside a grid's
// nodes, or at a non-finite point, throws `TerrainError` naming the point and the bounds.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "solver/domain_error.h"

namespace hcc::stdlib {

/// A terrain that cannot be built or a query it cannot answer (outside the map, bad file).
class TerrainError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A query outside a map: a domain error (recoverable in an integrator's trial step).
class OutsideMapError : public solver::DomainError {
 public:
  using solver::DomainError::DomainError;
};

/// The region where a terrain is defined; infinite for planes and slope patches.
struct Bounds {
  double x_min = -std::numeric_limits<double>::infinity();
  double x_max = std::numeric_limits<double>::infinity();
  double y_min = -std::numeric_limits<double>::infinity();
  double y_max = std::numeric_limits<double>::infinity();

  /// False for NaN coordinates.
  bool contains(double x, double y) const {
    return x >= x_min && x <= x_max && y >= y_min && y <= y_max;
  }
};

/// Height and gradient at one point, computed in one pass.
struct TerrainSample {
  double z = 0.0;
  double dzdx = 0.0;
  double dzdy = 0.0;
};

/// Height, gradient and curvature (the second derivatives, 1/m) at one point.
struct TerrainCurvedSample : TerrainSample {
  double d2zdx2 = 0.0;
  double d2zdxdy = 0.0;
  double d2zdy2 = 0.0;
};

/// How a grid's heights are interpolated between its nodes.
enum class Interpolation {
  kBicubic,   ///< C2: the natural bicubic spline through the nodes (the default)
  kBilinear,  ///< C0: the bilinear interpolant of each cell (gradient jumps at cell edges)
};

/// z = z0 + slope_x * x + slope_y * y (slopes are dz/dx and dz/dy, dimensionless).
struct Plane {
  double z0 = 0.0;
  double slope_x = 0.0;
  double slope_y = 0.0;
};

/// A base plane plus a ramp beyond a straight edge:
///   u = dir_x * x + dir_y * y - start          (signed distance past the edge, m)
///   z = base(x, y) + slope * (r(u) - r(u - length))
/// with the C1 ramp of blend width w = blend
///   r(u) = 0                      for u <= -w/2
///   r(u) = (u + w/2)^2 / (2 w)    for |u| < w/2
///   r(u) = u                      for u >= w/2
/// so the ramp rises with `slope` beyond the edge and levels off after `length` metres
/// (infinite by default: a half-plane). (dir_x, dir_y) is normalised on construction.
/// With blend = 0 the gradient jumps at the edge (the one-sided value for u > 0 is used).
struct SlopePatch {
  Plane base;
  double dir_x = 1.0;
  double dir_y = 0.0;
  double start = 0.0;
  double slope = 0.0;
  double blend = 0.0;
  double length = std::numeric_limits<double>::infinity();

  /// The paper's Figure 7 set-up: flat at height z0, rising with `slope` for x > x_start.
  static SlopePatch right_half(double x_start, double slope, double blend, double z0 = 0.0);
};

/// Heights at the nodes of a regular grid: node (i, j) is at (x0 + i dx, y0 + j dy) with
/// height heights[j * nx + i] (rows run south to north). The map is the rectangle spanned
/// by the nodes; inside it the height is the bilinear interpolant of the four nodes of the
/// cell, and the gradient is that interpolant's exact derivative. On a cell edge the
/// height is continuous and the gradient is taken from the cell on the +x (+y) side, i.e.
/// it is the one-sided derivative from above, except on the map's last column (row), where
/// only the cell below exists.
class Grid {
 public:
  /// Throws TerrainError unless nx, ny >= 2, dx, dy > 0 and finite, heights.size() == nx*ny
  /// and every height is finite. `source` is shown by describe() (a path, "generator", ...).
  Grid(size_t nx, size_t ny, double x0, double y0, double dx, double dy,
       std::vector<double> heights, std::string source = "");

  size_t nx() const { return nx_; }
  size_t ny() const { return ny_; }
  double x0() const { return x0_; }
  double y0() const { return y0_; }
  double dx() const { return dx_; }
  double dy() const { return dy_; }
  const std::string& source() const { return source_; }
  const std::vector<double>& heights() const { return heights_; }
  double node(size_t i, size_t j) const { return heights_[j * nx_ + i]; }
  const Bounds& bounds() const { return bounds_; }

  /// Bilinear height and gradient; throws TerrainError outside bounds().
  TerrainSample sample(double x, double y) const {
    if (!bounds_.contains(x, y)) throw_outside(x, y);
    double fx = (x - x0_) * inv_dx_;
    double fy = (y - y0_) * inv_dy_;
    // fx >= 0 here, so truncation is floor; the last node belongs to the last cell.
    size_t i = static_cast<size_t>(fx);
    size_t j = static_cast<size_t>(fy);
    if (i > nx_ - 2) i = nx_ - 2;
    if (j > ny_ - 2) j = ny_ - 2;
    const double tx = fx - static_cast<double>(i);
    const double ty = fy - static_cast<double>(j);
    const double* p = heights_.data() + j * nx_ + i;
    const double h00 = p[0], h10 = p[1], h01 = p[nx_], h11 = p[nx_ + 1];
    const double a = h10 - h00;  // along x on the lower row
    const double b = h11 - h01;  // along x on the upper row
    const double lo = h00 + tx * a;
    const double hi = h01 + tx * b;
    TerrainSample s;
    s.z = lo + ty * (hi - lo);
    s.dzdx = (a + ty * (b - a)) * inv_dx_;
    s.dzdy = (hi - lo) * inv_dy_;
    return s;
  }

  /// @name Cells, for the engine's piecewise integration (solver::NativePieces)
  /// The bilinear interpolant is smooth inside a cell and its gradient jumps across cell
  /// edges, so an integrator works on one cell's interpolant at a time.
  ///@{
  /// The x of node column i and the y of node row j, computed as the switching functions
  /// at the cell edges compute them.
  double edge_x(size_t i) const { return x0_ + static_cast<double>(i) * dx_; }
  double edge_y(size_t j) const { return y0_ + static_cast<double>(j) * dy_; }
  /// The cell (i, j) that holds at (x, y): the one containing it, and on a cell edge the
  /// one a point moving at (rate_x, rate_y) enters (the +x / +y one when it does not
  /// move). Decided by comparing with edge_x / edge_y, so it agrees to the last bit with
  /// the signs of the switching functions. Throws OutsideMapError outside bounds().
  std::pair<size_t, size_t> cell_at(double x, double y, double rate_x, double rate_y) const;
  /// Cell (i, j)'s bilinear interpolant at any (x, y), inside the cell or beyond it (the
  /// same polynomial), with its gradient; `dxy` receives its one non-zero second
  /// derivative, d2z / dx dy. Inside the cell it equals sample(x, y).
  TerrainSample cell_sample(size_t i, size_t j, double x, double y, double* dxy) const {
    const double tx = (x - x0_) * inv_dx_ - static_cast<double>(i);
    const double ty = (y - y0_) * inv_dy_ - static_cast<double>(j);
    const double* p = heights_.data() + j * nx_ + i;
    const double h00 = p[0], h10 = p[1], h01 = p[nx_], h11 = p[nx_ + 1];
    const double a = h10 - h00;
    const double b = h11 - h01;
    const double lo = h00 + tx * a;
    const double hi = h01 + tx * b;
    TerrainSample s;
    s.z = lo + ty * (hi - lo);
    s.dzdx = (a + ty * (b - a)) * inv_dx_;
    s.dzdy = (hi - lo) * inv_dy_;
    if (dxy) *dxy = (b - a) * inv_dx_ * inv_dy_;
    return s;
  }
  ///@}

 private:
  [[noreturn]] void throw_outside(double x, double y) const;

  size_t nx_, ny_;
  double x0_, y0_, dx_, dy_, inv_dx_, inv_dy_;
  std::vector<double> heights_;
  std::string source_;
  Bounds bounds_;
};

/// A grid's heights interpolated by the tensor-product natural cubic spline through its
/// nodes: z is C2 (height, slope and curvature continuous across cell edges), equal to the
/// node heights at the nodes, exact for planes and for bilinear functions a + b x + c y +
/// d x y, with second derivatives zero across the map's edges (natural end conditions).
/// Gradient and curvature are the spline's exact derivatives. Formulas in
/// terrain_spline.cc and docs/terrain.md. The coefficients take (nx + 2) (ny + 2) doubles.
class BicubicSpline {
 public:
  explicit BicubicSpline(std::shared_ptr<const Grid> grid);
  const Grid& grid() const { return *grid_; }
  /// Throws the grid's OutsideMapError outside its bounds.
  TerrainCurvedSample sample(double x, double y) const;

 private:
  std::shared_ptr<const Grid> grid_;
  std::vector<double> coef_;  // c_{i,j} at [(j + 1) (nx + 2) + (i + 1)], i = -1 .. nx
};

/// Parameters of the seeded terrain generator (metres unless stated). The map is the
/// square [0, size] x [0, size] sampled every `cell` metres; craters and rocks are placed
/// uniformly over it and their profiles summed (formulas in docs/terrain.md).
struct GeneratorParams {
  /// The generated grid has at most this many nodes ((size / cell + 1)^2): 16 Mi doubles,
  /// 128 MiB, e.g. 1 km at 0.25 m. A larger request is an error, not an allocation that
  /// exhausts memory.
  static constexpr double kMaxGridNodes = 16.0 * 1024 * 1024;
  /// At most this many craters and this many rocks (each is stamped on the grid and
  /// summed by every height query off it): far more than a site needs.
  static constexpr int kMaxFeatures = 100000;
  uint64_t seed = 1;
  double size = 100.0;
  double cell = 0.25;
  double base_height = 0.0;
  int crater_count = 20;
  double crater_radius_min = 1.0;
  double crater_radius_max = 8.0;
  double crater_depth_ratio = 0.2;  ///< bowl depth below the surroundings / diameter
  double crater_rim_ratio = 0.2;    ///< rim height above the surroundings / bowl depth
  int rock_count = 200;
  double rock_radius_min = 0.05;
  double rock_radius_max = 0.5;
  double rock_height_ratio = 0.6;  ///< rock height / rock radius
};

/// One generated crater: centre, rim radius, bowl depth and rim height (m).
struct Crater {
  double x, y, radius, depth, rim;
};

/// One generated rock: centre, footprint radius and height (m).
struct Rock {
  double x, y, radius, height;
};

/// What the generator places, in draw order (the same for the same parameters everywhere).
struct GeneratedFeatures {
  std::vector<Crater> craters;
  std::vector<Rock> rocks;
};

/// Draws the features for `p` from std::mt19937_64(p.seed); throws TerrainError on bad
/// parameters (non-positive size or cell, min > max, negative counts, ...).
GeneratedFeatures generate_features(const GeneratorParams& p);

/// The ground height of one feature set at (x, y), without the grid (exact profiles).
double feature_height(const GeneratedFeatures& f, double base_height, double x, double y);

/// The terrain a model stands on: a cheap-to-copy immutable value (a copy shares its grid).
class Terrain {
 public:
  /// The default terrain: the flat plane z = 0.
  Terrain() = default;
  explicit Terrain(const Plane& p) : source_(p) {}
  /// Throws TerrainError on a zero direction, a negative blend or a non-positive length.
  explicit Terrain(const SlopePatch& p);
  /// A grid, interpolated bilinearly or (the default) by the bicubic spline.
  explicit Terrain(Grid g, Interpolation how = Interpolation::kBicubic);

  static Terrain flat(double z0 = 0.0) { return Terrain(Plane{z0, 0.0, 0.0}); }
  static Terrain plane(double z0, double slope_x, double slope_y) {
    return Terrain(Plane{z0, slope_x, slope_y});
  }
  /// A DEM read through GDAL (GeoTIFF, ESRI ASCII grid and any raster GDAL reads): band 1,
  /// one node per pixel centre, the file's origin and cell size (north-up or south-up).
  /// Throws TerrainError for a missing file, a file that is not a raster, a rotated or
  /// sheared geotransform, no geotransform, and for a nodata or non-finite cell (naming it).
  static Terrain from_file(const std::string& path, Interpolation how = Interpolation::kBicubic);
  /// The seeded crater-and-rock generator sampled on its grid (see GeneratorParams).
  static Terrain generate(const GeneratorParams& p, Interpolation how = Interpolation::kBicubic);

  double height(double x, double y) const;
  void gradient(double x, double y, double* dzdx, double* dzdy) const;
  /// Height and gradient together (one lookup).
  TerrainSample sample(double x, double y) const;
  /// Height, gradient and curvature. On a bilinear grid the curvature is the cell's
  /// (d2z/dxdy only), on a ramp's blend r''(u) along its direction.
  TerrainCurvedSample curved_sample(double x, double y) const;
  /// How the grid is interpolated (kBilinear for analytic sources, which need none).
  Interpolation interpolation() const;
  /// The surface's order of continuity: 2 for a plane and the bicubic spline (C2), 1 for a
  /// ramp (its C1 blend), 0 for a bilinear grid (C0: its gradient jumps at cell edges).
  int continuity() const;

  Bounds bounds() const;
  /// One line: the kind of source and its parameters, e.g. "flat plane z = 0".
  std::string describe() const;

  /// The grid behind this terrain, or null for the analytic sources.
  const Grid* grid() const;

 private:
  std::variant<Plane, SlopePatch, std::shared_ptr<const Grid>, std::shared_ptr<const BicubicSpline>>
      source_;
};

}  // namespace hcc::stdlib
