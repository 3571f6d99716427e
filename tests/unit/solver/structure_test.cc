// Matching, BLT order and Dulmage-Mendelsohn reports on small systems worked out by hand,
// and Hopcroft-Karp against an exhaustive search over all matchings of random small graphs.
#include "solver/structure.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

namespace hcc::solver {
namespace {

using Inc = std::vector<std::vector<int>>;

// Position of the block that solves unknown v.
std::size_t block_of(const StructureResult& r, int v) {
  for (std::size_t b = 0; b < r.blocks.size(); ++b) {
    const auto& vars = r.blocks[b].variables;
    if (std::find(vars.begin(), vars.end(), v) != vars.end()) return b;
  }
  return r.blocks.size();
}

TEST(StructureTest, TriangularChainIsSolvedInDependencyOrder) {
  // e0: x2 = f(x1), e1: x1 = g(x0), e2: x0 = 1 -> order x0, x1, x2, one unknown per block.
  Inc inc{{2, 1}, {1, 0}, {0}};
  StructureResult r = analyze_structure(3, inc);
  ASSERT_TRUE(r.well_determined()) << r.describe();
  ASSERT_EQ(r.blocks.size(), 3u);
  EXPECT_EQ(r.blocks[0].variables, std::vector<int>{0});
  EXPECT_EQ(r.blocks[0].equations, std::vector<int>{2});
  EXPECT_EQ(r.blocks[1].variables, std::vector<int>{1});
  EXPECT_EQ(r.blocks[2].variables, std::vector<int>{2});
}

TEST(StructureTest, AlgebraicLoopBecomesOneBlock) {
  // e0: x0 = 1; e1, e2 couple x1 and x2 (and use x0); e3: x3 = x1 + x2.
  Inc inc{{0}, {0, 1, 2}, {1, 2}, {3, 1, 2}};
  StructureResult r = analyze_structure(4, inc);
  ASSERT_TRUE(r.well_determined()) << r.describe();
  ASSERT_EQ(r.blocks.size(), 3u);
  EXPECT_EQ(block_of(r, 0), 0u);
  EXPECT_EQ(block_of(r, 1), 1u);
  EXPECT_EQ(block_of(r, 2), 1u);
  EXPECT_EQ(block_of(r, 3), 2u);
  std::vector<int> eqs = r.blocks[1].equations;
  std::sort(eqs.begin(), eqs.end());
  EXPECT_EQ(eqs, (std::vector<int>{1, 2}));
  // Each block pairs each equation with an unknown it mentions.
  for (const Block& b : r.blocks) {
    for (std::size_t k = 0; k < b.size(); ++k) {
      const auto& row = inc[static_cast<std::size_t>(b.equations[k])];
      EXPECT_NE(std::find(row.begin(), row.end(), b.variables[k]), row.end());
    }
  }
}

TEST(StructureTest, OverDeterminedNamesEquationsAndUnknowns) {
  // e0: x0 = 1, e1: x0 + x1 = 2, e2: x1 = 5, e3: x2 = 0 -> {e0, e1, e2} over {x0, x1}; x2 fine.
  Inc inc{{0}, {0, 1}, {1}, {2}};
  StructureResult r = analyze_structure(3, inc);
  EXPECT_FALSE(r.well_determined());
  ASSERT_EQ(r.overdetermined_equations.size(), 3u);
  std::vector<int> eqs = r.overdetermined_equations;
  std::sort(eqs.begin(), eqs.end());
  EXPECT_EQ(eqs, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(r.overdetermined_variables, (std::vector<int>{0, 1}));
  EXPECT_TRUE(r.underdetermined_variables.empty());
  // The well-determined rest still gets its block.
  ASSERT_EQ(r.blocks.size(), 1u);
  EXPECT_EQ(r.blocks[0].variables, std::vector<int>{2});
  EXPECT_NE(r.describe().find("over-determined"), std::string::npos);
}

TEST(StructureTest, UnderDeterminedNamesUnknownsAndEquations) {
  // e0: x0 + x1 = 1 with nothing else for x0, x1; e1: x2 = 3.
  Inc inc{{0, 1}, {2}};
  StructureResult r = analyze_structure(3, inc);
  EXPECT_FALSE(r.well_determined());
  EXPECT_TRUE(r.overdetermined_equations.empty());
  std::vector<int> vars = r.underdetermined_variables;
  std::sort(vars.begin(), vars.end());
  EXPECT_EQ(vars, (std::vector<int>{0, 1}));
  EXPECT_EQ(r.underdetermined_equations, std::vector<int>{0});
  ASSERT_EQ(r.blocks.size(), 1u);
  EXPECT_EQ(r.blocks[0].variables, std::vector<int>{2});
}

TEST(StructureTest, StructurallySingularSquareSystemReportsBothParts) {
  // Square 3x3, but e0 and e1 mention only x0: one equation too many there, x1/x2 one short.
  Inc inc{{0}, {0}, {1, 2}};
  StructureResult r = analyze_structure(3, inc);
  EXPECT_FALSE(r.well_determined());
  std::vector<int> over = r.overdetermined_equations;
  std::sort(over.begin(), over.end());
  EXPECT_EQ(over, (std::vector<int>{0, 1}));
  EXPECT_EQ(r.overdetermined_variables, std::vector<int>{0});
  std::vector<int> under = r.underdetermined_variables;
  std::sort(under.begin(), under.end());
  EXPECT_EQ(under, (std::vector<int>{1, 2}));
  EXPECT_EQ(r.underdetermined_equations, std::vector<int>{2});
  EXPECT_TRUE(r.blocks.empty());
}

TEST(StructureTest, EquationWithoutUnknownsIsOverDetermined) {
  Inc inc{{}, {0}};
  StructureResult r = analyze_structure(1, inc);
  EXPECT_EQ(r.overdetermined_equations, std::vector<int>{0});
  EXPECT_TRUE(r.overdetermined_variables.empty());
  EXPECT_THROW(analyze_structure(1, Inc{{3}}), std::invalid_argument);
}

TEST(StructureTest, LargeChainOrdersAllBlocks) {
  // x_i = x_{i-1} + 1 for i = 1..n-1, x_0 = 0, equations listed in reverse.
  const int n = 2000;
  Inc inc;
  for (int i = n - 1; i >= 1; --i) inc.push_back({i, i - 1});
  inc.push_back({0});
  StructureResult r = analyze_structure(n, inc);
  ASSERT_TRUE(r.well_determined());
  ASSERT_EQ(r.blocks.size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(r.blocks[static_cast<std::size_t>(i)].variables, std::vector<int>{i});
  }
}

// ---- Hopcroft-Karp against brute force ----

// Every maximum matching of a small graph, by exhaustive search (equation e takes one of its
// unknowns or stays unmatched): the reference the algorithm is checked against.
std::vector<std::vector<int>> all_maximum_matchings(int nv, const Inc& adj) {
  std::vector<std::vector<int>> best;
  std::size_t best_size = 0;
  std::vector<int> mate(adj.size(), -1);
  std::vector<bool> used(static_cast<std::size_t>(nv), false);
  std::function<void(std::size_t, std::size_t)> go = [&](std::size_t e, std::size_t size) {
    if (e == adj.size()) {
      if (size > best_size) {
        best_size = size;
        best.clear();
      }
      if (size == best_size) best.push_back(mate);
      return;
    }
    go(e + 1, size);  // e unmatched
    for (int v : std::set<int>(adj[e].begin(), adj[e].end())) {
      if (used[static_cast<std::size_t>(v)]) continue;
      used[static_cast<std::size_t>(v)] = true;
      mate[e] = v;
      go(e + 1, size + 1);
      mate[e] = -1;
      used[static_cast<std::size_t>(v)] = false;
    }
  };
  go(0, 0);
  return best;
}

std::size_t matched(const std::vector<int>& mate) {
  return static_cast<std::size_t>(
      std::count_if(mate.begin(), mate.end(), [](int v) { return v >= 0; }));
}

// A random bipartite graph: ne equations, nv unknowns, each edge with probability p; some
// duplicate entries, as incidence lists may have.
Inc random_graph(std::mt19937& rng, int ne, int nv, double p) {
  std::bernoulli_distribution edge(p), dup(0.1);
  Inc adj(static_cast<std::size_t>(ne));
  for (auto& row : adj) {
    for (int v = 0; v < nv; ++v) {
      if (!edge(rng)) continue;
      row.push_back(v);
      if (dup(rng)) row.push_back(v);
    }
    std::shuffle(row.begin(), row.end(), rng);
  }
  return adj;
}

// The neighbours of a set of equations (over `adj`) or of unknowns.
std::vector<int> sorted(std::set<int> s) { return {s.begin(), s.end()}; }

TEST(HopcroftKarpTest, RandomSmallGraphsMatchTheExhaustiveSearch) {
  std::mt19937 rng(20261215);  // fixed seed: the same graphs every run
  std::uniform_int_distribution<int> size(0, 7);
  std::uniform_real_distribution<double> density(0.05, 0.6);
  for (int trial = 0; trial < 600; ++trial) {
    const int ne = size(rng), nv = size(rng);
    const Inc adj = random_graph(rng, ne, nv, density(rng));
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ": " << ne << " x " << nv);
    const std::vector<std::vector<int>> all = all_maximum_matchings(nv, adj);
    ASSERT_FALSE(all.empty());
    // A valid matching of the maximum size.
    std::vector<int> mate = hopcroft_karp(nv, adj);
    ASSERT_EQ(mate.size(), adj.size());
    std::set<int> taken;
    for (std::size_t e = 0; e < adj.size(); ++e) {
      if (mate[e] < 0) continue;
      EXPECT_NE(std::find(adj[e].begin(), adj[e].end(), mate[e]), adj[e].end());
      EXPECT_TRUE(taken.insert(mate[e]).second) << "unknown " << mate[e] << " matched twice";
    }
    EXPECT_EQ(matched(mate), matched(all[0]));
    EXPECT_EQ(hopcroft_karp(nv, adj), mate) << "not deterministic";

    // Dulmage-Mendelsohn parts from the definition: an equation is over-determined when some
    // maximum matching leaves it unmatched, an unknown under-determined likewise; the
    // over-determined unknowns are the over-determined equations' neighbours, and the
    // under-determined equations the under-determined unknowns' neighbours.
    std::set<int> over_eq, under_var, over_var, under_eq;
    for (const auto& m : all) {
      std::vector<bool> var_used(static_cast<std::size_t>(nv), false);
      for (std::size_t e = 0; e < m.size(); ++e) {
        if (m[e] < 0) {
          over_eq.insert(static_cast<int>(e));
        } else {
          var_used[static_cast<std::size_t>(m[e])] = true;
        }
      }
      for (int v = 0; v < nv; ++v) {
        if (!var_used[static_cast<std::size_t>(v)]) under_var.insert(v);
      }
    }
    for (int e : over_eq)
      over_var.insert(adj[static_cast<std::size_t>(e)].begin(),
                      adj[static_cast<std::size_t>(e)].end());
    for (std::size_t e = 0; e < adj.size(); ++e) {
      for (int v : adj[e]) {
        if (under_var.count(v)) under_eq.insert(static_cast<int>(e));
      }
    }
    const StructureResult r = analyze_structure(nv, adj);
    EXPECT_EQ(matched(r.variable_of_equation), matched(all[0]));
    EXPECT_EQ(r.overdetermined_equations, sorted(over_eq));
    EXPECT_EQ(r.overdetermined_variables, sorted(over_var));
    EXPECT_EQ(r.underdetermined_variables, sorted(under_var));
    EXPECT_EQ(r.underdetermined_equations, sorted(under_eq));
  }
}

TEST(HopcroftKarpTest, RandomSquareSystemsGetTheUniqueBlocksInAValidOrder) {
  // For a structurally regular system the blocks are unique: two equations share a block
  // when each depends on the other through the unknowns a perfect matching gives them, for
  // any perfect matching. Checked with the exhaustive search's first perfect matching and a
  // transitive closure (Floyd-Warshall), independent of the code's matching and of Tarjan.
  std::mt19937 rng(4242);
  std::uniform_int_distribution<int> size(1, 7);
  std::uniform_real_distribution<double> density(0.15, 0.5);
  int checked = 0;
  for (int trial = 0; trial < 800 && checked < 200; ++trial) {
    const int n = size(rng);
    Inc adj = random_graph(rng, n, n, density(rng));
    const auto all = all_maximum_matchings(n, adj);
    if (matched(all[0]) != static_cast<std::size_t>(n)) continue;  // singular: skip
    ++checked;
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ", n = " << n);
    const std::vector<int>& mate = all[0];
    std::vector<int> eq_of_var(static_cast<std::size_t>(n));
    for (int e = 0; e < n; ++e)
      eq_of_var[static_cast<std::size_t>(mate[static_cast<std::size_t>(e)])] = e;
    const auto un = static_cast<std::size_t>(n);
    std::vector<std::vector<bool>> reach(un, std::vector<bool>(un, false));
    for (std::size_t e = 0; e < un; ++e) {
      reach[e][e] = true;
      for (int v : adj[e])
        reach[e][static_cast<std::size_t>(eq_of_var[static_cast<std::size_t>(v)])] = true;
    }
    for (std::size_t k = 0; k < un; ++k)
      for (std::size_t i = 0; i < un; ++i)
        for (std::size_t j = 0; j < un; ++j)
          if (reach[i][k] && reach[k][j]) reach[i][j] = true;
    std::set<std::vector<int>> expected;
    for (std::size_t i = 0; i < un; ++i) {
      std::vector<int> block;
      for (std::size_t j = 0; j < un; ++j) {
        if (reach[i][j] && reach[j][i]) block.push_back(static_cast<int>(j));
      }
      expected.insert(block);
    }
    const StructureResult r = analyze_structure(n, adj);
    ASSERT_TRUE(r.well_determined()) << r.describe();
    std::set<std::vector<int>> got;
    std::vector<bool> solved(un, false);
    for (const Block& b : r.blocks) {
      std::vector<int> eqs = b.equations;
      std::sort(eqs.begin(), eqs.end());
      got.insert(eqs);
      for (int v : b.variables) solved[static_cast<std::size_t>(v)] = true;
      // A block uses only unknowns of itself and of earlier blocks.
      for (int e : b.equations) {
        for (int v : adj[static_cast<std::size_t>(e)])
          EXPECT_TRUE(solved[static_cast<std::size_t>(v)]);
      }
    }
    EXPECT_EQ(got, expected);
  }
  EXPECT_GE(checked, 100);
}

TEST(HopcroftKarpTest, OneAugmentingPathThroughALongChainCostsLinearWork) {
  // e_i mentions x_{i+1} first, then x_i; the last equation only x_{n-1}. The greedy start
  // matches e_i to x_{i+1}, leaving the last equation free with one augmenting path through
  // the whole chain (length 2n - 1): the iterative search must not overflow the stack, and
  // must find it in one phase, looking at each edge a bounded number of times.
  const int n = 200000;
  Inc adj;
  for (int i = 0; i + 1 < n; ++i) adj.push_back({i + 1, i});
  adj.push_back({n - 1});
  std::size_t edges = 0;
  for (const auto& row : adj) edges += row.size();
  MatchingStats st;
  const std::vector<int> mate = hopcroft_karp(n, adj, &st);
  for (int i = 0; i < n; ++i) ASSERT_EQ(mate[static_cast<std::size_t>(i)], i);
  EXPECT_LE(st.phases, 2u);  // one that augments, one that finds nothing more
  EXPECT_LE(st.edge_visits, 4 * edges);
}

TEST(HopcroftKarpTest, PhasesStayWithinTheSquareRootBound) {
  // Hopcroft-Karp needs at most about 2 sqrt(V) phases of O(E) each; on random sparse graphs
  // much fewer. The counters bound the work without timing anything.
  std::mt19937 rng(7);
  const int n = 20000;
  std::uniform_int_distribution<int> pick(0, n - 1);
  Inc adj(static_cast<std::size_t>(n));
  for (auto& row : adj) {
    for (int k = 0; k < 3; ++k) row.push_back(pick(rng));
  }
  std::size_t edges = 3 * static_cast<std::size_t>(n);
  MatchingStats st;
  const std::vector<int> mate = hopcroft_karp(n, adj, &st);
  const double bound = 2.0 * std::sqrt(2.0 * n) + 2.0;
  EXPECT_LE(static_cast<double>(st.phases), bound);
  EXPECT_LE(static_cast<double>(st.edge_visits), (bound + 1.0) * 2.0 * static_cast<double>(edges));
  // The result is maximum: no augmenting path is left (a breadth-first search from the free
  // equations along alternating paths reaches no free unknown).
  std::vector<int> eq_of(static_cast<std::size_t>(n), -1);
  for (std::size_t e = 0; e < mate.size(); ++e) {
    if (mate[e] >= 0) eq_of[static_cast<std::size_t>(mate[e])] = static_cast<int>(e);
  }
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  std::vector<std::size_t> queue;
  for (std::size_t e = 0; e < mate.size(); ++e) {
    if (mate[e] < 0) {
      queue.push_back(e);
      seen[e] = true;
    }
  }
  for (std::size_t h = 0; h < queue.size(); ++h) {
    for (int v : adj[queue[h]]) {
      const int m = eq_of[static_cast<std::size_t>(v)];
      ASSERT_GE(m, 0) << "an augmenting path is left";
      if (!seen[static_cast<std::size_t>(m)]) {
        seen[static_cast<std::size_t>(m)] = true;
        queue.push_back(static_cast<std::size_t>(m));
      }
    }
  }
  EXPECT_THROW(hopcroft_karp(2, Inc{{0, 2}}), std::invalid_argument);
}

}  // namespace
}  // namespace hcc::solver

// The waits-for graph of calls at an instant's fixed point (runtime/point_phase.cc,
// fire_first): a swap a <-> b, a reader c -> a, a lone d. Components with no edge out are
// {a, b} and {d}; c's component has an edge out. Checked against the definition, by hand.
TEST(StructureTest, StrongComponentsAreNumberedInReverseTopologicalOrder) {
  const std::vector<std::vector<int>> succ = {{1}, {0}, {0}, {}};
  const std::vector<int> comp = hcc::solver::strong_components(succ);
  ASSERT_EQ(comp.size(), 4u);
  EXPECT_EQ(comp[0], comp[1]);
  EXPECT_NE(comp[2], comp[0]);
  EXPECT_NE(comp[3], comp[0]);
  EXPECT_NE(comp[3], comp[2]);
  // No edge leads to a higher-numbered component: c (2) -> a (0) goes down.
  for (size_t v = 0; v < succ.size(); ++v) {
    for (int w : succ[v]) EXPECT_LE(comp[static_cast<size_t>(w)], comp[v]);
  }
  EXPECT_TRUE(hcc::solver::strong_components({}).empty());
  EXPECT_THROW(hcc::solver::strong_components(std::vector<std::vector<int>>{{5}}),
               std::invalid_argument);
}
