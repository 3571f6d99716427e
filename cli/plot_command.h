// `hcc plot CSV... --x COL --y COL [--label L] ... --out fig.svg [--png fig.png]`: draws
// columns of CSV files written by `hcc run` (header `time,<paths>`) as x-y line plots
// with cairo: several series with labels and colours, axes with ticks and labels, a
// legend, an optional equal aspect ratio, and an optional terrain background (a DEM or the
// crater generator as a hillshade or height map, cli/terrain_image.h). Exit 0 ok, 64 usage
// (bad option, unknown column), 65 a terrain file that is not a usable DEM, 66 an input
// that cannot be read, 73 an output that cannot be written.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace hcc::cli {

struct PlotOptions {
  std::vector<std::string> files;   // CSV inputs; series k reads file min(k, files - 1)
  std::vector<std::string> xs, ys;  // one x and one y column per series (same count)
  std::vector<std::string> labels;  // legend labels (default: the y column)
  std::vector<std::string> colors;  // "#rrggbb" per series (default: a palette)
  std::string svg_out;              // SVG output file (empty: none)
  std::string png_out;              // PNG output file (empty: none)
  std::string title;
  std::string xlabel, ylabel;     // default: the first series' columns
  bool equal_aspect = false;      // one unit is as long on both axes
  int width = 800, height = 600;  // size in points (SVG) and pixels (PNG)
  std::string terrain_file;       // a DEM drawn under the series (GDAL; relative to the cwd)
  std::string terrain_generator;  // or the crater generator: "SEED" or "seed=7,size=40,..."
  std::string shade;              // "hillshade" (the default) or "height"
};

int run_plot(const PlotOptions& options, std::ostream& err);

}  // namespace hcc::cli
