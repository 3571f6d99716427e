#include "stdlib/terrain.h"

#include <fmt/format.h>

#include <utility>

namespace hcc::stdlib {

namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

TerrainSample plane_sample(const Plane& p, double x, double y) {
  return {p.z0 + p.slope_x * x + p.slope_y * y, p.slope_x, p.slope_y};
}

// The C1 ramp r(u) of SlopePatch and its derivative.
void ramp(double u, double w, double* r, double* dr) {
  const double h = 0.5 * w;
  if (u >= h) {
    // For w = 0 this is also the one-sided branch at the edge itself (u = 0).
    *r = u;
    *dr = u > 0.0 || w > 0.0 ? 1.0 : 0.0;
  } else if (u <= -h) {
    *r = 0.0;
    *dr = 0.0;
  } else {
    const double v = u + h;
    *r = v * v / (2.0 * w);
    *dr = v / w;
  }
}

TerrainSample patch_sample(const SlopePatch& p, double x, double y) {
  TerrainSample s = plane_sample(p.base, x, y);
  const double u = p.dir_x * x + p.dir_y * y - p.start;
  double r, dr;
  ramp(u, p.blend, &r, &dr);
  if (std::isfinite(p.length)) {
    double r2, dr2;
    ramp(u - p.length, p.blend, &r2, &dr2);
    r -= r2;
    dr -= dr2;
  }
  s.z += p.slope * r;
  s.dzdx += p.slope * dr * p.dir_x;
  s.dzdy += p.slope * dr * p.dir_y;
  return s;
}

std::string grid_text(const Grid& g, const char* how) {
  const Bounds& b = g.bounds();
  return fmt::format("grid {} x {} nodes ({}), cell {} x {} m, x in [{}, {}], y in [{}, {}]{}",
                     g.nx(), g.ny(), how, g.dx(), g.dy(), b.x_min, b.x_max, b.y_min, b.y_max,
                     g.source().empty() ? "" : ", from " + g.source());
}

[[noreturn]] void throw_not_finite(double x, double y) {
  throw TerrainError(fmt::format("terrain query at ({}, {}) is not a finite point", x, y));
}

}  // namespace

SlopePatch SlopePatch::right_half(double x_start, double slope, double blend, double z0) {
  SlopePatch p;
  p.base = Plane{z0, 0.0, 0.0};
  p.start = x_start;
  p.slope = slope;
  p.blend = blend;
  return p;
}

Terrain::Terrain(const SlopePatch& p) {
  const double n = std::hypot(p.dir_x, p.dir_y);
  if (!(n > 0.0) || !std::isfinite(n)) {
    throw TerrainError(fmt::format(
        "slope patch direction ({}, {}) must be a non-zero finite vector", p.dir_x, p.dir_y));
  }
  if (!(p.blend >= 0.0) || !std::isfinite(p.blend)) {
    throw TerrainError(fmt::format("slope patch blend width {} must be finite and >= 0", p.blend));
  }
  if (!(p.length > 0.0)) {
    throw TerrainError(fmt::format("slope patch length {} must be > 0", p.length));
  }
  if (!std::isfinite(p.start) || !std::isfinite(p.slope)) {
    throw TerrainError(
        fmt::format("slope patch start {} and slope {} must be finite", p.start, p.slope));
  }
  SlopePatch q = p;
  q.dir_x = p.dir_x / n;
  q.dir_y = p.dir_y / n;
  source_ = q;
}

Terrain::Terrain(Grid g, Interpolation how) {
  auto grid = std::make_shared<const Grid>(std::move(g));
  if (how == Interpolation::kBicubic) {
    source_ = std::make_shared<const BicubicSpline>(std::move(grid));
  } else {
    source_ = std::move(grid);
  }
}

