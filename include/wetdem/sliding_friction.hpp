#pragma once
/// \file sliding_friction.hpp
/// Tangential contact: linear spring with history plus dashpot, capped by Coulomb's law
/// |f_t| <= mu f_n. The paper is silent on the tangential model (it gives only mu_p, Table I);
/// this is the form the authors' code uses, with k_t = 2/7 k and gamma_t = 2/7 gamma_n by default.
///
/// Per contact it stores the tangential spring elongation xi. Each step xi is projected onto the
/// current tangent plane (so it follows the contact as the pair rotates), grown by v_t dt, and
/// turned into f_t = -k_t xi - gamma_t v_t. When |f_t| exceeds the cap the contact slides:
/// f_t is scaled onto the cap and xi is reset to the elongation that gives exactly that force.
/// When the particles separate xi is cleared.

#include <cmath>

#include "contact.hpp"
#include "detail/simd.hpp"
#include "detail/validate.hpp"

WETDEM_NO_CONTRACTION_BEGIN

namespace wetdem {

/// Which normal force limits the tangential force.
enum class CoulombCap : std::uint8_t {
  repulsive, ///< mu * max(0, elastic + dissipative normal force): the authors' code, default
  net        ///< mu * max(0, total normal force), adhesion included (adhesion lowers the cap)
};

template <class T = double> class SlidingFriction {
public:
  using scalar = T;
  struct state_type {
    Vec3<T> spring = Vec3<T>::Zero(); ///< tangential elongation xi [m]
  };
  /// This law reads the normal force: laws that produce it must come before it in ContactModel.
  static constexpr bool reads_normal_force = true;
  static constexpr bool tangential_force = true;

  struct Params {
    T friction = T(0.01);               ///< mu_p (Table I)
    T stiffness = T(2) / T(7) * T(120); ///< k_t [N/m]
    T damping = T(2) / T(7) * T(5e-3);  ///< gamma_t [kg/s]
    CoulombCap cap = CoulombCap::repulsive;
  };

  /// Defaults of the reference card for a given normal law: k_t = 2/7 k, gamma_t = 2/7 gamma_n.
  static Params for_normal(T mu, T k_n, T gamma_n) {
    Params p;
    p.friction = mu;
    p.stiffness = T(2) / T(7) * k_n;
    p.damping = T(2) / T(7) * gamma_n;
    return p;
  }

  SlidingFriction() : SlidingFriction(Params{}) {}
  explicit SlidingFriction(const Params& p) : p_(p) {
    detail::require_non_negative("friction", p.friction);
    detail::require_non_negative("tangential_stiffness", p.stiffness);
    detail::require_non_negative("tangential_damping", p.damping);
    inv_stiffness_ = p.stiffness > T(0) ? T(1) / p.stiffness : T(0);
  }

  const Params& params() const { return p_; }

  /// Largest stable time step for the tangential spring of a contact of effective mass m_eff.
  /// The spring also turns both solid spheres (I = 2/5 m r^2), so the mass it moves at the contact
  /// point is 2/7 m_eff: the limit is that of stiffness 7/2 k_t and damping 7/2 gamma_t on m_eff
  /// (with the defaults k_t = 2/7 k, gamma_t = 2/7 gamma_n, the normal law's own limit).
  T critical_time_step(T m_eff) const {
    return detail::verlet_limit(T(3.5) * p_.stiffness, T(3.5) * p_.damping, m_eff);
  }

  template <class Rec>
  void touching(const Contact<T>& c, state_type& s, ContactForce<T>& f, Rec&) const {
    const Vec3<T> vt = c.vt();
    s.spring -= s.spring.dot(c.n) * c.n;
    s.spring += vt * c.dt;
    Vec3<T> ft = -p_.stiffness * s.spring - p_.damping * vt;
    const T load = p_.cap == CoulombCap::repulsive ? f.repulsive : f.normal;
    const T limit = p_.friction * std::max(load, T(0));
    const T ft2 = ft.squaredNorm();
    if (ft2 > limit * limit) {
      ft *= limit / std::sqrt(ft2);
      if (p_.stiffness > T(0))
        s.spring = -(ft + p_.damping * vt) * inv_stiffness_;
    }
    f.tangential += ft;
  }

#if WETDEM_HAS_LANES
  /// touching() on four contacts where `touch` is set, apart() (spring released) elsewhere: the
  /// same operations in the same order, the sliding branch taken by mask.
  struct lane_state {
    __m256d x, y, z;
  };
  WETDEM_AVX static void load_lanes(lane_state& ls, const state_type& a, const state_type& b,
                                    const state_type& c, const state_type& d) {
    ls.x = _mm256_setr_pd(a.spring[0], b.spring[0], c.spring[0], d.spring[0]);
    ls.y = _mm256_setr_pd(a.spring[1], b.spring[1], c.spring[1], d.spring[1]);
    ls.z = _mm256_setr_pd(a.spring[2], b.spring[2], c.spring[2], d.spring[2]);
  }
  /// Writes back the lanes set in `mask` (bit l: lane l to *s[l]).
  WETDEM_AVX static void store_lanes(const lane_state& ls, state_type* const s[4], int mask) {
    alignas(32) double x[4], y[4], z[4];
    _mm256_store_pd(x, ls.x);
    _mm256_store_pd(y, ls.y);
    _mm256_store_pd(z, ls.z);
    for (int l = 0; l < 4; ++l)
      if (mask & (1 << l))
        s[l]->spring = Vec3<T>(x[l], y[l], z[l]);
  }
  /// The elongation that gives tangential force ft on a sliding contact: -(ft + gamma_t v_t) / k_t.
  WETDEM_AVX static __m256d spring_of(__m256d ft, __m256d vt, __m256d g, __m256d inv_k) {
    return _mm256_mul_pd(
        _mm256_xor_pd(_mm256_add_pd(ft, _mm256_mul_pd(g, vt)), _mm256_set1_pd(-0.0)), inv_k);
  }
  WETDEM_AVX void lanes(const detail::LaneContact& c, lane_state& ls, detail::LaneForce& f,
                        __m256d touch) const {
    using detail::lane_select;
    const __m256d vtx = _mm256_sub_pd(c.vrel.x, _mm256_mul_pd(c.vn, c.n.x));
    const __m256d vty = _mm256_sub_pd(c.vrel.y, _mm256_mul_pd(c.vn, c.n.y));
    const __m256d vtz = _mm256_sub_pd(c.vrel.z, _mm256_mul_pd(c.vn, c.n.z));
    __m256d sx = ls.x, sy = ls.y, sz = ls.z;
    const __m256d along =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(sx, c.n.x), _mm256_mul_pd(sy, c.n.y)),
                      _mm256_mul_pd(sz, c.n.z));
    sx = _mm256_add_pd(_mm256_sub_pd(sx, _mm256_mul_pd(along, c.n.x)), _mm256_mul_pd(vtx, c.dt));
    sy = _mm256_add_pd(_mm256_sub_pd(sy, _mm256_mul_pd(along, c.n.y)), _mm256_mul_pd(vty, c.dt));
    sz = _mm256_add_pd(_mm256_sub_pd(sz, _mm256_mul_pd(along, c.n.z)), _mm256_mul_pd(vtz, c.dt));
    const __m256d mk = _mm256_set1_pd(-p_.stiffness), g = _mm256_set1_pd(p_.damping);
    __m256d fx = _mm256_sub_pd(_mm256_mul_pd(mk, sx), _mm256_mul_pd(g, vtx));
    __m256d fy = _mm256_sub_pd(_mm256_mul_pd(mk, sy), _mm256_mul_pd(g, vty));
    __m256d fz = _mm256_sub_pd(_mm256_mul_pd(mk, sz), _mm256_mul_pd(g, vtz));
    const __m256d load = p_.cap == CoulombCap::repulsive ? f.repulsive : f.normal;
    const __m256d limit =
        _mm256_mul_pd(_mm256_set1_pd(p_.friction), _mm256_max_pd(_mm256_setzero_pd(), load));
    const __m256d ft2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(fx, fx), _mm256_mul_pd(fy, fy)),
                                      _mm256_mul_pd(fz, fz));
    const __m256d slide = _mm256_cmp_pd(ft2, _mm256_mul_pd(limit, limit), _CMP_GT_OQ);
    const __m256d scale = _mm256_div_pd(limit, _mm256_sqrt_pd(ft2));
    fx = lane_select(slide, _mm256_mul_pd(fx, scale), fx);
    fy = lane_select(slide, _mm256_mul_pd(fy, scale), fy);
    fz = lane_select(slide, _mm256_mul_pd(fz, scale), fz);
    if (p_.stiffness > T(0)) {
      const __m256d ik = _mm256_set1_pd(inv_stiffness_);
      sx = lane_select(slide, spring_of(fx, vtx, g, ik), sx);
      sy = lane_select(slide, spring_of(fy, vty, g, ik), sy);
      sz = lane_select(slide, spring_of(fz, vtz, g, ik), sz);
    }
    const __m256d zero = _mm256_setzero_pd();
    ls.x = lane_select(touch, sx, zero);
    ls.y = lane_select(touch, sy, zero);
    ls.z = lane_select(touch, sz, zero);
    f.tangential.x = lane_select(touch, _mm256_add_pd(f.tangential.x, fx), f.tangential.x);
    f.tangential.y = lane_select(touch, _mm256_add_pd(f.tangential.y, fy), f.tangential.y);
    f.tangential.z = lane_select(touch, _mm256_add_pd(f.tangential.z, fz), f.tangential.z);
  }
