#pragma once
// The split-bottom ring shear cell of the example driver (examples/split_bottom.cpp): its
// settings, the scene built from them and the driving of its rotating bottom. A header of its
// own so that tests can build the same cell.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <wetdem/wetdem.hpp>

namespace split_bottom {

using namespace wetdem;

using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
using Cap = WillettCapillary<>;
using Sim = Simulation<Wet, Wedge<>, WallTypes<CylinderWall<>, AnnulusWall<>>, LiquidMigration<>>;

/// Every setting of a run, in SI units unless the name says otherwise.
struct Config {
  // Geometry (Sec. II A)
  double outer_radius = 0.110, inner_radius = 0.0147, split_radius = 0.085;
  double rotation = 0.19;     // Omega [rev/s] of the outer cylinder and outer bottom
  double angle_deg = 30;      // wedge opening [deg]; 360 is the full cell
  double fill_height = 0.040; // H [m], sets the particle count unless `particles` is given
  long particles = 0;         // 0: derived from fill_height
  double solid_fraction = 0.6;
  // Particles and contacts (Sec. II B, Table I)
  double mean_radius = 1.1e-3, density = 2000;
  double stiffness = 120, damping = 5e-3, friction = 0.01;
  double wall_friction = 0.5; // the paper is silent; the bottom must be able to drag the bed
  bool rough_bottom = true;   // a layer of glued spheres on the bottom, rotating outside R_s
  double surface_tension = 0.01, contact_angle_deg = 20;
  // Open choices of the model (docs/model.md): r in S* ("effective" r_eff or "mean" r_p), the
  // fraction of S_c over which the bridge force tapers to zero (0: cut at S_c)
  std::string separation_radius = "effective";
  double taper = 0;
  // Liquid (Sec. II C-D)
  double film_volume = 50e-12, beta = 0.03;
  std::string initial = "A";
  // which bridges share a ruptured bridge's liquid ("wet" bridges or "all" bonded contacts) and
  // how a step's events are applied ("simultaneous" or "sequential", the authors' order)
  std::string rupture_share = "wet", rule_order = "simultaneous";
  // Run control. The skin (0.45 r_p; the library's default is 0.2 mm) changes no physics, only
  // how often lists are rebuilt against how many pairs they hold: in this cell, whose bed pours
  // and shears, 0.5 mm ran fastest on one thread and two (docs/performance.md, "The skin").
  double steps_per_collision = 50, skin = 0.5e-3;
  double relax_ratio = 1e-3, max_pour_time = 2.0;
  double shear_strain = 2.0; // global shear gamma_g to reach
  double snapshot_interval = 0.05, series_interval = 0.005, checkpoint_interval = 0.25;
  bool resume = false; // continue from checkpoint.ckpt in the output folder
  std::string output = "split_bottom_output";
  unsigned seed = 1;
  int threads = 1; // OpenMP threads; results are bitwise the same for any count
  // Storage sorted into cell order every n-th list rebuild (0: never): with two threads the
  // threads' particles then lie apart in memory as their shares of the list do.
  int sort_every = 10;
  // Analysis (Sec. III): snapshots every analysis_interval during shear, averaged in windows of
  // analysis_window; Gaussian width and grid spacing in mean radii; the band's alpha.
  bool analysis = true;
  double analysis_interval = 0.015;
  int analysis_window = 5;
  double cg_width = 1.0, cg_spacing = 2.0, alpha = 0.4;
  bool quick = false;
};

/// The cell scaled down to a few hundred particles (40 degree wedge, 6 mm fill), turning at
/// 1 rev/s so that it shears within a short run: the scene of the tests and of
/// bench/wedge_accuracy.cpp.
inline Config small_wedge() {
  Config c;
  c.outer_radius = 0.045;
  c.inner_radius = 0.012;
  c.split_radius = 0.032;
  c.angle_deg = 40;
  c.fill_height = 0.006;
  c.rotation = 1.0;
  c.skin = 0.2e-3; // the library's default: more rebuilds for the tests that run this cell
  return c;
}

inline double mean_pair_mass(const Config& c) {
  const double m = c.density * 4.0 / 3.0 * pi<double> * std::pow(c.mean_radius, 3);
  return m / 2;
}

/// Radii are uniform in [r_min, 2 r_min] with mean r_p: r_min = 2 r_p / 3.
inline double min_radius(const Config& c) {
  return 2 * c.mean_radius / 3;
}

inline long particle_count(const Config& c) {
  if (c.particles > 0)
    return c.particles;
  const double rmin = min_radius(c);
  const double mean_volume =
      4.0 / 3.0 * pi<double> * 3.75 * rmin * rmin * rmin; // <r^3> = 3.75 r_min^3
  const double area = c.angle_deg / 360 * pi<double> *
                      (c.outer_radius * c.outer_radius - c.inner_radius * c.inner_radius);
  return std::lround(c.solid_fraction * area * c.fill_height / mean_volume);
}

inline Wet make_model(const Config& c, double friction) {
  LinearViscoelastic<>::Params n;
  n.stiffness = c.stiffness;
  n.damping = c.damping;
  Cap::Params w;
  w.surface_tension = c.surface_tension;
  w.contact_angle = c.contact_angle_deg * pi<double> / 180;
  w.mean_radius = c.mean_radius;
  w.separation_radius =
      c.separation_radius == "mean" ? SeparationRadius::mean : SeparationRadius::effective;
  w.taper = c.taper;
  return Wet(LinearViscoelastic<>(n), Cap(w),
             SlidingFriction<>(SlidingFriction<>::for_normal(friction, c.stiffness, c.damping)));
}

inline LiquidMigration<> make_liquid(const Config& c) {
  LiquidMigration<>::Params l;
  l.max_volume = LiquidMigration<>::max_volume_for(c.beta, c.mean_radius);
  l.share = c.rupture_share == "all" ? RuptureShare::all_contacts : RuptureShare::wet_bridges;
  l.order = c.rule_order == "sequential" ? RuleOrder::sequential : RuleOrder::simultaneous;
  return LiquidMigration<>(l);
}

/// Stops the run before it starts with a message (printf format) that names the options.
template <class... A> [[noreturn]] void refuse(const char* format, A... args) {
  char text[600];
  std::snprintf(text, sizeof text, format, args...);
  throw std::invalid_argument(text);
}

/// The cell: wedge domain, cylinders, split bottom, particles on a loose lattice above the floor.
struct Cell {
  Config cfg;
  Sim sim;
  double omega; // angular velocity of the rotating parts [rad/s]
  double shear_start = 0;

