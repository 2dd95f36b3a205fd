#pragma once
/// \file contact.hpp
/// What a contact law sees of one contact, and what it gives back. The same two structs serve
/// particle pairs and particle-wall contacts, so every law works on walls unchanged.

#include <cmath>
#include <limits>

#include "config.hpp"

namespace wetdem {

/// Geometry and kinematics of one contact between particle i and a partner j (a particle or a
/// wall), expressed in the frame of i.
template <class T> struct Contact {
  Vec3<T> n;    ///< unit normal from the centre of i towards the partner
  T overlap;    ///< delta = r_i + r_j - |x_j - x_i| (negative: a gap S = -delta)
  Vec3<T> vrel; ///< velocity of i's contact point relative to the partner's contact point
  T vn;         ///< vrel . n, the rate at which the overlap grows
  T r_i;        ///< radius of i
  T r_j;        ///< radius of the partner; +infinity for a wall
  T dt;         ///< time step of this evaluation
  bool wall;    ///< true when the partner is a wall

  bool touching() const { return overlap > T(0); }
  T gap() const { return -overlap; }
  /// Tangential part of the relative velocity at the contact point.
  Vec3<T> vt() const { return vrel - vn * n; }
};

/// Force on i accumulated by the laws of one contact. The force on i is
/// F_i = -normal n + tangential; the partner receives -F_i.
template <class T> struct ContactForce {
  T normal = T(0);    ///< total normal force, positive pushing i away from the partner
  T repulsive = T(0); ///< the contact-mechanical part of `normal` (elastic plus dissipative)
  Vec3<T> tangential = Vec3<T>::Zero(); ///< tangential force on i, at the contact point
};

/// Kinds of events a contact law reports. Bridge laws report a bridge formed when two particles
/// touch and a bridge ruptured when they separate beyond the rupture distance.
enum class EventKind : std::uint8_t { formed, ruptured };

/// One event: which contact (its slot in the contact list of this step) and, for a rupture, the
/// liquid volume the bridge held.
template <class T> struct ContactEvent {
  Index contact;
  EventKind kind;
  T volume;
};

/// Sink that drops events; scenes whose laws never bond use it, so recording costs nothing.
struct NoEvents {
  template <class T> void formed(Index, T) {}
  template <class T> void ruptured(Index, T) {}
  void clear() {}
  void append(const NoEvents&) {}
  template <class Parts> void merge(const Parts&) {}
  std::size_t size() const { return 0; }
};

/// Passes a law's events to a sink, tagged with the contact slot. Laws call formed()/ruptured()
/// without knowing where the contact lives.
template <class Sink> struct EventRecorder {
  Sink& sink;
  Index contact;
  template <class T> void formed(T volume) { sink.formed(contact, volume); }
  template <class T> void ruptured(T volume) { sink.ruptured(contact, volume); }
};

} // namespace wetdem
