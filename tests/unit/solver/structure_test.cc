// Matching, BLT order and Dulmage-Mendelsohn reports on small systems worked out by hand.
#include "solver/structure.h"

#include <algorithm>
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

}  // namespace
}  // namespace hcc::solver
