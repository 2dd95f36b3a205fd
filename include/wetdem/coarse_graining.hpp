#pragma once
/// \file coarse_graining.hpp
/// Coarse-grained fields in cylindrical coordinates (paper Sec. III A, reference card Sec. 6):
/// particle and contact data smoothed onto an (r, z) grid of toroidal cells, averaged over the
/// azimuth and over a window of snapshots.
///
/// Each point quantity (a particle at its centre, a contact at its contact point) is spread over
/// the nodes with a Gaussian of standard deviation `width` in r and z, cut at `cutoff` widths and
/// normalised on the grid itself: the weights of one point, times the volumes of the toroidal
/// cells (angle * R * dr * dz), sum to exactly one. So the coarse-grained density integrates to
/// the mass of the particles inside the grid at any resolution, and near walls mass is kept inside
/// rather than lost beyond them.
///
/// Fields, per node, over the snapshots added:
///   density rho = sum m_i W_i,  solid fraction phi = sum V_i W_i,
///   angular velocity omega = sum m_i omega_i W_i / rho, omega_i = (x v_y - y v_x) / (x^2 + y^2),
///   shear rate gammadot = c R |grad omega|: the velocity field is u_theta = omega(r, z) r, whose
///     strain-rate tensor has the shear components D_r theta = (r/2) d omega/dr and
///     D_z theta = (r/2) d omega/dz. c = 1/2 (default) gives |(D_r theta, D_z theta)|, the
///     convention of the split-bottom coarse-graining literature of the paper's group (e.g.
///     Luding, Singh et al.); c = 1 gives the engineering shear rate. The paper does not state its
///     choice; local strain scales with c. Gradients: central differences on the grid.
///   contact stress sigma = sum over contacts F (x) d W (F the force on the partner j, d the
///     branch vector from i to j; compression positive), in cylindrical components at each
///     contact point and symmetrised: stress[0..5] = rr, theta theta, zz, r theta, r z, theta z;
///   pressure p = tr(sigma) / 3 = sum f_n |d| / 3 W (only the normal force contributes to the
///     trace), film per particle V_f, liquid per wet contact
///     V_b, contacts per particle C and wet contacts per particle C_w (2 x per-pair counts / n).
/// Only free particles, and pairs of two free particles, count: fixed and kinematic particles are
/// walls (the glued rough bottom).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "config.hpp"
#include "contact_model.hpp"
#include "detail/validate.hpp"
#include "neighbor_list.hpp"
#include "pair_forces.hpp"
#include "particles.hpp"
#include "willett_capillary.hpp"

