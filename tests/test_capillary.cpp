// Capillary bridges (Willett force, eq. 1; effective radius, eq. 2; rupture distance, eq. 3) and
// their hysteresis: a bridge forms only on touch, follows eq. 1 while the pair separates and
// ruptures just beyond S_c, even after the pair has left the neighbour list's search reach.

#include <wetdem/wetdem.hpp>

#include <cmath>
#include <vector>

#include "catch_compat.hpp"

using namespace wetdem;

namespace {

using V3 = Vec3<double>;
using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>>;

// Table I, written out here independently of the library's defaults.
constexpr double kSigma = 0.01;                       // N/m
const double kTheta = 20.0 * std::acos(-1.0) / 180.0; // rad
const double kPi = std::acos(-1.0);
constexpr double kNl = 1e-12; // one nanolitre in m^3

double ref_reff(double ri, double rj) {
  return 2.0 * ri * rj / (ri + rj);
}

// Eq. 1 with S* = S sqrt(r_eff / V_b).
double ref_force_reff(double gap, double volume, double reff) {
  const double s = gap * std::sqrt(reff / volume);
  return 2.0 * kPi * reff * kSigma * std::cos(kTheta) / (1.0 + 1.05 * s + 2.5 * s * s);
}
double ref_force(double gap, double volume, double ri, double rj) {
  return ref_force_reff(gap, volume, ref_reff(ri, rj));
}
// Eq. 3.
double ref_rupture(double volume) {
  return (1.0 + kTheta / 2.0) * std::cbrt(volume);
}

WillettCapillary<>::Params wet_params(double formation_volume) {
  WillettCapillary<>::Params p;
  p.surface_tension = kSigma;
  p.contact_angle = kTheta;
  p.formation_volume = formation_volume;
  return p;
}

double transverse(const V3& f, const V3& n) {
  return (f - f.dot(n) * n).norm();
}

} // namespace

TEST_CASE("Willett force and rupture distance match eqs. 1-3", "[capillary]") {
  const WillettCapillary<> law(wet_params(0.0));

  // Reference card numbers: S_c(40 nl) = 0.40 mm, S_c(11 nl) = 0.26 mm (two digits).
  CHECK_THAT(law.rupture_distance(40 * kNl), WithinAbs(0.40e-3, 0.005e-3));
  CHECK_THAT(law.rupture_distance(11 * kNl), WithinAbs(0.26e-3, 0.005e-3));
  CHECK(law.rupture_distance(0.0) == 0.0);
  // Hand value: 2 pi (1 mm) (0.01 N/m) cos(20 deg) = 5.9043e-5 N at contact.
  CHECK_THAT(law.force(0.0, 40 * kNl, 1e-3), WithinRel(5.9043e-5, 1e-4));
  // No liquid, no force.
  CHECK(law.force(1e-5, 0.0, 1e-3) == 0.0);

  const std::vector<double> gaps = {0.0, 1e-6, 2e-5, 1e-4, 2.5e-4, 3.9e-4};
  const std::vector<double> volumes = {1 * kNl, 11 * kNl, 30 * kNl, 40 * kNl};
  const std::vector<std::pair<double, double>> radii = {
      {1.1e-3, 1.1e-3}, {0.7e-3, 1.4e-3}, {1.5e-3, 0.75e-3}, {0.55e-3, 1.0e-3}};
  for (const auto& [ri, rj] : radii) {
    CHECK_THAT(law.effective_radius(ri, rj, false), WithinRel(ref_reff(ri, rj), 1e-14));
    CHECK(law.effective_radius(ri, rj, true) == ri); // flat wall: r_eff = r_i by default
    for (double V : volumes) {
      CHECK_THAT(law.rupture_distance(V), WithinRel(ref_rupture(V), 1e-14));
      for (double S : gaps) {
        INFO("r_i=" << ri << " r_j=" << rj << " V=" << V << " S=" << S);
        CHECK_THAT(law.force(S, V, law.effective_radius(ri, rj, false)),
                   WithinRel(ref_force(S, V, ri, rj), 1e-13));
      }
    }
  }
  // Negative gaps (overlap) give the contact value.
  CHECK_THAT(law.force(-1e-5, 30 * kNl, 1e-3),
             WithinRel(ref_force_reff(0.0, 30 * kNl, 1e-3), 1e-14));

  // The documented alternatives: S* with a fixed mean radius, and the Derjaguin wall radius.
  auto alt = wet_params(0.0);
  alt.separation_radius = SeparationRadius::mean;
  alt.mean_radius = 1.1e-3;
  alt.wall_radius = WallBridgeRadius::derjaguin;
  const WillettCapillary<> law_alt(alt);
  {
    const double ri = 0.7e-3, rj = 1.4e-3, V = 20 * kNl, S = 1e-4;
    const double reff = ref_reff(ri, rj);
    const double s = S * std::sqrt(1.1e-3 / V);
    CHECK_THAT(law_alt.force(S, V, reff),
               WithinRel(2 * kPi * reff * kSigma * std::cos(kTheta) / (1 + 1.05 * s + 2.5 * s * s),
                         1e-13));
    CHECK(law_alt.effective_radius(ri, rj, true) == 2 * ri);
  }
}

