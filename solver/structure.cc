#include "solver/structure.h"

#include <algorithm>
#include <deque>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/strong_components.hpp>

namespace hcc::solver {
namespace {

using Directed = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS>;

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

std::vector<int> hopcroft_karp(int num_variables, std::span<const std::vector<int>> adjacency,
                               MatchingStats* stats) {
  const std::size_t ne = adjacency.size();
  const std::size_t nv = static_cast<std::size_t>(std::max(num_variables, 0));
  MatchingStats local_stats;
  MatchingStats& st = stats != nullptr ? *stats : local_stats;
  st = MatchingStats{};
  for (std::size_t e = 0; e < ne; ++e) {
    for (int v : adjacency[e]) {
      if (v < 0 || idx(v) >= nv) {
        throw std::invalid_argument(
            fmt::format("hopcroft_karp: equation {} mentions unknown {} of {}", e, v, nv));
      }
    }
  }
  std::vector<int> var_of(ne, -1);  // equation -> unknown
  std::vector<int> eq_of(nv, -1);   // unknown -> equation
  // Greedy start: each equation takes its first free unknown. On the systems models make
  // (mostly triangular) this matches nearly everything, leaving few phases.
  for (std::size_t e = 0; e < ne; ++e) {
    for (int v : adjacency[e]) {
      ++st.edge_visits;
      if (eq_of[idx(v)] < 0) {
        eq_of[idx(v)] = static_cast<int>(e);
        var_of[e] = v;
        break;
      }
    }
  }
  constexpr int kUnreached = -1;
  std::vector<int> layer(ne);
  std::vector<int> queue;
  queue.reserve(ne);
  std::vector<std::size_t> next(ne);  // the next edge the search tries
  std::vector<std::size_t> stack;     // equations of the path being grown
  while (true) {
    // Breadth-first from the free equations, layer by layer along alternating paths, up to
    // the first layer that reaches a free unknown: the shortest augmenting paths' length.
    ++st.phases;
    queue.clear();
    for (std::size_t e = 0; e < ne; ++e) {
      layer[e] = var_of[e] < 0 ? 0 : kUnreached;
      if (var_of[e] < 0) queue.push_back(static_cast<int>(e));
    }
    int free_layer = kUnreached;  // the layer whose equations reach a free unknown
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::size_t e = idx(queue[head]);
      if (free_layer != kUnreached && layer[e] >= free_layer) break;
      for (int v : adjacency[e]) {
        ++st.edge_visits;
        const int mate = eq_of[idx(v)];
        if (mate < 0) {
          if (free_layer == kUnreached) free_layer = layer[e];
        } else if (layer[idx(mate)] == kUnreached) {
          layer[idx(mate)] = layer[e] + 1;
          queue.push_back(mate);
        }
      }
    }
    if (free_layer == kUnreached) break;  // no augmenting path: the matching is maximum
    // Depth-first from each free equation along the layers, augmenting along vertex-
    // disjoint shortest paths. Iterative: a path can be as long as the system.
    std::fill(next.begin(), next.end(), 0);
    for (std::size_t root = 0; root < ne; ++root) {
      if (var_of[root] >= 0 || layer[root] != 0) continue;
      stack.assign(1, root);
      while (!stack.empty()) {
        const std::size_t e = stack.back();
        const std::vector<int>& adj = adjacency[e];
        if (next[e] == adj.size()) {
          layer[e] = kUnreached;  // a dead end for the rest of this phase
          stack.pop_back();
          continue;
        }
        const int v = adj[next[e]++];
        ++st.edge_visits;
        const int mate = eq_of[idx(v)];
        if (mate < 0) {
          if (layer[e] != free_layer) continue;  // only shortest paths in this phase
          // Augment: each equation on the path takes the unknown it went through (the top
          // one the free unknown), and leaves the phase.
          int take = v;
          for (std::size_t k = stack.size(); k-- > 0;) {
            const std::size_t q = stack[k];
            const int had = var_of[q];
            var_of[q] = take;
            eq_of[idx(take)] = static_cast<int>(q);
            layer[q] = kUnreached;
            take = had;
          }
          break;
        }
        if (layer[e] < free_layer && layer[idx(mate)] == layer[e] + 1) stack.push_back(idx(mate));
      }
    }
  }
  return var_of;
}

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

  StructureResult r;
  r.variable_of_equation = hopcroft_karp(num_variables, eq_adj);
  r.equation_of_variable.assign(nv, -1);
  for (std::size_t e = 0; e < ne; ++e) {
    const int v = r.variable_of_equation[e];
    if (v >= 0) r.equation_of_variable[idx(v)] = static_cast<int>(e);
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

std::vector<int> strong_components(std::span<const std::vector<int>> successors) {
  Directed g(successors.size());
  for (std::size_t v = 0; v < successors.size(); ++v) {
    for (int w : successors[v]) {
      if (w < 0 || static_cast<std::size_t>(w) >= successors.size())
        throw std::invalid_argument(fmt::format("strong_components: vertex {} out of range", w));
      boost::add_edge(v, idx(w), g);
    }
  }
  std::vector<int> component(successors.size());
  if (!successors.empty()) boost::strong_components(g, component.data());
  return component;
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
