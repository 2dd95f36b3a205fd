// The hard cases (ctest label "stability"): each asserts that nothing becomes NaN or infinite,
// that energy stays bounded, that liquid is conserved, or that a clear exception names the
// offending parameter before anything runs.

#include "catch_compat.hpp"
#include "test_scale.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

using Dry = ContactModel<LinearViscoelastic<>>;
using DryFriction = ContactModel<LinearViscoelastic<>, SlidingFriction<>>;
using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
using Cap = WillettCapillary<>;
template <class Model, class Liquid = NoLiquid>
using BoxSim = Simulation<Model, Box<>, WallTypes<PlaneWall<>>, Liquid>;

constexpr double rho = 2000, rp = 1.1e-3;

bool finite(const Particles<>& p) {
  for (std::size_t k = 0; k < p.size(); ++k)
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(p.x[k][a]) || !std::isfinite(p.v[k][a]) || !std::isfinite(p.w[k][a]) ||
          !std::isfinite(p.f[k][a]) || !std::isfinite(p.torque[k][a]))
        return false;
  return true;
}

/// Kinetic plus elastic (normal springs) plus gravitational energy of a dry or wet scene.
template <class Sim> double energy(const Sim& sim, const Vec3<double>& g) {
  const auto& p = sim.particles();
  double e = kinetic_energy(p) + gravitational_energy(p, g);
  const auto& l = sim.neighbors().pairs();
  const auto& law = sim.model().template get<LinearViscoelastic<>>();
  for (std::size_t k = 0; k < l.size(); ++k) {
    const double d = (sim.domain().image_position(l.image[k], p.x[l.j[k]]) - p.x[l.i[k]]).norm();
    e += law.elastic_energy(p.r[l.i[k]] + p.r[l.j[k]] - d);
  }
  return e;
}

Wet wet_model(double formation = 0) {
  Cap::Params cp;
  cp.formation_volume = formation;
  return Wet(LinearViscoelastic<>(), Cap(cp), SlidingFriction<>());
}

LiquidMigration<> migration(double vmax = 40e-12) {
  LiquidMigration<>::Params lp;
  lp.max_volume = vmax;
  return LiquidMigration<>(lp);
}

/// A loose random bed of n spheres in a periodic box over a floor.
template <class Sim>
void fill(Sim& sim, int n, unsigned seed, double rmin = 0.8 * rp, double rmax = 1.2 * rp) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double L = sim.domain().length(0), cell = 2.6 * rmax;
  const int per = int(L / cell);
  for (int k = 0; k < n; ++k) {
    const int ix = k % per, iy = (k / per) % per, iz = k / (per * per);
    const Vec3<double> x((ix + 0.5) * cell, (iy + 0.5) * cell,
                         rmax + iz * cell + 0.2 * rmax * u(rng));
    sim.particles().add(x, rmin + (rmax - rmin) * u(rng), rho);
  }
  sim.walls().add(PlaneWall<>({0, 0, 0}, {0, 0, 1}));
}

Box<> box(double L) {
  return Box<>({0, 0, 0}, {L, L, 0}, true, true);
}

double dt_of(double fraction_of_tc = 1.0 / 50) {
  return LinearViscoelastic<>().collision_time(0.5 * rho * 4.0 / 3 * pi<double> *
                                               std::pow(0.8 * rp, 3)) *
         fraction_of_tc;
}

/// Two spheres of radius r at centre distance d along x, optional approach speed.
template <class Sim> void pair(Sim& sim, double r1, double r2, double d, double speed = 0) {
  sim.particles().add({0, 0, 0}, r1, rho, Motion::free, {speed / 2, 0, 0});
  sim.particles().add({d, 0, 0}, r2, rho, Motion::free, {-speed / 2, 0, 0});
}

const Vec3<double> no_gravity(0, 0, 0), gravity(0, 0, -9.81);

} // namespace