TEST_CASE("a tapered bridge force falls linearly to zero over the last part of S_c",
          "[capillary]") {
  const double taper = 0.1, V = 20 * kNl, ri = 0.8e-3, rj = 1.1e-3;
  auto params = wet_params(0.0);
  params.taper = taper;
  const WillettCapillary<> law(params);
  const double Sc = ref_rupture(V), reff = ref_reff(ri, rj);
  // Below (1 - taper) S_c eq. 1 unchanged; above it eq. 1 times (S_c - S) / (taper S_c).
  for (double frac : {0.0, 0.5, 0.899, 0.91, 0.95, 0.999, 1.0}) {
    const double S = frac * Sc;
    const double ramp = S <= (1 - taper) * Sc ? 1.0 : (Sc - S) / (taper * Sc);
    INFO("S/S_c = " << frac);
    CHECK_THAT(law.force(S, V, reff),
               WithinAbs(ref_force_reff(S, V, reff) * ramp, 1e-13 * ramp + 1e-20));
  }
  // Continuous where the taper starts.
  const double start = (1 - taper) * Sc;
  CHECK_THAT(law.force(start * (1 + 1e-9), V, reff), WithinRel(law.force(start, V, reff), 1e-7));

  // The contact loop applies the same taper to a bridged pair pulled into the taper region.
  using Model = ContactModel<LinearViscoelastic<>, WillettCapillary<>>;
  const Model model(LinearViscoelastic<>(), law);
  const V3 u = V3(0.3, -1.0, 0.2).normalized();
  const double S = 0.96 * Sc;
  Particles<> p;
  p.add(V3::Zero(), ri, 2000.0);
  p.add((ri + rj + S) * u, rj, 2000.0);
  NeighborList<Model> nl(1e-3);
  const Box<> open;
  nl.rebuild(p, open);
  REQUIRE(nl.pairs().size() == 1);
  law.set_volume(Model::state_of<WillettCapillary<>>(nl.pairs().state[0]), V, ri, rj, false);
  p.reset_forces(V3::Zero());
  ContactEvents<double> ev;
  evaluate_pairs(model, p, nl.pairs(), open, 1e-5, ev);
  const double expected = ref_force_reff(S, V, reff) * (Sc - S) / (taper * Sc);
  CHECK_THAT(p.f[0].dot(u), WithinRel(expected, 1e-9));
  CHECK(ev.size() == 0);
}

