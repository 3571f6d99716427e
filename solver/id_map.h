// A map from node indices (non-negative int32) to int32 values, for the memos of passes over
// an expression graph (derivatives, tape registers, rebuilt nodes).
//
// Design: open addressing with linear probing in one array of (key, value) pairs, at most
// half full, so an insert or a look-up is one probe in the common case and no allocation
// per entry. std::unordered_map, used before, allocates a node per entry: setting up a model
// of 100,000 unknowns made millions of them (one memo per Jacobian column and slot kind).
// Keys must be >= 0 (-1 marks an empty slot); there is no erase.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

namespace hcc::solver {

class IdMap {
 public:
  /// The value of `key`, or nullptr.
  const std::int32_t* find(std::int32_t key) const {
    if (slots_.empty()) return nullptr;
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t at = position(key, mask);; at = (at + 1) & mask) {
      const auto& s = slots_[at];
      if (s.first == key) return &s.second;
      if (s.first == kEmpty) return nullptr;
    }
  }
  bool contains(std::int32_t key) const { return find(key) != nullptr; }
  /// The value of `key`; throws std::out_of_range when absent (as std::map::at).
  std::int32_t at(std::int32_t key) const {
    const std::int32_t* v = find(key);
    if (v == nullptr) throw std::out_of_range("IdMap::at: no such key");
    return *v;
  }
  /// Inserts key -> value unless key is present; true when inserted.
  bool emplace(std::int32_t key, std::int32_t value) {
    if (key < 0) throw std::invalid_argument("IdMap: negative key");
    if ((size_ + 1) * 2 > slots_.size()) grow();
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t at = position(key, mask);; at = (at + 1) & mask) {
      auto& s = slots_[at];
      if (s.first == key) return false;
      if (s.first == kEmpty) {
        s = {key, value};
        ++size_;
        return true;
      }
    }
  }
  std::size_t size() const { return size_; }
  /// Room for `n` entries without growing.
  void reserve(std::size_t n) {
    while (slots_.size() < 2 * n + 2) grow();
  }

 private:
  static constexpr std::int32_t kEmpty = -1;
  static constexpr std::size_t kFirstSlots = 16;
  static std::size_t position(std::int32_t key, std::size_t mask) {
    // Fibonacci hashing: consecutive node indices spread over the table.
    const std::uint64_t k = static_cast<std::uint32_t>(key);
    return static_cast<std::size_t>((k * 0x9e3779b97f4a7c15ull) >> 20) & mask;
  }
  void grow() {
    std::vector<std::pair<std::int32_t, std::int32_t>> old(
        slots_.empty() ? kFirstSlots : 2 * slots_.size(), {kEmpty, 0});
    old.swap(slots_);
    const std::size_t mask = slots_.size() - 1;
    for (const auto& s : old) {
      if (s.first == kEmpty) continue;
      std::size_t at = position(s.first, mask);
      while (slots_[at].first != kEmpty) at = (at + 1) & mask;
      slots_[at] = s;
    }
  }

  std::vector<std::pair<std::int32_t, std::int32_t>> slots_;
  std::size_t size_ = 0;
};

}  // namespace hcc::solver
