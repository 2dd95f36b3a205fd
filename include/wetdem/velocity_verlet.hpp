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

/// Every function takes the scene's Rotation: with Rotation::off (no tangential law, so no
/// torques) spins are left alone instead of being kicked by zero torques.
template <class T = double> struct VelocityVerlet {
  static void kick(Particles<T>& p, T h, int threads = 1, Rotation rotation = Rotation::on) {
    sweep<false>(p, h, T(0), threads, rotation);
  }
  static void drift(Particles<T>& p, T dt, int threads = 1) {
    detail::for_shares(p.size(), detail::usable_threads(threads),
                       [&](std::size_t begin, std::size_t end) {
                         for (std::size_t k = begin; k < end; ++k)
                           p.x[k] += dt * p.v[k];
                       });
  }
  /// kick(dt/2) then drift(dt), fused into one pass over the particles (the same arithmetic per
  /// particle, so the same result, with one sweep through memory instead of two).
  static void first_half(Particles<T>& p, T dt, int threads = 1, Rotation rotation = Rotation::on) {
    sweep<true>(p, T(0.5) * dt, dt, threads, rotation);
  }
  static void second_half(Particles<T>& p, T dt, int threads = 1,
                          Rotation rotation = Rotation::on) {
    kick(p, T(0.5) * dt, threads, rotation);
  }

private:
  /// One pass over the particles: kicks by h (spins too with Rotation::on), then with Drift moves
  /// by dt. The rotation is turned into a template argument here, once per pass.
  template <bool Drift>
  static void sweep(Particles<T>& p, T h, T dt, int threads, Rotation rotation) {
    if (rotation == Rotation::on)
      pass<true, Drift>(p, h, dt, threads);
    else
      pass<false, Drift>(p, h, dt, threads);
  }
  template <bool Spin, bool Drift>
  static void pass(Particles<T>& p, T h, [[maybe_unused]] T dt, int threads) {
    detail::for_shares(p.size(), detail::usable_threads(threads),
                       [&](std::size_t begin, std::size_t end) {
                         for (std::size_t k = begin; k < end; ++k) {
                           p.v[k] += (h * p.inv_m[k]) * p.f[k];
                           if constexpr (Spin)
                             p.w[k] += (h * p.inv_I[k]) * p.torque[k];
                           if constexpr (Drift)
                             p.x[k] += dt * p.v[k];
                         }
                       });
  }
};

} // namespace wetdem