TEST_CASE("a bridge of 1e-30 m^3 stays finite and ruptures at its own S_c", "[stability]") {
  const double v = 1e-30;
  const Wet model = wet_model(v);
  Simulation<Wet> sim(model, {1e-6, 1e-4, no_gravity});
  pair(sim, rp, rp, 2 * rp - 1e-6, -0.05); // touching, separating at 5 cm/s
  const double sc = model.get<Cap>().rupture_distance(v);
  REQUIRE(sc < 1e-9);
  bool formed = false, ruptured = false;
  for (int s = 0; s < 20000 && !ruptured; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
    for (const auto& e : sim.pair_events()) {
      formed |= e.kind == EventKind::formed;
      if (e.kind == EventKind::ruptured) {
        ruptured = true;
        const auto& p = sim.particles();
        const double gap = (p.x[1] - p.x[0]).norm() - 2 * rp;
        CHECK(gap > sc);
        CHECK(gap < sc + 2 * 0.05 * 1e-6); // within a step of travel
      }
    }
  }
  CHECK(formed);
  CHECK(ruptured);
}

TEST_CASE("a separation of exactly S_c keeps the bridge; beyond it ruptures", "[stability]") {
  const Wet model = wet_model();
  const Cap& cap = model.get<Cap>();
  Particles<> p;
  p.add({0, 0, 0}, rp, rho);
  p.add({1, 0, 0}, rp, rho);
  NeighborList<Wet> nl(1e-3);
  const double v = 20e-12, sc = cap.rupture_distance(v);
  int kept = 0, ruptured = 0;
  for (double gap : {sc * (1 - 1e-9), sc, sc * (1 + 1e-9)}) {
    p.x[1] = {2 * rp + gap, 0, 0};
    nl.rebuild(p, Box<>());
    REQUIRE(nl.pairs().size() == 1);
    cap.set_volume(Wet::state_of<Cap>(nl.pairs().state[0]), v, rp, rp, false);
    ContactEvents<double> ev;
    p.reset_forces(no_gravity);
    evaluate_pairs(model, p, nl.pairs(), Box<>(), 1e-5, ev);
    // The gap as the kernel sees it (2 rp + gap rounds): at S_c exactly the bridge holds.
    const double measured = (p.x[1] - p.x[0]).norm() - 2 * rp;
    CHECK(finite(p));
    if (measured > sc) {
      ++ruptured;
      CHECK(ev.size() == 1);
      CHECK(p.f[0].norm() == 0.0);
    } else {
      ++kept;
      CHECK(ev.size() == 0);
      CHECK_THAT(p.f[0][0], WithinRel(cap.force(measured, v, rp), 1e-12));
    }
  }
  CHECK(kept >= 1);
  CHECK(ruptured >= 1);
}

TEST_CASE("bridges held at exactly V_max: migration keeps them there, conserves liquid",
          "[stability]") {
  const double vmax = 40e-12;
  BoxSim<Wet, LiquidMigration<>> sim(wet_model(), {dt_of(), 2e-4, gravity}, box(0.02),
                                     migration(vmax));
  fill(sim, 200, 3);
  for (int s = 0; s < 3000; ++s)
    sim.step();
  sim.detect();
  // Every touching pair exactly full, films holding more than any bridge can take.
  const auto& cap = sim.model().get<Cap>();
  auto& l = sim.neighbors().pairs();
  const auto& p = sim.particles();
  for (std::size_t k = 0; k < l.size(); ++k) {
    const double d = (sim.domain().image_position(l.image[k], p.x[l.j[k]]) - p.x[l.i[k]]).norm();
    if (d < p.r[l.i[k]] + p.r[l.j[k]])
      cap.set_volume(Wet::state_of<Cap>(l.state[k]), vmax, p.r[l.i[k]], p.r[l.j[k]], false);
  }
  for (auto& f : sim.liquid().film)
    f = 100e-12;
  sim.invalidate();
  const double before = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls()).total();
  for (int s = 0; s < 3000; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
  }
  const auto& l2 = sim.neighbors().pairs();
  for (std::size_t k = 0; k < l2.size(); ++k)
    CHECK(Wet::state_of<Cap>(l2.state[k]).volume <= vmax);
  const double after = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls()).total();
  CHECK_THAT(after, WithinRel(before, 1e-12));
}

TEST_CASE("empty films everywhere: contacts are dry bridges, no liquid appears", "[stability]") {
  BoxSim<Wet, LiquidMigration<>> sim(wet_model(), {dt_of(), 2e-4, gravity}, box(0.02), migration());
  fill(sim, 150, 4);
  for (int s = 0; s < 4000; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
  }
  const auto b = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls());
  CHECK(b.total() == 0.0);
  for (double f : sim.liquid().film)
    CHECK(f == 0.0);
}

