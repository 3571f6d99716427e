#include "cli/plot_command.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <ostream>
#include <sstream>

#include "cli/exit_codes.h"
#include "cli/terrain_image.h"
#include "stdlib/terrain.h"

namespace hcc::cli {

namespace {

constexpr int kUsage = kExitUsage;
constexpr int kNoInput = kExitNoInput;
constexpr int kCantCreate = kExitCantCreate;
constexpr int kDataError = kExitModelError;

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  // rows[i][column]
};

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.push_back(cell);
      cell.clear();
    } else if (c != '\r') {
      cell += c;
    }
  }
  out.push_back(cell);
  return out;
}

double parse_number(const std::string& s) {
  if (s == "true") return 1.0;
  if (s == "false") return 0.0;
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str()) return std::numeric_limits<double>::quiet_NaN();
  return v;
}

bool read_table(const std::string& file, Table& t, std::ostream& err) {
  std::ifstream in(file);
  if (!in) {
    err << "hcc plot: cannot read '" << file << "'\n";
    return false;
  }
  std::string line;
  if (!std::getline(in, line)) {
    err << "hcc plot: '" << file << "' is empty (expected a header 'time,<paths>')\n";
    return false;
  }
  t.columns = split_csv_line(line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    auto cells = split_csv_line(line);
    std::vector<double> row(t.columns.size(), std::numeric_limits<double>::quiet_NaN());
    for (size_t i = 0; i < cells.size() && i < row.size(); ++i) row[i] = parse_number(cells[i]);
    t.rows.push_back(std::move(row));
  }
  return true;
}

struct Series {
  std::vector<double> x, y;
  std::string label;
  double r = 0, g = 0, b = 0;
};

bool parse_color(const std::string& s, Series& out) {
  if (s.size() != 7 || s[0] != '#') return false;
  for (size_t i = 1; i < 7; ++i) {
    if (!std::isxdigit(static_cast<unsigned char>(s[i]))) return false;
  }
  auto channel = [&](size_t at) {
    return static_cast<double>(std::strtol(s.substr(at, 2).c_str(), nullptr, 16)) / 255.0;
  };
  out.r = channel(1);
  out.g = channel(3);
  out.b = channel(5);
  return true;
}

// A "nice" tick step (1, 2 or 5 times a power of ten) for about `target` ticks.
double nice_step(double span, int target) {
  if (!(span > 0)) return 1.0;
  double raw = span / target;
  double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double f = raw / mag;
  double nice = f < 1.5 ? 1 : (f < 3.5 ? 2 : (f < 7.5 ? 5 : 10));
  return nice * mag;
}

std::string tick_text(double v, double step) {
  if (std::abs(v) < step * 1e-9) v = 0.0;
  int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(decimals);
  os << v;
  return os.str();
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void pad() {
    if (!(lo <= hi)) {
      lo = 0;
      hi = 1;
    }
    if (hi - lo < 1e-12) {
      lo -= 0.5;
      hi += 0.5;
    }
    double m = (hi - lo) * 0.05;
    lo -= m;
    hi += m;
  }
};

void text_at(cairo_t* cr, const std::string& s, double x, double y, double ax, double ay) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - e.width * ax - e.x_bearing, y - e.height * ay - e.y_bearing);
  cairo_show_text(cr, s.c_str());
}

// Where the plot area is on the page and the x-y extent it shows.
struct Layout {
  double left = 70, top = 20, pw = 0, ph = 0;
  Range rx, ry;
};

Layout layout(const PlotOptions& o, const std::vector<Series>& series) {
  Layout l;
  const double right = 20, bottom = 55;
  l.top = o.title.empty() ? 20 : 45;
  l.pw = o.width - l.left - right;
  l.ph = o.height - l.top - bottom;
  const double pw = l.pw, ph = l.ph;
  Range& rx = l.rx;
  Range& ry = l.ry;
  for (const auto& s : series) {
    for (double v : s.x) rx.add(v);
    for (double v : s.y) ry.add(v);
  }
  rx.pad();
  ry.pad();
  if (o.equal_aspect) {
    // the same units per point on both axes: widen the tighter range about its centre
    double ux = (rx.hi - rx.lo) / pw, uy = (ry.hi - ry.lo) / ph, u = std::max(ux, uy);
    double cx = (rx.lo + rx.hi) / 2, cy = (ry.lo + ry.hi) / 2;
    rx.lo = cx - u * pw / 2;
    rx.hi = cx + u * pw / 2;
    ry.lo = cy - u * ph / 2;
    ry.hi = cy + u * ph / 2;
  }
  return l;
}

