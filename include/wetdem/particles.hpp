#pragma once
/// \file particles.hpp
/// The particle store: structure-of-arrays state of spheres.

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "config.hpp"
#include "detail/parallel.hpp"
#include "detail/validate.hpp"

namespace wetdem {

/// How a particle moves. Fixed and kinematic particles have zero inverse mass and inertia, so the
/// integrator treats all particles alike without a branch: a fixed particle keeps v = w = 0, a
/// kinematic one moves with the velocity the user prescribes.
enum class Motion : std::uint8_t { free, fixed, kinematic };

/// Spheres in structure-of-arrays layout. Members are public so that a user's own loop (and the
/// library's kernels) read them directly. Per-particle data of optional physics (a liquid film,
/// say) is owned by the policy that needs it, never by this store, so a dry scene carries none.
template <class T = double> class Particles {
public:
  using scalar = T;
  using vec = Vec3<T>;

  std::vector<vec> x;      ///< position [m]
  std::vector<vec> v;      ///< velocity [m/s]
  std::vector<vec> w;      ///< angular velocity [rad/s]
  std::vector<vec> f;      ///< force [N], rebuilt every step
  std::vector<vec> torque; ///< torque [N m], rebuilt every step (with Rotation::on)
  std::vector<T> r;        ///< radius [m]
  std::vector<T> m;        ///< mass [kg]
  std::vector<T> inv_m;    ///< 1/m for free particles, 0 for fixed and kinematic ones
  std::vector<T> inv_I;    ///< 1/I (solid sphere I = 2/5 m r^2), 0 for fixed and kinematic ones
  std::vector<ParticleId> id;
  std::vector<Motion> motion;

  std::size_t size() const { return x.size(); }
  bool empty() const { return x.empty(); }

  /// Adds a sphere of radius r [m] and density rho [kg/m^3]; returns its storage index. Ids are
  /// given in the order particles are added (0, 1, 2, ...) and move with them on reordering.
  Index add(const vec& position, T radius, T density, Motion how = Motion::free,
            const vec& velocity = vec::Zero(), const vec& angular_velocity = vec::Zero()) {
    detail::require_positive("radius", radius);
    detail::require_positive("density", density);
    const T mass = density * T(4) / T(3) * pi<T> * radius * radius * radius;
    return add_with_mass(position, radius, mass, how, velocity, angular_velocity);
  }

  /// Adds a sphere with a given mass [kg] (I = 2/5 m r^2).
  Index add_with_mass(const vec& position, T radius, T mass, Motion how = Motion::free,
                      const vec& velocity = vec::Zero(),
                      const vec& angular_velocity = vec::Zero()) {
    detail::require_positive("radius", radius);
    detail::require_positive("mass", mass);
    for (int k = 0; k < 3; ++k) {
      detail::require_finite("position", position[k]);
      detail::require_finite("velocity", velocity[k]);
      detail::require_finite("angular_velocity", angular_velocity[k]);
    }
    if (size() >= (std::size_t(1) << 28))
      throw std::length_error("wetdem: at most 2^28 particles per store");
    x.push_back(position);
    v.push_back(how == Motion::fixed ? vec::Zero() : velocity);
    w.push_back(how == Motion::fixed ? vec::Zero() : angular_velocity);
    f.push_back(vec::Zero());
    torque.push_back(vec::Zero());
    r.push_back(radius);
    m.push_back(mass);
    inv_m.push_back(T(0));
    inv_I.push_back(T(0));
    id.push_back(next_id_++);
    motion.push_back(how);
    set_motion(Index(size() - 1), how);
    return Index(size() - 1);
  }

  /// Changes how particle i moves. Velocities of a kinematic particle stay as they are (set them
  /// with v[i], w[i]); a fixed particle is stopped.
  void set_motion(Index i, Motion how) {
    motion[i] = how;
    const bool moves = how == Motion::free;
    inv_m[i] = moves ? T(1) / m[i] : T(0);
    inv_I[i] = moves ? T(1) / (T(2) / T(5) * m[i] * r[i] * r[i]) : T(0);
    if (how == Motion::fixed) {
      v[i].setZero();
      w[i].setZero();
    }
  }

  /// Moment of inertia of particle i (solid sphere).
  T inertia(Index i) const { return T(2) / T(5) * m[i] * r[i] * r[i]; }

  /// The id the next added particle gets (for checkpoints).
  ParticleId next_id() const { return next_id_; }
  void set_next_id(ParticleId n) { next_id_ = n; }

  T max_radius() const { return r.empty() ? T(0) : *std::max_element(r.begin(), r.end()); }

  /// Sets every force to gravity (m g on free particles, nothing on others) and, unless rotation
  /// is off, every torque to 0. With Rotation::off the torques are left as they are: the library
  /// writes none in a scene without a tangential law (pair or wall), and the integrator with
  /// Rotation::off reads none; a torque your own code adds would stay, and turn nothing. Written
  /// through raw pointers held as locals (weights()): through the vectors the compiler must
  /// assume that each store may change gravity or the arrays' pointers.
  void reset_forces(const vec& gravity, int threads = 1, Rotation rotation = Rotation::on) {
    detail::for_shares(
        size(), detail::usable_threads(threads),
        [&](std::size_t begin, std::size_t end) { reset_forces(gravity, begin, end, rotation); });
  }
  /// reset_forces() of particles [begin, end) only (from a pass that visits them anyway:
  /// VelocityVerlet::first_half's `then`).
  void reset_forces(const vec& gravity, std::size_t begin, std::size_t end,
                    Rotation rotation = Rotation::on) {
    static_assert(sizeof(vec) == 3 * sizeof(T), "3-vectors stored as three scalars");
    if (begin >= end)
      return;
    // + 0 turns a -0 component into +0: every force sum then starts from +0 or a nonzero value
    // and is never -0, so adding a zero contribution leaves it bitwise unchanged (the lane
    // kernels of normal-only models add the zeros of pairs that do not touch in a block where
    // another does, and which pairs share a block depends on the threads' shares).
    const T g[3] = {gravity[0] + T(0), gravity[1] + T(0), gravity[2] + T(0)};
    weights(f.data(), m.data(), inv_m.data(), g, begin, end);
    if (rotation == Rotation::on)
      std::fill(torque[0].data() + 3 * begin, torque[0].data() + 3 * end, T(0));
  }

  /// Reorders storage: afterwards slot k holds what slot order[k] held. Ids move with particles.
  void permute(const std::vector<Index>& order) {
    if (order.size() != size())
      throw std::invalid_argument("wetdem: permutation size mismatch");
    apply(order, x, v, w, f, torque, r, m, inv_m, inv_I, id, motion);
  }

  /// Finds the storage index of a particle id (linear search; for tests and set-up, not loops).
  Index index_of(ParticleId pid) const {
    auto it = std::find(id.begin(), id.end(), pid);
    if (it == id.end())
      throw std::out_of_range("wetdem: no particle with that id");
    return Index(it - id.begin());
  }

private:
  /// Forces m g (0 on particles that do not move) of particles [begin, end), with the pointers
  /// and gravity's components as locals: captured by a parallel region's body they are shared
  /// variables, which every force store might change, and were read again for every particle
  /// (12.4 us for 10,000 particles instead of 9.1 with the region skipped for one thread).
  WETDEM_PREFETCHW static void weights(vec* force, const T* mass, const T* inv, const T g[3],
                                       std::size_t begin, std::size_t end) {
    const T g0 = g[0], g1 = g[1], g2 = g[2];
    auto body = [&](std::size_t i) {
      const bool moves = inv[i] > T(0);
      const T mi = mass[i];
      const T f0 = moves ? mi * g0 : T(0), f1 = moves ? mi * g1 : T(0);
      const T f2 = moves ? mi * g2 : T(0);
      T* const out = force[i].data();
      out[0] = f0;
      out[1] = f1;
      out[2] = f2;
    };
    detail::writing_pass(begin, end, body, force);
  }

  template <class... Vs> static void apply(const std::vector<Index>& order, Vs&... vs) {
    (reorder(order, vs), ...);
  }
  template <class V> static void reorder(const std::vector<Index>& order, V& values) {
    V out(values.size());
    for (std::size_t k = 0; k < order.size(); ++k)
      out[k] = values[order[k]];
    values.swap(out);
  }

  ParticleId next_id_ = 0;
};

} // namespace wetdem