namespace wetdem {

/// Which multiple of R |grad omega| is called the shear rate (see the file comment).
enum class ShearRateDefinition : std::uint8_t {
  half,       ///< gammadot = (1/2) R |grad omega|: the tensor's shear component (default)
  engineering ///< gammadot = R |grad omega|
};

/// An (r, z) grid of nr x nz toroidal cells over [r_min, r_max) x [z_min, z_max) and an angular
/// section of opening `angle` [rad] (2 pi for a full ring). Nodes sit at the cell centres.
template <class T = double> struct CylindricalGrid {
  T r_min = T(0), r_max = T(1), z_min = T(0), z_max = T(1);
  int nr = 1, nz = 1;
  T angle = T(2) * pi<T>;

  void validate() const {
    detail::require_non_negative("grid.r_min", r_min);
    if (!(r_max > r_min) || !std::isfinite(r_max))
      detail::invalid("grid.r_max", r_max, "finite and > grid.r_min");
    detail::require_finite("grid.z_min", z_min);
    if (!(z_max > z_min) || !std::isfinite(z_max))
      detail::invalid("grid.z_max", z_max, "finite and > grid.z_min");
    if (nr < 1)
      detail::invalid("grid.nr", nr, ">= 1");
    if (nz < 1)
      detail::invalid("grid.nz", nz, ">= 1");
    if (!(angle > T(0) && angle <= T(2) * pi<T> * (T(1) + T(1e-12))))
      detail::invalid("grid.angle", angle, "0 < angle <= 2 pi");
  }

  T dr() const { return (r_max - r_min) / T(nr); }
  T dz() const { return (z_max - z_min) / T(nz); }
  T r(int a) const { return r_min + (T(a) + T(0.5)) * dr(); }
  T z(int b) const { return z_min + (T(b) + T(0.5)) * dz(); }
  std::size_t size() const { return std::size_t(nr) * std::size_t(nz); }
  std::size_t index(int a, int b) const {
    return std::size_t(a) + std::size_t(nr) * std::size_t(b);
  }
  /// Volume of the toroidal cell of node (a, b).
  T volume(int a) const { return angle * r(a) * dr() * dz(); }
  /// The node whose cell holds (r, z), or -1 outside the grid.
  std::int32_t node_of(T r_, T z_) const {
    const T fa = (r_ - r_min) / dr(), fb = (z_ - z_min) / dz();
    if (!(fa >= T(0) && fa < T(nr) && fb >= T(0) && fb < T(nz)))
      return -1;
    return std::int32_t(index(int(fa), int(fb)));
  }
};

/// Reads one value written with std::hexfloat (operator>> does not parse hexadecimal floats on
/// every standard library).
template <class T> T read_hexfloat(std::istream& in) {
  std::string word;
  in >> word;
  return T(std::strtold(word.c_str(), nullptr));
}

/// Distance of x from the z axis and its height.
template <class T> struct RZ { T r, z; };
template <class T> RZ<T> cylindrical(const Vec3<T>& x) {
  return {std::hypot(x[0], x[1]), x[2]};
}

/// Coarse-grained fields on a grid (see the file comment for each). `valid` marks nodes with
/// solid fraction of at least Params::min_solid_fraction: omega and the shear rate are computed
/// there only (elsewhere they are 0), and gradients use valid neighbours only.
template <class T = double> struct CylindricalFields {
  CylindricalGrid<T> grid;
  std::size_t snapshots = 0;
  std::vector<T> density, solid_fraction, omega, shear_rate, pressure;
  std::vector<T> film, bridge_volume, contacts, wet_contacts;
  std::array<std::vector<T>, 6> stress; ///< rr, theta theta, zz, r theta, r z, theta z [Pa]
  std::vector<char> valid;

  /// Integral of the density over the grid (the mass inside it, per snapshot).
  T mass() const {
    T m = T(0);
    for (int b = 0; b < grid.nz; ++b)
      for (int a = 0; a < grid.nr; ++a)
        m += density[grid.index(a, b)] * grid.volume(a);
    return m;
  }
};

template <class T = double> class CoarseGraining {
public:
  struct Params {
    CylindricalGrid<T> grid;
    T width = T(1.1e-3); ///< Gaussian standard deviation [m] (a multiple of the mean radius)
    T cutoff = T(3);     ///< kernel cut at this many widths
    T min_solid_fraction = T(0.1);
    ShearRateDefinition shear_rate = ShearRateDefinition::half;
  };

  explicit CoarseGraining(const Params& p) : p_(p) {
    p.grid.validate();
    detail::require_positive("width", p.width);
    if (!(p.cutoff >= T(1)) || !std::isfinite(p.cutoff))
      detail::invalid("cutoff", p.cutoff, "finite and >= 1 (widths)");
    detail::require_non_negative("min_solid_fraction", p.min_solid_fraction);
    clear();
  }

  const Params& params() const { return p_; }
  const CylindricalGrid<T>& grid() const { return p_.grid; }
  std::size_t snapshots() const { return snapshots_; }

  /// Forgets every snapshot (starts a new averaging window).
  void clear() {
    for (auto* v : sums())
      v->assign(p_.grid.size(), T(0));
    snapshots_ = 0;
  }

  /// Adds one snapshot of the free particles (and their films: one value per particle, or empty
  /// for none) and of the pairs between them: contacts, pressure and, when the model has a
  /// WillettCapillary law, bridges.
  template <class Model, class Domain>
  void add(const Model& model, const Particles<T>& p,
           const PairList<typename Model::state_type>& pairs, const Domain& dom,
           const std::vector<T>& films = {}) {
    if (!films.empty() && films.size() != p.size())
      detail::invalid("films.size()", films.size(), "0 or the particle count");
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (p.motion[k] != Motion::free)
        continue;
      add_particle(p, k, films.empty() ? T(0) : films[k]);
    }
    for (std::size_t k = 0; k < pairs.size(); ++k)
      add_pair(model, p, pairs, dom, k);
    ++snapshots_;
  }

