#pragma once
/// \file plane_wall.hpp
/// An infinite plane wall, optionally translating. Particles touch it from the side its normal
/// points to.
///
/// Wall duck-type (what Walls<> needs of any wall type W):
///   - `using scalar = T;`
///   - `bool locate(const Vec3<T>& x, T r, T reach, WallPoint<T>& out) const`: true when a sphere
///   at
///     x of radius r is within `reach` of the surface, filling the normal (from the centre towards
///     the wall), the centre-surface distance and the wall's velocity at the contact point;
///   - optionally `bool near(const Vec3<T>& x, T r, T reach) const`: the test used when lists are
///     built, where it may be wider than locate() (walls with edges list particles near an edge);
///   - `void move(T dt)` advances prescribed motion; `T normal_speed() const` bounds how fast the
///     surface moves along its normal (for the neighbour-list skin).

#include <cmath>

#include "config.hpp"
#include "detail/validate.hpp"

namespace wetdem {

/// Where a sphere meets a wall.
template <class T> struct WallPoint {
  Vec3<T> n;        ///< unit normal from the particle centre towards the wall
  T distance;       ///< centre-to-surface distance along n (negative once the centre is past it)
  Vec3<T> velocity; ///< velocity of the wall surface at the contact point
};

template <class T = double> class PlaneWall {
public:
  using scalar = T;

  /// Plane through `point` with unit `normal` pointing into the particle side, translating with
  /// `velocity` [m/s].
  PlaneWall(const Vec3<T>& point, const Vec3<T>& normal, const Vec3<T>& velocity = Vec3<T>::Zero())
      : point_(point), velocity_(velocity) {
    const T len = normal.norm();
    detail::require_positive("plane_wall.normal length", len);
    normal_ = normal / len;
  }

  const Vec3<T>& point() const { return point_; }
  const Vec3<T>& normal() const { return normal_; }
  const Vec3<T>& velocity() const { return velocity_; }
  void set_velocity(const Vec3<T>& u) { velocity_ = u; }

  bool locate(const Vec3<T>& x, T r, T reach, WallPoint<T>& out) const {
    const T h = (x - point_).dot(normal_);
    // A centre up to one radius behind the plane is still pushed back; beyond that it is lost.
    if (h > r + reach || h < -r)
      return false;
    out.n = -normal_;
    out.distance = h;
    out.velocity = velocity_;
    return true;
  }

  void move(T dt) { point_ += dt * velocity_; }
  T normal_speed() const { return std::abs(velocity_.dot(normal_)); }

private:
  Vec3<T> point_, normal_, velocity_;
};

} // namespace wetdem
