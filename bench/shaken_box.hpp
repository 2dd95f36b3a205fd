#pragma once
/// \file shaken_box.hpp
/// A wet scene in which capillary bridges form and rupture at a high rate, for checking liquid
/// migration (conservation, the V_max cap, determinism) and for timing it.
///
/// Polydisperse spheres (radii uniform in [r_min, 2 r_min], mean radius 1.1 mm, density 2000) with
/// the contact law of Table I (k 120 N/m, gamma 5e-3 kg/s, sigma 0.01 N/m, theta 20 deg, sliding
/// friction mu) fill a box that is periodic in x and y, between a floor and a lid (plane walls).
/// Liquid: LiquidMigration<> with V_max = 40 nl; every particle starts with a film V_f0 = 50 nl and
/// bridges form at the contacts of the settled bed one after another (initial condition A), or
/// only the films are set and the first step forms the bridges.
///
/// Drives (the driver sets the wall velocities before every step):
///   vibrate: the floor oscillates vertically, z_floor(t) = A sin(omega t), under a fixed lid. Its
///     velocity over each step is the secant (z(t + dt) - z(t)) / dt, so the floor position is
///     exact and does not drift.
///   shear: floor and lid slide in opposite x directions at +-U/2 and drag the bed along by
///     friction (this needs a friction coefficient well above Table I's 0.01).
///
/// The bed is poured once per configuration: a loose jittered FCC lattice collapses under gravity
/// onto the floor (with a dry frictional model, extra contact damping and a velocity drag that
/// speeds settling up) until E_kin / E_pot < 1e-3, all deterministic from the seed.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <wetdem/wetdem.hpp>

namespace wetdem_shaken {

using T = double;
using wetdem::Vec3;

using Normal = wetdem::LinearViscoelastic<T>;
using Capillary = wetdem::WillettCapillary<T>;
using Friction = wetdem::SlidingFriction<T>;
using Model = wetdem::ContactModel<Normal, Capillary, Friction>;
using Liquid = wetdem::LiquidMigration<T>;
using Wall = wetdem::PlaneWall<T>;
using Sim = wetdem::Simulation<Model, wetdem::Box<T>, wetdem::WallTypes<Wall>, Liquid>;

inline constexpr T nanolitre = 1e-12; // [m^3]

enum class Drive : std::uint8_t { vibrate, shear };

struct Config {
  // Particles and contact law (Table I).
  std::size_t particles = 2000;
  T mean_radius = 1.1e-3; ///< r_p [m]; radii uniform in [r_min, 2 r_min], r_min = r_p / 1.5
  T density = 2000;       ///< [kg/m^3]
  T stiffness = 120;      ///< k [N/m]
  T damping = 5e-3;       ///< gamma_0 [kg/s]
  T friction = 0.01;      ///< mu_p (walls use the same law)
  T surface_tension = 0.01;
  T contact_angle_deg = 20;
  /// Time step [s]; 0 means t_c / 50 of a pair of mean particles (1.36e-5 s with Table I).
  T dt = 0;
  T skin = 3e-4;      ///< neighbour-list skin [m]
  int sort_every = 0; ///< Simulation::Params::sort_every (storage sorted every n-th rebuild)
  int threads = 1;    ///< Simulation::Params::threads
  T gravity = 9.81;

  // Box: lx = ly = cells_xy FCC cells of the pouring lattice.
  int cells_xy = 7;

  // Liquid.
  T max_volume = 40 * nanolitre;  ///< V_max
  T film_volume = 50 * nanolitre; ///< V_f0
  wetdem::RuleOrder order = wetdem::RuleOrder::simultaneous;
  bool bridges_at_start = true; ///< initial condition A; false: films only
  std::uint64_t seed = 20240917u;