  /// Writes the sums of the window in progress (exactly: hexadecimal floats), so that a resumed
  /// run continues the window bitwise; read_state() restores them into an object of the same grid.
  void write_state(std::ostream& out) const {
    out << snapshots_ << ' ' << mass_.size() << std::hexfloat;
    for (const auto* v : sums())
      for (T x : *v)
        out << ' ' << x;
    out << std::defaultfloat << '\n';
  }
  void read_state(std::istream& in) {
    std::size_t n = 0;
    in >> snapshots_ >> n;
    if (!in || n != p_.grid.size())
      detail::invalid("coarse-graining state size", n, "the grid's node count");
    for (auto* v : sums())
      for (T& x : *v)
        x = read_hexfloat<T>(in);
    if (!in)
      throw std::runtime_error("wetdem: truncated coarse-graining state");
  }

  /// The fields averaged over the snapshots added since the last clear().
  CylindricalFields<T> fields() const {
    const auto& g = p_.grid;
    const std::size_t n = g.size();
    const T s = snapshots_ > 0 ? T(1) / T(snapshots_) : T(0);
    CylindricalFields<T> f;
    f.grid = g;
    f.snapshots = snapshots_;
    for (auto* v : {&f.density, &f.solid_fraction, &f.omega, &f.shear_rate, &f.pressure, &f.film,
                    &f.bridge_volume, &f.contacts, &f.wet_contacts})
      v->assign(n, T(0));
    for (auto& v : f.stress)
      v.assign(n, T(0));
    f.valid.assign(n, 0);
    for (std::size_t q = 0; q < n; ++q) {
      f.density[q] = mass_[q] * s;
      f.solid_fraction[q] = volume_[q] * s;
      f.pressure[q] = pressure_[q] * s;
      for (int c = 0; c < 6; ++c)
        f.stress[std::size_t(c)][q] = stress_[std::size_t(c)][q] * s;
      f.valid[q] = snapshots_ > 0 && f.solid_fraction[q] >= p_.min_solid_fraction && mass_[q] > 0;
      if (f.valid[q])
        f.omega[q] = spin_[q] / mass_[q];
      if (number_[q] > T(0)) {
        f.film[q] = film_[q] / number_[q];
        f.contacts[q] = T(2) * touch_[q] / number_[q];
        f.wet_contacts[q] = T(2) * wet_[q] / number_[q];
      }
      if (wet_[q] > T(0))
        f.bridge_volume[q] = bridge_[q] / wet_[q];
    }
    shear_rates(f);
    return f;
  }

private:
  /// Calls add(node, weight) for every node within the cutoff of (r, z), with weights whose sum
  /// times the cell volumes is one. Returns false (adding nothing) when no node is in reach.
  template <class F> bool spread(T r, T z, F&& add) const {
    const auto& g = p_.grid;
    const T reach = p_.cutoff * p_.width;
    const int a0 = std::max(0, int(std::ceil((r - reach - g.r_min) / g.dr() - T(0.5))));
    const int a1 = std::min(g.nr - 1, int(std::floor((r + reach - g.r_min) / g.dr() - T(0.5))));
    const int b0 = std::max(0, int(std::ceil((z - reach - g.z_min) / g.dz() - T(0.5))));
    const int b1 = std::min(g.nz - 1, int(std::floor((z + reach - g.z_min) / g.dz() - T(0.5))));
    if (a0 > a1 || b0 > b1)
      return false;
    const T c = T(-0.5) / (p_.width * p_.width);
    ga_.resize(std::size_t(a1 - a0 + 1));
    gb_.resize(std::size_t(b1 - b0 + 1));
    T sr = T(0), sz = T(0);
    for (int a = a0; a <= a1; ++a) {
      const T u = g.r(a) - r;
      ga_[std::size_t(a - a0)] = std::exp(c * u * u);
      sr += ga_[std::size_t(a - a0)] * g.volume(a);
    }
    for (int b = b0; b <= b1; ++b) {
      const T u = g.z(b) - z;
      gb_[std::size_t(b - b0)] = std::exp(c * u * u);
      sz += gb_[std::size_t(b - b0)];
    }
    const T norm = sr * sz;
    if (!(norm > T(0)))
      return false;
    const T inv = T(1) / norm;
    for (int b = b0; b <= b1; ++b)
      for (int a = a0; a <= a1; ++a)
        add(g.index(a, b), ga_[std::size_t(a - a0)] * gb_[std::size_t(b - b0)] * inv);
    return true;
  }

