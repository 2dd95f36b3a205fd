#pragma once
/// \file box.hpp
/// The rectangular domain: open, or periodic in x and/or y. Pairs across a periodic face interact
/// through an image of the partner; the contact list stores which image (a small code), so the
/// kernels never search for the nearest image.

#include <array>
#include <cmath>
#include <stdexcept>

#include "config.hpp"
#include "detail/validate.hpp"
#include "particles.hpp"

namespace wetdem {

/// Image code of a pair: which periodic copy of the partner j is meant. Code 4 is j itself.
using ImageCode = std::uint8_t;

template <class T = double> class Box {
public:
  using scalar = T;
  static constexpr ImageCode identity = 4;

  /// An open domain: no periodic directions.
  Box() { update_shifts(); }

  /// A box [lo, hi) periodic in x and/or y. Periodic directions need hi > lo.
  Box(const Vec3<T>& lo, const Vec3<T>& hi, bool periodic_x, bool periodic_y)
      : lo_(lo), hi_(hi), periodic_{periodic_x, periodic_y, false} {
    for (int d = 0; d < 2; ++d)
      if (periodic_[d] && !(hi[d] > lo[d]))
        detail::invalid(d == 0 ? "box.hi.x - box.lo.x" : "box.hi.y - box.lo.y", hi[d] - lo[d],
                        "> 0 for a periodic direction");
    update_shifts();
  }

  bool periodic(int d) const { return periodic_[d]; }
  T lo(int d) const { return lo_[d]; }
  T length(int d) const { return hi_[d] - lo_[d]; }

  static ImageCode code(int sx, int sy) { return ImageCode((sx + 1) + 3 * (sy + 1)); }
  /// The image code of i seen from j, when c is that of j seen from i.
  static ImageCode inverse(ImageCode c) { return ImageCode(8 - c); }
  /// Position of image `c` of a partner at x.
  Vec3<T> image_position(ImageCode c, const Vec3<T>& x) const { return x + shift_[c]; }
  /// The translation of image c: image_position(c, x) is x + shift(c).
  const Vec3<T>& shift(ImageCode c) const { return shift_[c]; }
  /// A vector (velocity, angular velocity) of the partner seen through image c; translations
  /// leave vectors unchanged.
  Vec3<T> image_vector(ImageCode, const Vec3<T>& v) const { return v; }
  /// Maps a vector from the image frame back to the partner's own frame.
  Vec3<T> from_image_vector(ImageCode, const Vec3<T>& v) const { return v; }

  /// Image code that brings a partner at xj nearest to xi.
  ImageCode nearest_image(const Vec3<T>& xi, const Vec3<T>& xj) const {
    int s[2] = {0, 0};
    for (int d = 0; d < 2; ++d)
      if (periodic_[d])
        s[d] = int(std::lround((xi[d] - xj[d]) / length(d)));
    return code(std::clamp(s[0], -1, 1), std::clamp(s[1], -1, 1));
  }

  /// Maps positions into [lo, hi) along periodic directions.
  void wrap(Particles<T>& p) const {
    for (int d = 0; d < 2; ++d) {
      if (!periodic_[d])
        continue;
      const T L = length(d);
      for (auto& x : p.x) {
        if (x[d] < lo_[d] || x[d] >= hi_[d]) {
          x[d] -= L * std::floor((x[d] - lo_[d]) / L);
          if (x[d] >= hi_[d])
            x[d] = lo_[d];
        }
      }
    }
  }

private:
  void update_shifts() {
    for (int sy = -1; sy <= 1; ++sy)
      for (int sx = -1; sx <= 1; ++sx)
        shift_[code(sx, sy)] = Vec3<T>(periodic_[0] ? T(sx) * length(0) : T(0),
                                       periodic_[1] ? T(sy) * length(1) : T(0), T(0));
  }

  Vec3<T> lo_ = Vec3<T>::Zero(), hi_ = Vec3<T>::Zero();
  std::array<bool, 3> periodic_{false, false, false};
  std::array<Vec3<T>, 9> shift_;
};

} // namespace wetdem