TEST_CASE("the contact loop applies eq. 1 on a bridged pair and 2 pi r sigma cos(theta) in "
          "overlap",
          "[capillary]") {
  const double k = 120.0;
  LinearViscoelastic<>::Params lp;
  lp.stiffness = k;
  lp.damping = 5e-3;

  struct Case {
    double gap, V, ri, rj;
  };
  const std::vector<Case> cases = {{5e-5, 30 * kNl, 1.0e-3, 1.0e-3},
                                   {2e-4, 40 * kNl, 0.6e-3, 1.2e-3},
                                   {1e-5, 11 * kNl, 1.3e-3, 0.65e-3},
                                   {3e-4, 20 * kNl, 0.8e-3, 1.1e-3}};
  const V3 u = V3(1.0, 2.0, -0.5).normalized();
  const Box<> open;

  SECTION("apart, bridged through set_volume") {
    const Wet model(LinearViscoelastic<>(lp), WillettCapillary<>(wet_params(0.0)));
    for (const auto& c : cases) {
      INFO("gap=" << c.gap << " V=" << c.V << " r_i=" << c.ri << " r_j=" << c.rj);
      Particles<> p;
      const V3 x0(1e-3, -2e-3, 3e-3);
      p.add(x0, c.ri, 2000.0);
      p.add(x0 + (c.ri + c.rj + c.gap) * u, c.rj, 2000.0);
      NeighborList<Wet> nl(1e-3);
      nl.rebuild(p, open);
      REQUIRE(nl.pairs().size() == 1);
      auto& st = Wet::state_of<WillettCapillary<>>(nl.pairs().state[0]);
      model.get<WillettCapillary<>>().set_volume(st, c.V, p.r[nl.pairs().i[0]],
                                                 p.r[nl.pairs().j[0]], false);
      REQUIRE(Wet::bonded(nl.pairs().state[0]));

      p.reset_forces(V3::Zero());
      ContactEvents<double> ev;
      evaluate_pairs(model, p, nl.pairs(), open, 1e-5, ev);
      CHECK(ev.size() == 0);
      const double expected = ref_force(c.gap, c.V, c.ri, c.rj);
      // Attraction: the force on particle 0 points towards particle 1.
      CHECK_THAT(p.f[0].dot(u), WithinRel(expected, 1e-9));
      CHECK(transverse(p.f[0], u) <= 1e-12 * expected);
      CHECK((p.f[0] + p.f[1]).norm() <= 1e-15 * expected);

      // Beyond S_c the same pair ruptures: one event carrying V, no force, no bridge left.
      p.x[1] = x0 + (c.ri + c.rj + ref_rupture(c.V) * (1 + 1e-6)) * u;
      p.reset_forces(V3::Zero());
      evaluate_pairs(model, p, nl.pairs(), open, 1e-5, ev);
      REQUIRE(ev.size() == 1);
      CHECK(ev.events()[0].kind == EventKind::ruptured);
      CHECK(ev.events()[0].volume == c.V);
      CHECK(p.f[0] == V3::Zero());
      CHECK(p.f[1] == V3::Zero());
      CHECK_FALSE(Wet::bonded(nl.pairs().state[0]));
    }
  }

  SECTION("overlapping: capillary part is the contact value, elastic part k delta") {
    for (const auto& c : cases) {
      INFO("V=" << c.V << " r_i=" << c.ri << " r_j=" << c.rj);
      const Wet model(LinearViscoelastic<>(lp), WillettCapillary<>(wet_params(c.V)));
      const double delta = 2e-6;
      Particles<> p;
      p.add(V3::Zero(), c.ri, 2000.0);
      p.add((c.ri + c.rj - delta) * u, c.rj, 2000.0);
      NeighborList<Wet> nl(1e-4);
      nl.rebuild(p, open);
      REQUIRE(nl.pairs().size() == 1);
      p.reset_forces(V3::Zero());
      ContactEvents<double> ev;
      evaluate_pairs(model, p, nl.pairs(), open, 1e-5, ev);
      REQUIRE(ev.size() == 1);
      CHECK(ev.events()[0].kind == EventKind::formed);
      CHECK(ev.events()[0].volume == c.V);
      const double overlap = c.ri + c.rj - (p.x[1] - p.x[0]).norm();
      // Force on 0 along u is -(k delta) + f_cap; at rest the dashpot is silent.
      const double capillary = p.f[0].dot(u) + k * overlap;
      CHECK_THAT(capillary,
                 WithinRel(2 * kPi * ref_reff(c.ri, c.rj) * kSigma * std::cos(kTheta), 1e-9));
      CHECK(transverse(p.f[0], u) <= 1e-12 * k * overlap);

      // A second evaluation keeps the same bridge: no new event, same force.
      const V3 f_first = p.f[0];
      p.reset_forces(V3::Zero());
      ev.clear();
      evaluate_pairs(model, p, nl.pairs(), open, 1e-5, ev);
      CHECK(ev.size() == 0);
      CHECK(p.f[0] == f_first);
    }
  }
}