// `terrain` (may be null) is drawn under the ticks and the series, stretched over the plot
// area.
void draw(cairo_t* cr, const PlotOptions& o, const std::vector<Series>& series,
          const std::string& xlabel, const std::string& ylabel, const Layout& l,
          cairo_surface_t* terrain) {
  const double h = o.height;
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  const double left = l.left, top = l.top, pw = l.pw, ph = l.ph;
  const Range &rx = l.rx, &ry = l.ry;
  if (terrain != nullptr) {
    cairo_save(cr);
    cairo_rectangle(cr, left, top, pw, ph);
    cairo_clip(cr);
    cairo_translate(cr, left, top);
    cairo_scale(cr, pw / cairo_image_surface_get_width(terrain),
                ph / cairo_image_surface_get_height(terrain));
    cairo_set_source_surface(cr, terrain, 0, 0);
    // one image pixel per device pixel unless the image was capped (then smooth it)
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_BILINEAR);
    cairo_paint(cr);
    cairo_restore(cr);
  }
  auto px = [&](double x) { return left + (x - rx.lo) / (rx.hi - rx.lo) * pw; };
  auto py = [&](double y) { return top + ph - (y - ry.lo) / (ry.hi - ry.lo) * ph; };

  // grid and ticks
  cairo_set_font_size(cr, 12);
  double sx = nice_step(rx.hi - rx.lo, 8), sy = nice_step(ry.hi - ry.lo, 8);
  cairo_set_line_width(cr, 0.6);
  for (double v = std::ceil(rx.lo / sx) * sx; v <= rx.hi + sx * 1e-9; v += sx) {
    if (terrain == nullptr) {  // no grid lines over a terrain image
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      cairo_move_to(cr, px(v), top);
      cairo_line_to(cr, px(v), top + ph);
      cairo_stroke(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, px(v), top + ph);
    cairo_line_to(cr, px(v), top + ph + 5);
    cairo_stroke(cr);
    text_at(cr, tick_text(v, sx), px(v), top + ph + 8, 0.5, 0.0);
  }
  for (double v = std::ceil(ry.lo / sy) * sy; v <= ry.hi + sy * 1e-9; v += sy) {
    if (terrain == nullptr) {
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      cairo_move_to(cr, left, py(v));
      cairo_line_to(cr, left + pw, py(v));
      cairo_stroke(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, left - 5, py(v));
    cairo_line_to(cr, left, py(v));
    cairo_stroke(cr);
    text_at(cr, tick_text(v, sy), left - 8, py(v), 1.0, 0.5);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_stroke(cr);

  // axis labels and title
  cairo_set_font_size(cr, 13);
  text_at(cr, xlabel, left + pw / 2, h - 12, 0.5, 1.0);
  cairo_save(cr);
  cairo_translate(cr, 16, top + ph / 2);
  cairo_rotate(cr, -std::numbers::pi / 2);
  text_at(cr, ylabel, 0, 0, 0.5, 0.5);
  cairo_restore(cr);
  if (!o.title.empty()) {
    cairo_set_font_size(cr, 15);
    text_at(cr, o.title, left + pw / 2, 14, 0.5, 0.0);
  }

  // the series, clipped to the plot area
  cairo_save(cr);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_clip(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (size_t k = 0; k < series.size(); ++k) {
    const auto& s = series[k];
    cairo_set_source_rgb(cr, s.r, s.g, s.b);
    cairo_set_line_width(cr, 2.0);
    if (k % 2 == 1) {
      const double dash[] = {7.0, 4.0};
      cairo_set_dash(cr, dash, 2, 0);
    } else {
      cairo_set_dash(cr, nullptr, 0, 0);
    }
    bool pen = false;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen = false;
        continue;
      }
      if (pen) {
        cairo_line_to(cr, px(s.x[i]), py(s.y[i]));
      } else {
        cairo_move_to(cr, px(s.x[i]), py(s.y[i]));
        pen = true;
      }
    }
    cairo_stroke(cr);
  }
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_restore(cr);

  // legend (top left inside the plot area)
  cairo_set_font_size(cr, 12);
  double lw = 0;
  for (const auto& s : series) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, s.label.c_str(), &e);
    lw = std::max(lw, e.x_advance);
  }
  const double row = 18, lx = left + 10, ly = top + 10;
  const double bw = lw + 50, bh = row * static_cast<double>(series.size()) + 8;
  cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
  cairo_rectangle(cr, lx, ly, bw, bh);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
  cairo_set_line_width(cr, 0.8);
  cairo_stroke(cr);
  for (size_t k = 0; k < series.size(); ++k) {
    const auto& s = series[k];
    double yk = ly + 4 + row * (static_cast<double>(k) + 0.5);
    cairo_set_source_rgb(cr, s.r, s.g, s.b);
    cairo_set_line_width(cr, 2.0);
    if (k % 2 == 1) {
      const double dash[] = {7.0, 4.0};
      cairo_set_dash(cr, dash, 2, 0);
    }
    cairo_move_to(cr, lx + 8, yk);
    cairo_line_to(cr, lx + 36, yk);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, s.label, lx + 42, yk, 0.0, 0.5);
  }
}

