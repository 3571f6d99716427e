#include "cli/terrain_image.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <vector>

#include "cli/number_option.h"

namespace hcc::cli {

double hillshade(double dzdx, double dzdy, double azimuth_deg, double altitude_deg) {
  const double a = azimuth_deg * std::numbers::pi / 180.0;
  const double h = altitude_deg * std::numbers::pi / 180.0;
  const double lx = std::sin(a) * std::cos(h), ly = std::cos(a) * std::cos(h), lz = std::sin(h);
  const double dot = (lz - dzdx * lx - dzdy * ly) / std::sqrt(1.0 + dzdx * dzdx + dzdy * dzdy);
  return std::max(0.0, dot);
}

namespace {

uint32_t grey(double level) {  // level in [0, 1]; opaque ARGB32
  const auto v = static_cast<uint32_t>(std::lround(std::clamp(level, 0.0, 1.0) * 255.0));
  return 0xff000000u | (v << 16) | (v << 8) | v;
}

}  // namespace

cairo_surface_t* render_terrain(const stdlib::Terrain& terrain, Shade shade, const TerrainView& v,
                                TerrainImageInfo* info) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, v.width, v.height);
  cairo_surface_flush(s);
  unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  const stdlib::Bounds b = terrain.bounds();
  const double sx = (v.x_hi - v.x_lo) / v.width, sy = (v.y_hi - v.y_lo) / v.height;
  // Heights (NaN off the map) first, so the height ramp can span what is shown.
  const size_t n = static_cast<size_t>(v.width) * static_cast<size_t>(v.height);
  std::vector<double> value(n, std::numeric_limits<double>::quiet_NaN());
  TerrainImageInfo out;
  out.z_lo = std::numeric_limits<double>::infinity();
  out.z_hi = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < v.height; ++j) {
    const double y = v.y_hi - (j + 0.5) * sy;
    for (int i = 0; i < v.width; ++i) {
      const double x = v.x_lo + (i + 0.5) * sx;
      if (!b.contains(x, y)) continue;
      const stdlib::TerrainSample t = terrain.sample(x, y);
      out.z_lo = std::min(out.z_lo, t.z);
      out.z_hi = std::max(out.z_hi, t.z);
      ++out.inside;
      value[static_cast<size_t>(j) * static_cast<size_t>(v.width) + static_cast<size_t>(i)] =
          shade == Shade::kHillshade ? hillshade(t.dzdx, t.dzdy) : t.z;
    }
  }
  const double span = out.z_hi - out.z_lo;
  for (int j = 0; j < v.height; ++j) {
    auto* row = reinterpret_cast<uint32_t*>(data + static_cast<ptrdiff_t>(j) * stride);
    for (int i = 0; i < v.width; ++i) {
      const double w =
          value[static_cast<size_t>(j) * static_cast<size_t>(v.width) + static_cast<size_t>(i)];
      if (std::isnan(w)) {
        row[i] = 0;  // transparent: the plot's background shows
      } else if (shade == Shade::kHillshade) {
        row[i] = grey(w);
      } else {
        row[i] = grey(span > 0 ? (w - out.z_lo) / span : 0.5);
      }
    }
  }
  cairo_surface_mark_dirty(s);
  if (out.inside == 0) out.z_lo = out.z_hi = 0.0;
  if (info) *info = out;
  return s;
}

bool parse_generator_spec(const std::string& spec, stdlib::GeneratorParams* p,
                          stdlib::Interpolation* how, std::string* error) {
  *how = stdlib::Interpolation::kBicubic;
  std::vector<std::string> items;
  std::stringstream ss(spec);
  for (std::string item; std::getline(ss, item, ',');) items.push_back(item);
  if (spec.empty() || spec.back() == ',') items.push_back("");
  // A whole number in [0, max] (as GeneratedTerrain's `whole`).
  auto whole = [&](const std::string& key, const std::string& text, double max, double* out) {
    std::string why;
    auto v = parse_decimal(text, &why);
    if (!v || !(*v >= 0 && *v <= max) || std::floor(*v) != *v) {
      *error = fmt::format("--terrain-generator: {} must be a whole number in [0, {}], not '{}'",
                           key, max, text);
      return false;
    }
    *out = *v;
    return true;
  };
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    const std::string key = eq == std::string::npos ? "seed" : item.substr(0, eq);
    const std::string text = eq == std::string::npos ? item : item.substr(eq + 1);
    if (eq == std::string::npos && items.size() != 1) {
      *error = fmt::format("--terrain-generator: '{}' is not key=value (a bare seed stands alone)",
                           item);
      return false;
    }
    double d = 0;
    if (key == "seed") {
      // Seeds up to 2^53: every whole number a double holds exactly (as GeneratedTerrain).
      if (!whole(key, text, 0x1.0p53, &d)) return false;
      p->seed = static_cast<uint64_t>(d);
    } else if (key == "craters" || key == "rocks") {
      if (!whole(key, text, stdlib::GeneratorParams::kMaxFeatures, &d)) return false;
      (key == "craters" ? p->crater_count : p->rock_count) = static_cast<int>(d);
    } else if (key == "size" || key == "cell") {
      std::string why;
      auto v = parse_decimal(text, &why);
      if (!v) {
        *error = fmt::format("--terrain-generator: {} = '{}': {}", key, text, why);
        return false;
      }
      (key == "size" ? p->size : p->cell) = *v;
    } else if (key == "interpolation") {
      if (text == "bicubic") {
        *how = stdlib::Interpolation::kBicubic;
      } else if (text == "bilinear") {
        *how = stdlib::Interpolation::kBilinear;
      } else {
        *error = fmt::format(
            "--terrain-generator: interpolation must be bicubic or bilinear, not '{}'", text);
        return false;
      }
    } else {
      *error = fmt::format(
          "--terrain-generator: unknown key '{}' (the keys of GeneratedTerrain: seed, size, "
          "cell, craters, rocks, interpolation)",
          key);
      return false;
    }
  }
  return true;
}

}  // namespace hcc::cli