  // Drive.
  Drive drive = Drive::vibrate;
  T frequency = 60;         ///< vibration frequency f [Hz], omega = 2 pi f
  T amplitude = 0.6e-3;     ///< vibration amplitude A [m]
  T lid_headroom = 2e-3;    ///< lid height above the settled bed's top plus A [m]
  T shear_speed = 0.2;      ///< U [m/s]: floor at +U/2, lid at -U/2 (shear drive)
  T shear_squeeze = 0.2e-3; ///< lid below the bed's top by this much [m] (shear drive)
};

inline T r_min_of(const Config& c) {
  return c.mean_radius / T(1.5);
}
inline T sphere_mass(const Config& c, T r) {
  return c.density * T(4) / T(3) * wetdem::pi<T> * r * r * r;
}
inline T table_dt(const Config& c) {
  if (c.dt > T(0))
    return c.dt;
  const Normal normal({c.stiffness, c.damping, true});
  return normal.collision_time(T(0.5) * sphere_mass(c, c.mean_radius)) / T(50);
}

inline Model make_model(const Config& c) {
  Capillary::Params cp;
  cp.surface_tension = c.surface_tension;
  cp.contact_angle = c.contact_angle_deg * wetdem::pi<T> / T(180);
  cp.formation_volume = T(0); // bridges are filled from the films
  return Model(Normal({c.stiffness, c.damping, true}), Capillary(cp),
               Friction(Friction::for_normal(c.friction, c.stiffness, c.damping)));
}

inline Liquid make_liquid(const Config& c) {
  Liquid::Params lp;
  lp.max_volume = c.max_volume;
  lp.order = c.order;
  return Liquid(lp);
}

/// Uniform double in [0, 1) from 53 random bits (the same with every standard library).
inline T uniform01(std::mt19937_64& rng) {
  return T(rng() >> 11) * T(0x1.0p-53);
}

// ---------------------------------------------------------------------------------------------
// The poured bed
// ---------------------------------------------------------------------------------------------

struct Bed {
  std::vector<Vec3<T>> x, v, w;
  std::vector<T> r;
  T lx = 0, ly = 0; ///< periodic lengths; the floor is the plane z = 0
  T top = 0;        ///< highest particle top (max z + r) [m]
  T kinetic_over_potential = 0;
  std::size_t steps = 0;
  double seconds = 0;

  std::size_t size() const { return x.size(); }
  wetdem::Box<T> box() const {
    return wetdem::Box<T>(Vec3<T>(0, 0, 0), Vec3<T>(lx, ly, 0), true, true);
  }
};

namespace detail {

using DryModel = wetdem::ContactModel<Normal, Friction>;
using DrySim = wetdem::Simulation<DryModel, wetdem::Box<T>, wetdem::WallTypes<Wall>>;

inline void copy_state(const wetdem::Particles<T>& from, DrySim& to, T density) {
  for (std::size_t k = 0; k < from.size(); ++k)
    to.particles().add(from.x[k], from.r[k], density, wetdem::Motion::free, from.v[k], from.w[k]);
}

/// Runs n steps, multiplying velocities by (1 - c dt) after each.
inline void run_with_drag(DrySim& sim, std::size_t n, T c) {
  const T keep = T(1) - c * sim.params().dt;
  auto& p = sim.particles();
  for (std::size_t s = 0; s < n; ++s) {
    sim.step();
    for (std::size_t k = 0; k < p.size(); ++k) {
      p.v[k] *= keep;
      p.w[k] *= keep;
    }
  }
}

inline T energy_ratio(const wetdem::Particles<T>& p, T g) {
  return wetdem::kinetic_energy(p) / wetdem::gravitational_energy(p, Vec3<T>(0, 0, -g));
}

} // namespace detail

/// Pours `c.particles` spheres onto the floor and lets them settle (see the file comment).
inline Bed pour(const Config& c) {
  const auto t0 = std::chrono::steady_clock::now();
  Bed bed;
  const T r_lo = r_min_of(c), r_hi = T(2) * r_lo;
  // FCC lattice whose nearest-neighbour distance leaves room for two of the largest spheres.
  const T nearest = T(2.1) * r_hi;
  const T a = nearest * std::sqrt(T(2));
  bed.lx = bed.ly = T(c.cells_xy) * a;
  std::mt19937_64 rng(c.seed);
  const T basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int cz = 0; bed.x.size() < c.particles; ++cz)
    for (int cy = 0; cy < c.cells_xy; ++cy)
      for (int cx = 0; cx < c.cells_xy; ++cx)
        for (const auto& b : basis) {
          if (bed.x.size() == c.particles)
            continue;
          const T r = r_lo * (T(1) + uniform01(rng));
          const T room = T(0.5) * (nearest - T(2) * r) / std::sqrt(T(3));
          Vec3<T> x((cx + b[0]) * a, (cy + b[1]) * a, r_hi + (cz + b[2]) * a);
          for (int d = 0; d < 3; ++d)
            x[d] += room * (T(2) * uniform01(rng) - T(1));
          bed.x.push_back(x);
          bed.r.push_back(r);
        }

