#include "stdlib/terrain_natives.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "stdlib/terrain.h"

namespace hcc::stdlib {

namespace {

class TerrainObject : public runtime::NativeObject {
 public:
  explicit TerrainObject(Terrain t) : terrain_(std::make_shared<Terrain>(std::move(t))) {
    auto tr = terrain_;
    auto fn = [](std::string name, runtime::NativeFunction::ValueFn v,
                 runtime::NativeFunction::GradientFn g) {
      runtime::NativeFunction f;
      f.decl.name = std::move(name);
      f.decl.params = {{"x", lang::TypeKind::kReal, false}, {"y", lang::TypeKind::kReal, false}};
      f.value = std::move(v);
      f.gradient = std::move(g);
      return f;
    };
    height_ = fn(
        "height", [tr](const double* a) { return tr->height(a[0], a[1]); },
        [tr](const double* a, double* g) { tr->gradient(a[0], a[1], &g[0], &g[1]); });
    // The slopes' gradients are the terrain's exact curvature.
    auto slope_fn = [tr](bool along_x) {
      return [tr, along_x](const double* a, double* g) {
        const TerrainCurvedSample c = tr->curved_sample(a[0], a[1]);
        g[0] = along_x ? c.d2zdx2 : c.d2zdxdy;
        g[1] = along_x ? c.d2zdxdy : c.d2zdy2;
      };
    };
    dzdx_ = fn(
        "dzdx",
        [tr](const double* a) {
          double dx, dy;
          tr->gradient(a[0], a[1], &dx, &dy);
          return dx;
        },
        slope_fn(true));
    dzdy_ = fn(
        "dzdy",
        [tr](const double* a) {
          double dx, dy;
          tr->gradient(a[0], a[1], &dx, &dy);
          return dy;
        },
        slope_fn(false));
    continuity_.decl.name = "continuity";
    continuity_.value = [tr](const double*) { return static_cast<double>(tr->continuity()); };
    continuity_.gradient = [](const double*, double*) {};
    const Grid* grid = tr->grid();
    if (grid && tr->interpolation() == Interpolation::kBilinear) attach_cells(*grid);
  }

  const runtime::NativeFunction* function(const std::string& name) const override {
    if (name == "height") return &height_;
    if (name == "dzdx") return &dzdx_;
    if (name == "dzdy") return &dzdy_;
    if (name == "continuity") return &continuity_;
    return nullptr;
  }

 private:
  // A grid's bilinear interpolant is one polynomial per cell, and its gradient jumps across
  // cell edges: the three functions declare the cells as their pieces, with each cell's
  // polynomial and its exact derivatives (for dzdx and dzdy these are exact too, unlike the
  // central differences used at instants).
  void attach_cells(const Grid& g) {
    auto tr = terrain_;  // keeps the grid alive with the functions
    const Grid* grid = &g;
    const auto cells_x = static_cast<std::int64_t>(g.nx() - 1);
    auto cell = [cells_x](std::int64_t piece) {
      return std::pair<size_t, size_t>{static_cast<size_t>(piece % cells_x),
                                       static_cast<size_t>(piece / cells_x)};
    };
    auto make = [&](int which) {
      auto p = std::make_shared<solver::NativePieces>();
      p->piece_at = [tr, grid, cells_x](const double* a, const double* r) {
        auto [i, j] = grid->cell_at(a[0], a[1], r[0], r[1]);
        return static_cast<std::int64_t>(j) * cells_x + static_cast<std::int64_t>(i);
      };
      p->boundaries = [grid, cell](std::int64_t piece) {
        auto [i, j] = cell(piece);
        // Inside while x_i <= x <= x_i+1 and y_j <= y <= y_j+1.
        return std::vector<solver::AffineBoundary>{{{1.0, 0.0}, -grid->edge_x(i)},
                                                   {{-1.0, 0.0}, grid->edge_x(i + 1)},
                                                   {{0.0, 1.0}, -grid->edge_y(j)},
                                                   {{0.0, -1.0}, grid->edge_y(j + 1)}};
      };
      p->value = [grid, cell, which](std::int64_t piece, const double* a) {
        auto [i, j] = cell(piece);
        TerrainSample s = grid->cell_sample(i, j, a[0], a[1], nullptr);
        return which == 0 ? s.z : (which == 1 ? s.dzdx : s.dzdy);
      };
      p->gradient = [grid, cell, which](std::int64_t piece, const double* a, double* out) {
        auto [i, j] = cell(piece);
        double dxy = 0.0;
        TerrainSample s = grid->cell_sample(i, j, a[0], a[1], &dxy);
        if (which == 0) {
          out[0] = s.dzdx;
          out[1] = s.dzdy;
        } else {  // bilinear: d2z/dx2 = d2z/dy2 = 0
          out[0] = which == 1 ? 0.0 : dxy;
          out[1] = which == 1 ? dxy : 0.0;
        }
      };
      return p;
    };
    height_.pieces = make(0);
    dzdx_.pieces = make(1);
    dzdy_.pieces = make(2);
  }

