// Liquid migration (paper Sec. II C-D, eqs. 4-6): formation, rupture, the V_max cap, walls,
// conservation and determinism, and the initial conditions A and B.

#include "catch_compat.hpp"

#include <cmath>
#include <random>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
using Cap = WillettCapillary<>;
constexpr double nl = 1e-12; // one nanolitre in m^3
constexpr double r = 1.1e-3; // mean radius

Cap::state_type& bridge(Wet::state_type& s) {
  return Wet::state_of<Cap>(s);
}
const Cap::state_type& bridge(const Wet::state_type& s) {
  return Wet::state_of<Cap>(s);
}

/// A hand-made contact list for testing the rules directly: bridges on chosen pairs.
struct Cluster {
  Wet model;
  Particles<> p;
  PairList<Wet::state_type> pairs;
  Walls<Wet, PlaneWall<>> walls;
  LiquidMigration<> liquid;
  ContactEvents<double> pair_events, wall_events;

  explicit Cluster(int n, LiquidMigration<>::Params lp = {}) : liquid(lp) {
    for (int k = 0; k < n; ++k)
      p.add({3.0 * r * k, 0, 0}, r, 2000);
    liquid.resize(p.size());
  }
  std::size_t bond(Index a, Index b, double volume) {
    Wet::state_type s{};
    model.get<Cap>().set_volume(bridge(s), volume, r, r, false);
    pairs.push(a, b, Box<>::identity, s);
    return pairs.size() - 1;
  }
  /// What the force loop does at a rupture: report the volume, clear the state.
  void rupture(std::size_t k) {
    pair_events.ruptured(Index(k), bridge(pairs.state[k]).volume);
    bridge(pairs.state[k]) = Cap::state_type{};
  }
  double volume(std::size_t k) { return bridge(pairs.state[k]).volume; }
  double total() { return liquid.balance<Wet>(pairs, walls).total(); }
  void migrate() {
    liquid.migrate(model, p, pairs, walls, pair_events, wall_events);
    pair_events.clear();
  }
  /// migrate() given the pairs of each particle, as Simulation does.
  void migrate_with_rows() {
    PairIncidence rows;
    rows.build(pairs, p.size());
    liquid.migrate(model, p, pairs, rows, walls, pair_events, wall_events);
    pair_events.clear();
  }
};

} // namespace

TEST_CASE("formation takes min(V_f^i + V_f^j, V_max) in proportion to the films (eq. 4)",
          "[liquid]") {
  Cluster c(4);
  c.liquid.film = {30 * nl, 20 * nl, 5 * nl, 0};
  const auto k01 = c.bond(0, 1, 0); // formed dry this step (as the force loop does)
  const auto k23 = c.bond(2, 3, 0);
  c.pair_events.formed(Index(k01), 0.0);
  c.pair_events.formed(Index(k23), 0.0);
  c.migrate();
  CHECK(c.volume(k01) == Approx(40 * nl).epsilon(1e-14)); // capped at V_max
  CHECK(c.liquid.film[0] == Approx(30 * nl - 40 * nl * 30 / 50).epsilon(1e-14));
  CHECK(c.liquid.film[1] == Approx(20 * nl - 40 * nl * 20 / 50).epsilon(1e-14));
  CHECK(c.volume(k23) == Approx(5 * nl).epsilon(1e-14)); // all of both films
  CHECK(c.liquid.film[2] == 0.0);
  CHECK(c.liquid.film[3] == 0.0);
  CHECK(c.total() == Approx(55 * nl).epsilon(1e-15));
}

TEST_CASE("empty films make a dry contact; V_min stays in the film", "[liquid]") {
  LiquidMigration<>::Params lp;
  lp.min_volume = 4 * nl;
  Cluster c(4, lp);
  c.liquid.film = {3 * nl, 2 * nl, 10 * nl, 4 * nl};
  const auto dry = c.bond(0, 1, 0), wet = c.bond(2, 3, 0);
  c.pair_events.formed(Index(dry), 0.0);
  c.pair_events.formed(Index(wet), 0.0);
  c.migrate();
  CHECK(c.volume(dry) == 0.0); // nothing above V_min
  CHECK(Cap::bonded(bridge(c.pairs.state[dry])));
  CHECK(c.volume(wet) == Approx(6 * nl).epsilon(1e-14)); // 10 - 4 from particle 2, none from 3
  CHECK(c.liquid.film[2] == Approx(4 * nl).epsilon(1e-14));
  CHECK(c.liquid.film[3] == Approx(4 * nl).epsilon(1e-14));
}

