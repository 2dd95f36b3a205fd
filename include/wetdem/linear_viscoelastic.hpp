#pragma once
/// \file linear_viscoelastic.hpp
/// Linear spring-dashpot normal contact (paper Sec. II B 2, the line before eq. 1):
///   f_n = k delta + gamma_n d(delta)/dt   for overlap delta > 0.
/// The paper writes f_n = k delta - gamma_0 d(delta)/dt with the normal relative velocity taken
/// positive when the particles separate; here d(delta)/dt is the rate at which overlap grows, so
/// the dashpot always opposes the relative normal motion.

#include <cmath>

#include "contact.hpp"
#include "detail/simd.hpp"
#include "detail/validate.hpp"
#include "lanes.hpp"

WETDEM_NO_CONTRACTION_BEGIN

namespace wetdem {

template <class T = double> class LinearViscoelastic {
public:
  using scalar = T;
  using state_type = NoState;

  struct Params {
    T stiffness = T(120); ///< k [N/m] (Table I)
    T damping = T(5e-3);  ///< gamma_n [kg/s] (Table I, gamma_0)
    /// When false the total normal force is clamped at zero, so the dashpot never pulls
    /// separating particles together. Default true: the unclamped oscillator, for which the
    /// collision time and restitution below are exact (and which the authors' code uses).
    bool allow_attraction = true;
  };

  LinearViscoelastic() : LinearViscoelastic(Params{}) {}
  explicit LinearViscoelastic(const Params& p) : p_(p) {
    detail::require_positive("stiffness", p.stiffness);
    detail::require_non_negative("damping", p.damping);
  }

  /// Stiffness and damping that give collision time t_c [s] and restitution e for a pair of
  /// effective mass m_eff = m_i m_j / (m_i + m_j) [kg].
  static Params from_collision(T t_c, T e, T m_eff) {
    detail::require_positive("collision_time", t_c);
    detail::require_in("restitution", e, std::nextafter(T(0), T(1)), std::nextafter(T(1), T(2)),
                       "0 < e <= 1");
    detail::require_positive("effective_mass", m_eff);
    const T log_e = std::log(e);
    Params p;
    p.damping = -T(2) * m_eff * log_e / t_c;
    p.stiffness = m_eff * (pi<T> * pi<T> + log_e * log_e) / (t_c * t_c);
    return p;
  }

  /// Duration of a collision of a pair of effective mass m_eff:
  /// t_c = pi / sqrt(k/m_eff - (gamma_n / (2 m_eff))^2).
  T collision_time(T m_eff) const {
    const T b = p_.damping / (T(2) * m_eff);
    const T w2 = p_.stiffness / m_eff - b * b;
    if (!(w2 > T(0)))
      detail::invalid("effective_mass", m_eff, "underdamped: k/m_eff > (gamma_n/2m_eff)^2");
    return pi<T> / std::sqrt(w2);
  }

  /// Coefficient of normal restitution e = exp(-gamma_n t_c / (2 m_eff)).
  T restitution(T m_eff) const {
    return std::exp(-p_.damping * collision_time(m_eff) / (T(2) * m_eff));
  }

  /// A time step resolving the collision of the lightest pair: t_c(m_eff) / steps_per_collision.
  T recommended_dt(T m_eff_min, T steps_per_collision = T(50)) const {
    return collision_time(m_eff_min) / steps_per_collision;
  }

  /// Largest stable time step of velocity Verlet for this spring-dashpot at effective mass m_eff:
  /// dt_crit = 2 / omega_0 (sqrt(1 + zeta^2) - zeta), omega_0 = sqrt(k / m_eff),
  /// zeta = gamma_n / (2 sqrt(k m_eff)) (the central-difference limit with a dashpot; 2 / omega_0
  /// without one). Simulation refuses a dt at or above it for its lightest pair.
  T critical_time_step(T m_eff) const {
    return detail::verlet_limit(p_.stiffness, p_.damping, m_eff);
  }

  const Params& params() const { return p_; }

  /// f_n = k delta + gamma_n d(delta)/dt (Sec. II B 2), clamped at zero unless attraction is
  /// allowed; V is T for one contact, Lanes<T, 4> for four (the pair kernel's lanes) or
  /// detail::LaneNumber8 for eight.
  template <class V> WETDEM_INLINE V normal_force(const V& overlap, const V& rate) const {
    V fn = p_.stiffness * overlap + p_.damping * rate;
    if (!p_.allow_attraction)
      fn = lane_max(fn, V(T(0)));
    return fn;
  }

  template <class Rec>
  void touching(const Contact<T>& c, state_type&, ContactForce<T>& f, Rec&) const {
    const T fn = normal_force(c.overlap, c.vn);
    f.normal += fn;
    f.repulsive += fn;
  }

#if WETDEM_HAS_LANES
  /// touching() on four contacts, on the lanes where `touch` is set (the four-pair kernel).
  struct lane_state {};
  static void load_lanes(lane_state&, const state_type&, const state_type&, const state_type&,
                         const state_type&) {}
  static void store_lanes(const lane_state&, state_type* const[4], int) {}
  WETDEM_AVX void lanes(const detail::LaneContact& c, lane_state&, detail::LaneForce& f,
                        __m256d touch) const {
    Lanes<double, 4> overlap, rate;
    _mm256_storeu_pd(overlap.v, c.overlap);
    _mm256_storeu_pd(rate.v, c.vn);
    const __m256d fn = _mm256_loadu_pd(normal_force(overlap, rate).v);
    f.normal = detail::lane_select(touch, _mm256_add_pd(f.normal, fn), f.normal);
    f.repulsive = detail::lane_select(touch, _mm256_add_pd(f.repulsive, fn), f.repulsive);
  }
#endif
#if WETDEM_HAS_LANES512
  /// The same on eight contacts (the eight-pair kernel).
  struct lane_state8 {};
  static void load_lanes8(lane_state8&, const state_type* const[8]) {}
  static void store_lanes8(const lane_state8&, state_type* const[8], int) {}
  WETDEM_AVX512 void lanes8(const detail::LaneContact8& c, lane_state8&, detail::LaneForce8& f,
                            detail::Mask8 touch) const {
    const detail::Lane8 fn = detail::normal_force8(*this, c.overlap, c.vn);
    f.normal = detail::lane_select(touch, f.normal + fn, f.normal);
    f.repulsive = detail::lane_select(touch, f.repulsive + fn, f.repulsive);
  }
#endif

  /// Elastic energy stored in one contact of overlap delta.
  T elastic_energy(T overlap) const {
    return overlap > T(0) ? T(0.5) * p_.stiffness * overlap * overlap : T(0);
  }

private:
  Params p_;
};

} // namespace wetdem

WETDEM_NO_CONTRACTION_END