#endif
#if WETDEM_HAS_LANES512
  /// The same on eight contacts (the eight-pair kernel), operation for operation.
  struct lane_state8 {
    detail::Lane8 x, y, z;
  };
  // The springs as records of three doubles, moved with one load (of four: see
  // lanes_from_records) or store each and a transpose.
  WETDEM_AVX512 static void load_lanes8(lane_state8& ls, const state_type* const s[8]) {
    const double* rec[8];
    for (int l = 0; l < 8; ++l)
      rec[l] = s[l]->spring.data();
    detail::Lane8 r[4];
    detail::lanes_from_records(rec, r);
    ls = {r[0], r[1], r[2]};
  }
  WETDEM_AVX512 static void store_lanes8(const lane_state8& ls, state_type* const s[8], int mask) {
    double* rec[8];
    for (int l = 0; l < 8; ++l)
      rec[l] = s[l]->spring.data();
    detail::Lane8 r[4] = {ls.x, ls.y, ls.z, detail::lane8(0.0)};
    detail::lanes_to_records3(r, rec, mask);
  }
  WETDEM_AVX512 void lanes8(const detail::LaneContact8& c, lane_state8& ls, detail::LaneForce8& f,
                            detail::Mask8 touch) const {
    using detail::Lane8;
    using detail::lane_select;
    const Lane8 vtx = c.vrel.x - c.vn * c.n.x;
    const Lane8 vty = c.vrel.y - c.vn * c.n.y;
    const Lane8 vtz = c.vrel.z - c.vn * c.n.z;
    Lane8 sx = ls.x, sy = ls.y, sz = ls.z;
    const Lane8 along = (sx * c.n.x + sy * c.n.y) + sz * c.n.z;
    sx = (sx - along * c.n.x) + vtx * c.dt;
    sy = (sy - along * c.n.y) + vty * c.dt;
    sz = (sz - along * c.n.z) + vtz * c.dt;
    const Lane8 mk = detail::lane8(-p_.stiffness), g = detail::lane8(p_.damping);
    Lane8 fx = mk * sx - g * vtx, fy = mk * sy - g * vty, fz = mk * sz - g * vtz;
    const Lane8 load = p_.cap == CoulombCap::repulsive ? f.repulsive : f.normal;
    const Lane8 limit = detail::lane8(p_.friction) * detail::lane_max0(load);
    const Lane8 ft2 = (fx * fx + fy * fy) + fz * fz;
    const detail::Mask8 slide = detail::lanes_greater(ft2, limit * limit);
    const Lane8 scale = limit / detail::lane_sqrt(ft2);
    fx = lane_select(slide, fx * scale, fx);
    fy = lane_select(slide, fy * scale, fy);
    fz = lane_select(slide, fz * scale, fz);
    if (p_.stiffness > T(0)) {
      const Lane8 ik = detail::lane8(inv_stiffness_);
      sx = lane_select(slide, -(fx + g * vtx) * ik, sx);
      sy = lane_select(slide, -(fy + g * vty) * ik, sy);
      sz = lane_select(slide, -(fz + g * vtz) * ik, sz);
    }
    const Lane8 zero = detail::lane8(0.0);
    ls.x = lane_select(touch, sx, zero);
    ls.y = lane_select(touch, sy, zero);
    ls.z = lane_select(touch, sz, zero);
    f.tangential.x = lane_select(touch, f.tangential.x + fx, f.tangential.x);
    f.tangential.y = lane_select(touch, f.tangential.y + fy, f.tangential.y);
    f.tangential.z = lane_select(touch, f.tangential.z + fz, f.tangential.z);
  }
#endif

  /// Called when the surfaces do not touch: the spring is released.
  template <class Rec> void apart(const Contact<T>&, state_type& s, ContactForce<T>&, Rec&) const {
    s.spring.setZero();
  }
  static void release(state_type& s) {
    s.spring.setZero();
  }
  static void rotate(state_type& s, const Eigen::Matrix<T, 3, 3>& R) {
    s.spring = R * s.spring;
  }

private:
  Params p_;
  T inv_stiffness_ = T(0);
};

} // namespace wetdem

WETDEM_NO_CONTRACTION_END