  std::shared_ptr<const Terrain> terrain_;
  runtime::NativeFunction height_, dzdx_, dzdy_;
  runtime::NativeFunction continuity_;  // no arguments: Terrain::continuity()
};

double num(const runtime::NativeArgs& a, const char* name, double def) {
  auto it = a.numbers.find(name);
  return it == a.numbers.end() ? def : it->second;
}

// A whole-number argument in [0, max] (checked before the conversion, which would be
// undefined behaviour out of range).
double whole(const runtime::NativeArgs& a, const char* name, double def, double max) {
  double v = num(a, name, def);
  if (!(v >= 0 && v <= max) || std::floor(v) != v) {
    throw TerrainError(fmt::format("{} must be a whole number in [0, {}], not {}", name, max, v));
  }
  return v;
}

lang::NativeClassDecl decl(std::string name, std::vector<lang::NativeParam> params,
                           std::string doc) {
  lang::NativeClassDecl d;
  d.name = std::move(name);
  d.params = std::move(params);
  for (const char* f : {"height", "dzdx", "dzdy"}) {
    d.functions.push_back(
        {f,
         {{"x", lang::TypeKind::kReal, false}, {"y", lang::TypeKind::kReal, false}},
         lang::TypeKind::kReal,
         ""});
  }
  // The surface's order of continuity (2: C2, 1: C1, 0: a bilinear grid, C0), so that a
  // model can refuse what needs a smoother surface (rovers/rocker_bogie.hcc, form (b)).
  d.functions.push_back({"continuity", {}, lang::TypeKind::kReal, ""});
  d.doc = std::move(doc);
  return d;
}

runtime::NativeClass cls(lang::NativeClassDecl d,
                         std::function<Terrain(const runtime::NativeArgs&)> make) {
  runtime::NativeClass c;
  c.decl = std::move(d);
  c.make = [make](const runtime::NativeArgs& a) -> std::shared_ptr<runtime::NativeObject> {
    return std::make_shared<TerrainObject>(make(a));
  };
  return c;
}

lang::NativeParam real_param(const char* name) { return {name, lang::TypeKind::kReal, true}; }

// `interpolation = "bicubic"` (the default, C2) or "bilinear" for a grid.
lang::NativeParam interpolation_param() { return {"interpolation", lang::TypeKind::kString, true}; }

Interpolation interpolation(const runtime::NativeArgs& a) {
  auto it = a.strings.find("interpolation");
  if (it == a.strings.end() || it->second == "bicubic") return Interpolation::kBicubic;
  if (it->second == "bilinear") return Interpolation::kBilinear;
  throw TerrainError(
      fmt::format("interpolation must be \"bicubic\" (C2, the default) or \"bilinear\", not \"{}\"",
                  it->second));
}

}  // namespace

void register_terrain_classes(runtime::NativeRegistry& r, bool allow_files) {
  r.add_class(cls(decl("FlatTerrain", {real_param("z0")}, "the plane z = z0"),
                  [](const runtime::NativeArgs& a) { return Terrain::flat(num(a, "z0", 0.0)); }));
  r.add_class(cls(
      decl("PlaneTerrain", {real_param("z0"), real_param("slope_x"), real_param("slope_y")},
           "z = z0 + slope_x x + slope_y y"),
      [](const runtime::NativeArgs& a) {
        return Terrain::plane(num(a, "z0", 0.0), num(a, "slope_x", 0.0), num(a, "slope_y", 0.0));
      }));
  r.add_class(
      cls(decl("SlopeTerrain",
               {real_param("x_start"), real_param("slope"), real_param("blend"), real_param("z0")},
               "flat for x < x_start, then rising with `slope` (C1 blend of width `blend`)"),
          [](const runtime::NativeArgs& a) {
            return Terrain(SlopePatch::right_half(num(a, "x_start", 0.0), num(a, "slope", 0.1),
                                                  num(a, "blend", 0.5), num(a, "z0", 0.0)));
          }));
  r.add_class(cls(
      decl("DemTerrain",
           {{"file", lang::TypeKind::kString, false, /*input_file=*/true}, interpolation_param()},
           "a DEM file read through GDAL"),
      [allow_files](const runtime::NativeArgs& a) {
        if (!allow_files) throw TerrainError("DemTerrain: reading files is disabled");
        auto it = a.strings.find("file");
        if (it == a.strings.end()) throw TerrainError("DemTerrain needs file = \"...\"");
        return Terrain::from_file(it->second, interpolation(a));
      }));
  r.add_class(cls(decl("GeneratedTerrain",
                       {real_param("seed"), real_param("size"), real_param("cell"),
                        real_param("craters"), real_param("rocks"), interpolation_param()},
                       "seeded craters and rocks"),
                  [](const runtime::NativeArgs& a) {
                    GeneratorParams p;
                    // Seeds up to 2^53: every whole number a double holds exactly.
                    p.seed = static_cast<uint64_t>(whole(a, "seed", 1.0, 0x1.0p53));
                    p.size = num(a, "size", p.size);
                    p.cell = num(a, "cell", p.cell);
                    p.crater_count = static_cast<int>(
                        whole(a, "craters", p.crater_count, GeneratorParams::kMaxFeatures));
                    p.rock_count = static_cast<int>(
                        whole(a, "rocks", p.rock_count, GeneratorParams::kMaxFeatures));
                    return Terrain::generate(p, interpolation(a));
                  }));
}

}  // namespace hcc::stdlib
