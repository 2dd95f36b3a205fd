#pragma once
/// \file detail/simd.hpp
/// What the four-pair kernel and the laws' four-contact forms share: whether lanes exist here
/// (GCC or Clang on x86-64, unless WETDEM_NO_LANES is defined), the attribute that compiles a
/// function for AVX whatever the translation unit's flags (such functions run only after
/// cpu_has_avx() said yes; no FMA, so every lane rounds exactly as the scalar code does), and the
/// contact and force of four contacts, one lane each.

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "../lanes.hpp"

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(WETDEM_NO_LANES)
#define WETDEM_HAS_LANES 1
#include <immintrin.h>
#define WETDEM_AVX __attribute__((target("avx")))
#else
#define WETDEM_HAS_LANES 0
#endif

// The eight-pair kernel in AVX-512 registers, unless WETDEM_NO_LANES512 is defined. AVX-512F
// implies FMA, and a fused a * b + c rounds once where the scalar code rounds twice, so the
// functions compiled for it must not contract: GCC's `optimize` attribute says so per function;
// Clang (which contracts within an expression by default) takes a pragma instead, and the headers
// that hold such functions put their code between WETDEM_NO_CONTRACTION_BEGIN and _END, which
// restore the includer's setting after them.
// (Clang before 11 has no float_control to restore the includer's setting: the four-pair kernel.)
#if WETDEM_HAS_LANES && !defined(WETDEM_NO_LANES512) &&                                            \
    (!defined(__clang__) || __clang_major__ >= 11)
#define WETDEM_HAS_LANES512 1
#if defined(__clang__)
#define WETDEM_AVX512 __attribute__((target("avx512f")))
// A lambda inside such a function that takes or makes vectors or calls intrinsics: Clang
// compiles it for the translation unit's target unless told (GCC gives it the function's).
#define WETDEM_AVX512_LAMBDA __attribute__((target("avx512f")))
#define WETDEM_NO_CONTRACTION_BEGIN _Pragma("float_control(push)") _Pragma("clang fp contract(off)")
#define WETDEM_NO_CONTRACTION_END _Pragma("float_control(pop)")
#else
#define WETDEM_AVX512 __attribute__((target("avx512f"), optimize("fp-contract=off")))
#define WETDEM_AVX512_LAMBDA
#endif
#else
#define WETDEM_HAS_LANES512 0
#endif
#ifndef WETDEM_NO_CONTRACTION_BEGIN
#define WETDEM_NO_CONTRACTION_BEGIN
#define WETDEM_NO_CONTRACTION_END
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

#if WETDEM_HAS_LANES512
WETDEM_NO_CONTRACTION_BEGIN
/// True when this processor (and its operating system) runs AVX-512F (asked once).
inline bool cpu_has_avx512() {
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
}

/// Eight doubles, one per lane, with + - * / and comparisons as the compilers' vector operators
/// (the same type as __m512d without its aliasing attribute, so that it may be a template
/// argument).
typedef double Lane8 __attribute__((vector_size(64)));
/// A mask of eight lanes, bit l for lane l (an AVX-512 mask register).
using Mask8 = __mmask8;

struct LaneVec8 {
  Lane8 x, y, z;
};
/// LaneContact of eight contacts.
struct LaneContact8 {
  LaneVec8 n, vrel;
  Lane8 overlap, vn, r_i, r_j, dt;
};
/// LaneForce of eight contacts.
struct LaneForce8 {
  Lane8 normal, repulsive;
  LaneVec8 tangential;
};

/// Lane by lane, mask ? a : b.
WETDEM_AVX512 inline Lane8 lane_select(Mask8 mask, Lane8 a, Lane8 b) {
  return _mm512_mask_blend_pd(mask, b, a);
}
/// Every lane set to a.
WETDEM_AVX512 inline Lane8 lane8(double a) {
  return _mm512_set1_pd(a);
}
/// Lanes of a < b, a > b and a >= b (ordered: false where either is NaN).
WETDEM_AVX512 inline Mask8 lanes_less(Lane8 a, Lane8 b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_LT_OQ);
}
WETDEM_AVX512 inline Mask8 lanes_greater(Lane8 a, Lane8 b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ);
}
WETDEM_AVX512 inline Mask8 lanes_at_least(Lane8 a, Lane8 b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_GE_OQ);
}
// The masked forms below (all lanes set) are the plain instructions; GCC 12's unmasked
// intrinsics pass an undefined operand that warns under -Wall (-Wmaybe-uninitialized).
/// sqrt lane by lane.
WETDEM_AVX512 inline Lane8 lane_sqrt(Lane8 a) {
  return _mm512_mask_sqrt_pd(a, Mask8(0xFF), a);
}
/// (0 > a) ? 0 : a, as maxpd(0, a) in the four-pair forms.
WETDEM_AVX512 inline Lane8 lane_max0(Lane8 a) {
  return _mm512_mask_max_pd(a, Mask8(0xFF), _mm512_setzero_pd(), a);
}
/// The low and the high four lanes (GCC 12's _mm512_castpd512_pd256 is an extract that warns).
WETDEM_AVX512 inline __m256d low_half(Lane8 a) {
  return _mm512_mask_extractf64x4_pd(_mm256_setzero_pd(), Mask8(0xF), a, 0);
}
WETDEM_AVX512 inline __m256d high_half(Lane8 a) {
  return _mm512_mask_extractf64x4_pd(_mm256_setzero_pd(), Mask8(0xF), a, 1);
}
/// Lane l set to get(l), for l = 0 .. 7.
template <class Get> WETDEM_AVX512 WETDEM_INLINE Lane8 lanes_from(const Get& get) {
  return Lane8{get(0), get(1), get(2), get(3), get(4), get(5), get(6), get(7)};
}
/// Register t of a block holds the records of pairs lo8[t] (low half) and hi8[t] (high half):
/// the order in which transpose8 puts pair l into lane l.
inline constexpr std::size_t lo8[4] = {0, 1, 4, 5}, hi8[4] = {2, 3, 6, 7};

