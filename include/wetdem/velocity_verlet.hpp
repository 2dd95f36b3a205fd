#pragma once
/// \file velocity_verlet.hpp
/// Velocity Verlet for translation and rotation of spheres (isotropic inertia, so the angular
/// update needs no orientation). One step is: first_half (kick by dt/2, drift by dt), then new
/// forces, then second_half (kick by dt/2). Forces are evaluated with the half-step velocities.
/// Fixed and kinematic particles have zero inverse mass: kicks leave them alone and drifts move
/// them with their prescribed velocity. Every update is per particle, so `threads` (OpenMP) splits
/// the particles without changing any result.

#include "detail/parallel.hpp"
#include "particles.hpp"

namespace wetdem {

template <class T = double> struct VelocityVerlet {
  static void kick(Particles<T>& p, T h, int threads = 1) {
    const std::size_t n = p.size();
    [[maybe_unused]] const int nt = detail::usable_threads(threads);
    WETDEM_PARALLEL_FOR(nt)
    for (std::size_t k = 0; k < n; ++k)
      kick_one(p, k, h);
  }
  static void drift(Particles<T>& p, T dt, int threads = 1) {
    const std::size_t n = p.size();
    [[maybe_unused]] const int nt = detail::usable_threads(threads);
    WETDEM_PARALLEL_FOR(nt)
    for (std::size_t k = 0; k < n; ++k)
      p.x[k] += dt * p.v[k];
  }
  /// kick(dt/2) then drift(dt), fused into one pass over the particles (the same arithmetic per
  /// particle, so the same result, with one sweep through memory instead of two).
  static void first_half(Particles<T>& p, T dt, int threads = 1) {
    const std::size_t n = p.size();
    const T h = T(0.5) * dt;
    [[maybe_unused]] const int nt = detail::usable_threads(threads);
    WETDEM_PARALLEL_FOR(nt)
    for (std::size_t k = 0; k < n; ++k) {
      kick_one(p, k, h);
      p.x[k] += dt * p.v[k];
    }
  }
  static void second_half(Particles<T>& p, T dt, int threads = 1) { kick(p, T(0.5) * dt, threads); }

private:
  static WETDEM_INLINE void kick_one(Particles<T>& p, std::size_t k, T h) {
    p.v[k] += (h * p.inv_m[k]) * p.f[k];
    p.w[k] += (h * p.inv_I[k]) * p.torque[k];
  }
};

} // namespace wetdem
