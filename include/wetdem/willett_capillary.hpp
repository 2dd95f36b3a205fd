#pragma once
/// \file willett_capillary.hpp
/// Hysteretic capillary bridge force of Willett et al. (paper eqs. 1-3):
///   f_c = 2 pi r_eff sigma cos(theta) / (1 + 1.05 S* + 2.5 S*^2),   S* = S sqrt(r / V_b)   (eq. 1)
///   r_eff = 2 r_i r_j / (r_i + r_j)                                                    (eq. 2)
///   S_c = (1 + theta/2) V_b^(1/3)      (rupture distance, Lian et al.)                  (eq. 3)
/// The force is attractive along the normal. While the particles overlap (S = 0) it is the
/// constant 2 pi r_eff sigma cos(theta). Hysteresis: a bridge forms only when the surfaces touch
/// and ruptures once S > S_c; two particles approaching each other feel nothing until they touch.
///
/// A bridge of volume 0 is a dry contact: it counts as a contact, carries no force and ends as soon
/// as the surfaces part (S_c(0) = 0).
///
/// At S_c the force drops from f_c(S_c) to zero in one step (the paper). Params::taper > 0 instead
/// lets it fall linearly to zero over the last fraction `taper` of S_c,
///   f = f_c(S) (S_c - S) / (taper S_c)   for (1 - taper) S_c < S <= S_c,
/// which makes the work of pulling a bridge apart converge faster as dt shrinks (docs/accuracy.md)
/// at the price of a slightly weaker bridge near rupture.

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "contact.hpp"
#include "detail/simd.hpp"
#include "detail/validate.hpp"

WETDEM_NO_CONTRACTION_BEGIN