/// Two records as one register: low in the low half, high in the high.
WETDEM_AVX512 WETDEM_INLINE Lane8 join(__m256d low, __m256d high) {
  return _mm512_mask_broadcast_f64x4(_mm512_castpd256_pd512(low), Mask8(0xF0), high);
}
/// Elements of a (0-7) and b (8-15) by the indices I. The permutes are written this way, not
/// with the unpack and shuffle intrinsics, whose GCC 12 forms warn under -Wall
/// (-Wmaybe-uninitialized on their undefined pass-through operand); the compilers pick the same
/// instructions.
template <int... I> struct Pick8 {};
template <int... I> WETDEM_AVX512 WETDEM_INLINE Lane8 pick(Lane8 a, Lane8 b, Pick8<I...>) {
#if defined(__clang__)
  return __builtin_shufflevector(a, b, I...);
#else
  typedef long long Index8 __attribute__((vector_size(64)));
  return __builtin_shuffle(a, b, Index8{I...});
#endif
}
inline constexpr Pick8<0, 8, 2, 10, 4, 12, 6, 14> unpack_lo{};
inline constexpr Pick8<1, 9, 3, 11, 5, 13, 7, 15> unpack_hi{};
inline constexpr Pick8<0, 1, 4, 5, 8, 9, 12, 13> even_pairs{};
inline constexpr Pick8<2, 3, 6, 7, 10, 11, 14, 15> odd_pairs{};
/// Four registers of two records each (as lo8/hi8) into lanes: element e of pair l to lane l of
/// r[e].
WETDEM_AVX512 WETDEM_INLINE void transpose8(Lane8 r[4]) {
  const Lane8 lo01 = pick(r[0], r[1], unpack_lo), hi01 = pick(r[0], r[1], unpack_hi);
  const Lane8 lo23 = pick(r[2], r[3], unpack_lo), hi23 = pick(r[2], r[3], unpack_hi);
  r[0] = pick(lo01, lo23, even_pairs);
  r[1] = pick(hi01, hi23, even_pairs);
  r[2] = pick(lo01, lo23, odd_pairs);
  r[3] = pick(hi01, hi23, odd_pairs);
}
/// The inverse of transpose8.
WETDEM_AVX512 WETDEM_INLINE void untranspose8(Lane8 r[4]) {
  constexpr Pick8<0, 1, 8, 9, 2, 3, 10, 11> first{};
  constexpr Pick8<4, 5, 12, 13, 6, 7, 14, 15> second{};
  const Lane8 lo01 = pick(r[0], r[2], first), lo23 = pick(r[0], r[2], second);
  const Lane8 hi01 = pick(r[1], r[3], first), hi23 = pick(r[1], r[3], second);
  r[0] = pick(lo01, hi01, unpack_lo);
  r[1] = pick(lo01, hi01, unpack_hi);
  r[2] = pick(lo23, hi23, unpack_lo);
  r[3] = pick(lo23, hi23, unpack_hi);
}
/// Four doubles before p, as an address only: a masked access there with elements 4 .. 7 set
/// touches p[0 .. 3] alone (the computation goes through integers, since p may be an
/// allocation's first element).
template <class P> inline P* half_back(P* p) {
  return reinterpret_cast<P*>(reinterpret_cast<std::uintptr_t>(p) - 4 * sizeof(double));
}
/// The four doubles at each rec[l] as lanes (element e of rec[l] to lane l of r[e]): a load per
/// record and a transpose instead of a load per element. For a record of three doubles r[3] is
/// whatever follows each record, which must be readable and not written meanwhile: in the
/// eight-pair kernel a law's state is followed by the rest of its contact's state or by the next
/// slot's, since lane_pairs_tangential8 leaves each range's last block to the four-pair kernel.
WETDEM_AVX512 WETDEM_INLINE void lanes_from_records(const double* const rec[8], Lane8 r[4]) {
  for (std::size_t t = 0; t < 4; ++t)
    r[t] = join(_mm256_loadu_pd(rec[lo8[t]]), _mm256_loadu_pd(rec[hi8[t]]));
  transpose8(r);
}
/// Lanes r[0 .. 2] into the first three elements of the records rec[l] of the lanes set in
/// `mask` (the inverse of lanes_from_records on records of three; r is overwritten, r[3] is not
/// stored; masked stores write nothing past a record).
WETDEM_AVX512 WETDEM_INLINE void lanes_to_records3(Lane8 r[4], double* const rec[8], int mask) {
  untranspose8(r);
  for (std::size_t t = 0; t < 4; ++t) {
    if (mask & (1 << lo8[t]))
      _mm512_mask_storeu_pd(rec[lo8[t]], Mask8(0x07), r[t]);
    if (mask & (1 << hi8[t]))
      _mm512_mask_storeu_pd(half_back(rec[hi8[t]]), Mask8(0x70), r[t]);
  }
}
/// Eight lanes as the number type of a law's template form (lanes.hpp: +, -, *, / and
/// lane_max, with doubles mixed in): Lanes<double, 8> whose operators are one vector operation
/// each, through the compilers' vector type. Clang compiled the element loops of
/// Lanes<double, 8> into 128-bit pieces with horizontal adds (its dry kernel 5.04 ns per contact;
/// 3.87 with this type, GCC's 4.13 in the same minutes); GCC gives both forms the same
/// arithmetic. Plain functions on a plain array (no vector crosses a call), so that a law's
/// template, compiled for the translation unit's target, may call them; they become AVX-512
/// instructions once inlined into the kernel.
struct LaneNumber8 {
  double v[8];
  LaneNumber8() = default;
  WETDEM_INLINE LaneNumber8(double a) {
    for (double& e : v)
      e = a;
  }
};
/// f(x, y) on the lanes of a and b as vectors, x holding the result (vectors by reference only).
template <class F>
WETDEM_INLINE LaneNumber8 lanewise(const LaneNumber8& a, const LaneNumber8& b, const F& f) {
  Lane8 x, y;
  __builtin_memcpy(&x, a.v, sizeof x);
  __builtin_memcpy(&y, b.v, sizeof y);
  f(x, y);
  LaneNumber8 r;
  __builtin_memcpy(r.v, &x, sizeof x);
  return r;
}
#define WETDEM_LANE_NUMBER8_OP(op)                                                                 \
  WETDEM_INLINE LaneNumber8 operator op(const LaneNumber8& a, const LaneNumber8& b) {              \
    return lanewise(a, b, [](Lane8& x, const Lane8& y) { x = x op y; });                           \
  }                                                                                                \
  WETDEM_INLINE LaneNumber8 operator op(double a, const LaneNumber8& b) {                          \
    return LaneNumber8(a) op b;                                                                    \
  }                                                                                                \
  WETDEM_INLINE LaneNumber8 operator op(const LaneNumber8& a, double b) {                          \
    return a op LaneNumber8(b);                                                                    \
  }
