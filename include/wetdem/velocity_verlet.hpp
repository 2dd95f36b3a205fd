#pragma once
/// \file velocity_verlet.hpp
/// Velocity Verlet for translation and rotation of spheres (isotropic inertia, so the angular
/// update needs no orientation). One step is: first_half (kick by dt/2, drift by dt), then new
/// forces, then second_half (kick by dt/2). Forces are evaluated with the half-step velocities.
/// Fixed and kinematic particles have zero inverse mass: kicks leave them alone and drifts move
/// them with their prescribed velocity. Every update is per particle, so `threads` (OpenMP) splits
/// the particles without changing any result.

#include <algorithm>
#include <type_traits>

#include "detail/parallel.hpp"
#include "particles.hpp"

namespace wetdem {

/// Every function takes the scene's Rotation: with Rotation::off (no tangential law, so no
/// torques) spins are left alone instead of being kicked by zero torques.
template <class T = double> struct VelocityVerlet {
  static void kick(Particles<T>& p, T h, int threads = 1, Rotation rotation = Rotation::on) {
    sweep<false>(p, h, T(0), threads, rotation, NoThen{}, {0, p.size()});
  }
  static void drift(Particles<T>& p, T dt, int threads = 1) {
    Vec3<T>* const x = p.x.data();
    const Vec3<T>* const v = p.v.data();
    detail::for_shares(p.size(), detail::usable_threads(threads),
                       [&](std::size_t begin, std::size_t end) { move(x, v, dt, begin, end); });
  }
  /// kick(dt/2) then drift(dt), fused into one pass over the particles (the same arithmetic per
  /// particle, so the same result, with one sweep through memory instead of two).
  static void first_half(Particles<T>& p, T dt, int threads = 1, Rotation rotation = Rotation::on) {
    first_half(p, dt, threads, rotation, NoThen{});
  }
  /// The same, with then(begin, end) called on every range of particles right after the pass
  /// updated it, on the thread that did, while the range is in its cache: for per-particle work
  /// that follows the drift in the step (the driver's skin check and force reset), without
  /// another sweep through memory or, on several threads, another parallel region. Ranges are
  /// disjoint, and on several threads then() runs on several at once.
  template <class Then>
  static void first_half(Particles<T>& p, T dt, int threads, Rotation rotation, const Then& then) {
    sweep<true>(p, T(0.5) * dt, dt, threads, rotation, then, {0, p.size()});
  }
  /// first_half of particles [begin, end) alone, on the calling thread, with then() on its
  /// pieces as above (for the first() of evaluate_pairs, which runs it on each thread's range).
  template <class Then>
  static void first_half(Particles<T>& p, T dt, std::size_t begin, std::size_t end,
                         Rotation rotation, const Then& then) {
    sweep<true>(p, T(0.5) * dt, dt, 1, rotation, then, {begin, end});
  }
  static void second_half(Particles<T>& p, T dt, int threads = 1,
                          Rotation rotation = Rotation::on) {
    kick(p, T(0.5) * dt, threads, rotation);
  }
  /// second_half of particles [begin, end) alone, on the calling thread (for a range whose
  /// forces are final while others' are not yet: evaluate_pairs' `then`).
  static void second_half(Particles<T>& p, T dt, std::size_t begin, std::size_t end,
                          Rotation rotation) {
    sweep<false>(p, T(0.5) * dt, T(0), 1, rotation, NoThen{}, {begin, end});
  }

private:
  struct NoThen {
    void operator()(std::size_t, std::size_t) const {}
  };
  /// Particles per range handed to a `then`: what the pass and the driver's then() touch of 2048
  /// particles (350 KB) is still in the core's L2 cache when then() runs.
  static constexpr std::size_t then_chunk = 2048;

  /// One pass over the particles: kicks by h (spins too with Rotation::on), then with Drift moves
  /// by dt. The rotation is turned into a template argument here, once per pass.
  /// (over particles `range`, split among the threads).
  template <bool Drift, class Then>
  static void sweep(Particles<T>& p, T h, T dt, int threads, Rotation rotation, const Then& then,
                    detail::Share range) {
    if (rotation == Rotation::on)
      pass<true, Drift>(p, h, dt, threads, then, range);
    else
      pass<false, Drift>(p, h, dt, threads, then, range);
  }
  template <bool Spin, bool Drift, class Then>
  static void pass(Particles<T>& p, T h, [[maybe_unused]] T dt, int threads, const Then& then,
                   detail::Share all) {
    using V = Vec3<T>;
    V *const x = p.x.data(), *const v = p.v.data(), *const w = p.w.data();
    const V *const f = p.f.data(), *const torque = p.torque.data();
    const T *const inv_m = p.inv_m.data(), *const inv_I = p.inv_I.data();
    detail::for_shares(all.end - all.begin, detail::usable_threads(threads),
                       [&](std::size_t from, std::size_t to) {
                         const std::size_t begin = all.begin + from, end = all.begin + to;
                         if constexpr (std::is_same_v<Then, NoThen>) {
                           range<Spin, Drift>(x, v, w, f, torque, inv_m, inv_I, h, dt, begin, end);
                         } else {
                           for (std::size_t b = begin; b < end; b += then_chunk) {
                             const std::size_t e = std::min(end, b + then_chunk);
                             range<Spin, Drift>(x, v, w, f, torque, inv_m, inv_I, h, dt, b, e);
                             then(b, e);
                           }
                         }
                       });
  }
  /// One pass over particles [begin, end), on the arrays as locals: through the store (variables
  /// shared with a parallel region) the compiler must assume that every store might move them,
  /// and the step's passes with the force reset took 76 us for 10,000 spheres instead of 65.
  template <bool Spin, bool Drift>
  WETDEM_PREFETCHW static void range(Vec3<T>* x, Vec3<T>* v, Vec3<T>* w, const Vec3<T>* f,
                                     const Vec3<T>* torque, const T* inv_m, const T* inv_I, T h,
                                     [[maybe_unused]] T dt, std::size_t begin, std::size_t end) {
    auto body = [&](std::size_t k) {
      v[k] += (h * inv_m[k]) * f[k];
      if constexpr (Spin)
        w[k] += (h * inv_I[k]) * torque[k];
      if constexpr (Drift)
        x[k] += dt * v[k];
    };
    if constexpr (Spin && Drift)
      detail::writing_pass(begin, end, body, v, w, x);
    else if constexpr (Spin)
      detail::writing_pass(begin, end, body, v, w);
    else if constexpr (Drift)
      detail::writing_pass(begin, end, body, v, x);
    else
      detail::writing_pass(begin, end, body, v);
  }
  static void move(Vec3<T>* x, const Vec3<T>* v, T dt, std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k)
      x[k] += dt * v[k];
  }
};

} // namespace wetdem