TEST_CASE("two particles at the same centre are pushed apart without NaN", "[stability]") {
  Simulation<DryFriction> sim(DryFriction(), {dt_of(), 1e-4, no_gravity});
  pair(sim, rp, rp, 0.0);
  for (int s = 0; s < 2000; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
  }
  const auto& p = sim.particles();
  CHECK((p.x[1] - p.x[0]).norm() > 2 * rp); // apart now
  CHECK((p.v[0] + p.v[1]).norm() < 1e-12);  // momentum still zero
}

TEST_CASE("an overlap larger than a radius: finite forces, no energy gained", "[stability]") {
  LinearViscoelastic<>::Params np;
  np.damping = 0; // undamped, so energy must be conserved, not merely bounded
  const Dry model{LinearViscoelastic<>(np)};
  Simulation<Dry> sim(model, {dt_of(1.0 / 200), 1e-4, no_gravity});
  pair(sim, rp, rp, 0.7 * rp); // overlap 1.3 rp
  sim.detect();
  const double e0 = energy(sim, no_gravity);
  REQUIRE(e0 > 0);
  double e_max = 0;
  for (int s = 0; s < 4000; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
    e_max = std::max(e_max, energy(sim, no_gravity));
  }
  CHECK(e_max < e0 * (1 + 1e-3));
  CHECK(kinetic_energy(sim.particles()) == Approx(e0).epsilon(1e-3)); // all elastic energy released
}

TEST_CASE("radius ratio 10: pairs found, momentum conserved, nothing blows up", "[stability]") {
  Simulation<DryFriction> sim(DryFriction(), {dt_of(), 2e-4, no_gravity});
  auto& p = sim.particles();
  p.add({0, 0, 0}, 10 * rp, rho);
  // A ring of small spheres flying at the big one.
  for (int k = 0; k < 12; ++k) {
    const double t = 2 * pi<double> * k / 12;
    const Vec3<double> dir(std::cos(t), std::sin(t), 0.1 * std::sin(3 * t));
    p.add(13 * rp * dir.normalized(), rp, rho, Motion::free, -0.1 * dir.normalized());
  }
  Vec3<double> p0 = Vec3<double>::Zero();
  for (std::size_t k = 0; k < p.size(); ++k)
    p0 += p.m[k] * p.v[k];
  const double e0 = kinetic_energy(p);
  int touched = 0;
  for (int s = 0; s < 30000; ++s) {
    sim.step();
    REQUIRE(finite(p));
    touched = std::max<int>(touched, int(sim.neighbors().pairs().size()));
  }
  Vec3<double> p1 = Vec3<double>::Zero();
  for (std::size_t k = 0; k < p.size(); ++k)
    p1 += p.m[k] * p.v[k];
  CHECK(touched >= 12);
  CHECK((p1 - p0).norm() < 1e-12 * p.m[0]);
  CHECK(energy(sim, no_gravity) <= e0 * (1 + 1e-9));
}

TEST_CASE("dt at half the stability limit runs stably", "[stability]") {
  BoxSim<DryFriction> probe(DryFriction(), {1e-9, 2e-4, gravity}, box(0.02));
  fill(probe, 150, 5);
  const double limit = probe.critical_time_step();
  BoxSim<DryFriction> sim(DryFriction(), {0.5 * limit, 2e-4, gravity}, box(0.02));
  fill(sim, 150, 5);
  const double e0 = energy(sim, gravity);
  for (int s = 0; s < 5000; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
  }
  CHECK(energy(sim, gravity) <= e0); // damped contacts and friction only take energy out
}

TEST_CASE("dt at the stability limit is refused before anything moves", "[stability]") {
  BoxSim<DryFriction> probe(DryFriction(), {1e-9, 2e-4, gravity}, box(0.02));
  fill(probe, 20, 6);
  const double limit = probe.critical_time_step();
  // Independent: 2/omega (sqrt(1 + zeta^2) - zeta) for the lightest pair, by hand.
  double m = 1e30;
  for (double mk : probe.particles().m)
    m = std::min(m, mk);
  const double k = 120, c = 5e-3, me = m / 2, w = std::sqrt(k / me),
               z = c / (2 * std::sqrt(k * me));
  CHECK_THAT(limit, WithinRel(2 / w * (std::sqrt(1 + z * z) - z), 1e-12));
  BoxSim<DryFriction> sim(DryFriction(), {limit, 2e-4, gravity}, box(0.02));
  fill(sim, 20, 6);
  const auto x0 = sim.particles().x;
  CHECK_THROWS_WITH(sim.step(), Has("'dt'") && Has("stability limit"));
  CHECK(sim.particles().x == x0);
}

