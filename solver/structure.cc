#include "solver/structure.h"

#include <algorithm>
#include <deque>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/max_cardinality_matching.hpp>
#include <boost/graph/strong_components.hpp>

namespace hcc::solver {
namespace {

using Undirected = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS>;
using Directed = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS>;
using Vertex = boost::graph_traits<Undirected>::vertex_descriptor;

std::size_t idx(int i) { return static_cast<std::size_t>(i); }

// Breadth-first search along alternating paths. From a "source side" vertex we may follow
// any edge; from the other side only the matching edge. `adj` is the source side's
// adjacency, `mate` the other side's matched partner.
void alternating_reach(const std::vector<std::vector<int>>& adj, const std::vector<int>& mate,
                       std::vector<int> start, std::vector<bool>& seen_src,
                       std::vector<bool>& seen_dst) {
  std::deque<int> queue(start.begin(), start.end());
  for (int s : start) seen_src[idx(s)] = true;
  while (!queue.empty()) {
    int s = queue.front();
    queue.pop_front();
    for (int d : adj[idx(s)]) {
      if (seen_dst[idx(d)]) continue;
      seen_dst[idx(d)] = true;
      int next = mate[idx(d)];
      if (next >= 0 && !seen_src[idx(next)]) {
        seen_src[idx(next)] = true;
        queue.push_back(next);
      }
    }
  }
}

std::vector<int> members(const std::vector<bool>& mask) {
  std::vector<int> out;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) out.push_back(static_cast<int>(i));
  }
  return out;
}

}  // namespace

StructureResult analyze_structure(int num_variables, std::span<const std::vector<int>> incidence) {
  const std::size_t ne = incidence.size();
  const std::size_t nv = static_cast<std::size_t>(num_variables);
  std::vector<std::vector<int>> eq_adj(ne);
  std::vector<std::vector<int>> var_adj(nv);
  for (std::size_t e = 0; e < ne; ++e) {
    std::vector<int> vars = incidence[e];
    std::sort(vars.begin(), vars.end());
    vars.erase(std::unique(vars.begin(), vars.end()), vars.end());
    for (int v : vars) {
      if (v < 0 || v >= num_variables) {
        throw std::invalid_argument(
            fmt::format("analyze_structure: equation {} mentions unknown {} of {}", e, v, nv));
      }
      var_adj[idx(v)].push_back(static_cast<int>(e));
    }
    eq_adj[e] = std::move(vars);
  }

  // Maximum matching. Vertices 0..ne-1 are equations, ne..ne+nv-1 unknowns.
  Undirected g(ne + nv);
  for (std::size_t e = 0; e < ne; ++e) {
    for (int v : eq_adj[e]) boost::add_edge(e, ne + idx(v), g);
  }
  std::vector<Vertex> mate(ne + nv);
  boost::edmonds_maximum_cardinality_matching(g, mate.data());
  const Vertex none = boost::graph_traits<Undirected>::null_vertex();

  StructureResult r;
  r.variable_of_equation.assign(ne, -1);
  r.equation_of_variable.assign(nv, -1);
  for (std::size_t e = 0; e < ne; ++e) {
    if (mate[e] != none) {
      auto v = static_cast<int>(mate[e] - ne);
      r.variable_of_equation[e] = v;
      r.equation_of_variable[idx(v)] = static_cast<int>(e);
    }
  }

  // Dulmage-Mendelsohn coarse parts.
  std::vector<int> free_eqs, free_vars;
  for (std::size_t e = 0; e < ne; ++e) {
    if (r.variable_of_equation[e] < 0) free_eqs.push_back(static_cast<int>(e));
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if (r.equation_of_variable[v] < 0) free_vars.push_back(static_cast<int>(v));
  }
  std::vector<bool> over_eq(ne, false), over_var(nv, false);
  std::vector<bool> under_eq(ne, false), under_var(nv, false);
  alternating_reach(eq_adj, r.equation_of_variable, free_eqs, over_eq, over_var);
  alternating_reach(var_adj, r.variable_of_equation, free_vars, under_var, under_eq);
  if (!free_eqs.empty()) {
    r.overdetermined_equations = members(over_eq);
    r.overdetermined_variables = members(over_var);
  }
  if (!free_vars.empty()) {
    r.underdetermined_variables = members(under_var);
    r.underdetermined_equations = members(under_eq);
  }

  // BLT on the well-determined part: equation e depends on equation e' when e mentions the
  // unknown matched to e'.
  std::vector<int> square;  // local index -> equation
  std::vector<int> local(ne, -1);
  for (std::size_t e = 0; e < ne; ++e) {
    if (r.variable_of_equation[e] >= 0 && !over_eq[e] && !under_eq[e]) {
      local[e] = static_cast<int>(square.size());
      square.push_back(static_cast<int>(e));
    }
  }
  Directed dg(square.size());
  for (std::size_t k = 0; k < square.size(); ++k) {
    for (int v : eq_adj[idx(square[k])]) {
      int other = r.equation_of_variable[idx(v)];
      if (other >= 0 && local[idx(other)] >= 0 && idx(other) != idx(square[k])) {
        boost::add_edge(k, idx(local[idx(other)]), dg);
      }
    }
  }
  std::vector<int> component(square.size());
  int num_components = square.empty() ? 0 : boost::strong_components(dg, component.data());
  // Tarjan numbers components in reverse topological order of the dependency edges, so
  // component 0 depends on nothing later: ascending numbers are the solve order.
  r.blocks.resize(idx(num_components));
  for (std::size_t k = 0; k < square.size(); ++k) {
    Block& b = r.blocks[idx(component[k])];
    b.equations.push_back(square[k]);
    b.variables.push_back(r.variable_of_equation[idx(square[k])]);
  }
  return r;
}

std::string StructureResult::describe() const {
  std::string s;
  if (!overdetermined_equations.empty()) {
    s += fmt::format("over-determined: equations {} for unknowns {}",
                     fmt::join(overdetermined_equations, ", "),
                     fmt::join(overdetermined_variables, ", "));
  }
  if (!underdetermined_variables.empty()) {
    if (!s.empty()) s += "; ";
    s += fmt::format("under-determined: unknowns {} with equations {}",
                     fmt::join(underdetermined_variables, ", "),
                     fmt::join(underdetermined_equations, ", "));
  }
  if (s.empty()) s = fmt::format("well-determined: {} blocks", blocks.size());
  return s;
}

}  // namespace hcc::solver
