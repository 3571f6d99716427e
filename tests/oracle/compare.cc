#include "tests/oracle/compare.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace hcc::oracle {

namespace {

struct Group {
  double t;
  size_t first, last;  // row indexes
};

std::vector<Group> groups(const Trajectory& tr) {
  std::vector<Group> g;
  for (size_t i = 0; i < tr.rows.size(); ++i) {
    if (!g.empty() && std::fabs(tr.rows[i].t - g.back().t) <= kGroupTime) {
      g.back().last = i;
    } else {
      g.push_back({tr.rows[i].t, i, i});
    }
  }
  return g;
}

bool close(double a, double b, double tol) {
  return std::fabs(a - b) <= tol * (1.0 + std::fabs(a));
}

std::string row_text(const Trajectory& tr, size_t i, const std::vector<size_t>& order) {
  std::string s = fmt::format("t={}", tr.rows[i].t);
  for (size_t c : order) s += fmt::format(" {}={}", tr.columns[c], tr.rows[i].values[c]);
  return s;
}

// Numbers in a print line, compared within tol; words exactly.
bool same_line(const std::string& a, const std::string& b, double tol) {
  std::istringstream sa(a), sb(b);
  std::string x, y;
  for (;;) {
    bool ea = !(sa >> x), eb = !(sb >> y);
    if (ea || eb) return ea && eb;
    if (x == y) continue;
    char* end1 = nullptr;
    char* end2 = nullptr;
    double u = std::strtod(x.c_str(), &end1);
    double v = std::strtod(y.c_str(), &end2);
    if (*end1 || *end2 || !close(u, v, tol)) return false;
  }
}

}  // namespace

std::string compare(const Trajectory& e, const Trajectory& g, double tol) {
  // Columns by name.
  std::vector<size_t> map(e.columns.size());
  for (size_t i = 0; i < e.columns.size(); ++i) {
    auto it = std::find(g.columns.begin(), g.columns.end(), e.columns[i]);
    if (it == g.columns.end()) return "column " + e.columns[i] + " missing from the engine's CSV";
    map[i] = static_cast<size_t>(it - g.columns.begin());
  }
  if (g.columns.size() != e.columns.size()) {
    return fmt::format("the engine's CSV has {} columns, expected {}", g.columns.size(),
                       e.columns.size());
  }
  std::vector<size_t> ident(e.columns.size());
  for (size_t i = 0; i < ident.size(); ++i) ident[i] = i;
  auto ge = groups(e);
  auto gg = groups(g);
  for (size_t k = 0; k < std::max(ge.size(), gg.size()); ++k) {
    if (k >= ge.size() || k >= gg.size() || !close(ge[k].t, gg[k].t, tol)) {
      std::string s = fmt::format("row group {}: times differ\n", k);
      if (k < ge.size())
        s += "  expected " + row_text(e, ge[k].first, ident) + "\n";
      else
        s += "  expected no more rows\n";
      if (k < gg.size())
        s += "  engine   " + row_text(g, gg[k].first, map) + "\n";
      else
        s += "  engine   has no more rows\n";
      return s;
    }
    for (int which = 0; which < 2; ++which) {
      size_t re = which ? ge[k].last : ge[k].first;
      size_t rg = which ? gg[k].last : gg[k].first;
      for (size_t c = 0; c < e.columns.size(); ++c) {
        if (!close(e.rows[re].values[c], g.rows[rg].values[map[c]], tol)) {
          return fmt::format(
              "row group {} at t = {} ({}): {} differs\n  expected {}\n  engine   {}\n", k, ge[k].t,
              which ? "value after the instant" : "first row / left limit", e.columns[c],
              row_text(e, re, ident), row_text(g, rg, map));
        }
      }
    }
  }
  // Each expected line matches one engine line (numbers within tol), in any order.
  std::vector<bool> used(g.prints.size(), false);
  for (const auto& line : e.prints) {
    bool found = false;
    for (size_t j = 0; j < g.prints.size() && !found; ++j) {
      if (!used[j] && same_line(line, g.prints[j], tol)) used[j] = found = true;
    }
    if (!found) {
      std::string all;
      for (const auto& l : g.prints) all += "\n    " + l;
      return fmt::format(
          "print output differs: no engine line matches '{}'; the engine printed:{}\n", line, all);
    }
  }
  for (size_t j = 0; j < g.prints.size(); ++j) {
    if (!used[j])
      return fmt::format("print output differs: the engine also printed '{}'\n", g.prints[j]);
  }
  return "";
}

}  // namespace hcc::oracle
