#pragma once
/// \file detail/pair_lanes.hpp
/// The pair kernel four pairs at a time, for models whose laws give the normal force from the
/// overlap and its rate alone (ContactModel::lanes: the dry frictionless composition) in a Box of
/// doubles. Positions with radii, velocities and forces are copied into packed records of four
/// doubles (one SIMD load each), four pairs' records are transposed into lanes, the geometry and
/// the laws run on the lanes, and the forces are transposed back and added to both particles in
/// list order. The arithmetic is that of the one-pair kernel operation for operation (AVX without
/// FMA, same order of every sum), so the results are bitwise the same as the scalar path's: the
/// choice of path never changes a simulation, on any machine or thread count.
///
/// Compiled for AVX through a function attribute (never through the user's flags) and taken only
/// when the processor reports AVX; elsewhere (other compilers, other processors, or with
/// WETDEM_NO_LANES defined) the scalar kernel runs.

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "../box.hpp"
#include "../lanes.hpp"
#include "../particles.hpp"

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(WETDEM_NO_LANES)
#define WETDEM_HAS_LANES 1
#include <immintrin.h>
#define WETDEM_AVX __attribute__((target("avx")))
#else
#define WETDEM_HAS_LANES 0
#endif

namespace wetdem::detail {

template <class Model, class = void> struct model_has_lanes : std::false_type {};
template <class Model>
struct model_has_lanes<Model, std::enable_if_t<Model::lanes>> : std::true_type {};

/// Whether the four-pair kernel serves this model, scalar and domain.
template <class Model, class T, class Domain> struct lane_kernel_fits : std::false_type {};
#if WETDEM_HAS_LANES
template <class Model>
struct lane_kernel_fits<Model, double, Box<double>> : model_has_lanes<Model> {};

/// True when this processor runs AVX (asked once).
inline bool cpu_has_avx() {
  static const bool yes = __builtin_cpu_supports("avx");
  return yes;
}

/// Four doubles on a 32-byte boundary: x, y, z and the radius, or a velocity or force and 0.
struct alignas(32) Record {
  double a[4];
};

/// Packed copies of what the lane kernel reads and writes. Keep one per scene (it only grows).
struct LaneStore {
  std::vector<Record> xr, v, f;
  Record shift[9];

