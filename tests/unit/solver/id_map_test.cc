// IdMap (solver/id_map.h) against std::unordered_map on random keys, growth included.
#include "solver/id_map.h"

#include <random>
#include <stdexcept>
#include <unordered_map>

#include <gtest/gtest.h>

namespace hcc::solver {
namespace {

TEST(IdMapTest, AgreesWithUnorderedMapOnRandomInsertsAndLookups) {
  std::mt19937 rng(5);
  for (int range : {8, 1000, 1 << 30}) {
    IdMap m;
    std::unordered_map<std::int32_t, std::int32_t> ref;
    std::uniform_int_distribution<std::int32_t> key(0, range);
    std::uniform_int_distribution<std::int32_t> value(-5, 1 << 20);
    for (int k = 0; k < 50000; ++k) {
      const std::int32_t x = key(rng), v = value(rng);
      EXPECT_EQ(m.emplace(x, v), ref.emplace(x, v).second);
      const std::int32_t y = key(rng);
      const std::int32_t* got = m.find(y);
      auto it = ref.find(y);
      ASSERT_EQ(got != nullptr, it != ref.end()) << "key " << y;
      if (got != nullptr) {
        EXPECT_EQ(*got, it->second);
      }
    }
    EXPECT_EQ(m.size(), ref.size());
    for (const auto& [x, v] : ref) EXPECT_EQ(m.at(x), v);
  }
}

TEST(IdMapTest, KeepsTheFirstValueAndRejectsBadKeys) {
  IdMap m;
  EXPECT_FALSE(m.contains(0));
  EXPECT_TRUE(m.emplace(0, 7));
  EXPECT_FALSE(m.emplace(0, 9));
  EXPECT_EQ(m.at(0), 7);
  EXPECT_THROW(m.at(1), std::out_of_range);
  EXPECT_THROW(m.emplace(-1, 0), std::invalid_argument);
  m.reserve(1000);
  for (std::int32_t k = 0; k < 1000; ++k) m.emplace(k, -k);
  for (std::int32_t k = 0; k < 1000; ++k) EXPECT_EQ(m.at(k), k == 0 ? 7 : -k);
}

}  // namespace
}  // namespace hcc::solver