TEST_CASE("rupture in a chain: half to each side's other bridges, or to its film (eq. 6)",
          "[liquid]") {
  // 0 - 1 - 2 - 3: rupture 1-2. Particle 1 shares its half with bridge 0-1, particle 2 with 2-3.
  Cluster c(4);
  const auto k01 = c.bond(0, 1, 10 * nl), k12 = c.bond(1, 2, 30 * nl), k23 = c.bond(2, 3, 35 * nl);
  c.liquid.film = {1 * nl, 2 * nl, 3 * nl, 4 * nl};
  const double before = c.total();
  c.rupture(k12);
  c.migrate();
  CHECK(c.volume(k01) == Approx(25 * nl).epsilon(1e-14));
  CHECK(c.volume(k23) == Approx(40 * nl).epsilon(1e-14)); // 35 + 15 capped at V_max = 40
  CHECK(c.liquid.film[2] == Approx(3 * nl + 10 * nl).epsilon(1e-14)); // the excess to side 2
  CHECK(c.liquid.film[1] == Approx(2 * nl).epsilon(1e-14));
  CHECK(c.total() == Approx(before).epsilon(1e-15));

  // Now rupture 0-1: particle 0 has no other bridge (its half goes to its film), particle 1 has
  // none left either.
  c.rupture(k01);
  c.migrate();
  CHECK(c.liquid.film[0] == Approx(1 * nl + 12.5 * nl).epsilon(1e-14));
  CHECK(c.liquid.film[1] == Approx(2 * nl + 12.5 * nl).epsilon(1e-14));
  CHECK(c.total() == Approx(before).epsilon(1e-15));
}

TEST_CASE("rupture in a star shares equally over the other wet bridges only", "[liquid]") {
  // Centre 0 bridged to 1..4; 0-4 is a dry contact (V = 0); rupture 0-1 (24 nl).
  Cluster c(5);
  const auto k1 = c.bond(0, 1, 24 * nl), k2 = c.bond(0, 2, 5 * nl), k3 = c.bond(0, 3, 38 * nl),
             k4 = c.bond(0, 4, 0);
  c.rupture(k1);
  c.migrate();
  // Side 0 gives 12 nl over its 2 wet bridges: 6 each; 0-3 overflows by 4 into film 0.
  CHECK(c.volume(k2) == Approx(11 * nl).epsilon(1e-14));
  CHECK(c.volume(k3) == Approx(40 * nl).epsilon(1e-14));
  CHECK(c.volume(k4) == 0.0);
  CHECK(c.liquid.film[0] == Approx(4 * nl).epsilon(1e-14));
  CHECK(c.liquid.film[1] == Approx(12 * nl).epsilon(1e-14)); // no other bridge: to the film

  SECTION("with RuptureShare::all_contacts the dry contact takes a share too") {
    LiquidMigration<>::Params lp;
    lp.share = RuptureShare::all_contacts;
    Cluster d(5, lp);
    const auto a = d.bond(0, 1, 24 * nl), b = d.bond(0, 2, 5 * nl), e = d.bond(0, 4, 0);
    d.rupture(a);
    d.migrate();
    CHECK(d.volume(b) == Approx(11 * nl).epsilon(1e-14));
    CHECK(d.volume(e) == Approx(6 * nl).epsilon(1e-14));
  }
  SECTION("a distribution coefficient sends part of each half straight to the film") {
    LiquidMigration<>::Params lp;
    lp.to_film = 0.25;
    Cluster d(3, lp);
    const auto a = d.bond(0, 1, 24 * nl), b = d.bond(0, 2, 5 * nl);
    d.rupture(a);
    d.migrate();
    CHECK(d.liquid.film[0] == Approx(3 * nl).epsilon(1e-14));
    CHECK(d.volume(b) == Approx(14 * nl).epsilon(1e-14));
  }
}

