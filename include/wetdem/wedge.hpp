#pragma once
/// \file wedge.hpp
/// An angular section 0 <= theta < angle about the z axis, periodic in the azimuth: a particle
/// leaving through one face re-enters through the other, rotated by the opening angle, and pairs
/// across the seam interact through a rotated image. Positions, velocities and angular velocities
/// rotate with a particle that crosses, and so does every vector of its contact history (the
/// tangential spring), since history is kept in the frame of the pair's first particle. An
/// opening of 2 pi (the full cell) has no seam at all.
///
/// Domain duck-type (what NeighborList needs; Box is the other model): image_position,
/// image_vector, from_image_vector, nearest_image, and either wrap(Particles&) (translations:
/// history unchanged) or, with `static constexpr bool rotates = true`, wrap(Particles&,
/// std::vector<std::int8_t>& turned) plus rotation(turn), which says how each particle turned.
/// A domain without `uses_ghosts` (a Box) must have translations for images: the cell search
/// moves partners by image_position(code, 0).

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "box.hpp"
#include "config.hpp"
#include "detail/validate.hpp"
#include "particles.hpp"

namespace wetdem {

template <class T = double> class Wedge {
public:
  using scalar = T;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  static constexpr bool rotates = true;
  static constexpr bool uses_ghosts = true;
  /// Image codes: 0 rotates the partner by -angle, 1 is the partner itself, 2 rotates by +angle.
  static constexpr ImageCode identity = 1;

  /// Opening angle in radians, 0 < angle <= 2 pi.
  explicit Wedge(T angle) : angle_(angle) {
    if (!(angle > T(0) && angle <= T(2) * pi<T> * (T(1) + T(1e-12))))
      detail::invalid("wedge.angle", angle, "0 < angle <= 2 pi");
    seam_ = angle < T(2) * pi<T> * (T(1) - T(1e-12));
    for (int s = -1; s <= 1; ++s)
      rot_[s + 1] = rotation_z(T(s) * angle);
    cos_ = std::cos(angle);
    sin_ = std::sin(angle);
  }

  T angle() const { return angle_; }
  /// False for the full circle: no images, no wrapping.
  bool has_seam() const { return seam_; }

  static Mat3 rotation_z(T a) {
    Mat3 R = Mat3::Identity();
    R(0, 0) = R(1, 1) = std::cos(a);
    R(1, 0) = std::sin(a);
    R(0, 1) = -R(1, 0);
    return R;
  }
  /// Rotation applied by image code c, and by a wrap that turned a particle by `turn` (-1, 0, 1).
  const Mat3& image_rotation(ImageCode c) const { return rot_[c]; }
  static ImageCode inverse(ImageCode c) { return ImageCode(2 - c); }
  const Mat3& rotation(int turn) const { return rot_[turn + 1]; }

  Vec3<T> image_position(ImageCode c, const Vec3<T>& x) const { return rot_[c] * x; }
  Vec3<T> image_vector(ImageCode c, const Vec3<T>& v) const { return rot_[c] * v; }
  Vec3<T> from_image_vector(ImageCode c, const Vec3<T>& v) const { return rot_[c].transpose() * v; }

  ImageCode nearest_image(const Vec3<T>& xi, const Vec3<T>& xj) const {
    if (!seam_)
      return identity;
    ImageCode best = identity;
    T d2 = (xj - xi).squaredNorm();
    for (ImageCode c : {ImageCode(0), ImageCode(2)}) {
      const T e2 = (rot_[c] * xj - xi).squaredNorm();
      if (e2 < d2)
        d2 = e2, best = c;
    }
    return best;
  }

  /// Azimuth of x in [0, 2 pi).
  static T azimuth(const Vec3<T>& x) {
    T a = std::atan2(x[1], x[0]);
    return a < T(0) ? a + T(2) * pi<T> : a;
  }

  /// Brings every particle into 0 <= theta < angle, rotating position, velocity and angular
  /// velocity; turned[k] is -1 (rotated by -angle), +1 or 0.
  void wrap(Particles<T>& p, std::vector<std::int8_t>& turned) const {
    turned.assign(p.size(), 0);
    if (!seam_)
      return;
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (clearly_inside(p.x[k]))
        continue;
      const T a = azimuth(p.x[k]);
      if (a < angle_)
        continue;
      // Past the far face (a little) or below the near face (a near 2 pi).
      const int turn = a < angle_ + (T(2) * pi<T> - angle_) / T(2) ? -1 : 1;
      const Mat3& R = rot_[turn + 1];
      p.x[k] = R * p.x[k];
      p.v[k] = R * p.v[k];
      p.w[k] = R * p.w[k];
      turned[k] = std::int8_t(turn);
    }
  }

  /// Whether x lies within `d` of the face at theta = 0 (the half-plane y = 0, x > 0).
  bool near_first_face(const Vec3<T>& x, T d) const { return x[1] < d && x[0] > -d; }
  /// Whether x lies within `d` of the face at theta = angle.
  bool near_second_face(const Vec3<T>& x, T d) const {
    return x[0] * sin_ - x[1] * cos_ < d && x[0] * cos_ + x[1] * sin_ > -d;
  }

private:
  /// Whether x is inside by more than rounding could blur: its distances from both faces exceed
  /// 64 epsilon of |x| + |y| (for openings up to pi), so that the azimuth (whose atan2 was most
  /// of the wrap's time) would certainly fall in [0, angle) too.
  bool clearly_inside(const Vec3<T>& x) const {
    if (!(angle_ <= pi<T>))
      return false;
    const T margin = T(64) * std::numeric_limits<T>::epsilon() * (std::abs(x[0]) + std::abs(x[1]));
    return x[1] > margin && x[0] * sin_ - x[1] * cos_ > margin;
  }

  T angle_;
  T cos_, sin_; ///< of angle_
  bool seam_ = true;
  Mat3 rot_[3];
};

} // namespace wetdem
