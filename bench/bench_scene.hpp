#pragma once
/// \file bench_scene.hpp
/// The benchmark scene: a dense, settled, polydisperse bed of spheres on a flat floor, periodic in
/// x and y, with the parameters of Table I. It is prepared once per process (deterministically,
/// with a fixed seed) by letting a loose jittered lattice collapse under gravity with the library
/// itself, and cached; every benchmark then starts from the same geometry.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include <wetdem/wetdem.hpp>

#include "random_order.hpp"

namespace wetdem_bench {

using T = double;
using wetdem::Vec3;

// ---------------------------------------------------------------------------------------------
// Table I parameters (reference card, Sec. 1 and 2)
// ---------------------------------------------------------------------------------------------
inline constexpr T density = 2000;            // [kg/m^3]
inline constexpr T mean_radius = 1.1e-3;      // r_p [m]
inline constexpr T r_min = mean_radius / 1.5; // radii uniform in [r_min, 2 r_min]
inline constexpr T r_max = 2 * r_min;
inline constexpr T stiffness = 120;        // k [N/m]
inline constexpr T damping = 5e-3;         // gamma_0 [kg/s]
inline constexpr T friction = 0.01;        // mu_p
inline constexpr T surface_tension = 0.01; // sigma [N/m]
inline constexpr T contact_angle_deg = 20; // theta
inline constexpr T bridge_volume = 20e-12; // V_b of the bridges on the contacts: 20 nl [m^3]
inline constexpr T film_volume = 50e-12;   // V_f0 of initial condition A with migration: 50 nl
inline constexpr T max_bridge = 40e-12;    // V_max of liquid migration: 40 nl (beta r_p^3)
inline constexpr T skin = 2e-4;            // neighbour-list skin [m] (Simulation default)
inline const Vec3<T> gravity(0, 0, -9.81);

/// Mass of a sphere of radius r.
inline T sphere_mass(T r) {
  return density * T(4) / T(3) * wetdem::pi<T> * r * r * r;
}

/// The time step of the benchmarks: t_c / 50 of a pair of mean particles (the authors' choice,
/// 1.36e-5 s); the lightest pair still gets about 28 steps per collision.
inline T time_step() {
  const wetdem::LinearViscoelastic<T> normal({stiffness, damping, true});
  return normal.collision_time(T(0.5) * sphere_mass(mean_radius)) / T(50);
}

// ---------------------------------------------------------------------------------------------
// Contact models of the three compositions
// ---------------------------------------------------------------------------------------------
using Normal = wetdem::LinearViscoelastic<T>;
using Friction = wetdem::SlidingFriction<T>;
using Capillary = wetdem::WillettCapillary<T>;
using Dry = wetdem::ContactModel<Normal>;
using DryFriction = wetdem::ContactModel<Normal, Friction>;
using WetFriction = wetdem::ContactModel<Normal, Capillary, Friction>;

inline Normal table_normal() {
  return Normal({stiffness, damping, true});
}
inline Friction table_friction() {
  return Friction(Friction::for_normal(friction, stiffness, damping));
}
/// Capillary law whose bridges form with `formation` [m^3] on first touch (20 nl by default; 0
/// when a liquid-migration policy fills the bridges from the films).
inline Capillary table_capillary(T formation = bridge_volume) {
  Capillary::Params p;
  p.surface_tension = surface_tension;
  p.contact_angle = contact_angle_deg * wetdem::pi<T> / T(180);
  p.formation_volume = formation;
  return Capillary(p);
}

template <class Model> Model make_model();
template <> inline Dry make_model<Dry>() {
  return Dry(table_normal());
}
template <> inline DryFriction make_model<DryFriction>() {
  return DryFriction(table_normal(), table_friction());
}
template <> inline WetFriction make_model<WetFriction>() {
  return WetFriction(table_normal(), table_capillary(), table_friction());
}
/// The wet composition for scenes with liquid migration: bridges form empty and are filled from
/// the films (formation_volume = 0, as Simulation requires with a migration policy).
inline WetFriction migrating_wet_model() {
  return WetFriction(table_normal(), table_capillary(T(0)), table_friction());
}
/// The migration policy of the wet step benchmarks: V_max = 40 nl, the other rules default.
inline wetdem::LiquidMigration<T> table_migration() {
  wetdem::LiquidMigration<T>::Params p;
  p.max_volume = max_bridge;
  return wetdem::LiquidMigration<T>(p);
}

// ---------------------------------------------------------------------------------------------
// The settled bed
// ---------------------------------------------------------------------------------------------
struct Bed {
  std::vector<Vec3<T>> x, v, w; ///< settled positions and (small) residual velocities
  std::vector<T> r;
  T lx = 0, ly = 0;      ///< periodic lengths; the floor is the plane z = 0
  std::size_t steps = 0; ///< time steps the preparation took
  double seconds = 0;    ///< wall-clock time of the preparation
  std::size_t pair_contacts = 0, wall_contacts = 0;

