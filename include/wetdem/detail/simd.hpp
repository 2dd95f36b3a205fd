#pragma once
/// \file detail/simd.hpp
/// What the four-pair kernel and the laws' four-contact forms share: whether lanes exist here
/// (GCC or Clang on x86-64, unless WETDEM_NO_LANES is defined), the attribute that compiles a
/// function for AVX whatever the translation unit's flags (such functions run only after
/// cpu_has_avx() said yes; no FMA, so every lane rounds exactly as the scalar code does), and the
/// contact and force of four contacts, one lane each.

#include <atomic>

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(WETDEM_NO_LANES)
#define WETDEM_HAS_LANES 1
#include <immintrin.h>
#define WETDEM_AVX __attribute__((target("avx")))
#else
#define WETDEM_HAS_LANES 0
#endif

namespace wetdem::detail {

#if WETDEM_HAS_LANES
/// True when this processor runs AVX (asked once).
inline bool cpu_has_avx() {
  static const bool yes = __builtin_cpu_supports("avx");
  return yes;
}

/// Four 3-vectors, one per lane.
struct LaneVec {
  __m256d x, y, z;
};

/// Contact<double> of four contacts (pair contacts only: no wall flag).
struct LaneContact {
  LaneVec n, vrel;
  __m256d overlap, vn, r_i, r_j, dt;
};

/// ContactForce<double> of four contacts.
struct LaneForce {
  __m256d normal, repulsive;
  LaneVec tangential;
};

/// Lane by lane, mask ? a : b (mask lanes all ones or all zeros). Written with bitwise
/// operations, not blendv: GCC turns blendv into a comparison of the mask as integers, which AVX
/// (without AVX2) has no 256-bit instruction for, and then splits it lane by lane through
/// general registers.
WETDEM_AVX inline __m256d lane_select(__m256d mask, __m256d a, __m256d b) {
  return _mm256_or_pd(_mm256_and_pd(mask, a), _mm256_andnot_pd(mask, b));
}
#else
inline bool cpu_has_avx() {
  return false;
}
#endif

/// Whether the pair kernel may take its four-pair form (where it fits and the processor runs
/// AVX). On by default; tests turn it off to compare the two forms through whole simulations.
/// Atomic, so that flipping it while another thread evaluates is no data race (that evaluation
/// takes either form; both give the same bits).
inline std::atomic<bool>& lanes_enabled() {
  static std::atomic<bool> on{true};
  return on;
}

} // namespace wetdem::detail