TEST_CASE("hysteresis: no force on approach, bridge on touch, eq. 1 out to S_c, one rupture",
          "[capillary]") {
  const double V = 30 * kNl, k = 120.0, gamma = 5e-3;
  LinearViscoelastic<>::Params lp;
  lp.stiffness = k;
  lp.damping = gamma;
  const Wet model(LinearViscoelastic<>(lp), WillettCapillary<>(wet_params(V)));
  Simulation<Wet>::Params sp;
  sp.dt = 1e-5;
  sp.skin = 2e-4;
  sp.gravity = V3::Zero();
  Simulation<Wet> sim(model, sp);

  const double r0 = 1.0e-3, r1 = 0.8e-3, speed = 5e-3, gap0 = 0.6e-3;
  const double travel = 2 * speed * sp.dt; // gap change per step
  const double Sc = ref_rupture(V);
  const double fmax = 2 * kPi * ref_reff(r0, r1) * kSigma * std::cos(kTheta);
  REQUIRE(gap0 > Sc);
  const V3 u = V3(2.0, -1.0, 1.0).normalized();
  auto& p = sim.particles();
  p.add(V3(0.01, 0.02, 0.0), r0, 2000.0, Motion::kinematic, speed * u);
  p.add(V3(0.01, 0.02, 0.0) + (r0 + r1 + gap0) * u, r1, 2000.0, Motion::kinematic, -speed * u);

  int formed = 0, ruptured = 0, silent_within_sc = 0, overlap_steps = 0, followed = 0;
  double rupture_gap = -1.0;
  auto geometry = [&](V3& n, double& gap) {
    const V3 d = p.x[1] - p.x[0];
    const double dist = d.norm();
    n = d / dist;
    gap = dist - r0 - r1;
  };
  auto check_overlap = [&](const V3& n, double gap) {
    // Force on 0 along n: -(k delta + gamma vn) + f_cap, vn = (v0 - v1).n.
    const double vn = (p.v[0] - p.v[1]).dot(n);
    const double capillary = p.f[0].dot(n) + k * (-gap) + gamma * vn;
    CHECK_THAT(capillary, WithinRel(fmax, 1e-9));
    ++overlap_steps;
  };

  // Approach until the overlap reaches 3 um.
  bool touched = false;
  for (int s = 0; s < 20000; ++s) {
    sim.step();
    V3 n;
    double gap;
    geometry(n, gap);
    const auto& ev = sim.pair_events();
    for (const auto& e : ev) {
      if (e.kind == EventKind::formed) {
        ++formed;
        CHECK(e.volume == V);
        CHECK(gap < 0.0);
        CHECK(gap > -travel * (1 + 1e-9)); // formed in the step the surfaces met
      } else {
        ++ruptured;
      }
    }
    if (gap > 0.0) {
      REQUIRE_FALSE(touched);
      CHECK(ev.size() == 0);
      CHECK(p.f[0] == V3::Zero());
      CHECK(p.f[1] == V3::Zero());
      if (gap < Sc)
        ++silent_within_sc;
    } else {
      touched = true;
      check_overlap(n, gap);
      if (gap < -3e-6)
        break;
    }
  }
  REQUIRE(touched);
  CHECK(formed == 1);
  CHECK(ruptured == 0);
  // The approach crossed the whole range 0 < S < S_c without any force.
  CHECK(silent_within_sc >= int(0.99 * Sc / travel));

  // Separate slowly.
  p.v[0] = -speed * u;
  p.v[1] = speed * u;
  for (int s = 0; s < 20000; ++s) {
    sim.step();
    V3 n;
    double gap;
    geometry(n, gap);
    const auto& ev = sim.pair_events();
    for (const auto& e : ev) {
      if (e.kind == EventKind::formed) {
        ++formed;
      } else {
        ++ruptured;
        rupture_gap = gap;
        CHECK(e.volume == V);
        const auto& list = sim.neighbors().pairs();
        REQUIRE(e.contact < list.size());
        CHECK(p.id[list.i[e.contact]] == 0);
        CHECK(p.id[list.j[e.contact]] == 1);
      }
    }
    if (gap <= 0.0) {
      check_overlap(n, gap);
    } else if (gap <= Sc) {
      CHECK(ev.size() == 0);
      const double expected = ref_force(gap, V, r0, r1);
      CHECK_THAT(p.f[0].dot(n), WithinRel(expected, 1e-9));
      CHECK(transverse(p.f[0], n) <= 1e-12 * expected);
      CHECK((p.f[0] + p.f[1]).norm() <= 1e-15 * expected);
      ++followed;
    } else {
      CHECK(p.f[0] == V3::Zero());
      CHECK(p.f[1] == V3::Zero());
      if (gap > Sc + 20 * travel)
        break;
    }
  }
  CHECK(formed == 1);
  CHECK(ruptured == 1);
  CHECK(followed >= int(0.99 * Sc / travel));
  CHECK(rupture_gap > Sc);
  CHECK(rupture_gap <= Sc + travel * (1 + 1e-6));
  CHECK(overlap_steps > 0);
}