  void add_particle(const Particles<T>& p, std::size_t k, T film) {
    const RZ<T> c = cylindrical(p.x[k]);
    const T r2 = p.x[k][0] * p.x[k][0] + p.x[k][1] * p.x[k][1];
    const T omega = r2 > T(0) ? (p.x[k][0] * p.v[k][1] - p.x[k][1] * p.v[k][0]) / r2 : T(0);
    const T vol = T(4) / T(3) * pi<T> * p.r[k] * p.r[k] * p.r[k];
    spread(c.r, c.z, [&](std::size_t q, T w) {
      mass_[q] += p.m[k] * w;
      volume_[q] += vol * w;
      spin_[q] += p.m[k] * omega * w;
      number_[q] += w;
      film_[q] += film * w;
    });
  }

  template <class Model, class Domain>
  void add_pair(const Model& model, const Particles<T>& p,
                const PairList<typename Model::state_type>& pairs, const Domain& dom,
                std::size_t k) {
    const Index i = pairs.i[k], j = pairs.j[k];
    if (p.motion[i] != Motion::free || p.motion[j] != Motion::free)
      return;
    const auto& s = pairs.state[k];
    const Vec3<T> d = dom.image_position(pairs.image[k], p.x[j]) - p.x[i];
    const T dist2 = d.squaredNorm();
    const bool touching = dist2 < (p.r[i] + p.r[j]) * (p.r[i] + p.r[j]);
    if (!touching && !Model::bonded(s))
      return;
    Contact<T> c;
    const ContactForce<T> f = pair_force_now(model, p, pairs, dom, k, d, dist2, c);
    const T dist = std::sqrt(dist2);
    const T volume = bridge_volume(model, s);
    const bool wet = volume > T(0);
    const Vec3<T> point = contact_point(p.x[i], c);
    const RZ<T> at = cylindrical(point);
    const std::array<T, 6> sigma =
        cylindrical_stress(point, Vec3<T>(f.normal * c.n - f.tangential), d);
    spread(at.r, at.z, [&](std::size_t q, T w) {
      pressure_[q] += f.normal * dist / T(3) * w;
      for (std::size_t a = 0; a < 6; ++a)
        stress_[a][q] += sigma[a] * w;
      touch_[q] += touching ? w : T(0);
      wet_[q] += wet ? w : T(0);
      bridge_[q] += volume * w;
    });
  }

  /// The symmetrised cylindrical components (rr, tt, zz, rt, rz, tz) of F (x) d at `point`.
  static std::array<T, 6> cylindrical_stress(const Vec3<T>& point, const Vec3<T>& F,
                                             const Vec3<T>& d) {
    const T r = std::hypot(point[0], point[1]);
    const Vec3<T> er = r > T(0) ? Vec3<T>(point[0] / r, point[1] / r, T(0)) : Vec3<T>(1, 0, 0);
    const Vec3<T> et(-er[1], er[0], T(0)), ez(T(0), T(0), T(1));
    auto comp = [&](const Vec3<T>& a, const Vec3<T>& b) {
      return T(0.5) * (a.dot(F) * b.dot(d) + b.dot(F) * a.dot(d));
    };
    return {comp(er, er), comp(et, et), comp(ez, ez), comp(er, et), comp(er, ez), comp(et, ez)};
  }

