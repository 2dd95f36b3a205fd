#pragma once
/// \file detail/parallel.hpp
/// The little wetdem needs of OpenMP. Without OpenMP (no -fopenmp) every loop runs on the calling
/// thread and the thread count is ignored; results are the same either way, since no loop's
/// result depends on how its iterations are split.

#include <cstddef>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

/// Splits the loop that follows over `nt` threads in fixed contiguous shares (nothing without
/// OpenMP, and nothing when nt is 1).
#ifdef _OPENMP
#define WETDEM_PRAGMA(x) _Pragma(#x)
#define WETDEM_PARALLEL_FOR(nt)                                                                    \
  WETDEM_PRAGMA(omp parallel for num_threads(nt) schedule(static) if (nt > 1))
#else
#define WETDEM_PARALLEL_FOR(nt)
#endif

namespace wetdem::detail {

/// Threads a parallel region uses for a request: at least 1; always 1 without OpenMP.
inline int usable_threads(int requested) {
#ifdef _OPENMP
  return requested < 1 ? 1 : requested;
#else
  (void)requested;
  return 1;
#endif
}

inline int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// Contiguous share [begin, end) of n items for thread t of `threads`.
struct Share {
  std::size_t begin, end;
};
inline Share share(std::size_t n, int t, int threads) {
  return {n * std::size_t(t) / std::size_t(threads), n * std::size_t(t + 1) / std::size_t(threads)};
}

/// Bounds of the shares of n items for `threads` threads: share t is [bounds[t], bounds[t + 1]).
inline std::vector<std::size_t> even_shares(std::size_t n, int threads) {
  std::vector<std::size_t> bounds(std::size_t(threads) + 1);
  for (int t = 0; t < threads; ++t)
    bounds[std::size_t(t)] = share(n, t, threads).begin;
  bounds[std::size_t(threads)] = n;
  return bounds;
}

} // namespace wetdem::detail