  static Sim::Params params(const Config& c, const Wet& model) {
    Sim::Params sp;
    try {
      sp.dt = model.get<LinearViscoelastic<>>().collision_time(mean_pair_mass(c)) /
              c.steps_per_collision;
    } catch (const std::invalid_argument& e) { // said in the options' terms too
      refuse("--damping %g: two mean spheres (--density %g, --mean-radius %g) on --stiffness %g "
             "would not bounce (overdamped); lower --damping, or raise --stiffness or --density "
             "(%s)",
             c.damping, c.density, c.mean_radius, c.stiffness, e.what());
    }
    sp.skin = c.skin;
    sp.threads = c.threads;
    sp.sort_every = c.sort_every;
    return sp;
  }

  explicit Cell(const Config& c)
      : cfg(c), sim(make_model(c, c.friction), params(c, make_model(c, c.friction)),
                    Wedge<>(c.angle_deg * pi<double> / 180), make_liquid(c)),
        omega(2 * pi<double> * c.rotation) {
    sim.set_wall_model(make_model(c, c.wall_friction));
    auto& w = sim.walls();
    w.add(CylinderWall<>(c.outer_radius, Side::inside));         // rotates once shearing starts
    w.add(CylinderWall<>(c.inner_radius, Side::outside));        // fixed
    w.add(AnnulusWall<>(0, 0, c.split_radius));                  // fixed inner bottom
    w.add(AnnulusWall<>(0, c.split_radius, 2 * c.outer_radius)); // rotating outer bottom
    if (c.rough_bottom)
      glue_bottom();
    place_particles();
  }