TerrainSample Terrain::sample(double x, double y) const {
  if (const auto* g = std::get_if<std::shared_ptr<const Grid>>(&source_)) {
    return (*g)->sample(x, y);  // the grid's bounds check also rejects NaN
  }
  if (const auto* s = std::get_if<std::shared_ptr<const BicubicSpline>>(&source_)) {
    return (*s)->sample(x, y);
  }
  if (!std::isfinite(x) || !std::isfinite(y)) throw_not_finite(x, y);
  if (const auto* p = std::get_if<Plane>(&source_)) return plane_sample(*p, x, y);
  return patch_sample(std::get<SlopePatch>(source_), x, y);
}

TerrainCurvedSample Terrain::curved_sample(double x, double y) const {
  if (const auto* s = std::get_if<std::shared_ptr<const BicubicSpline>>(&source_)) {
    return (*s)->sample(x, y);
  }
  TerrainCurvedSample c;
  static_cast<TerrainSample&>(c) = sample(x, y);  // also the bounds and finiteness checks
  if (const auto* g = std::get_if<std::shared_ptr<const Grid>>(&source_)) {
    auto [i, j] = (*g)->cell_at(x, y, 0.0, 0.0);
    (*g)->cell_sample(i, j, x, y, &c.d2zdxdy);
  } else if (const auto* p = std::get_if<SlopePatch>(&source_)) {
    // z'' = slope r''(u) d d^T, with r'' = 1/w inside a blend and 0 elsewhere.
    auto r2 = [&](double u) {
      return p->blend > 0.0 && std::abs(u) < 0.5 * p->blend ? 1.0 / p->blend : 0.0;
    };
    const double u = p->dir_x * x + p->dir_y * y - p->start;
    double k = r2(u);
    if (std::isfinite(p->length)) k -= r2(u - p->length);
    k *= p->slope;
    c.d2zdx2 = k * p->dir_x * p->dir_x;
    c.d2zdxdy = k * p->dir_x * p->dir_y;
    c.d2zdy2 = k * p->dir_y * p->dir_y;
  }
  return c;
}

Interpolation Terrain::interpolation() const {
  return std::holds_alternative<std::shared_ptr<const BicubicSpline>>(source_)
             ? Interpolation::kBicubic
             : Interpolation::kBilinear;
}

int Terrain::continuity() const {
  if (std::holds_alternative<SlopePatch>(source_)) return 1;
  if (std::holds_alternative<std::shared_ptr<const Grid>>(source_)) return 0;
  return 2;
}

double Terrain::height(double x, double y) const { return sample(x, y).z; }

void Terrain::gradient(double x, double y, double* dzdx, double* dzdy) const {
  const TerrainSample s = sample(x, y);
  *dzdx = s.dzdx;
  *dzdy = s.dzdy;
}

Bounds Terrain::bounds() const {
  if (const Grid* g = grid()) return g->bounds();
  return Bounds{};
}

const Grid* Terrain::grid() const {
  if (const auto* g = std::get_if<std::shared_ptr<const Grid>>(&source_)) return g->get();
  if (const auto* s = std::get_if<std::shared_ptr<const BicubicSpline>>(&source_)) {
    return &(*s)->grid();
  }
  return nullptr;
}

std::string Terrain::describe() const {
  auto plane_text = [](const Plane& p) {
    if (p.slope_x == 0.0 && p.slope_y == 0.0) return fmt::format("flat plane z = {}", p.z0);
    return fmt::format("plane z = {} + {} x + {} y", p.z0, p.slope_x, p.slope_y);
  };
  return std::visit(
      Overloaded{
          plane_text,
          [&](const SlopePatch& p) {
            std::string s = fmt::format("{} with a ramp of slope {} where {} x + {} y > {}",
                                        plane_text(p.base), p.slope, p.dir_x, p.dir_y, p.start);
            if (std::isfinite(p.length)) s += fmt::format(", levelling off after {} m", p.length);
            s += fmt::format(" (blend {} m)", p.blend);
            return s;
          },
          [](const std::shared_ptr<const Grid>& g) { return grid_text(*g, "bilinear"); },
          [](const std::shared_ptr<const BicubicSpline>& s) {
            return grid_text(s->grid(), "bicubic spline");
          },
      },
      source_);
}

}  // namespace hcc::stdlib
