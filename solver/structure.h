// Structural analysis of a system of equations: matching, Dulmage-Mendelsohn, BLT.
//
// Design: the analysis sees only the bipartite incidence graph (which unknowns each equation
// mentions), never the expressions, so it is cheap and can run once per mode. A maximum
// matching comes from Hopcroft-Karp (`hopcroft_karp`, O(E sqrt(V)), iterative so that the
// long augmenting paths of a chain of 100,000 unknowns do not overflow the stack) after a
// greedy start. Boost's `edmonds_maximum_cardinality_matching`, used before, is a
// general-graph algorithm (blossoms), needless on a bipartite graph, and wanted its own
// linked adjacency list built per call. The matched part is ordered by
// `boost::strong_components` on the equation dependency graph into blocks (block lower
// triangular order). The parts a matching cannot close are reported Dulmage-Mendelsohn
// style: the over-determined part is the unmatched equations plus everything reachable from
// them by alternating paths, the under-determined part likewise from the unmatched unknowns.
// Both are unique (independent of which maximum matching was found), so messages naming them
// are stable.
#pragma once

#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace hcc::solver {

/// One block of the BLT order: `equations[k]` is matched to `variables[k]`.
struct Block {
  std::vector<int> equations;
  std::vector<int> variables;
  std::size_t size() const { return equations.size(); }
};

/// Result of `analyze_structure`. Indices are equation and unknown numbers as given.
struct StructureResult {
  std::vector<int> variable_of_equation;  ///< matched unknown, or -1
  std::vector<int> equation_of_variable;  ///< matched equation, or -1
  /// Blocks of the well-determined part, in solve order (a block only uses unknowns of
  /// itself and of earlier blocks).
  std::vector<Block> blocks;
  /// Over-determined part: unmatched equations and everything reachable from them by
  /// alternating paths, ascending. Empty when none. Which equation of the part is left
  /// unmatched depends on the matching, so only the part is reported.
  std::vector<int> overdetermined_equations;
  std::vector<int> overdetermined_variables;
  /// Under-determined part: unmatched unknowns and everything reachable from them, ascending.
  std::vector<int> underdetermined_equations;
  std::vector<int> underdetermined_variables;

  /// True when every equation and unknown is matched (a square, structurally regular system).
  bool well_determined() const {
    return overdetermined_equations.empty() && underdetermined_variables.empty();
  }
  /// Human-readable summary with indices (callers with names should build their own).
  std::string describe() const;
};

/// Work counters of one `hopcroft_karp` call (for tests of its cost, not of its result).
struct MatchingStats {
  std::size_t phases = 0;       ///< breadth-first phases (at most about 2 sqrt(V) + 1)
  std::size_t edge_visits = 0;  ///< edges looked at, greedy start and phases together
};

/// A maximum matching of the bipartite graph of equations (0 .. adjacency.size()-1) and
/// unknowns (0 .. num_variables-1), equation e adjacent to the unknowns in `adjacency[e]`
/// (duplicates allowed): the unknown matched to each equation, or -1. Deterministic: the same
/// graph gives the same matching. Throws std::invalid_argument on an out-of-range unknown.
std::vector<int> hopcroft_karp(int num_variables, std::span<const std::vector<int>> adjacency,
                               MatchingStats* stats = nullptr);

/// The strongly connected components of the directed graph on 0 .. successors.size()-1
/// with edges v -> successors[v] (boost::strong_components): each vertex's component, the
/// components numbered so that no edge leads from a component to a higher-numbered one
/// (reverse topological order: component 0 has no edge out of itself).
std::vector<int> strong_components(std::span<const std::vector<int>> successors);

/// Analyses `incidence[e]` = the unknowns (0 .. num_variables-1) equation e mentions.
/// Duplicate entries are allowed. Throws std::invalid_argument on an out-of-range unknown.
StructureResult analyze_structure(int num_variables, std::span<const std::vector<int>> incidence);

/// Thrown by consumers (PointSolver, index checks) that need a well-determined system.
class StructureError : public std::runtime_error {
 public:
  StructureError(const std::string& what, StructureResult result)
      : std::runtime_error(what), result_(std::move(result)) {}
  const StructureResult& result() const { return result_; }

 private:
  StructureResult result_;
};

}  // namespace hcc::solver