TEST_CASE("simultaneous ruptures and formations are applied independently of event order",
          "[liquid]") {
  // Particle 0 loses bridges to 1 and 2 in the same step; its halves go to 0-3 only, which also
  // receives from particle 3's own rupture with 4. Bridge 0-3 overflows: each end takes back its
  // share of the excess.
  auto run = [](bool reversed) {
    Cluster c(5);
    const auto k01 = c.bond(0, 1, 20 * nl), k02 = c.bond(0, 2, 16 * nl),
               k03 = c.bond(0, 3, 10 * nl), k34 = c.bond(3, 4, 30 * nl);
    std::vector<std::size_t> order = {k01, k02, k34};
    if (reversed)
      std::reverse(order.begin(), order.end());
    for (auto k : order)
      c.rupture(k);
    c.migrate();
    return std::make_tuple(c.volume(k03), c.liquid.film[0], c.liquid.film[3], c.total());
  };
  const auto [v, f0, f3, total] = run(false);
  CHECK(run(true) == std::make_tuple(v, f0, f3, total));
  // Side 0 sends 10 + 8 = 18 nl, side 3 sends 15 nl: 10 + 33 = 43 nl, 3 nl over V_max.
  CHECK(v == Approx(40 * nl).epsilon(1e-14));
  CHECK(f0 == Approx(3 * nl * 18 / 33).epsilon(1e-13));
  CHECK(f3 == Approx(3 * nl * 15 / 33).epsilon(1e-13));
  CHECK(total == Approx(76 * nl).epsilon(1e-15));
}

TEST_CASE("migration given each particle's pairs: the same rules, steps apart, stale rows refused",
          "[liquid]") {
  // The scene of the test above, then a second step in which the overflowing bridge 0-3
  // ruptures while 3-5 forms: only this step's ruptured ends may share (0 and 3 were marked
  // in the first step too; 1, 2 and 4 were, and must not be now).
  Cluster c(6);
  const auto k01 = c.bond(0, 1, 20 * nl), k02 = c.bond(0, 2, 16 * nl), k03 = c.bond(0, 3, 10 * nl),
             k34 = c.bond(3, 4, 30 * nl), k15 = c.bond(1, 5, 8 * nl);
  for (auto k : {k01, k02, k34})
    c.rupture(k);
  c.migrate_with_rows();
  CHECK(c.volume(k03) == Approx(40 * nl).epsilon(1e-14));
  CHECK(c.liquid.film[0] == Approx(3 * nl * 18 / 33).epsilon(1e-13));
  CHECK(c.liquid.film[1] == Approx(0.0).margin(1e-30)); // its half went to 1-5
  CHECK(c.volume(k15) == Approx(18 * nl).epsilon(1e-14));
  CHECK(c.liquid.film[2] == Approx(8 * nl).epsilon(1e-14));
  CHECK(c.liquid.film[4] == Approx(15 * nl).epsilon(1e-14));

  const double before = c.total(), f0 = c.liquid.film[0], f3 = c.liquid.film[3];
  const auto k35 = c.bond(3, 5, 0);
  c.rupture(k03);
  c.pair_events.formed(Index(k35), 0.0);
  c.migrate_with_rows();
  // 0 has no wet bridge left: 20 nl to its film. 3 has only the new, still empty bridge 3-5
  // (it receives nothing: it was not wet when 0-3 broke): 20 nl to its film, then 3-5 takes
  // films 3 and 5 (0) in proportion, i.e. all of film 3.
  CHECK(c.liquid.film[0] == Approx(f0 + 20 * nl).epsilon(1e-14));
  CHECK(c.volume(k35) == Approx(f3 + 20 * nl).epsilon(1e-13));
  CHECK(c.liquid.film[3] == Approx(0.0).margin(1e-24));
  CHECK(c.volume(k15) == Approx(18 * nl).epsilon(1e-14)); // 1 was marked only last step
  CHECK(c.total() == Approx(before).epsilon(1e-15));

  PairIncidence stale;
  stale.build(c.pairs, c.p.size());
  c.rupture(c.bond(2, 4, 5 * nl)); // a wet rupture: the step needs the rows
  const std::vector<double> films = c.liquid.film;
  CHECK_THROWS_WITH(
      c.liquid.migrate(c.model, c.p, c.pairs, stale, c.walls, c.pair_events, c.wall_events),
      Has("'rows.entry.size()' = 12") && Has("= 14"));
  CHECK(c.liquid.film == films); // refused before anything moved
  c.migrate_with_rows();         // the 5 nl of 2-4 back in films 2 and 4 (no other wet bridge)
  CHECK(c.total() == Approx(before + 5 * nl).epsilon(1e-15));
  CHECK(c.liquid.film[4] == Approx(films[4] + 2.5 * nl).epsilon(1e-14));
}