  std::size_t size() const { return x.size(); }
  wetdem::Box<T> box() const {
    return wetdem::Box<T>(Vec3<T>(0, 0, 0), Vec3<T>(lx, ly, 0), true, true);
  }
  /// Mean number of touching particle-particle contacts per particle (2 C / N).
  double contacts_per_particle() const { return 2.0 * double(pair_contacts) / double(size()); }
};

/// Uniform double in [0, 1) from 53 random bits (portable, unlike std::uniform_real_distribution).
inline T uniform01(std::mt19937_64& rng) {
  return T(rng() >> 11) * T(0x1.0p-53);
}

/// Touching pairs of a list (overlap > 0), evaluated on the particles' current positions.
template <class List, class Domain>
std::size_t touching_pairs(const wetdem::Particles<T>& p, const List& list, const Domain& dom) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const Vec3<T> d = dom.image_position(list.image[k], p.x[list.j[k]]) - p.x[list.i[k]];
    const T rs = p.r[list.i[k]] + p.r[list.j[k]];
    n += d.squaredNorm() < rs * rs;
  }
  return n;
}

inline std::size_t touching_floor(const wetdem::Particles<T>& p) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    n += p.x[k][2] < p.r[k];
  return n;
}

namespace detail {

using PrepSim =
    wetdem::Simulation<DryFriction, wetdem::Box<T>, wetdem::WallTypes<wetdem::PlaneWall<T>>>;

/// Multiplies all velocities by `keep` (extra, non-physical damping used only while preparing).
inline void drag(wetdem::Particles<T>& p, T keep) {
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.v[k] *= keep;
    p.w[k] *= keep;
  }
}

/// Runs n steps, multiplying velocities by 1 - c dt after each (c [1/s]).
inline void run_with_drag(PrepSim& sim, std::size_t n, T c) {
  const T keep = T(1) - c * sim.params().dt;
  for (std::size_t s = 0; s < n; ++s) {
    sim.step();
    drag(sim.particles(), keep);
  }
}

/// Copies positions and velocities into an empty simulation.
inline void transfer(const wetdem::Particles<T>& from, PrepSim& to) {
  for (std::size_t k = 0; k < from.size(); ++k)
    to.particles().add(from.x[k], from.r[k], density, wetdem::Motion::free, from.v[k], from.w[k]);
}

inline Bed prepare_bed() {
  const auto t0 = std::chrono::steady_clock::now();
  Bed bed;

  // A loose FCC lattice whose nearest-neighbour distance leaves room for two of the largest
  // spheres, jittered inside that room; cells_xy conventional cells across, 4 sites per cell.
  constexpr int cells_xy = 12;
  constexpr std::size_t target = 10000;
  const T gap = T(0.06) * r_max;
  const T nearest = T(2) * r_max + gap;
  const T a = nearest * std::sqrt(T(2));
  bed.lx = bed.ly = cells_xy * a;
  std::mt19937_64 rng(20240611u);
  const Vec3<T> basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int cz = 0; bed.x.size() < target; ++cz)
    for (int cy = 0; cy < cells_xy && bed.x.size() < target; ++cy)
      for (int cx = 0; cx < cells_xy && bed.x.size() < target; ++cx)
        for (const auto& b : basis) {
          if (bed.x.size() == target)
            break;
          const T r = r_min * (T(1) + uniform01(rng));
          const T room = T(0.5) * (nearest - T(2) * r) / std::sqrt(T(3));
          Vec3<T> x((cx + b[0]) * a, (cy + b[1]) * a, nearest + (cz + b[2]) * a);
          for (int d = 0; d < 3; ++d)
            x[d] += room * (T(2) * uniform01(rng) - T(1));
          bed.x.push_back(x);
          bed.r.push_back(r);
        }

  const wetdem::Box<T> box = bed.box();
  const wetdem::PlaneWall<T> floor(Vec3<T>::Zero(), Vec3<T>(0, 0, 1));
  // Stage 1: the lattice collapses onto the floor under true gravity. Near-critical contact
  // damping (gamma = 0.025 kg/s instead of 5e-3), a mild drag and a step of 0.26 / omega_0 of
  // the softest pair (stable for velocity Verlet, accurate enough for a preparation).
  const T dt1 = 3e-5;
  PrepSim fall(DryFriction(Normal({stiffness, T(0.025), true}), table_friction()),
               {dt1, T(5e-4), gravity}, box);
  fall.walls().add(floor);
  for (std::size_t k = 0; k < bed.x.size(); ++k)
    fall.particles().add(bed.x[k], bed.r[k], density);
  run_with_drag(fall, 5000, T(5));

  // Stage 2: Table I parameters; a strong drag lets the bed come to rest at the same step size.
  PrepSim relax(make_model<DryFriction>(), {dt1, skin, gravity}, box);
  relax.walls().add(floor);
  transfer(fall.particles(), relax);
  run_with_drag(relax, 2000, T(50));

  // Stage 3: the benchmark step and no drag, so the velocities left are the bed's own.
  PrepSim sim(make_model<DryFriction>(), {time_step(), skin, gravity}, box);
  sim.walls().add(floor);
  transfer(relax.particles(), sim);
  sim.run(200);
  bed.steps = 5000 + 2000 + 200;

  const auto& p = sim.particles();
  bed.x = p.x;
  bed.v = p.v;
  bed.w = p.w;
  bed.r = p.r;
  bed.pair_contacts = touching_pairs(p, sim.neighbors().pairs(), box);
  bed.wall_contacts = touching_floor(p);
  bed.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr,
               "bench scene: %zu spheres, box %.1f x %.1f mm, prepared in %zu steps, %.1f s; "
               "%zu particle contacts (%.2f per particle), %zu floor contacts, E_kin/E_pot %.2g\n",
               bed.size(), bed.lx * 1e3, bed.ly * 1e3, bed.steps, bed.seconds, bed.pair_contacts,
               bed.contacts_per_particle(), bed.wall_contacts,
               wetdem::kinetic_energy(p) / wetdem::gravitational_energy(p, gravity));
  return bed;
}

} // namespace detail

