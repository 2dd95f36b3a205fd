#pragma once
/// \file velocity_verlet.hpp
/// Velocity Verlet for translation and rotation of spheres (isotropic inertia, so the angular
/// update needs no orientation). One step is: first_half (kick by dt/2, drift by dt), then new
/// forces, then second_half (kick by dt/2). Forces are evaluated with the half-step velocities.
/// Fixed and kinematic particles have zero inverse mass: kicks leave them alone and drifts move
/// them with their prescribed velocity.

#include "particles.hpp"

namespace wetdem {

template <class T = double> struct VelocityVerlet {
  static void kick(Particles<T>& p, T h) {
    const std::size_t n = p.size();
    for (std::size_t k = 0; k < n; ++k) {
      p.v[k] += (h * p.inv_m[k]) * p.f[k];
      p.w[k] += (h * p.inv_I[k]) * p.torque[k];
    }
  }
  static void drift(Particles<T>& p, T dt) {
    const std::size_t n = p.size();
    for (std::size_t k = 0; k < n; ++k)
      p.x[k] += dt * p.v[k];
  }
  static void first_half(Particles<T>& p, T dt) {
    kick(p, T(0.5) * dt);
    drift(p, dt);
  }
  static void second_half(Particles<T>& p, T dt) { kick(p, T(0.5) * dt); }
};

} // namespace wetdem