TEST_CASE("dt at twice the stability limit is refused, the wall law's limit too", "[stability]") {
  BoxSim<DryFriction> probe(DryFriction(), {1e-9, 2e-4, gravity}, box(0.02));
  fill(probe, 1, 7);
  // One particle: only wall contacts, m_eff = m.
  const double limit = probe.critical_time_step();
  CHECK_THAT(limit, WithinRel(DryFriction().critical_time_step(probe.particles().m[0]), 1e-12));
  BoxSim<DryFriction> sim(DryFriction(), {2 * limit, 2e-4, gravity}, box(0.02));
  fill(sim, 1, 7);
  CHECK_THROWS_WITH(sim.step(), Has("'dt'"));
  // A stiffer wall law lowers the limit.
  BoxSim<DryFriction> stiff(DryFriction(), {0.9 * limit, 2e-4, gravity}, box(0.02));
  fill(stiff, 1, 7);
  LinearViscoelastic<>::Params np;
  np.stiffness = 1200;
  stiff.set_wall_model(DryFriction(LinearViscoelastic<>(np), SlidingFriction<>()));
  CHECK_THROWS_WITH(stiff.step(), Has("'dt'"));
}

TEST_CASE("impacts at 100 times the usual speed: finite, momentum kept, no energy gained",
          "[stability]") {
  // Usual impact speeds in the cell are about 0.1 m/s; here 10 m/s, enough for the spheres to
  // pass almost through each other.
  LinearViscoelastic<>::Params np;
  np.damping = 0;
  const DryFriction model{LinearViscoelastic<>(np), SlidingFriction<>()};
  Simulation<DryFriction> sim(model, {dt_of(1.0 / 50) / 10, 1e-4, no_gravity});
  auto& p = sim.particles();
  p.add({0, 0, 0}, rp, rho, Motion::free, {5, 0.3, 0});
  p.add({3 * rp, 0.2 * rp, 0}, 0.9 * rp, rho, Motion::free, {-5, 0, 0.1});
  const double e0 = kinetic_energy(p);
  const Vec3<double> q0 = p.m[0] * p.v[0] + p.m[1] * p.v[1];
  for (int s = 0; s < 20000; ++s) {
    sim.step();
    REQUIRE(finite(p));
  }
  const Vec3<double> q1 = p.m[0] * p.v[0] + p.m[1] * p.v[1];
  CHECK((q1 - q0).norm() < 1e-12 * q0.norm());
  CHECK(kinetic_energy(p) <= e0 * (1 + 1e-6)); // friction may only take energy out
}

TEST_CASE("a wet column hangs from a ceiling by capillary force", "[stability]") {
  // Spheres of 0.2 mm: each bridge holds 2 pi r sigma cos(theta) = 1.2e-5 N, each sphere weighs
  // 6.6e-7 N, so a column of 8 hangs (the top bridge carries 5.3e-6 N).
  const double r = 2e-4;
  Simulation<Wet, Box<>, WallTypes<PlaneWall<>>> sim(wet_model(5e-12), {5e-7, 2e-5, gravity});
  sim.walls().add(PlaneWall<>({0, 0, 0}, {0, 0, -1})); // ceiling at z = 0, facing down
  for (int k = 0; k < 8; ++k)
    sim.particles().add({0, 0, -r - k * (2 * r - 1e-7) + 1e-7}, r, rho);
  for (int s = 0; s < 40000; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
  }
  const auto& p = sim.particles();
  // Still hanging: the lowest sphere has not fallen and nothing moves.
  CHECK(p.x[7][2] > -16 * r - 1e-4);
  CHECK(kinetic_energy(p) < 1e-12);
  for (const auto& e : sim.pair_events())
    CHECK(e.kind != EventKind::ruptured);
}