  const Vec3<T> g(0, 0, -c.gravity);
  const Wall floor(Vec3<T>::Zero(), Vec3<T>(0, 0, 1));
  const Friction friction(Friction::for_normal(c.friction, c.stiffness, c.damping));
  // Stage 1: collapse with near-critical contact damping, a mild drag and a longer step.
  const T dt1 = 3e-5;
  detail::DrySim fall(detail::DryModel(Normal({c.stiffness, T(0.025), true}), friction),
                      {dt1, T(5e-4), g}, bed.box());
  fall.walls().add(floor);
  for (std::size_t k = 0; k < bed.size(); ++k)
    fall.particles().add(bed.x[k], bed.r[k], c.density);
  detail::run_with_drag(fall, 4000, T(5));
  bed.steps += 4000;
  // Stage 2: the scene's own contact law and step, with a strong drag, until at rest.
  detail::DrySim rest(detail::DryModel(Normal({c.stiffness, c.damping, true}), friction),
                      {table_dt(c), c.skin, g}, bed.box());
  rest.walls().add(floor);
  detail::copy_state(fall.particles(), rest, c.density);
  do {
    detail::run_with_drag(rest, 500, T(50));
    bed.steps += 500;
  } while (detail::energy_ratio(rest.particles(), c.gravity) > T(1e-4) && bed.steps < 40000);
  // Stage 3: no drag, so that the velocities left are the bed's own.
  rest.run(200);
  bed.steps += 200;

  const auto& p = rest.particles();
  bed.x = p.x;
  bed.v = p.v;
  bed.w = p.w;
  bed.r = p.r;
  bed.top = T(0);
  for (std::size_t k = 0; k < p.size(); ++k)
    bed.top = std::max(bed.top, p.x[k][2] + p.r[k]);
  bed.kinetic_over_potential = detail::energy_ratio(p, c.gravity);
  bed.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return bed;
}

// ---------------------------------------------------------------------------------------------
// The driven scene
// ---------------------------------------------------------------------------------------------

/// What a run saw.
struct Tally {
  std::uint64_t steps = 0;
  std::uint64_t formed = 0, ruptured = 0; ///< bridge events, particle pairs and walls
  std::uint64_t wall_events = 0;          ///< of which at walls
  std::uint64_t wet_ruptures = 0;         ///< ruptures of bridges holding liquid (V_b > 0)
  wetdem::LiquidBalance<T> start, end;    ///< liquid at the start and the end of the run
  T max_bridge = 0;                       ///< largest bridge volume seen [m^3]
  T min_bridge = std::numeric_limits<T>::infinity();     ///< smallest bonded bridge volume seen
  T min_wet_bridge = std::numeric_limits<T>::infinity(); ///< smallest V_b > 0 seen
  T min_film = std::numeric_limits<T>::infinity();       ///< smallest film volume seen
  std::uint64_t over_max = 0, negative = 0; ///< bridge volumes found above V_max (1 ulp) or < 0
  std::uint64_t non_finite = 0;             ///< bridge or film volumes found NaN or infinite
  std::uint64_t checks = 0;                 ///< full scans of all bridges
  T max_drift = 0; ///< largest |total - start| / start over the balance checks
  double seconds = 0;

  std::uint64_t events() const { return formed + ruptured; }
  T relative_error() const { return std::abs(end.total() - start.total()) / start.total(); }
  bool violated() const { return over_max != 0 || negative != 0 || non_finite != 0; }
};

class ShakenBox {
public:
  explicit ShakenBox(const Config& c, const Bed& bed)
      : c_(c), sim_(make_model(c),
                    {table_dt(c), c.skin, Vec3<T>(0, 0, -c.gravity), c.threads, c.sort_every},
                    bed.box(), make_liquid(c)) {
    for (std::size_t k = 0; k < bed.size(); ++k)
      sim_.particles().add(bed.x[k], bed.r[k], c.density, wetdem::Motion::free, bed.v[k], bed.w[k]);
    sim_.walls().add(Wall(Vec3<T>::Zero(), Vec3<T>(0, 0, 1)));
    const T lid = c.drive == Drive::vibrate ? bed.top + c.amplitude + c.lid_headroom
                                            : bed.top - c.shear_squeeze;
    sim_.walls().add(Wall(Vec3<T>(0, 0, lid), Vec3<T>(0, 0, -1)));
    if (c.drive == Drive::shear) {
      walls()[0].set_velocity(Vec3<T>(T(0.5) * c.shear_speed, 0, 0));
      walls()[1].set_velocity(Vec3<T>(-T(0.5) * c.shear_speed, 0, 0));
    }
    sim_.detect();
    if (c.bridges_at_start) {
      wetdem::wet_films_then_bridges(sim_.model(), sim_.particles(), sim_.neighbors().pairs(),
                                     sim_.domain(), sim_.liquid(), c.film_volume, c.seed);
    } else {
      sim_.liquid().film.assign(sim_.particles().size(), c.film_volume);
    }
    sim_.invalidate();
  }

