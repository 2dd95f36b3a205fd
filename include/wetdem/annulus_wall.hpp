#pragma once
/// \file annulus_wall.hpp
/// A horizontal plane section bounded by two radii about a vertical axis: inner_radius <= rho <
/// outer_radius, with rho the distance from the axis. Two of them make a split bottom: the part
/// inside the split radius at rest, the part outside it rotating with the outer cylinder. The
/// surface faces +z (particles above it) and may rotate about the axis with omega; its velocity
/// at the contact point is omega z x (point - axis).
///
/// A particle touches the section under its centre, so at the split line it passes from one part
/// to the other at once: its contact with the old section ends there (friction history and any
/// bridge with it: the bridge's liquid returns to the film) and one with the new section begins.
/// Both contacts are listed near the split (see near()). The gap at the split is zero, as in the
/// paper's cell. See plane_wall.hpp for the wall duck-type.

#include <cmath>
#include <limits>

#include "config.hpp"
#include "detail/validate.hpp"
#include "plane_wall.hpp"

namespace wetdem {

template <class T = double> class AnnulusWall {
public:
  using scalar = T;

  /// Plane z = height, inner_radius <= rho < outer_radius (outer may be +infinity), rotating with
  /// omega [rad/s] about the vertical axis through (axis_x, axis_y).
  AnnulusWall(T height, T inner_radius, T outer_radius, T omega = T(0), T axis_x = T(0),
              T axis_y = T(0))
      : height_(height), inner_(inner_radius), outer_(outer_radius), omega_(omega), axis_x_(axis_x),
        axis_y_(axis_y) {
    detail::require_finite("annulus.height", height);
    detail::require_non_negative("annulus.inner_radius", inner_radius);
    if (!(outer_radius > inner_radius))
      detail::invalid("annulus.outer_radius", outer_radius, "> inner_radius");
    detail::require_finite("annulus.omega", omega);
  }

  T height() const { return height_; }
  T inner_radius() const { return inner_; }
  T outer_radius() const { return outer_; }
  T omega() const { return omega_; }
  T angle() const { return angle_; }
  void set_omega(T omega) { omega_ = omega; }

  /// List test: also particles up to r + reach beyond either radial edge, so that a particle
  /// crossing the split already has its contact with the next section listed.
  bool near(const Vec3<T>& x, T r, T reach) const {
    const T dx = x[0] - axis_x_, dy = x[1] - axis_y_;
    const T rho = std::sqrt(dx * dx + dy * dy), h = x[2] - height_;
    return rho >= inner_ - r - reach && rho < outer_ + r + reach && h <= r + reach && h >= -r;
  }

  bool locate(const Vec3<T>& x, T r, T reach, WallPoint<T>& out) const {
    const T dx = x[0] - axis_x_, dy = x[1] - axis_y_;
    const T rho2 = dx * dx + dy * dy;
    if (rho2 < inner_ * inner_ || rho2 >= outer_ * outer_)
      return false;
    const T h = x[2] - height_;
    if (h > r + reach || h < -r)
      return false;
    out.n = Vec3<T>(T(0), T(0), T(-1));
    out.distance = h;
    out.velocity = Vec3<T>(-omega_ * dy, omega_ * dx, T(0));
    return true;
  }

  void move(T dt) { angle_ += omega_ * dt; }
  T normal_speed() const { return T(0); }

private:
  T height_, inner_, outer_, omega_, axis_x_, axis_y_;
  T angle_ = T(0);
};

} // namespace wetdem