namespace wetdem {

/// Which radius scales the separation in S* = S sqrt(r / V_b).
enum class SeparationRadius : std::uint8_t {
  effective, ///< r = r_eff of the pair: the authors' code, default
  mean       ///< r = r_p, a fixed mean radius (the paper's text)
};

/// r_eff of a particle-wall bridge (a flat wall has infinite radius).
enum class WallBridgeRadius : std::uint8_t {
  particle, ///< r_eff = r_i: the reference card and the authors' code, default
  derjaguin ///< r_eff = 2 r_i: the limit of eq. 2 for r_j -> infinity
};

template <class T = double> class WillettCapillary {
public:
  using scalar = T;
  /// One bridge. `rupture < 0` means no bridge exists on this contact.
  struct state_type {
    T volume = T(0);   ///< V_b [m^3]
    T rupture = T(-1); ///< S_c [m]
    T scale = T(0);    ///< sqrt(r / V_b) [1/m], 0 for a dry contact
    T f_max = T(0);    ///< 2 pi r_eff sigma cos(theta) [N], 0 for a dry contact
  };

  struct Params {
    T surface_tension = T(0.01);              ///< sigma [N/m] (Table I)
    T contact_angle = T(20) * pi<T> / T(180); ///< theta [rad] (Table I: 20 deg)
    /// V_b [m^3] a new bridge receives when the surfaces touch. Scenes with a liquid-migration
    /// policy keep it 0: the policy fills the bridge from the particles' films in the same step.
    T formation_volume = T(0);
    SeparationRadius separation_radius = SeparationRadius::effective;
    T mean_radius = T(1.1e-3); ///< r_p [m], used with SeparationRadius::mean
    WallBridgeRadius wall_radius = WallBridgeRadius::particle;
    /// Fraction of S_c over which the force tapers linearly to zero before rupture; 0 (the paper)
    /// cuts it at S_c. 0 <= taper <= 1.
    T taper = T(0);
  };

  WillettCapillary() : WillettCapillary(Params{}) {}
  explicit WillettCapillary(const Params& p) : p_(p) {
    detail::require_positive("surface_tension", p.surface_tension);
    detail::require_in("contact_angle", p.contact_angle, T(0), pi<T> / T(2), "0 <= theta < pi/2");
    detail::require_non_negative("formation_volume", p.formation_volume);
    detail::require_positive("mean_radius", p.mean_radius);
    detail::require_in("taper", p.taper, T(0), std::nextafter(T(1), T(2)), "0 <= taper <= 1");
    cos_theta_ = std::cos(p.contact_angle);
    rupture_factor_ = T(1) + p.contact_angle / T(2);
  }

  const Params& params() const { return p_; }

  /// Eq. 3: S_c = (1 + theta/2) V_b^(1/3).
  T rupture_distance(T volume) const { return rupture_factor_ * std::cbrt(volume); }

  /// Eq. 2 (and its wall variant): effective radius of a bridge between radii r_i and r_j.
  T effective_radius(T r_i, T r_j, bool wall) const {
    if (wall)
      return p_.wall_radius == WallBridgeRadius::particle ? r_i : T(2) * r_i;
    return T(2) * r_i * r_j / (r_i + r_j);
  }

  /// Eq. 1 evaluated directly: the force [N] of a bridge of volume V at gap S >= 0.
  T force(T gap, T volume, T r_eff) const {
    if (!(volume > T(0)))
      return T(0);
    const T r = p_.separation_radius == SeparationRadius::effective ? r_eff : p_.mean_radius;
    const T s = std::max(gap, T(0)) * std::sqrt(r / volume);
    const T f = T(2) * pi<T> * r_eff * p_.surface_tension * cos_theta_ /
                (T(1) + T(1.05) * s + T(2.5) * s * s);
    return p_.taper > T(0) ? f * taper_factor(gap, rupture_distance(volume)) : f;
  }

  /// The taper's factor at gap S of a bridge rupturing at S_c: 1 below (1 - taper) S_c, falling
  /// linearly to 0 at S_c and staying 0 beyond; always 1 with taper = 0. (Beyond S_c a bridge no
  /// longer exists, so the contact loop never asks; force() without a taper still returns eq. 1
  /// there.)
  T taper_factor(T gap, T rupture) const {
    if (!(p_.taper > T(0)) || gap <= (T(1) - p_.taper) * rupture)
      return T(1);
    return std::clamp((rupture - gap) / (p_.taper * rupture), T(0), T(1));
  }

  /// Sets the bridge of a contact to volume V [m^3] (>= 0), e.g. from a migration policy.
  void set_volume(state_type& s, T volume, T r_i, T r_j, bool wall) const {
    detail::require_non_negative("bridge volume", volume);
    const T r_eff = effective_radius(r_i, r_j, wall);
    const T r = p_.separation_radius == SeparationRadius::effective ? r_eff : p_.mean_radius;
    s.volume = volume;
    s.rupture = rupture_distance(volume);
    const bool wet = volume > T(0);
    s.scale = wet ? std::sqrt(r / volume) : T(0);
    s.f_max = wet ? T(2) * pi<T> * r_eff * p_.surface_tension * cos_theta_ : T(0);
  }

  static bool bonded(const state_type& s) { return s.rupture >= T(0); }

  template <class Rec>
  void touching(const Contact<T>& c, state_type& s, ContactForce<T>& f, Rec& rec) const {
    if (!bonded(s)) {
      set_volume(s, p_.formation_volume, c.r_i, c.r_j, c.wall);
      rec.formed(s.volume);
    }
    f.normal -= s.f_max;
  }

  template <class Rec>
  void apart(const Contact<T>& c, state_type& s, ContactForce<T>& f, Rec& rec) const {
    if (!bonded(s))
      return;
    const T gap = c.gap();
    if (gap > s.rupture) {
      rec.ruptured(s.volume);
      s = state_type{};
      return;
    }
    const T sn = gap * s.scale;
    f.normal -= s.f_max / (T(1) + sn * (T(1.05) + T(2.5) * sn)) * taper_factor(gap, s.rupture);
  }

#if WETDEM_HAS_LANES
  /// touching() and apart() on four contacts that hold a bridge and neither form nor rupture one
  /// now; lanes_need_scalar() names the others (events are recorded on the one-pair path).
  struct lane_state {
    __m256d rupture, scale, f_max;
  };
  WETDEM_AVX static void load_lanes(lane_state& ls, const state_type& a, const state_type& b,
                                    const state_type& c, const state_type& d) {
    ls.rupture = _mm256_setr_pd(a.rupture, b.rupture, c.rupture, d.rupture);
    ls.scale = _mm256_setr_pd(a.scale, b.scale, c.scale, d.scale);
    ls.f_max = _mm256_setr_pd(a.f_max, b.f_max, c.f_max, d.f_max);
  }
  /// Held bridges do not change in the lanes: nothing to write back.
  static void store_lanes(const lane_state&, state_type* const[4], int) {}
  /// Lanes that form a bridge (touching without one) or rupture it (beyond S_c), and, with a
  /// taper, every bridge across a gap.
  WETDEM_AVX __m256d lanes_need_scalar(const detail::LaneContact& c, const lane_state& ls,
                                       __m256d touch) const {
    const __m256d rupture = ls.rupture;
    const __m256d bonded = _mm256_cmp_pd(rupture, _mm256_setzero_pd(), _CMP_GE_OQ);
    const __m256d gap = _mm256_xor_pd(c.overlap, _mm256_set1_pd(-0.0));
    const __m256d beyond = p_.taper > T(0) ? _mm256_castsi256_pd(_mm256_set1_epi64x(-1))
                                           : _mm256_cmp_pd(gap, rupture, _CMP_GT_OQ);
    return _mm256_or_pd(_mm256_andnot_pd(bonded, touch),
                        _mm256_andnot_pd(touch, _mm256_and_pd(bonded, beyond)));
  }
  WETDEM_AVX void lanes(const detail::LaneContact& c, lane_state& ls, detail::LaneForce& f,
                        __m256d touch) const {
    const __m256d one = _mm256_set1_pd(1.0), f_max = ls.f_max;
    const __m256d bonded = _mm256_cmp_pd(ls.rupture, _mm256_setzero_pd(), _CMP_GE_OQ);
    __m256d pull = f_max;
    // Bridges across a gap are few (the pair list puts touching pairs together): the division
    // only where there is one.
    if (_mm256_movemask_pd(_mm256_andnot_pd(touch, bonded)) != 0) {
      const __m256d sn = _mm256_mul_pd(_mm256_xor_pd(c.overlap, _mm256_set1_pd(-0.0)), ls.scale);
      const __m256d across = _mm256_mul_pd(
          _mm256_div_pd(
              f_max,
              _mm256_add_pd(
                  one, _mm256_mul_pd(sn, _mm256_add_pd(_mm256_set1_pd(1.05),
                                                       _mm256_mul_pd(_mm256_set1_pd(2.5), sn))))),
          one);
      pull = detail::lane_select(touch, f_max, across);
    }
    f.normal = detail::lane_select(bonded, _mm256_sub_pd(f.normal, pull), f.normal);
  }
#endif
#if WETDEM_HAS_LANES512
  /// The same on eight contacts (the eight-pair kernel), operation for operation.
  struct lane_state8 {
    detail::Lane8 rupture, scale, f_max;
  };
  // The bridges as records of four doubles, one load each and a transpose.
  WETDEM_AVX512 static void load_lanes8(lane_state8& ls, const state_type* const s[8]) {
    static_assert(sizeof(state_type) == 4 * sizeof(double) && offsetof(state_type, volume) == 0 &&
                      offsetof(state_type, rupture) == sizeof(double) &&
                      offsetof(state_type, scale) == 2 * sizeof(double) &&
                      offsetof(state_type, f_max) == 3 * sizeof(double),
                  "a bridge is a record of four doubles");
    const double* rec[8];
    for (int l = 0; l < 8; ++l)
      rec[l] = &s[l]->volume;
    detail::Lane8 r[4];
    detail::lanes_from_records(rec, r);
    ls = {r[1], r[2], r[3]};
  }
  static void store_lanes8(const lane_state8&, state_type* const[8], int) {}
  /// bonded() lane by lane (rupture >= 0, false for NaN as in the scalar test).
  WETDEM_AVX512 static detail::Mask8 bonded_lanes8(const lane_state8& ls) {
    return detail::lanes_at_least(ls.rupture, detail::lane8(0.0));
  }
  WETDEM_AVX512 detail::Mask8 lanes_need_scalar8(const detail::LaneContact8& c,
                                                 const lane_state8& ls, detail::Mask8 touch) const {
    const detail::Mask8 bonded = bonded_lanes8(ls);
    const detail::Mask8 beyond =
        p_.taper > T(0) ? detail::Mask8(0xFF) : detail::lanes_greater(-c.overlap, ls.rupture);
    return detail::Mask8((~bonded & touch) | (~touch & bonded & beyond));
  }
  WETDEM_AVX512 void lanes8(const detail::LaneContact8& c, lane_state8& ls, detail::LaneForce8& f,
                            detail::Mask8 touch) const {
    using detail::Lane8;
    const Lane8 one = detail::lane8(1.0), f_max = ls.f_max;
    const detail::Mask8 bonded = bonded_lanes8(ls);
    Lane8 pull = f_max;
    if ((~touch & bonded) != 0) {
      const Lane8 sn = -c.overlap * ls.scale;
      const Lane8 across =
          (f_max / (one + sn * (detail::lane8(1.05) + detail::lane8(2.5) * sn))) * one;
      pull = detail::lane_select(touch, f_max, across);
    }
    f.normal = detail::lane_select(bonded, f.normal - pull, f.normal);
  }
#endif

private:
  Params p_;
  T cos_theta_ = T(1);
  T rupture_factor_ = T(1);
};

} // namespace wetdem

WETDEM_NO_CONTRACTION_END
