#pragma once
// A seeded random permutation of storage slots, for runs that shuffle particle storage (the
// storage-order tests, the shuffled-bed benchmarks). Fisher-Yates on mt19937_64 written out, so
// the permutation is the same with every standard library (std::shuffle's is not specified).

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include <wetdem/particles.hpp>

namespace wetdem_bench {

/// Slot k of the result names the old slot that moves to k.
inline std::vector<wetdem::Index> random_order(std::size_t n, std::uint64_t seed) {
  std::vector<wetdem::Index> order(n);
  for (std::size_t k = 0; k < n; ++k)
    order[k] = wetdem::Index(k);
  std::mt19937_64 rng(seed);
  for (std::size_t k = n; k > 1; --k)
    std::swap(order[k - 1], order[std::size_t(rng() % k)]);
  return order;
}

} // namespace wetdem_bench
