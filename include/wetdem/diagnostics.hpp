#pragma once
/// \file diagnostics.hpp
/// Whole-scene measures: energies and momenta, for tests, relaxation criteria and output.

#include "particles.hpp"

namespace wetdem {

template <class T> T translational_energy(const Particles<T>& p) {
  T e = T(0);
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.motion[k] == Motion::free)
      e += T(0.5) * p.m[k] * p.v[k].squaredNorm();
  return e;
}

template <class T> T rotational_energy(const Particles<T>& p) {
  T e = T(0);
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.motion[k] == Motion::free)
      e += T(0.5) * p.inertia(Index(k)) * p.w[k].squaredNorm();
  return e;
}

template <class T> T kinetic_energy(const Particles<T>& p) {
  return translational_energy(p) + rotational_energy(p);
}

/// Gravitational potential energy -sum m g.x of free particles.
template <class T> T gravitational_energy(const Particles<T>& p, const Vec3<T>& g) {
  T e = T(0);
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.motion[k] == Motion::free)
      e -= p.m[k] * g.dot(p.x[k]);
  return e;
}

template <class T> Vec3<T> linear_momentum(const Particles<T>& p) {
  Vec3<T> P = Vec3<T>::Zero();
  for (std::size_t k = 0; k < p.size(); ++k)
    P += p.m[k] * p.v[k];
  return P;
}

/// Angular momentum about the origin: orbital plus spin.
template <class T> Vec3<T> angular_momentum(const Particles<T>& p) {
  Vec3<T> L = Vec3<T>::Zero();
  for (std::size_t k = 0; k < p.size(); ++k)
    L += p.m[k] * p.x[k].cross(p.v[k]) + p.inertia(Index(k)) * p.w[k];
  return L;
}

} // namespace wetdem