TEST_CASE("a bridge outlives neighbour-list rebuilds until S_c", "[capillary]") {
  const double V = 30 * kNl;
  const double Sc = ref_rupture(V);
  const Wet model(LinearViscoelastic<>(), WillettCapillary<>(wet_params(V)));
  const double skin = 5e-5;
  REQUIRE(skin < 0.2 * Sc);

  SECTION("particle pair") {
    Simulation<Wet>::Params sp;
    sp.dt = 1e-5;
    sp.skin = skin;
    sp.gravity = V3::Zero();
    Simulation<Wet> sim(model, sp);
    auto& p = sim.particles();
    const double r0 = 1.0e-3, r1 = 1.2e-3, speed = 5e-3;
    const double travel = 2 * speed * sp.dt;
    // Start 0.35 um apart, approaching: the surfaces meet in the fourth step.
    p.add(V3::Zero(), r0, 2000.0, Motion::kinematic, V3(speed, 0.0, 0.0));
    p.add(V3(r0 + r1 + 3.5e-7, 0.0, 0.0), r1, 2000.0, Motion::kinematic, V3(-speed, 0.0, 0.0));
    // Bystanders far from the pair and from each other, moving fast: they trigger rebuilds.
    for (int b = 0; b < 6; ++b)
      p.add(V3(-15e-3 + 6e-3 * b, 10e-3, 0.0), 0.9e-3, 2000.0, Motion::kinematic,
            V3(0.0, 0.0, (b % 2 ? 1.0 : -1.0) * (0.01 + 0.004 * b)));

    int formed = 0;
    for (int s = 0; s < 6; ++s) {
      sim.step();
      for (const auto& e : sim.pair_events()) {
        CHECK(e.kind == EventKind::formed);
        CHECK(s == 3);
        ++formed;
      }
    }
    REQUIRE(formed == 1);
    p.v[0] = V3(-speed, 0.0, 0.0);
    p.v[1] = V3(speed, 0.0, 0.0);

    const std::size_t rebuilds_at_formation = sim.neighbors().rebuilds();
    std::size_t rebuilds_beyond_reach = 0, last_rebuilds = rebuilds_at_formation;
    int ruptures = 0;
    double rupture_gap = -1.0, max_bridged_gap = 0.0;
    for (int s = 0; s < 10000; ++s) {
      sim.step();
      const double gap = (p.x[1] - p.x[0]).norm() - r0 - r1;
      for (const auto& e : sim.pair_events()) {
        CHECK(e.kind == EventKind::ruptured);
        CHECK(e.volume == V);
        ++ruptures;
        rupture_gap = gap;
      }
      const bool rebuilt = sim.neighbors().rebuilds() != last_rebuilds;
      last_rebuilds = sim.neighbors().rebuilds();
      if (gap > 0.0 && gap <= Sc) {
        REQUIRE(ruptures == 0);
        CHECK_THAT(p.f[0].x(), WithinRel(ref_force(gap, V, r0, r1), 1e-9));
        // Still listed and bonded, although a fresh search would not find the pair.
        const auto& list = sim.neighbors().pairs();
        bool listed = false;
        for (std::size_t q = 0; q < list.size(); ++q)
          if (p.id[list.i[q]] == 0 && p.id[list.j[q]] == 1)
            listed = Wet::bonded(list.state[q]);
        CHECK(listed);
        if (rebuilt && gap > skin)
          ++rebuilds_beyond_reach;
        max_bridged_gap = gap;
      }
      if (gap > Sc + 20 * travel)
        break;
    }
    INFO("rebuilds beyond reach " << rebuilds_beyond_reach);
    CHECK(ruptures == 1);
    CHECK(rupture_gap > Sc);
    CHECK(rupture_gap <= Sc + travel * (1 + 1e-6));
    CHECK(max_bridged_gap > Sc - travel * (1 + 1e-6));
    CHECK(rebuilds_beyond_reach >= 5);
    CHECK(sim.neighbors().rebuilds() - rebuilds_at_formation >= 10);
    CHECK(p.f[0] == V3::Zero());
    // The ruptured pair is forgotten by the next rebuild.
    sim.invalidate();
    sim.step();
    CHECK(sim.neighbors().pairs().size() == 0);
  }

  SECTION("particle-wall pair, r_eff = r_i") {
    using WallSim = Simulation<Wet, Box<>, WallTypes<PlaneWall<>>>;
    WallSim::Params sp;
    sp.dt = 1e-5;
    sp.skin = skin;
    sp.gravity = V3::Zero();
    WallSim sim(model, sp);
    sim.walls().add(PlaneWall<>(V3::Zero(), V3(0.0, 0.0, 1.0)));
    auto& p = sim.particles();
    const double r = 1.1e-3, speed = 1e-2, gap0 = 0.5e-3;
    const double travel = speed * sp.dt;
    p.add(V3(0.0, 0.0, r + gap0), r, 2000.0, Motion::kinematic, V3(0.0, 0.0, -speed));

    int formed = 0, ruptures = 0, followed = 0, silent_within_sc = 0;
    std::size_t rebuilds_beyond_reach = 0, last_rebuilds = 0;
    double rupture_gap = -1.0;
    bool separating = false;
    for (int s = 0; s < 30000; ++s) {
      sim.step();
      const double gap = p.x[0].z() - r;
      CHECK(sim.pair_events().size() == 0);
      for (const auto& e : sim.wall_events()) {
        CHECK(e.volume == V);
        if (e.kind == EventKind::formed) {
          ++formed;
          CHECK(gap < 0.0);
        } else {
          ++ruptures;
          rupture_gap = gap;
        }
      }
      const bool rebuilt = sim.neighbors().rebuilds() != last_rebuilds;
      last_rebuilds = sim.neighbors().rebuilds();
      const auto& load = sim.walls().loads<PlaneWall<>>()[0];
      CHECK((load.force + p.f[0]).norm() <= 1e-18);
      if (!separating) {
        if (gap > 0.0) {
          CHECK(formed == 0);
          CHECK(p.f[0] == V3::Zero());
          if (gap < Sc)
            ++silent_within_sc;
        } else {
          // Wall below: force on the particle is +z (k delta + gamma vn) - f_cap.
          const double capillary = 120.0 * (-gap) + 5e-3 * speed - p.f[0].z();
          CHECK_THAT(capillary, WithinRel(2 * kPi * r * kSigma * std::cos(kTheta), 1e-9));
          if (gap < -2e-6) {
            separating = true;
            p.v[0] = V3(0.0, 0.0, speed);
          }
        }
      } else if (gap > 0.0 && gap <= Sc) {
        REQUIRE(ruptures == 0);
        const double expected = ref_force_reff(gap, V, r);
        CHECK_THAT(-p.f[0].z(), WithinRel(expected, 1e-9));
        CHECK(std::hypot(p.f[0].x(), p.f[0].y()) <= 1e-12 * expected);
        if (rebuilt && gap > skin)
          ++rebuilds_beyond_reach;
        ++followed;
      } else if (gap > Sc) {
        CHECK(p.f[0] == V3::Zero());
        if (gap > Sc + 20 * travel)
          break;
      }
    }
    CHECK(formed == 1);
    CHECK(ruptures == 1);
    CHECK(silent_within_sc >= int(0.99 * Sc / travel));
    CHECK(followed >= int(0.99 * Sc / travel));
    CHECK(rupture_gap > Sc);
    CHECK(rupture_gap <= Sc + travel * (1 + 1e-6));
    CHECK(rebuilds_beyond_reach >= 5);
  }
}
