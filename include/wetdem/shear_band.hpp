#pragma once
/// \file shear_band.hpp
/// The shear band and the liquid statistics inside it (paper Sec. III A-B, reference card Sec. 6).
///   - Band: the nodes with gammadot(r, z) >= alpha gammadot_max(z), gammadot_max(z) the largest
///     shear rate of the valid nodes at height z (alpha = 0.4 by default in the paper).
///   - Local strain: gamma = integral of gammadot dt per node, accumulated window by window, so it
///     stays right where the rate changes over time.
///   - Liquid statistics of the band from a snapshot of the liquid: histogram of the bridge volumes
///     V_b (100 bins over (0, V_max), with the dry bridges V_b = 0 and the full ones V_b = V_max
///     counted apart), the number of bridges and wet contacts (V_b > 0), the mean V_b per wet
///     contact, the wet contacts per particle C_w = 2 n_wet / n_particles, and the mean film.
/// A particle belongs to the band when its centre's cell does; a bridge when its contact point's
/// cell does. As in coarse_graining.hpp only free particles and pairs of two free ones count.

#include <cmath>
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <vector>

#include "coarse_graining.hpp"
#include "detail/validate.hpp"
#include "pair_forces.hpp"

namespace wetdem {

/// Band mask (one per node): gammadot >= alpha gammadot_max(z) at valid nodes of rows whose
/// gammadot_max is > 0. 0 <= alpha <= 1.
template <class T> std::vector<char> shear_band(const CylindricalFields<T>& f, T alpha) {
  if (!(alpha >= T(0) && alpha <= T(1)))
    detail::invalid("alpha", alpha, "0 <= alpha <= 1");
  const auto& g = f.grid;
  std::vector<char> band(g.size(), 0);
  for (int b = 0; b < g.nz; ++b) {
    T top = T(0);
    for (int a = 0; a < g.nr; ++a)
      if (f.valid[g.index(a, b)])
        top = std::max(top, f.shear_rate[g.index(a, b)]);
    if (!(top > T(0)))
      continue;
    for (int a = 0; a < g.nr; ++a) {
      const std::size_t q = g.index(a, b);
      band[q] = f.valid[q] && f.shear_rate[q] >= alpha * top;
    }
  }
  return band;
}

/// Adds gammadot * duration to each node's local strain (resized to the grid on first use).
template <class T>
void accumulate_strain(std::vector<T>& strain, const CylindricalFields<T>& f, T duration) {
  detail::require_non_negative("duration", duration);
  strain.resize(f.grid.size(), T(0));
  for (std::size_t q = 0; q < strain.size(); ++q)
    strain[q] += f.shear_rate[q] * duration;
}

/// Histogram of bridge volumes over [0, V_max]: `zero` counts V_b = 0 (dry bridges), `full`
/// counts V_b >= V_max (within a relative 1e-9), `bins` the rest in equal bins over (0, V_max).
template <class T = double> struct BridgeHistogram {
  T max_volume = T(0);
  std::vector<double> bins;
  double zero = 0, full = 0;

  BridgeHistogram() = default;
  BridgeHistogram(T v_max, int n_bins) : max_volume(v_max), bins(std::size_t(n_bins), 0.0) {
    detail::require_positive("max_volume", v_max);
    if (n_bins < 1)
      detail::invalid("bins", n_bins, ">= 1");
  }
  void add(T v, double weight = 1.0) {
    if (!(v > T(0))) {
      zero += weight;
    } else if (v >= max_volume * (T(1) - T(1e-9))) {
      full += weight;
    } else {
      const auto k = std::size_t(v / max_volume * T(bins.size()));
      bins[std::min(k, bins.size() - 1)] += weight;
    }
  }
  void add(const BridgeHistogram& o) {
    for (std::size_t k = 0; k < bins.size(); ++k)
      bins[k] += o.bins[k];
    zero += o.zero;
    full += o.full;
  }
  double total() const {
    double n = zero + full;
    for (double b : bins)
      n += b;
    return n;
  }
  /// Lower edge of bin k [m^3].
  T edge(std::size_t k) const { return max_volume * T(k) / T(bins.size()); }
};

/// Where the liquid was at one instant: each free particle's cell and film, each bridge between
/// two free particles' cell (of its contact point) and volume. Built by liquid_snapshot().
template <class T = double> struct LiquidSnapshot {
  std::vector<std::int32_t> particle_node;
  std::vector<T> film;
  std::vector<std::int32_t> bridge_node;
  std::vector<T> bridge_volume;
};

/// Writes a snapshot exactly (hexadecimal floats); read_snapshot() reads it back.
template <class T> void write_snapshot(std::ostream& out, const LiquidSnapshot<T>& s) {
  out << s.particle_node.size() << ' ' << s.bridge_node.size() << std::hexfloat;
  for (std::size_t k = 0; k < s.particle_node.size(); ++k)
    out << ' ' << s.particle_node[k] << ' ' << s.film[k];
  for (std::size_t k = 0; k < s.bridge_node.size(); ++k)
    out << ' ' << s.bridge_node[k] << ' ' << s.bridge_volume[k];
  out << std::defaultfloat << '\n';
}
template <class T> LiquidSnapshot<T> read_snapshot(std::istream& in) {
  std::size_t np = 0, nb = 0;
  in >> np >> nb;
  LiquidSnapshot<T> s;
  s.particle_node.resize(np);
  s.film.resize(np);
  s.bridge_node.resize(nb);
  s.bridge_volume.resize(nb);
  for (std::size_t k = 0; k < np; ++k) {
    in >> s.particle_node[k];
    s.film[k] = read_hexfloat<T>(in);
  }
  for (std::size_t k = 0; k < nb; ++k) {
    in >> s.bridge_node[k];
    s.bridge_volume[k] = read_hexfloat<T>(in);
  }
  if (!in)
    throw std::runtime_error("wetdem: truncated liquid snapshot");
  return s;
}

/// Records the liquid of a scene on `grid`: films (one per particle, or empty) and the bridges of
/// a model with a WillettCapillary law.
template <class Model, class T, class Domain>
LiquidSnapshot<T> liquid_snapshot(const CylindricalGrid<T>& grid, const Particles<T>& p,
                                  const PairList<typename Model::state_type>& pairs,
                                  const Domain& dom, const std::vector<T>& films) {
  static_assert(Model::template has<WillettCapillary<T>>, "liquid statistics need bridges");
  LiquidSnapshot<T> s;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.motion[k] != Motion::free)
      continue;
    const RZ<T> c = cylindrical(p.x[k]);
    s.particle_node.push_back(grid.node_of(c.r, c.z));
    s.film.push_back(films.empty() ? T(0) : films[k]);
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Index i = pairs.i[k], j = pairs.j[k];
    const auto& b = Model::template state_of<WillettCapillary<T>>(pairs.state[k]);
    if (!WillettCapillary<T>::bonded(b) || p.motion[i] != Motion::free ||
        p.motion[j] != Motion::free)
      continue;
    const Vec3<T> d = dom.image_position(pairs.image[k], p.x[j]) - p.x[i];
    const Contact<T> contact =
        pair_contact<false>(p, dom, i, j, pairs.image[k], d, d.squaredNorm(), T(0));
    const RZ<T> c = cylindrical(contact_point(p.x[i], contact));
    s.bridge_node.push_back(grid.node_of(c.r, c.z));
    s.bridge_volume.push_back(b.volume);
  }
  return s;
}

