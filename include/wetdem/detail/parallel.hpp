#pragma once
/// \file detail/parallel.hpp
/// The little wetdem needs of OpenMP. Without OpenMP (no -fopenmp) every loop runs on the calling
/// thread and the thread count is ignored; results are the same either way, since no loop's
/// result depends on how its iterations are split.

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <thread>
#include <vector>

#include "../config.hpp"

#ifdef _OPENMP
#include <omp.h>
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

/// Threads in the current parallel region (1 outside one).
inline int team_size() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

/// The shares the calling thread takes in a parallel region for nt shares: t = its index, then
/// t + team size, ... (one, unless the team is smaller than nt).
template <class F> void each_share(int nt, const F& f) {
  for (int t = thread_index(); t < nt; t += team_size())
    f(t);
}

/// Contiguous share [begin, end) of n items for thread t of `threads`.
struct Share {
  std::size_t begin, end;
};
inline Share share(std::size_t n, int t, int threads) {
  return {n * std::size_t(t) / std::size_t(threads), n * std::size_t(t + 1) / std::size_t(threads)};
}

/// f(begin, end) for each of nt contiguous shares of [0, n), in a team of nt threads (OpenMP;
/// a smaller team, in a nested region say, takes several shares per thread); on the
/// calling thread, without a parallel region, when nt is 1: a region costs about 1.4 us with
/// libgomp even when its if clause keeps it to one thread, and a step has several (a third of
/// a two-sphere scene's step). Only for loops whose result does not depend on the split.
template <class F> void for_shares(std::size_t n, int nt, const F& f) {
  if (nt <= 1) {
    f(std::size_t(0), n);
    return;
  }
#ifdef _OPENMP
#pragma omp parallel for num_threads(nt) schedule(static)
#endif
  for (int t = 0; t < nt; ++t) {
    const Share mine = share(n, t, nt);
    f(mine.begin, mine.end);
  }
}

/// PREFETCHW (x86-64) needs its target named to be emitted; processors without it run it as a
/// no-op.
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define WETDEM_PREFETCHW __attribute__((target("prfchw")))
#else
#define WETDEM_PREFETCHW
#endif

/// Asks for the cache lines of items [first, first + n) with intent to write.
template <class A>
WETDEM_INLINE WETDEM_PREFETCHW void prefetch_for_write(const A* first, std::size_t n) {
#if defined(__GNUC__) || defined(__clang__)
  const char* const bytes = reinterpret_cast<const char*>(first);
  for (std::size_t b = 0; b < n * sizeof(A); b += 64)
    __builtin_prefetch(bytes + b, 1, 3);
#else
  (void)first, (void)n;
#endif
}

/// body(k) for k in [begin, end) of a pass that writes the arrays `out`, in blocks of 8, each
/// block first asking for the lines of the items 24 ahead (inside the range) with intent to
/// write. On two threads a pass finds lines the other thread read in the step (the halo it
/// copied for its pairs) shared with that core, and each first store to one waited for the
/// other core to drop its copy, one line after another: the integrator's first half took 23-24
/// us per thread for 5,000 spheres, as long as one thread's for 10,000, and 17-18 with this.
/// Inlined into its caller, which must be WETDEM_PREFETCHW too, so that the arrays the body
/// reads stay in registers (a call receives them by reference, and every store might change
/// them).
template <class Body, class... Out>
WETDEM_INLINE WETDEM_PREFETCHW void writing_pass(std::size_t begin, std::size_t end,
                                                 const Body& body, Out*... out) {
  constexpr std::size_t block = 8, ahead = 24;
  std::size_t k = begin;
  for (; k + ahead + block <= end; k += block) {
    (prefetch_for_write(out + k + ahead, block), ...);
    for (std::size_t q = k; q < k + block; ++q)
      body(q);
  }
  for (; k < end; ++k)
    body(k);
}

/// A pause in a spin-wait loop (lets the core's sibling hardware thread run, and saves power).
inline void cpu_relax() {
#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
  __builtin_ia32_pause();
#elif (defined(__GNUC__) || defined(__clang__)) && defined(__aarch64__)
  __asm__ __volatile__("yield");
#else
  std::this_thread::yield();
#endif
}