/// The cached settled bed (built on first use).
inline const Bed& settled_bed() {
  static const Bed bed = detail::prepare_bed();
  return bed;
}

/// The bed repeated nx by ny times across its periodic box: a settled bed nx * ny times larger
/// (the copies meet as the periodic images did). Stored tile by tile, each in the bed's order.
inline Bed tiled(const Bed& bed, int nx, int ny) {
  Bed big;
  for (int ty = 0; ty < ny; ++ty)
    for (int tx = 0; tx < nx; ++tx)
      for (std::size_t k = 0; k < bed.size(); ++k) {
        big.x.push_back(bed.x[k] + Vec3<T>(T(tx) * bed.lx, T(ty) * bed.ly, T(0)));
        big.v.push_back(bed.v[k]);
        big.w.push_back(bed.w[k]);
        big.r.push_back(bed.r[k]);
      }
  const std::size_t copies = std::size_t(nx) * std::size_t(ny);
  big.lx = T(nx) * bed.lx;
  big.ly = T(ny) * bed.ly;
  big.steps = bed.steps;
  big.pair_contacts = copies * bed.pair_contacts;
  big.wall_contacts = copies * bed.wall_contacts;
  return big;
}

/// The settled bed tiled 3 x 3 (90,000 spheres): particle data and pair lists far beyond the
/// caches, for the effect of storage order.
inline const Bed& large_bed() {
  static const Bed bed = tiled(settled_bed(), 3, 3);
  return bed;
}

/// Adds the bed's spheres (positions, radii, velocities) to a particle store.
inline void load_particles(wetdem::Particles<T>& p, const Bed& bed) {
  for (std::size_t k = 0; k < bed.size(); ++k)
    p.add(bed.x[k], bed.r[k], density, wetdem::Motion::free, bed.v[k], bed.w[k]);
}

/// Loads the bed into a fresh simulation (particles and the floor).
template <class Sim> void load_bed(Sim& sim, const Bed& bed) {
  load_particles(sim.particles(), bed);
  sim.walls().add(wetdem::PlaneWall<T>(Vec3<T>::Zero(), Vec3<T>(0, 0, 1)));
}

// ---------------------------------------------------------------------------------------------
// What the kernel and step benchmarks run
// ---------------------------------------------------------------------------------------------

/// The event sink Simulation uses for a model (events only when bridges can form).
template <class Model>
using SinkOf = std::conditional_t<Model::can_bond, wetdem::ContactEvents<T>, wetdem::NoEvents>;

/// The contact kernel's scene: spheres in a domain and their pair list (no walls, no driver).
/// evaluate() is what BM_ContactKernel times: the forces reset, then one evaluate_pairs on one
/// thread. Construction warms it up with three evaluations: bridges form on every touching pair
/// (formation volume 20 nl), friction springs get their first elongation, and the data is in
/// cache as in a running simulation.
template <class Model, class Domain = wetdem::Box<T>> struct KernelScene {
  Model model = make_model<Model>();
  Domain domain;
  wetdem::Particles<T> p;
  wetdem::NeighborList<Model, Domain> neighbors{skin, model.reach()};
  SinkOf<Model> sink;

  KernelScene(wetdem::Particles<T> particles, const Domain& d)
      : domain(d), p(std::move(particles)) {
    neighbors.rebuild(p, domain);
    for (int k = 0; k < 3; ++k)
      evaluate();
  }
  /// The bed's spheres in its periodic box.
  explicit KernelScene(const Bed& bed) : KernelScene(particles_of(bed), bed.box()) {}

  void evaluate() {
    p.reset_forces(gravity, 1, Model::rotation);
    sink.clear();
    wetdem::evaluate_pairs(model, p, neighbors.pairs(), domain, time_step(), sink);
  }

private:
  static wetdem::Particles<T> particles_of(const Bed& bed) {
    wetdem::Particles<T> p;
    load_particles(p, bed);
    return p;
  }
};