  void resize(std::size_t n) {
    xr.resize(n);
    v.resize(n);
    f.resize(n);
  }
  /// Copies particles [begin, end): position and radius, velocity, and the force so far.
  void pack(const Particles<double>& p, std::size_t begin, std::size_t end) {
    for (std::size_t a = begin; a < end; ++a) {
      xr[a] = Record{{p.x[a][0], p.x[a][1], p.x[a][2], p.r[a]}};
      v[a] = Record{{p.v[a][0], p.v[a][1], p.v[a][2], 0.0}};
      f[a] = Record{{p.f[a][0], p.f[a][1], p.f[a][2], 0.0}};
    }
  }
  void unpack_force(Particles<double>& p, std::size_t a) const {
    p.f[a] = Vec3<double>(f[a].a[0], f[a].a[1], f[a].a[2]);
  }
  void set_shifts(const Box<double>& box) {
    for (int c = 0; c < 9; ++c) {
      const Vec3<double>& s = box.shift(ImageCode(c));
      shift[c] = Record{{s[0], s[1], s[2], 0.0}};
    }
  }
};

/// One scratch store per calling thread, for kernels called without one.
inline LaneStore& lane_scratch() {
  static thread_local LaneStore store;
  return store;
}

WETDEM_AVX inline void transpose4(__m256d& a, __m256d& b, __m256d& c, __m256d& d) {
  const __m256d t0 = _mm256_unpacklo_pd(a, b), t1 = _mm256_unpackhi_pd(a, b);
  const __m256d t2 = _mm256_unpacklo_pd(c, d), t3 = _mm256_unpackhi_pd(c, d);
  a = _mm256_permute2f128_pd(t0, t2, 0x20);
  b = _mm256_permute2f128_pd(t1, t3, 0x20);
  c = _mm256_permute2f128_pd(t0, t2, 0x31);
  d = _mm256_permute2f128_pd(t1, t3, 0x31);
}

WETDEM_AVX inline Lanes<double, 4> to_lanes(__m256d x) {
  Lanes<double, 4> l;
  _mm256_storeu_pd(l.v, x);
  return l;
}

/// Forces on i of pairs k .. k+3 as records (F_x, F_y, F_z, 0); past `end` the last pair is
/// repeated, so that every lane holds a real pair (its result is then not used). The same
/// operations as pair_contribution's masked path: the normal d / |d| (or +z for coincident
/// centres), overlap (r_i + r_j) - |d|, v_n = (v_i - v_j) . n, the model's normal force f, then
/// F = on (0 - f n) with on = 1 while |d|^2 < (r_i + r_j)^2.
template <bool Tail, class Model, class State>
WETDEM_AVX WETDEM_INLINE void lane_forces(const Model& model, const LaneStore& s,
                                          const PairList<State>& list, std::size_t k,
                                          std::size_t end, __m256d F[4]) {
  __m256d D[4], S[4], W[4];
  for (std::size_t l = 0; l < 4; ++l) {
    const std::size_t q = !Tail || k + l < end ? k + l : end - 1;
    const Index i = list.i[q], j = list.j[q];
    const __m256d xi = _mm256_load_pd(s.xr[i].a);
    const __m256d xj =
        _mm256_add_pd(_mm256_load_pd(s.xr[j].a), _mm256_load_pd(s.shift[list.image[q]].a));
    D[l] = _mm256_sub_pd(xj, xi);
    S[l] = _mm256_add_pd(xi, xj);
    W[l] = _mm256_sub_pd(_mm256_load_pd(s.v[i].a), _mm256_load_pd(s.v[j].a));
  }
  transpose4(D[0], D[1], D[2], D[3]);
  transpose4(W[0], W[1], W[2], W[3]);
  const __m256d act =
      _mm256_permute2f128_pd(_mm256_unpackhi_pd(S[0], S[1]), _mm256_unpackhi_pd(S[2], S[3]), 0x31);
  const __m256d d2 =
      _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(D[0], D[0]), _mm256_mul_pd(D[1], D[1])),
                    _mm256_mul_pd(D[2], D[2]));
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d on = _mm256_and_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(act, act), _CMP_LT_OQ), one);
  const __m256d dist = _mm256_sqrt_pd(d2);
  const __m256d inv = _mm256_div_pd(one, dist);
  const __m256d apart = _mm256_cmp_pd(dist, zero, _CMP_GT_OQ);
  const __m256d nx = _mm256_and_pd(apart, _mm256_mul_pd(D[0], inv));
  const __m256d ny = _mm256_and_pd(apart, _mm256_mul_pd(D[1], inv));
  const __m256d nz = _mm256_blendv_pd(one, _mm256_mul_pd(D[2], inv), apart);
  const __m256d vn = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(W[0], nx), _mm256_mul_pd(W[1], ny)),
                                   _mm256_mul_pd(W[2], nz));
  const Lanes<double, 4> fl = model.normal_force(to_lanes(_mm256_sub_pd(act, dist)), to_lanes(vn));
  const __m256d fn = _mm256_loadu_pd(fl.v);
  F[0] = _mm256_mul_pd(on, _mm256_sub_pd(zero, _mm256_mul_pd(fn, nx)));
  F[1] = _mm256_mul_pd(on, _mm256_sub_pd(zero, _mm256_mul_pd(fn, ny)));
  F[2] = _mm256_mul_pd(on, _mm256_sub_pd(zero, _mm256_mul_pd(fn, nz)));
  F[3] = zero;
  transpose4(F[0], F[1], F[2], F[3]);
}

/// Adds pair k's force F to i and subtracts it from j, or (Skipping, for flagged particles)
/// stores it for the straddling sums.
template <bool Skipping, class State>
WETDEM_AVX WETDEM_INLINE void add_lane(LaneStore& s, const PairList<State>& list, std::size_t k,
                                       __m256d F, const std::uint8_t* skip, Vec3<double>* stored) {
  const Index i = list.i[k], j = list.j[k];
  const bool si = Skipping && skip[i], sj = Skipping && skip[j];
  if (Skipping && (si || sj)) {
    alignas(32) double out[4];
    _mm256_store_pd(out, F);
    stored[k] = Vec3<double>(out[0], out[1], out[2]);
  }
  if (!si)
    _mm256_store_pd(s.f[i].a, _mm256_add_pd(_mm256_load_pd(s.f[i].a), F));
  if (!sj)
    _mm256_store_pd(s.f[j].a, _mm256_sub_pd(_mm256_load_pd(s.f[j].a), F));
}

/// Pairs [begin, end) of the list: their forces added to i and subtracted from j in list order,
/// except, when Skipping, for particles flagged in `skip`, whose pairs' forces go to `stored[k]`
/// instead (the threaded kernel's straddling particles). The model is taken by value so that its
/// parameters stay in registers (the force stores cannot alias a local).
template <bool Skipping, class Model, class State>
WETDEM_AVX void lane_pairs(const Model model, LaneStore& s, const PairList<State>& list,
                           std::size_t begin, std::size_t end, const std::uint8_t* skip,
                           Vec3<double>* stored) {
  std::size_t k = begin;
  for (; k + 4 <= end; k += 4) {
    __m256d F[4];
    lane_forces<false>(model, s, list, k, end, F);
    for (std::size_t l = 0; l < 4; ++l)
      add_lane<Skipping>(s, list, k + l, F[l], skip, stored);
  }
  if (k < end) {
    __m256d F[4];
    lane_forces<true>(model, s, list, k, end, F);
    for (std::size_t l = 0; k + l < end; ++l)
      add_lane<Skipping>(s, list, k + l, F[l], skip, stored);
  }
}
#else
inline bool cpu_has_avx() {
  return false;
}
#endif

} // namespace wetdem::detail