/// Liquid statistics of a region (a set of nodes) over one or more snapshots.
template <class T = double> struct BandStatistics {
  double particles = 0, bridges = 0, wet = 0;
  T bridge_liquid = T(0), film_liquid = T(0);
  BridgeHistogram<T> histogram;

  /// <V_b>: liquid per wet contact (0 without wet contacts).
  T mean_bridge_volume() const { return wet > 0 ? bridge_liquid / T(wet) : T(0); }
  /// C_w: wet contacts per particle.
  T wet_contacts_per_particle() const { return particles > 0 ? T(2 * wet / particles) : T(0); }
  /// Mean film per particle.
  T mean_film() const { return particles > 0 ? film_liquid / T(particles) : T(0); }
};

/// Adds the particles and bridges of `snap` lying in nodes where `region` is nonzero.
template <class T>
void add_statistics(BandStatistics<T>& out, const LiquidSnapshot<T>& snap,
                    const std::vector<char>& region) {
  auto inside = [&](std::int32_t q) {
    return q >= 0 && std::size_t(q) < region.size() && region[std::size_t(q)];
  };
  for (std::size_t k = 0; k < snap.particle_node.size(); ++k)
    if (inside(snap.particle_node[k])) {
      out.particles += 1;
      out.film_liquid += snap.film[k];
    }
  for (std::size_t k = 0; k < snap.bridge_node.size(); ++k)
    if (inside(snap.bridge_node[k])) {
      const T v = snap.bridge_volume[k];
      out.bridges += 1;
      out.histogram.add(v);
      if (v > T(0)) {
        out.wet += 1;
        out.bridge_liquid += v;
      }
    }
}

/// The nodes of `band` in row b (one height) only.
template <class T>
std::vector<char> band_row(const CylindricalGrid<T>& g, const std::vector<char>& band, int b) {
  std::vector<char> row(band.size(), 0);
  for (int a = 0; a < g.nr; ++a)
    row[g.index(a, b)] = band[g.index(a, b)];
  return row;
}

} // namespace wetdem