TEST_CASE("two spheres: bridge from films, force, rupture at S_c, liquid back in the films",
          "[liquid]") {
  Simulation<Wet, Box<>, WallTypes<>, LiquidMigration<>>::Params sp;
  sp.dt = 1e-5;
  sp.gravity.setZero();
  Simulation<Wet, Box<>, WallTypes<>, LiquidMigration<>> sim(Wet{}, sp);
  auto& p = sim.particles();
  p.add({0, 0, 0}, r, 2000, Motion::kinematic, {0.005, 0, 0});
  p.add({2 * r + 2e-6, 0, 0}, r, 2000, Motion::kinematic, {-0.005, 0, 0});
  sim.detect();
  sim.liquid().film = {12 * nl, 8 * nl};
  const Cap& cap = sim.model().get<Cap>();
  const double f_max = 2 * pi<double> * r * 0.01 * std::cos(20 * pi<double> / 180);
  bool formed = false, ruptured = false;
  int formed_at = -1;
  double gap_at_rupture = 0, volume_at_rupture = 0;
  for (int step = 0; step < 20000 && !ruptured; ++step) {
    if (step == 200)
      p.v[0][0] = -0.005, p.v[1][0] = 0.005; // now pull apart
    sim.step();
    const double gap = (p.x[1] - p.x[0]).norm() - 2 * r;
    for (const auto& e : sim.pair_events()) {
      if (e.kind == EventKind::formed)
        formed = true, formed_at = step;
      if (e.kind == EventKind::ruptured) {
        ruptured = true;
        gap_at_rupture = gap;
        volume_at_rupture = e.volume;
      }
    }
    if (formed && !ruptured && sim.neighbors().pairs().size() == 1) {
      const auto& s = bridge(sim.neighbors().pairs().state[0]);
      CHECK(s.volume == Approx(20 * nl).epsilon(1e-14));
      CHECK(sim.liquid().film[0] == 0.0);
      if (gap < 0 && step > formed_at) {
        // Kinematic particles feel the force without moving: elastic plus dashpot minus the
        // capillary force, which acts from the step after formation (the films fill the bridge
        // at the end of the formation step).
        CHECK(-p.f[0][0] ==
              Approx(120 * -gap - f_max + 5e-3 * 0.01 * (step < 200 ? 1 : -1)).margin(1e-9));
      }
    }
  }
  REQUIRE(formed);
  REQUIRE(ruptured);
  CHECK(volume_at_rupture == Approx(20 * nl).epsilon(1e-14));
  const double sc = cap.rupture_distance(20 * nl);
  CHECK(gap_at_rupture > sc);
  CHECK(gap_at_rupture < sc + 0.01 * sp.dt + 1e-12); // within one step's travel
  CHECK(sim.liquid().film[0] == Approx(10 * nl).epsilon(1e-14));
  CHECK(sim.liquid().film[1] == Approx(10 * nl).epsilon(1e-14));
}

TEST_CASE("particle-wall bridges form from the film and return all of it on rupture", "[liquid]") {
  using Sim = Simulation<Wet, Box<>, WallTypes<PlaneWall<>>, LiquidMigration<>>;
  Sim::Params sp;
  sp.gravity.setZero();
  Sim sim(Wet{}, sp);
  sim.walls().add(PlaneWall<>({0, 0, 0}, {0, 0, 1}));
  auto& p = sim.particles();
  p.add({0, 0, r + 1e-6}, r, 2000, Motion::kinematic, {0, 0, -0.005});
  sim.detect();
  sim.liquid().film = {55 * nl};
  double wall_volume = 0;
  bool ruptured = false;
  for (int step = 0; step < 20000 && !ruptured; ++step) {
    if (step == 100)
      p.v[0][2] = 0.005;
    sim.step();
    const auto& list = sim.walls().contacts<PlaneWall<>>();
    if (list.size() == 1)
      wall_volume = std::max(wall_volume, bridge(list.state[0]).volume);
    for (const auto& e : sim.wall_events()) {
      if (e.kind != EventKind::ruptured)
        continue;
      ruptured = true;
      const double gap = p.x[0][2] - r;
      const double sc = sim.model().get<Cap>().rupture_distance(40 * nl);
      CHECK(gap > sc);
      CHECK(gap < sc + 0.005 * sp.dt + 1e-12);
    }
  }
  REQUIRE(ruptured);
  CHECK(wall_volume == Approx(40 * nl).epsilon(1e-14)); // V_max: 15 nl stayed in the film
  CHECK(sim.liquid().film[0] == Approx(55 * nl).epsilon(1e-14));
}