// Loads the terrain of --terrain or --terrain-generator (if any) and renders it over the
// plot area: 0, or the exit code after a message.
int terrain_image(const PlotOptions& o, const std::vector<Series>& series, const Layout& l,
                  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>* image,
                  std::ostream& err) {
  if (o.terrain_file.empty() && o.terrain_generator.empty()) {
    if (!o.shade.empty()) {
      err << "hcc plot: --shade needs --terrain FILE or --terrain-generator SPEC\n";
      return kUsage;
    }
    return 0;
  }
  if (!o.terrain_file.empty() && !o.terrain_generator.empty()) {
    err << "hcc plot: give --terrain or --terrain-generator, not both\n";
    return kUsage;
  }
  Shade shade = Shade::kHillshade;
  if (o.shade == "height") {
    shade = Shade::kHeight;
  } else if (!o.shade.empty() && o.shade != "hillshade") {
    err << "hcc plot: --shade must be hillshade or height, not '" << o.shade << "'\n";
    return kUsage;
  }
  stdlib::Terrain terrain;
  if (!o.terrain_file.empty()) {
    // GDAL's own message for a missing file is long; say it plainly (66, as for a CSV).
    if (!std::ifstream(o.terrain_file)) {
      err << "hcc plot: cannot read the terrain '" << o.terrain_file
          << "': " << std::strerror(errno) << "\n";
      return kNoInput;
    }
    try {
      terrain = stdlib::Terrain::from_file(o.terrain_file);
    } catch (const stdlib::TerrainError& e) {
      err << "hcc plot: the terrain '" << o.terrain_file << "' is not a usable DEM: " << e.what()
          << "\n";
      return kDataError;
    }
  } else {
    stdlib::GeneratorParams p;
    stdlib::Interpolation how;
    std::string why;
    if (!parse_generator_spec(o.terrain_generator, &p, &how, &why)) {
      err << "hcc plot: " << why << "\n";
      return kUsage;
    }
    try {
      terrain = stdlib::Terrain::generate(p, how);
    } catch (const stdlib::TerrainError& e) {
      err << "hcc plot: --terrain-generator: " << e.what() << "\n";
      return kUsage;
    }
  }
  // Points of a series off the map: a note (the plot is still drawn).
  const stdlib::Bounds b = terrain.bounds();
  for (const Series& s : series) {
    size_t off = 0, all = 0;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      ++all;
      if (!b.contains(s.x[i], s.y[i])) ++off;
    }
    if (off > 0) {
      err << "hcc plot: note: " << off << " of " << all << " points of the series '" << s.label
          << "' are outside the terrain's map, x in [" << b.x_min << ", " << b.x_max << "], y in ["
          << b.y_min << ", " << b.y_max << "] (" << terrain.describe() << ")\n";
    }
  }
  // One image pixel per output pixel (point), fewer if that passes kMaxTerrainPixels.
  double iw = std::max(1.0, std::round(l.pw)), ih = std::max(1.0, std::round(l.ph));
  if (iw * ih > kMaxTerrainPixels) {
    const double f = std::sqrt(kMaxTerrainPixels / (iw * ih));
    iw = std::max(1.0, std::floor(iw * f));
    ih = std::max(1.0, std::floor(ih * f));
  }
  const TerrainView view{
      l.rx.lo, l.rx.hi, l.ry.lo, l.ry.hi, static_cast<int>(iw), static_cast<int>(ih)};
  TerrainImageInfo info;
  try {
    image->reset(render_terrain(terrain, shade, view, &info));
  } catch (const std::exception& e) {
    err << "hcc plot: cannot draw the terrain: " << e.what() << "\n";
    return kDataError;
  }
  if (info.inside == 0) {
    err << "hcc plot: note: the plot's extent does not meet the terrain's map, x in [" << b.x_min
        << ", " << b.x_max << "], y in [" << b.y_min << ", " << b.y_max << "]\n";
  }
  return 0;
}

}  // namespace

