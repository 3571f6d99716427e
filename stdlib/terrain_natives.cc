#include "stdlib/terrain_natives.h"

#include <fmt/format.h>

#include <cmath>
#include <memory>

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
    // Second derivatives by central differences, with a step scaled to the coordinates.
    auto slope_fn = [tr](bool along_x) {
      return [tr, along_x](const double* a, double* g) {
        for (int k = 0; k < 2; ++k) {
          double h = 1e-6 * (1.0 + std::abs(a[k]));
          double p[2] = {a[0], a[1]}, m[2] = {a[0], a[1]};
          p[k] += h;
          m[k] -= h;
          double dxp, dyp, dxm, dym;
          tr->gradient(p[0], p[1], &dxp, &dyp);
          tr->gradient(m[0], m[1], &dxm, &dym);
          g[k] = ((along_x ? dxp : dyp) - (along_x ? dxm : dym)) / (2 * h);
        }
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
  }

  const runtime::NativeFunction* function(const std::string& name) const override {
    if (name == "height") return &height_;
    if (name == "dzdx") return &dzdx_;
    if (name == "dzdy") return &dzdy_;
    return nullptr;
  }

 private:
  std::shared_ptr<const Terrain> terrain_;
  runtime::NativeFunction height_, dzdx_, dzdy_;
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
  r.add_class(
      cls(decl("DemTerrain", {{"file", lang::TypeKind::kString, false, /*input_file=*/true}},
               "a DEM file read through GDAL"),
          [allow_files](const runtime::NativeArgs& a) {
            if (!allow_files) throw TerrainError("DemTerrain: reading files is disabled");
            auto it = a.strings.find("file");
            if (it == a.strings.end()) throw TerrainError("DemTerrain needs file = \"...\"");
            return Terrain::from_file(it->second);
          }));
  r.add_class(cls(decl("GeneratedTerrain",
                       {real_param("seed"), real_param("size"), real_param("cell"),
                        real_param("craters"), real_param("rocks")},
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
                    return Terrain::generate(p);
                  }));
}

}  // namespace hcc::stdlib