WETDEM_LANE_NUMBER8_OP(+)
WETDEM_LANE_NUMBER8_OP(-)
WETDEM_LANE_NUMBER8_OP(*)
WETDEM_LANE_NUMBER8_OP(/)
#undef WETDEM_LANE_NUMBER8_OP
WETDEM_INLINE LaneNumber8 operator-(const LaneNumber8& a) {
  return lanewise(a, a, [](Lane8& x, const Lane8&) { x = -x; });
}
/// (a < b) ? b : a lane by lane, as lane_max.
WETDEM_INLINE LaneNumber8 lane_max(const LaneNumber8& a, const LaneNumber8& b) {
  return lanewise(a, b, [](Lane8& x, const Lane8& y) { x = x < y ? y : x; });
}
/// A law's (or model's) normal_force on eight lanes, through its template form.
template <class Law>
WETDEM_AVX512 WETDEM_INLINE Lane8 normal_force8(const Law& law, Lane8 overlap, Lane8 rate) {
  LaneNumber8 a, b;
  _mm512_storeu_pd(a.v, overlap);
  _mm512_storeu_pd(b.v, rate);
  return _mm512_loadu_pd(law.normal_force(a, b).v);
}
WETDEM_NO_CONTRACTION_END
#endif

/// Whether the pair kernel may take its eight-pair form, and the neighbour search its eight-slot
/// distance test, where the processor runs AVX-512 (on by default; tests turn it off to compare
/// them with the four-pair kernel and the compiler's two-slot loop).
inline std::atomic<bool>& wide_lanes_enabled() {
  static std::atomic<bool> on{true};
  return on;
}

#if WETDEM_HAS_LANES512
/// Whether an eight-lane form may run here and now: the processor runs AVX-512 and they are on.
inline bool wide_lanes_usable() {
  return cpu_has_avx512() && wide_lanes_enabled();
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
