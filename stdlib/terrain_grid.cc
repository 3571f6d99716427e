#include "stdlib/terrain.h"

#include <fmt/format.h>

#include <utility>

namespace hcc::stdlib {

Grid::Grid(size_t nx, size_t ny, double x0, double y0, double dx, double dy,
           std::vector<double> heights, std::string source)
    : nx_(nx),
      ny_(ny),
      x0_(x0),
      y0_(y0),
      dx_(dx),
      dy_(dy),
      inv_dx_(1.0 / dx),
      inv_dy_(1.0 / dy),
      heights_(std::move(heights)),
      source_(std::move(source)) {
  const std::string where = source_.empty() ? "" : " (" + source_ + ")";
  if (nx_ < 2 || ny_ < 2) {
    throw TerrainError(
        fmt::format("terrain grid{} has {} x {} nodes; bilinear interpolation "
                    "needs at least 2 x 2",
                    where, nx_, ny_));
  }
  if (!(dx_ > 0.0) || !(dy_ > 0.0) || !std::isfinite(dx_) || !std::isfinite(dy_)) {
    throw TerrainError(fmt::format("terrain grid{} cell size {} x {} must be positive and finite",
                                   where, dx_, dy_));
  }
  if (!std::isfinite(x0_) || !std::isfinite(y0_)) {
    throw TerrainError(
        fmt::format("terrain grid{} origin ({}, {}) must be finite", where, x0_, y0_));
  }
  if (heights_.size() != nx_ * ny_) {
    throw TerrainError(fmt::format("terrain grid{} has {} heights for {} x {} = {} nodes", where,
                                   heights_.size(), nx_, ny_, nx_ * ny_));
  }
  for (size_t k = 0; k < heights_.size(); ++k) {
    if (!std::isfinite(heights_[k])) {
      const size_t i = k % nx_, j = k / nx_;
      throw TerrainError(fmt::format(
          "terrain grid{} height at node ({}, {}), point ({}, {}), is {}", where, i, j,
          x0_ + static_cast<double>(i) * dx_, y0_ + static_cast<double>(j) * dy_, heights_[k]));
    }
  }
  bounds_.x_min = x0_;
  bounds_.x_max = x0_ + static_cast<double>(nx_ - 1) * dx_;
  bounds_.y_min = y0_;
  bounds_.y_max = y0_ + static_cast<double>(ny_ - 1) * dy_;
}

void Grid::throw_outside(double x, double y) const {
  throw OutsideMapError(
      fmt::format("terrain query at ({}, {}) is outside the map: x in [{}, {}], y in [{}, {}]", x,
                  y, bounds_.x_min, bounds_.x_max, bounds_.y_min, bounds_.y_max));
}

}  // namespace hcc::stdlib
