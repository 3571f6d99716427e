// `hcc plot CSV... --x COL --y COL [--label L] ... --out fig.svg [--png fig.png]`: draws
// columns of CSV files written by `hcc run` (header `time,<paths>`) as x-y line plots
// with cairo: several series with labels and colours, axes with ticks and labels, a
// legend, and an optional equal aspect ratio. Exit 0 ok, 64 usage (bad option, unknown
// column), 66 an input that cannot be read, 73 an output that cannot be written.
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
};

int run_plot(const PlotOptions& options, std::ostream& err);

}  // namespace hcc::cli
