#pragma once
/// \file cylinder_wall.hpp
/// A vertical cylinder wall (axis parallel to z), touched from inside (particles within the
/// radius: the outer wall of a ring shear cell) or from outside (the inner wall), optionally
/// rotating about its axis with angular velocity omega. Rotation moves the surface along itself,
/// so the surface velocity omega z x (point - axis) enters the contact's relative velocity while
/// the geometry stays fixed. See plane_wall.hpp for the wall duck-type.

#include <cmath>
#include <cstdint>

#include "config.hpp"
#include "detail/validate.hpp"
#include "plane_wall.hpp"

namespace wetdem {

/// Which side of a wall surface the particles are on.
enum class Side : std::uint8_t {
  inside, ///< particles inside the cylinder (distance from the axis < radius)
  outside ///< particles outside the cylinder
};

template <class T = double> class CylinderWall {
public:
  using scalar = T;

  /// Cylinder of `radius` [m] about the vertical axis through (axis_x, axis_y), rotating with
  /// `omega` [rad/s] (positive: counter-clockwise seen from +z).
  CylinderWall(T radius, Side side, T omega = T(0), T axis_x = T(0), T axis_y = T(0))
      : radius_(radius), omega_(omega), axis_x_(axis_x), axis_y_(axis_y), side_(side) {
    detail::require_positive("cylinder.radius", radius);
    detail::require_finite("cylinder.omega", omega);
  }

  T radius() const { return radius_; }
  T omega() const { return omega_; }
  Side side() const { return side_; }
  /// Angle [rad] the wall has turned since it was made (for output).
  T angle() const { return angle_; }
  void set_omega(T omega) { omega_ = omega; }

  bool locate(const Vec3<T>& x, T r, T reach, WallPoint<T>& out) const {
    const T dx = x[0] - axis_x_, dy = x[1] - axis_y_;
    const T rho = std::sqrt(dx * dx + dy * dy);
    // On the axis every radial direction is equally near; +x keeps the push deterministic.
    const T ux = rho > T(0) ? dx / rho : T(1), uy = rho > T(0) ? dy / rho : T(0);
    const bool in = side_ == Side::inside;
    const T h = in ? radius_ - rho : rho - radius_;
    if (h > r + reach || h < -r)
      return false;
    out.n = in ? Vec3<T>(ux, uy, T(0)) : Vec3<T>(-ux, -uy, T(0));
    out.distance = h;
    const T px = axis_x_ + radius_ * ux, py = axis_y_ + radius_ * uy;
    out.velocity = Vec3<T>(-omega_ * (py - axis_y_), omega_ * (px - axis_x_), T(0));
    return true;
  }

  void move(T dt) { angle_ += omega_ * dt; }
  T normal_speed() const { return T(0); }

private:
  T radius_, omega_, axis_x_, axis_y_;
  Side side_;
  /// The bytes up to the next member, set: checkpoints store walls as bytes, and left
  /// uninitialised they made two saves of the same state differ.
  std::uint8_t padding_[sizeof(T) - sizeof(Side)] = {};
  T angle_ = T(0);
};

} // namespace wetdem