TEST_CASE("tiny films and velocities near underflow stay finite and conserved", "[stability]") {
  BoxSim<Wet, LiquidMigration<>> sim(wet_model(), {dt_of(), 2e-4, gravity}, box(0.02), migration());
  fill(sim, 120, 8);
  for (int s = 0; s < 3000; ++s)
    sim.step();
  const double tiny = 1e-300;
  for (auto& f : sim.liquid().film)
    f = tiny;
  for (auto& v : sim.particles().v)
    v = Vec3<double>(1e-300, -1e-300, 4e-320); // the last one subnormal
  sim.invalidate();
  const double before = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls()).total();
  for (int s = 0; s < 3000; ++s) {
    sim.step();
    REQUIRE(finite(sim.particles()));
  }
  const auto b = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls());
  CHECK(std::isfinite(b.total()));
  CHECK_THAT(b.total(), WithinRel(before, 1e-12));
  for (double f : sim.liquid().film)
    CHECK(f >= 0.0);
}

TEST_CASE("1e6 steps of a resting wet bed: no energy growth, no liquid drift", "[stability]") {
  BoxSim<Wet, LiquidMigration<>> sim(wet_model(), {dt_of(), 2e-4, gravity}, box(0.012),
                                     migration());
  fill(sim, 40, 9);
  for (int s = 0; s < 20000; ++s)
    sim.step();
  sim.detect();
  wet_films_then_bridges(sim.model(), sim.particles(), sim.neighbors().pairs(), sim.domain(),
                         sim.liquid(), 50e-12, 1u);
  sim.invalidate();
  for (int s = 0; s < 20000; ++s)
    sim.step(); // settle with the bridges
  const double l0 = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls()).total();
  const double k0 = kinetic_energy(sim.particles());
  const auto x0 = sim.particles().x;
  double k_max = k0;
  const auto steps = scaled(1000000); // WETDEM_TEST_SCALE shortens it
  for (std::uint64_t s = 0; s < steps; ++s) {
    sim.step();
    if (s % 10000 == 0) {
      REQUIRE(finite(sim.particles()));
      k_max = std::max(k_max, kinetic_energy(sim.particles()));
    }
  }
  const double l1 = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls()).total();
  double moved = 0;
  for (std::size_t k = 0; k < x0.size(); ++k) {
    Vec3<double> d = sim.particles().x[k] - x0[k];
    for (int a = 0; a < 2; ++a)
      d[a] -= 0.012 * std::round(d[a] / 0.012);
    moved = std::max(moved, d.norm());
  }
  // At rest it stays at rest: the motion left decays and never grows, nothing creeps, and the
  // liquid is where it was to round-off.
  CHECK(k_max <= std::max(2 * k0, 1e-18));
  CHECK(kinetic_energy(sim.particles()) <= std::max(k0, 1e-18));
  CHECK(moved < 0.01 * rp);
  CHECK_THAT(l1, WithinRel(l0, 1e-12));
}

TEST_CASE("non-finite input is refused by name", "[stability]") {
  Particles<> p;
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(p.add({nan, 0, 0}, rp, rho), Has("'position'"));
  CHECK_THROWS_WITH(p.add({0, 0, 0}, rp, rho, Motion::free, {inf, 0, 0}), Has("'velocity'"));
  CHECK_THROWS_WITH(p.add({0, 0, 0}, rp, rho, Motion::free, {0, 0, 0}, {0, nan, 0}),
                    Has("'angular_velocity'"));
  CHECK_THROWS_WITH(p.add({0, 0, 0}, nan, rho), Has("'radius'"));
  CHECK(p.empty());
}

TEST_CASE("a NaN or infinity that appears mid-run stops the run with the particle named",
          "[stability]") {
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  // What goes bad: a position, or a velocity (the next drift then makes the position bad).
  for (int what = 0; what < 4; ++what) {
    BoxSim<Wet, LiquidMigration<>> sim(wet_model(), {dt_of(), 2e-4, gravity}, box(12e-3),
                                       migration());
    fill(sim, 40, 3);
    sim.run(20);
    const std::size_t k = 7;
    const auto id = sim.particles().id[k];
    auto& p = sim.particles();
    if (what == 0)
      p.x[k][0] = nan;
    else if (what == 1)
      p.x[k][2] = inf;
    else if (what == 2)
      p.v[k][1] = nan;
    else
      p.v[k][2] = -inf;
    const std::string named = "particle id " + std::to_string(id) + " ";
    // Within two steps: the skin check counts a NaN travel as moved, and the rebuild refuses.
    CHECK_THROWS_WITH(sim.run(2), Has(named) && Has("non-finite position"));
  }
}