  Sim& sim() { return sim_; }
  const Sim& sim() const { return sim_; }
  const Config& config() const { return c_; }
  std::vector<Wall>& walls() { return sim_.walls().of_type<Wall>(); }

  /// Liquid in films and bridges now.
  wetdem::LiquidBalance<T> balance() const {
    return sim_.liquid().template balance<Model>(sim_.neighbors().pairs(), sim_.walls());
  }

  /// Sets the wall velocities for the next step, advances it and counts its bridge events.
  void step(Tally& t) {
    if (c_.drive == Drive::vibrate) {
      const T w = T(2) * wetdem::pi<T> * c_.frequency, now = sim_.time(), dt = sim_.params().dt;
      const T dz = c_.amplitude * (std::sin(w * (now + dt)) - std::sin(w * now));
      walls()[0].set_velocity(Vec3<T>(0, 0, dz / dt));
    }
    sim_.step();
    ++t.steps;
    count(sim_.pair_events(), t, false);
    count(sim_.wall_events(), t, true);
  }

  /// Scans every bridge and film: records the extremes and counts bridge volumes above V_max (by
  /// more than one ulp, relative) or below zero, and volumes that are not finite.
  void check(Tally& t) const {
    const T vmax = sim_.liquid().params().max_volume;
    const T limit = vmax * (T(1) + std::numeric_limits<T>::epsilon());
    auto scan = [&](const auto& states, std::size_t n) {
      for (std::size_t k = 0; k < n; ++k) {
        const auto& b = Model::state_of<Capillary>(states[k]);
        if (!Capillary::bonded(b))
          continue;
        t.max_bridge = std::max(t.max_bridge, b.volume);
        t.min_bridge = std::min(t.min_bridge, b.volume);
        if (b.volume > T(0))
          t.min_wet_bridge = std::min(t.min_wet_bridge, b.volume);
        t.over_max += b.volume > limit;
        t.negative += b.volume < T(0);
        t.non_finite += !std::isfinite(b.volume);
      }
    };
    const auto& pairs = sim_.neighbors().pairs();
    scan(pairs.state, pairs.size());
    sim_.walls().each_contact_list(
        [&](const auto& list, std::size_t) { scan(list.state, list.size()); });
    for (T f : sim_.liquid().film) {
      t.min_film = std::min(t.min_film, f);
      t.non_finite += !std::isfinite(f);
    }
    ++t.checks;
  }

  /// Updates the largest relative deviation of the total liquid from the start of the run.
  void check_balance(Tally& t) const {
    const T drift = std::abs(balance().total() - t.start.total()) / t.start.total();
    // A NaN total must not hide behind std::max: once seen it stays.
    t.max_drift = std::isnan(drift) || std::isnan(t.max_drift) ? drift + t.max_drift
                                                               : std::max(t.max_drift, drift);
  }

  /// Starts a tally: the liquid now, and one scan of the bridges.
  Tally begin() const {
    Tally t;
    t.start = balance();
    check(t);
    return t;
  }
  void finish(Tally& t) const {
    t.end = balance();
    check(t);
    check_balance(t);
  }

  /// Runs `steps` steps, scanning all bridges every `check_every` steps (0: only at the ends)
  /// and the liquid balance every `balance_every` steps (0: only at the ends).
  Tally run(std::uint64_t steps, std::uint64_t check_every = 1, std::uint64_t balance_every = 0) {
    const auto t0 = std::chrono::steady_clock::now();
    Tally t = begin();
    for (std::uint64_t s = 1; s <= steps; ++s) {
      step(t);
      if (check_every && s % check_every == 0)
        check(t);
      if (balance_every && s % balance_every == 0)
        check_balance(t);
    }
    finish(t);
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return t;
  }

private:
  static void count(const wetdem::ContactEvents<T>& events, Tally& t, bool wall) {
    for (const auto& e : events) {
      if (e.kind == wetdem::EventKind::formed) {
        ++t.formed;
      } else {
        ++t.ruptured;
        t.wet_ruptures += e.volume > T(0);
      }
    }
    if (wall)
      t.wall_events += events.size();
  }

  Config c_;
  Sim sim_;
};

} // namespace wetdem_shaken