  /// A triangular layer of spheres of radius r_p with centres on the floor: fixed inside R_s,
  /// kinematic outside it (carried round with the outer bottom once shearing starts). Without it
  /// the bottom layer of the bed would roll over a smooth floor without resistance.
  void glue_bottom() {
    const double rp = cfg.mean_radius, d = 2 * rp, angle = cfg.angle_deg * pi<double> / 180;
    const bool full = angle > 2 * pi<double> - 1e-9;
    auto& p = sim.particles();
    for (int row = 0;; ++row) {
      const double y = -cfg.outer_radius + row * d * std::sqrt(3.0) / 2;
      if (y > cfg.outer_radius)
        break;
      for (double x = -cfg.outer_radius + (row % 2) * rp; x < cfg.outer_radius; x += d) {
        const double rho = std::hypot(x, y), theta = Wedge<>::azimuth({x, y, 0});
        if (rho < cfg.inner_radius + rp || rho > cfg.outer_radius - rp)
          continue;
        if (!full && (theta >= angle || theta * rho < rp || (angle - theta) * rho < rp))
          continue;
        const bool moves = rho >= cfg.split_radius;
        const Index k =
            p.add({x, y, 0}, rp, cfg.density, moves ? Motion::kinematic : Motion::fixed);
        if (moves) {
          carried.push_back(k);
          carried_id.push_back(p.id[k]);
          carried_radius.push_back(rho);
        }
      }
    }
  }

  /// Sets the velocity of the carried bottom spheres to the rotating bottom's (before a step)
  /// and puts them back on their circle (after it: the straight drift of one step would let them
  /// spiral outwards by (omega dt)^2 / 2 of the radius per step).
  void drive_bottom(double w) {
    auto& p = sim.particles();
    for (Index k : carried) {
      p.v[k] = Vec3<double>(-w * p.x[k][1], w * p.x[k][0], 0);
      p.w[k] = Vec3<double>(0, 0, w);
    }
  }
  void keep_on_circles() {
    auto& p = sim.particles();
    locate_carried();
    for (std::size_t q = 0; q < carried.size(); ++q) {
      auto& x = p.x[carried[q]];
      const double s = carried_radius[q] / std::hypot(x[0], x[1]);
      x[0] *= s;
      x[1] *= s;
    }
  }

  /// The z-torque of the free spheres' contacts on the carried bottom spheres: the bed's drag on
  /// the rotating bottom, which reaches it through them (torque_from_free; 0 without them). The
  /// carried spheres' contacts with the fixed ones at the split are left out.
  double carried_torque_z() {
    locate_carried();
    std::vector<char> marked(sim.particles().size(), 0);
    for (Index k : carried)
      marked[k] = 1;
    return torque_from_free(sim.model(), sim.particles(), sim.neighbors().pairs(), sim.domain(),
                            marked)[2];
  }

  std::size_t glued() const {
    std::size_t n = 0;
    for (auto m : sim.particles().motion)
      n += m != Motion::free;
    return n;
  }

  /// Storage indices of the carried spheres, found again from their ids when the list was
  /// rebuilt since the last look (with sort_every the simulation may have reordered storage) or
  /// the particle count changed (a checkpoint was loaded).
  void locate_carried() {
    const auto& p = sim.particles();
    if (carried.empty() ||
        (p.size() == carried_size && sim.neighbors().rebuilds() == carried_rebuilds))
      return;
    std::vector<Index> slot(p.next_id(), Index(-1));
    for (std::size_t k = 0; k < p.size(); ++k)
      slot[p.id[k]] = Index(k);
    for (std::size_t q = 0; q < carried.size(); ++q)
      carried[q] = slot[carried_id[q]];
    carried_size = p.size();
    carried_rebuilds = sim.neighbors().rebuilds();
  }

  std::vector<Index> carried; // storage indices, valid since the last locate_carried()
  std::vector<ParticleId> carried_id;
  std::vector<double> carried_radius;
  std::size_t carried_size = 0, carried_rebuilds = std::size_t(-1);