int run_plot(const PlotOptions& o, std::ostream& err) {
  if (o.files.empty()) {
    err << "hcc plot: give at least one CSV file\n";
    return kUsage;
  }
  if (o.xs.empty() || o.xs.size() != o.ys.size()) {
    err << "hcc plot: give one --x and one --y column for each series (got " << o.xs.size()
        << " --x and " << o.ys.size() << " --y)\n";
    return kUsage;
  }
  if (o.labels.size() > o.xs.size() || o.colors.size() > o.xs.size()) {
    err << "hcc plot: more --label or --color options than series\n";
    return kUsage;
  }
  if (o.svg_out.empty() && o.png_out.empty()) {
    err << "hcc plot: give --out FILE.svg and/or --png FILE.png\n";
    return kUsage;
  }
  if (o.width < 100 || o.height < 100 || o.width > 10000 || o.height > 10000) {
    err << "hcc plot: --width and --height must be between 100 and 10000\n";
    return kUsage;
  }
  std::map<std::string, Table> tables;
  for (const auto& f : o.files) {
    if (tables.count(f)) continue;
    if (!read_table(f, tables[f], err)) return kNoInput;
  }
  static const char* palette[] = {"#1f5fbf", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  std::vector<Series> series;
  for (size_t k = 0; k < o.xs.size(); ++k) {
    const std::string& file = o.files[std::min(k, o.files.size() - 1)];
    const Table& t = tables[file];
    auto col = [&](const std::string& name) -> long {
      auto it = std::find(t.columns.begin(), t.columns.end(), name);
      return it == t.columns.end() ? -1 : static_cast<long>(it - t.columns.begin());
    };
    long cx = col(o.xs[k]), cy = col(o.ys[k]);
    for (const auto& [name, c] : {std::pair{o.xs[k], cx}, std::pair{o.ys[k], cy}}) {
      if (c < 0) {
        err << "hcc plot: '" << file << "' has no column '" << name << "' (columns:";
        for (const auto& n : t.columns) err << ' ' << n;
        err << ")\n";
        return kUsage;
      }
    }
    Series s;
    s.label = k < o.labels.size() ? o.labels[k] : o.ys[k];
    std::string color = k < o.colors.size() ? o.colors[k] : palette[k % 6];
    if (!parse_color(color, s)) {
      err << "hcc plot: colour '" << color << "' is not of the form #rrggbb\n";
      return kUsage;
    }
    for (const auto& row : t.rows) {
      s.x.push_back(row[static_cast<size_t>(cx)]);
      s.y.push_back(row[static_cast<size_t>(cy)]);
    }
    series.push_back(std::move(s));
  }
  std::string xlabel = o.xlabel.empty() ? o.xs[0] : o.xlabel;
  std::string ylabel = o.ylabel.empty() ? o.ys[0] : o.ylabel;
  const Layout l = layout(o, series);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> image(nullptr,
                                                                           cairo_surface_destroy);
  if (int rc = terrain_image(o, series, l, &image, err); rc != 0) return rc;

  if (!o.svg_out.empty()) {
    cairo_surface_t* surface = cairo_svg_surface_create(o.svg_out.c_str(), o.width, o.height);
    if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
      err << "hcc plot: cannot write '" << o.svg_out << "'\n";
      cairo_surface_destroy(surface);
      return kCantCreate;
    }
    cairo_t* cr = cairo_create(surface);
    draw(cr, o, series, xlabel, ylabel, l, image.get());
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    cairo_status_t st = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (st != CAIRO_STATUS_SUCCESS) {
      err << "hcc plot: cannot write '" << o.svg_out << "': " << cairo_status_to_string(st) << "\n";
      return kCantCreate;
    }
  }
  if (!o.png_out.empty()) {
    cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, o.width, o.height);
    cairo_t* cr = cairo_create(surface);
    draw(cr, o, series, xlabel, ylabel, l, image.get());
    cairo_destroy(cr);
    cairo_status_t st = cairo_surface_write_to_png(surface, o.png_out.c_str());
    cairo_surface_destroy(surface);
    if (st != CAIRO_STATUS_SUCCESS) {
      err << "hcc plot: cannot write '" << o.png_out << "': " << cairo_status_to_string(st) << "\n";
      return kCantCreate;
    }
  }
  return 0;
}

}  // namespace hcc::cli
