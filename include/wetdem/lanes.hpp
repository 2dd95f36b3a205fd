#pragma once
/// \file lanes.hpp
/// Lanes<T, N>: N values of T handled as one, so that a law written once as a template on its
/// scalar serves both the one-contact path (V = T) and the pair kernel that evaluates four
/// contacts at once (V = Lanes<double, 4>, detail/pair_lanes.hpp). A plain array with element-wise
/// operators: the compiler turns each operator into one SIMD instruction once inlined into the
/// kernel, and the type passes through ordinary (non-SIMD) code without any ABI concern.
///
/// A normal law joins the four-contact kernel by offering
///   template <class V> V normal_force(const V& overlap, const V& rate) const;
/// written with the operations below only (+, -, *, lane_max), and by having its touching() add
/// exactly normal_force(c.overlap, c.vn) to ContactForce::normal and ::repulsive.

#include <algorithm>

#include "config.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace wetdem {

template <class T, int N> struct Lanes {
  T v[N];

  Lanes() = default;
  /// Every lane set to a (so that T(0) and a law's parameters mix with lanes).
  WETDEM_INLINE Lanes(T a) {
    for (int l = 0; l < N; ++l)
      v[l] = a;
  }
};

#define WETDEM_LANES_OP(op)                                                                        \
  template <class T, int N>                                                                        \
  WETDEM_INLINE Lanes<T, N> operator op(const Lanes<T, N>& a, const Lanes<T, N>& b) {              \
    Lanes<T, N> r;                                                                                 \
    for (int l = 0; l < N; ++l)                                                                    \
      r.v[l] = a.v[l] op b.v[l];                                                                   \
    return r;                                                                                      \
  }                                                                                                \
  template <class T, int N> WETDEM_INLINE Lanes<T, N> operator op(T a, const Lanes<T, N>& b) {     \
    return Lanes<T, N>(a) op b;                                                                    \
  }                                                                                                \
  template <class T, int N> WETDEM_INLINE Lanes<T, N> operator op(const Lanes<T, N>& a, T b) {     \
    return a op Lanes<T, N>(b);                                                                    \
  }
WETDEM_LANES_OP(+)
WETDEM_LANES_OP(-)
WETDEM_LANES_OP(*)
WETDEM_LANES_OP(/)
#undef WETDEM_LANES_OP

template <class T, int N> WETDEM_INLINE Lanes<T, N> operator-(const Lanes<T, N>& a) {
  Lanes<T, N> r;
  for (int l = 0; l < N; ++l)
    r.v[l] = -a.v[l];
  return r;
}

/// std::max, lane by lane with its exact semantics ((a < b) ? b : a), so a clamp rounds the same
/// on both paths; for plain scalars it is std::max.
template <class T> WETDEM_INLINE T lane_max(const T& a, const T& b) {
  return std::max(a, b);
}
#if defined(__SSE2__)
/// The same for doubles, two at a time with SSE2 (every x86-64 processor has it): maxpd(b, a)
/// is (b > a) ? b : a, which is (a < b) ? b : a exactly, NaN and signed zeros included. Written
/// as the comparison, GCC 12 makes a branch per lane of it inside the four-pair kernel (the dry
/// kernel with the clamp 7 % slower).
template <int N>
WETDEM_INLINE Lanes<double, N> lane_max(const Lanes<double, N>& a, const Lanes<double, N>& b) {
  Lanes<double, N> r;
  int l = 0;
  for (; l + 2 <= N; l += 2)
    _mm_storeu_pd(r.v + l, _mm_max_pd(_mm_loadu_pd(b.v + l), _mm_loadu_pd(a.v + l)));
  if (l < N) // an odd count's last lane
    r.v[l] = lane_max(a.v[l], b.v[l]);
  return r;
}
#endif

template <class T, int N>
WETDEM_INLINE Lanes<T, N> lane_max(const Lanes<T, N>& a, const Lanes<T, N>& b) {
  Lanes<T, N> r;
  for (int l = 0; l < N; ++l)
    r.v[l] = (a.v[l] < b.v[l]) ? b.v[l] : a.v[l];
  return r;
}

} // namespace wetdem