  void place_particles() {
    const long wanted = particle_count(cfg);
    if (wanted <= 0)
      refuse("--fill-height %g: at --solid-fraction %g it holds no sphere of --mean-radius %g m; "
             "raise the height, lower the radius or set --particles",
             cfg.fill_height, cfg.solid_fraction, cfg.mean_radius);
    const long n = wanted + long(sim.particles().size()); // after the glued layer
    const double base = cfg.rough_bottom ? 2 * cfg.mean_radius : 0;
    const double rmin = min_radius(cfg), rmax = 2 * rmin, d = 2.1 * rmax;
    const double angle = cfg.angle_deg * pi<double> / 180;
    std::mt19937_64 rng(cfg.seed);
    std::uniform_real_distribution<double> radius(rmin, rmax), jitter(-0.02 * d, 0.02 * d);
    auto& p = sim.particles();
    for (int layer = 0; long(p.size()) < n; ++layer) {
      const std::size_t before = p.size();
      const double z = base + rmax + layer * d;
      for (double x = d / 2; x < cfg.outer_radius && long(p.size()) < n; x += d)
        for (double y = -cfg.outer_radius; y < cfg.outer_radius && long(p.size()) < n; y += d) {
          const double rho = std::hypot(x, y), theta = Wedge<>::azimuth({x, y, 0});
          if (rho < cfg.inner_radius + d / 2 || rho > cfg.outer_radius - d / 2)
            continue;
          if (angle < 2 * pi<double> - 1e-9 &&
              (theta * rho < d / 2 || (angle - theta) * rho < d / 2 || theta > angle))
            continue;
          // Drawn one by one: the order in which a call's arguments are evaluated is the
          // compiler's, and drawn inside the call the cell filled differently with GCC and Clang
          // (this is the order GCC took, so GCC's runs are as before).
          const double vx = jitter(rng), vy = jitter(rng), r = radius(rng);
          const double dx = jitter(rng), dy = jitter(rng);
          p.add({x + dx, y + dy, z}, r, cfg.density, Motion::free, {vx, vy, 0});
        }
      if (p.size() == before) // every layer has the same sites: none will ever fit
        refuse("--mean-radius %g: no sphere fits in the cell (the spheres are placed %g m apart, "
               "more than the %g deg wedge between R_i = %g and R_o = %g m can hold); lower "
               "--mean-radius or widen the cell",
               cfg.mean_radius, d, cfg.angle_deg, cfg.inner_radius, cfg.outer_radius);
    }
  }

  void set_rotation(double w) {
    sim.walls().of_type<CylinderWall<>>()[0].set_omega(w);
    sim.walls().of_type<AnnulusWall<>>()[1].set_omega(w);
    rotation_now = w;
  }
  double rotation_now = 0;

  void step() {
    locate_carried();
    if (!carried.empty() && rotation_now != 0)
      drive_bottom(rotation_now);
    sim.step();
    if (!carried.empty() && rotation_now != 0)
      keep_on_circles();
  }

  double global_shear() const {
    return omega * cfg.outer_radius * (sim.time() - shear_start) /
           (cfg.outer_radius - cfg.inner_radius);
  }

  /// Potential energy of the particles above their resting height on the floor.
  double potential_energy() const {
    const auto& p = sim.particles();
    double e = 0;
    for (std::size_t k = 0; k < p.size(); ++k)
      e += p.m[k] * 9.81 * std::max(p.x[k][2] - p.r[k], 0.0);
    return e;
  }

  double elastic_energy() const {
    const auto& p = sim.particles();
    const auto& l = sim.neighbors().pairs();
    const auto& law = sim.model().get<LinearViscoelastic<>>();
    double e = 0;
    for (std::size_t k = 0; k < l.size(); ++k) {
      const Vec3<double> d = sim.domain().image_position(l.image[k], p.x[l.j[k]]) - p.x[l.i[k]];
      e += law.elastic_energy(p.r[l.i[k]] + p.r[l.j[k]] - d.norm());
    }
    return e;
  }
};

/// Contacts, wet contacts (bridges holding liquid) and wet contacts per particle.
struct ContactCounts {
  std::size_t contacts = 0, wet = 0;
  double wet_volume = 0; // liquid in the wet bridges [m^3]
  std::vector<double> wet_per_particle;
};

inline ContactCounts count_contacts(const Sim& sim) {
  ContactCounts c;
  const auto& l = sim.neighbors().pairs();
  c.wet_per_particle.assign(sim.particles().size(), 0);
  for (std::size_t k = 0; k < l.size(); ++k) {
    const auto& b = Wet::state_of<Cap>(l.state[k]);
    if (!Cap::bonded(b))
      continue;
    ++c.contacts;
    if (b.volume > 0) {
      ++c.wet;
      c.wet_volume += b.volume;
      ++c.wet_per_particle[l.i[k]];
      ++c.wet_per_particle[l.j[k]];
    }
  }
  return c;
}

/// One line of progress on long work: phase, simulated time, speed and time left.

} // namespace split_bottom