  void shear_rates(CylindricalFields<T>& f) const {
    const auto& g = f.grid;
    const T factor = p_.shear_rate == ShearRateDefinition::half ? T(0.5) : T(1);
    for (int b = 0; b < g.nz; ++b)
      for (int a = 0; a < g.nr; ++a) {
        const std::size_t q = g.index(a, b);
        if (!f.valid[q])
          continue;
        const T dw_dr = derivative(f, a, b, 1, 0, g.dr());
        const T dw_dz = derivative(f, a, b, 0, 1, g.dz());
        f.shear_rate[q] = factor * g.r(a) * std::sqrt(dw_dr * dw_dr + dw_dz * dw_dz);
      }
  }

  /// d omega along (da, db) at node (a, b): central where both neighbours are valid, one-sided
  /// where one is, 0 where none is.
  static T derivative(const CylindricalFields<T>& f, int a, int b, int da, int db, T h) {
    const auto& g = f.grid;
    auto ok = [&](int x, int y) {
      return x >= 0 && x < g.nr && y >= 0 && y < g.nz && f.valid[g.index(x, y)];
    };
    const bool lo = ok(a - da, b - db), hi = ok(a + da, b + db);
    const T mid = f.omega[g.index(a, b)];
    if (lo && hi)
      return (f.omega[g.index(a + da, b + db)] - f.omega[g.index(a - da, b - db)]) / (T(2) * h);
    if (hi)
      return (f.omega[g.index(a + da, b + db)] - mid) / h;
    if (lo)
      return (mid - f.omega[g.index(a - da, b - db)]) / h;
    return T(0);
  }

  template <class Model> static T bridge_volume(const Model&, const typename Model::state_type& s) {
    if constexpr (Model::template has<WillettCapillary<T>>) {
      const auto& b = Model::template state_of<WillettCapillary<T>>(s);
      return WillettCapillary<T>::bonded(b) ? b.volume : T(0);
    } else {
      (void)s;
      return T(0);
    }
  }

  /// Every accumulated field, in a fixed order (the order of the saved state).
  template <class Self> static auto sums_of(Self& self) {
    std::vector<decltype(&self.mass_)> v = {&self.mass_,   &self.volume_, &self.spin_,
                                            &self.number_, &self.film_,   &self.pressure_,
                                            &self.bridge_, &self.touch_,  &self.wet_};
    for (auto& c : self.stress_)
      v.push_back(&c);
    return v;
  }
  std::vector<std::vector<T>*> sums() { return sums_of(*this); }
  std::vector<const std::vector<T>*> sums() const { return sums_of(*this); }

  Params p_;
  std::vector<T> mass_, volume_, spin_, number_, film_, pressure_, bridge_, touch_, wet_;
  std::array<std::vector<T>, 6> stress_;
  std::size_t snapshots_ = 0;
  mutable std::vector<T> ga_, gb_;
};

/// Writes the fields as CSV: one row per node with r, z and every field, plus the columns of
/// `extra` (name, one value per node), e.g. the shear-band mask or the local strain.
template <class T>
void write_fields_csv(
    std::ostream& out, const CylindricalFields<T>& f,
    const std::vector<std::pair<std::string, const std::vector<T>*>>& extra = {}) {
  const auto& g = f.grid;
  out << "r,z,valid,density,solid_fraction,omega,shear_rate,pressure,film,bridge_volume,contacts,"
         "wet_contacts,stress_rr,stress_tt,stress_zz,stress_rt,stress_rz,stress_tz";
  for (const auto& e : extra) {
    if (e.second->size() != g.size())
      detail::invalid("extra field size", e.second->size(), "one value per grid node");
    out << ',' << e.first;
  }
  out << '\n';
  out.precision(9);
  for (int b = 0; b < g.nz; ++b)
    for (int a = 0; a < g.nr; ++a) {
      const std::size_t q = g.index(a, b);
      out << g.r(a) << ',' << g.z(b) << ',' << int(f.valid[q]) << ',' << f.density[q] << ','
          << f.solid_fraction[q] << ',' << f.omega[q] << ',' << f.shear_rate[q] << ','
          << f.pressure[q] << ',' << f.film[q] << ',' << f.bridge_volume[q] << ',' << f.contacts[q]
          << ',' << f.wet_contacts[q];
      for (const auto& c : f.stress)
        out << ',' << c[q];
      for (const auto& e : extra)
        out << ',' << (*e.second)[q];
      out << '\n';
    }
}

} // namespace wetdem