/// Seconds on a steady clock (for timing threads' shares).
inline double wall_seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

/// Contiguous shares of a list for nt threads, sized by how fast each thread went through its
/// shares, so that threads on cores of unequal speed (a vCPU shared with another tenant, a
/// slower core of a hybrid processor) finish together. Only for work whose result does not
/// depend on where shares end (the threaded pair kernel: every sum runs in list order).
/// A thread's speed is its best (items per second) over a window of calls: a call that lost its
/// core for a while (preempted, an interrupt) is slow for reasons the next one will not share,
/// and moves nothing. New bounds (whose set-up costs a pass over the particles) come at most
/// once per window.
class ShareBalance {
public:
  static constexpr int window = 16;

  /// Sizes the state for nt threads (even shares when the count changes); before record().
  void prepare(int nt) {
    if (fraction_.size() != std::size_t(nt)) {
      fraction_.assign(std::size_t(nt), 1.0 / nt);
      speed_.assign(std::size_t(nt), 0.0);
      calls_ = 0;
      pending_ = false;
    }
  }
  /// Bounds of the shares of n items: share t is [b[t], b[t + 1]); even until measured.
  std::vector<std::size_t> bounds(std::size_t n, int nt) {
    prepare(nt);
    std::vector<std::size_t> b(std::size_t(nt) + 1, n);
    double before = 0;
    for (std::size_t t = 0; t < std::size_t(nt); ++t) {
      b[t] = std::min(n, std::size_t(before * double(n) + 0.5));
      before += fraction_[t];
    }
    b[0] = 0;
    pending_ = false;
    return b;
  }
  /// Thread t took `seconds` for `items` items in this call (each thread writes its own entry).
  /// The items are the share it ran, whoever set its bounds (a split set by hand included).
  void record(int t, double seconds, std::size_t items) {
    if (seconds > 0 && items > 0)
      speed_[std::size_t(t)] = std::max(speed_[std::size_t(t)], double(items) / seconds);
  }
  /// After every thread recorded, once per window: where the times the shares would take at
  /// the measured speeds differ by more than `tolerance` of their mean, moves each share
  /// halfway toward its thread's part of the summed speed, and asks for new bounds (pending()).
  void update(double tolerance = 0.05) {
    if (++calls_ < window)
      return;
    calls_ = 0;
    const std::vector<double> speed = speed_;
    std::fill(speed_.begin(), speed_.end(), 0.0);
    double mean = 0, total = 0;
    std::vector<double> time(speed.size());
    for (std::size_t t = 0; t < speed.size(); ++t) {
      if (!(speed[t] > 0))
        return; // a thread without work all window: nothing to go by
      time[t] = fraction_[t] / speed[t];
      mean += time[t] / double(speed.size());
      total += speed[t];
    }
    ++windows_;
    const auto [lo, hi] = std::minmax_element(time.begin(), time.end());
    if (*hi - *lo <= tolerance * mean)
      return;
    // A thread slow for many windows keeps a tenth of an even share (renormalised below), so
    // that its speed is still measured on real work when it recovers.
    const double least = 0.1 / double(fraction_.size());
    double sum = 0;
    for (std::size_t t = 0; t < fraction_.size(); ++t) {
      fraction_[t] = std::max(least, 0.5 * (fraction_[t] + speed[t] / total));
      sum += fraction_[t];
    }
    for (double& f : fraction_)
      f /= sum;
    pending_ = true;
  }
  /// Whether update() moved the shares since the last bounds().
  bool pending() const { return pending_; }
  /// Each thread's share of the list (sums to 1).
  const std::vector<double>& fractions() const { return fraction_; }
  /// Windows of calls in which every thread was measured, so far.
  std::size_t windows() const { return windows_; }

private:
  std::vector<double> fraction_, speed_;
  std::size_t windows_ = 0;
  int calls_ = 0;
  bool pending_ = false;
};

} // namespace wetdem::detail