/// The 30 deg wedge of the split-bottom cell at the quick demo's size (radii 14.7-110 mm, 12 mm
/// deep).
inline wetdem::Wedge<T> quick_wedge() {
  return wetdem::Wedge<T>(wetdem::pi<T> / 6);
}

/// The quick wedge filled with 4,014 spheres on a jittered cubic lattice of 2.1 mm (radii as the
/// bed's, seeded): what the wedge's rebuild searches and its kernel evaluates, with the rotated
/// images across the seam.
inline wetdem::Particles<T> wedge_cloud() {
  const wetdem::Wedge<T> wedge = quick_wedge();
  wetdem::Particles<T> p;
  std::mt19937_64 rng(11u);
  const T a = 2.1e-3, r_in = 14.7e-3, r_out = 110e-3, depth = 12e-3;
  for (T z = a / 2; z < depth; z += a)
    for (T y = a / 2; y < r_out; y += a)
      for (T x = a / 2; x < r_out; x += a) {
        const T rho = std::hypot(x, y), phi = std::atan2(y, x);
        if (rho < r_in + a / 2 || rho > r_out - a / 2 || phi > wedge.angle() - a / (2 * rho))
          continue;
        // One draw per statement (a constructor's arguments are evaluated in the compiler's
        // order; this is GCC's).
        const T dy = uniform01(rng), dx = uniform01(rng);
        const Vec3<T> at(x + 0.1 * a * (dx - 0.5), y + 0.1 * a * (dy - 0.5), z);
        p.add(at, r_min * (1 + uniform01(rng)), density);
      }
  return p;
}

/// Steps between loading the bed and the timing of a step benchmark (lists built, bridges formed).
inline constexpr int warmup_steps = 5;

/// Library drivers of the step benchmarks: the bed, its floor, periodic in x and y.
template <class Model, class Liquid = wetdem::NoLiquid>
using BedSim =
    wetdem::Simulation<Model, wetdem::Box<T>, wetdem::WallTypes<wetdem::PlaneWall<T>>, Liquid>;

/// The step benchmarks' simulation of composition Sim::model_type (the wet one with liquid
/// migration, its bridges filled from films), empty.
template <class Sim> Sim make_bed_sim(const Bed& bed, int threads, int sort_every) {
  using Model = typename Sim::model_type;
  const typename Sim::Params params{time_step(), skin, gravity, threads, sort_every};
  if constexpr (Model::can_bond)
    return Sim(migrating_wet_model(), params, bed.box(), table_migration());
  else
    return Sim(make_model<Model>(), params, bed.box());
}

/// With a migration policy, puts the films of initial condition A on the loaded bed (every particle
/// V_f0 = 50 nl, bridges formed on the touching pairs in a seeded random order from the films, eq.
/// 4); floor bridges then form from the films on the first step.
template <class Sim> void load_liquid(Sim& sim) {
  if constexpr (!std::is_same_v<std::decay_t<decltype(sim.liquid())>, wetdem::NoLiquid>) {
    sim.detect();
    wetdem::wet_films_then_bridges(sim.model(), sim.particles(), sim.neighbors().pairs(),
                                   sim.domain(), sim.liquid(), film_volume, 7u);
    sim.invalidate();
  }
}

/// Storage order of the particles during a step benchmark.
enum class Layout {
  as_built,       ///< the bed's own order (its lattice, layer by layer: already local)
  shuffled,       ///< a random permutation (what a long run without sorting drifts towards)
  shuffled_sorted ///< the same permutation, then Simulation::Params::sort_every = 1
};

/// A step benchmark's simulation, ready to time: the bed and its floor loaded, storage in
/// `layout`'s order, the films put on (wet compositions), warmed up.
template <class Sim> Sim step_scene(const Bed& bed, int threads, Layout layout) {
  Sim sim = make_bed_sim<Sim>(bed, threads, layout == Layout::shuffled_sorted ? 1 : 0);
  load_bed(sim, bed);
  if (layout != Layout::as_built)
    sim.reorder(random_order(bed.size(), 5));
  load_liquid(sim);
  sim.run(warmup_steps);
  return sim;
}

} // namespace wetdem_bench
