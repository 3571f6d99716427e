// The terrain background of `hcc plot --terrain` / `--terrain-generator`: a raster of the
// terrain over the plot's x-y extent, shaded as a hillshade or coloured by height, as a
// cairo ARGB32 image surface.
//
// Hillshade (the standard formula of GIS tools, e.g. GDAL's gdaldem and ESRI's Hillshade,
// with the sun at azimuth A clockwise from north and altitude h above the horizon): with
// x east, y north and the terrain's exact gradient (p, q) = (dz/dx, dz/dy), the surface
// normal is n = (-p, -q, 1) / sqrt(1 + p^2 + q^2) and the direction to the sun is
// L = (sin A cos h, cos A cos h, sin h); the shade is max(0, n . L), i.e.
//   shade = max(0, (sin h - p sin A cos h - q cos A cos h) / sqrt(1 + p^2 + q^2)),
// the same value as ESRI's 255 (cos Z cos S + sin Z sin S cos(A_math - aspect)) / 255
// (those tools take the gradient from 3 x 3 finite differences; here it is the exact one).
// A pixel's grey level is round(255 shade); the default sun is A = 315 deg, h = 45 deg.
#pragma once

#include <cairo.h>

#include <cstdint>
#include <string>

#include "stdlib/terrain.h"

namespace hcc::cli {

/// The standard sun of a hillshade: from the north-west, 45 degrees above the horizon.
inline constexpr double kHillshadeAzimuthDeg = 315.0;
inline constexpr double kHillshadeAltitudeDeg = 45.0;

/// A terrain image has at most this many pixels (4 Mi, 16 MiB of ARGB32, about 1 s of
/// bicubic queries); a larger plot area gets a coarser image that cairo scales up.
inline constexpr double kMaxTerrainPixels = 4.0 * 1024 * 1024;

/// The hillshade in [0, 1] of a surface with gradient (dzdx, dzdy) (formula above).
double hillshade(double dzdx, double dzdy, double azimuth_deg = kHillshadeAzimuthDeg,
                 double altitude_deg = kHillshadeAltitudeDeg);

enum class Shade { kHillshade, kHeight };

/// The area an image covers and its size in pixels. Pixel (i, j) (i to the right, j down)
/// samples the terrain at its centre, x = x_lo + (i + 1/2) (x_hi - x_lo) / width and
/// y = y_hi - (j + 1/2) (y_hi - y_lo) / height.
struct TerrainView {
  double x_lo, x_hi, y_lo, y_hi;
  int width, height;
};

/// What the render found: pixels inside the terrain's map, and the heights shown.
struct TerrainImageInfo {
  int64_t inside = 0;  // pixels whose centre is on the map (the others are transparent)
  double z_lo = 0.0;   // the lowest and highest height sampled (kHeight maps z_lo to
  double z_hi = 0.0;   // dark and z_hi to light)
};

/// Renders the terrain: kHillshade gives grey round(255 hillshade(gradient)); kHeight a
/// grey ramp from the lowest (black) to the highest (white) height in the view. Pixels off
/// the map are transparent. Throws stdlib::TerrainError from the terrain's queries only
/// for a non-finite view. The caller destroys the surface.
cairo_surface_t* render_terrain(const stdlib::Terrain& terrain, Shade shade,
                                const TerrainView& view, TerrainImageInfo* info);

/// Parses `--terrain-generator`: a seed ("7") or key=value pairs separated by commas with
/// the keys of the language's GeneratedTerrain (seed, size, cell, craters, rocks,
/// interpolation = bicubic|bilinear). Returns false with a message in *error.
bool parse_generator_spec(const std::string& spec, stdlib::GeneratorParams* params,
                          stdlib::Interpolation* how, std::string* error);

}  // namespace hcc::cli
