// Boundary geometries: plane, annulus (split bottom), cylinders touched from inside and outside,
// rotating walls, and rough walls made of fixed or kinematic particles.

#include "catch_compat.hpp"

#include <cmath>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

using DryFriction = ContactModel<LinearViscoelastic<>, SlidingFriction<>>;
constexpr double r = 1.1e-3, rho = 2000, k = 120;

DryFriction friction_model(double mu) {
  return DryFriction(LinearViscoelastic<>{},
                     SlidingFriction<>(SlidingFriction<>::for_normal(mu, k, 5e-3)));
}

double sphere_mass() {
  return rho * 4.0 / 3.0 * pi<double> * r * r * r;
}

/// Lets one sphere settle against a wall under `gravity` and returns its overlap with the wall.
template <class Wall>
double resting_overlap(const Wall& wall, const Vec3<double>& start, const Vec3<double>& gravity) {
  using Sim = Simulation<DryFriction, Box<>, WallTypes<Wall>>;
  typename Sim::Params sp;
  sp.dt = 1e-5;
  sp.gravity = gravity;
  Sim sim(friction_model(0.3), sp);
  sim.walls().add(wall);
  sim.particles().add(start, r, rho);
  sim.run(40000);
  WallPoint<double> wp{};
  REQUIRE(wall.locate(sim.particles().x[0], r, 1e-3, wp));
  CHECK(sim.particles().v[0].norm() < 1e-6);
  return r - wp.distance;
}

} // namespace

TEST_CASE("a sphere rests on every wall type with overlap m g / k", "[walls]") {
  const double g = 9.81, expected = sphere_mass() * g / k;
  SECTION("plane") {
    CHECK(resting_overlap(PlaneWall<>({0, 0, 0}, {0, 0, 1}), {0, 0, r}, {0, 0, -g}) ==
          Approx(expected).epsilon(1e-6));
  }
  SECTION("annulus") {
    const AnnulusWall<> ring(0.01, 0.02, 0.05);
    CHECK(resting_overlap(ring, {0.03, 0.01, 0.01 + r}, {0, 0, -g}) ==
          Approx(expected).epsilon(1e-6));
  }
  SECTION("cylinder from inside, pressed outwards") {
    CHECK(resting_overlap(CylinderWall<>(0.05, Side::inside), {0.05 - r, 0, 0}, {g, 0, 0}) ==
          Approx(expected).epsilon(1e-6));
  }
  SECTION("cylinder from outside, pressed towards the axis") {
    CHECK(resting_overlap(CylinderWall<>(0.02, Side::outside), {0.02 + r, 0, 0}, {-g, 0, 0}) ==
          Approx(expected).epsilon(1e-6));
  }
}

TEST_CASE("cylinder and annulus geometry: normals, distances, surface velocities", "[walls]") {
  const double R = 0.11, omega = 1.194;
  const CylinderWall<> outer(R, Side::inside, omega), inner(0.0147, Side::outside);
  WallPoint<double> wp{};
  const double phi = 0.7, s = 0.1;
  const Vec3<double> x(s * std::cos(phi), s * std::sin(phi), 0.02);
  REQUIRE(outer.locate(x, 0.011, 0, wp));
  // Nearest surface point lies radially outwards; the surface moves at omega R tangentially.
  CHECK(wp.n[0] == Approx(std::cos(phi)).epsilon(1e-14));
  CHECK(wp.n[1] == Approx(std::sin(phi)).epsilon(1e-14));
  CHECK(wp.n[2] == 0.0);
  CHECK(wp.distance == Approx(R - s).epsilon(1e-12));
  CHECK(wp.velocity[0] == Approx(-omega * R * std::sin(phi)).epsilon(1e-12));
  CHECK(wp.velocity[1] == Approx(omega * R * std::cos(phi)).epsilon(1e-12));
  CHECK_FALSE(outer.locate(x, 1e-3, 1e-3, wp)); // 10 mm from the wall: out of reach

  const Vec3<double> y(0.015 * std::cos(phi), 0.015 * std::sin(phi), 0.0);
  REQUIRE(inner.locate(y, 1e-3, 0, wp));
  CHECK(wp.n[0] == Approx(-std::cos(phi)).epsilon(1e-14));
  CHECK(wp.n[1] == Approx(-std::sin(phi)).epsilon(1e-14));
  CHECK(wp.distance == Approx(0.015 - 0.0147).epsilon(1e-12));
  CHECK(wp.velocity.norm() == 0.0);

  // Split bottom: static inside R_s = 85 mm, rotating with the outer wall outside it.
  const AnnulusWall<> still(0, 0, 0.085), moving(0, 0.085, R, omega);
  const Vec3<double> a(0.06, 0.05, 1e-3), b(0.07, 0.06, 1e-3); // |a| = 78 mm, |b| = 92 mm
  CHECK(still.locate(a, r, 0, wp));
  CHECK(wp.velocity.norm() == 0.0);
  CHECK(wp.distance == Approx(1e-3).epsilon(1e-12));
  CHECK(wp.n == Vec3<double>(0, 0, -1));
  CHECK_FALSE(moving.locate(a, r, 0, wp));
  CHECK_FALSE(still.locate(b, r, 0, wp));
  REQUIRE(moving.locate(b, r, 0, wp));
  CHECK(wp.velocity[0] == Approx(-omega * 0.06).epsilon(1e-12));
  CHECK(wp.velocity[1] == Approx(omega * 0.07).epsilon(1e-12));
}

TEST_CASE("a sphere inside a rotating cylinder is dragged to the wall speed", "[walls]") {
  // No gravity: a capillary bridge holds the sphere on the wall, and friction drags its contact
  // point to the wall's speed, after which it is carried round without slip.
  using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
  using Sim = Simulation<Wet, Box<>, WallTypes<CylinderWall<>>>;
  Sim::Params sp;
  sp.dt = 1e-5;
  sp.gravity.setZero();
  WillettCapillary<>::Params cp;
  cp.formation_volume = 30e-12;
  const double R = 0.02, omega = 2.0;
  Sim sim(Wet(LinearViscoelastic<>{}, WillettCapillary<>(cp),
              SlidingFriction<>(SlidingFriction<>::for_normal(0.5, k, 5e-3))),
          sp);
  sim.walls().add(CylinderWall<>(R, Side::inside, omega));
  auto& p = sim.particles();
  p.add({R - r + 1e-7, 0, 0}, r, rho);
  double slip = 1, early_slip = 0;
  for (int step = 0; step < 100000; ++step) {
    sim.step();
    WallPoint<double> wp{};
    REQUIRE(sim.walls().of_type<CylinderWall<>>()[0].locate(p.x[0], r, 1e-3, wp));
    const Vec3<double> contact_velocity = p.v[0] + wp.distance * p.w[0].cross(wp.n);
    const Vec3<double> rel = contact_velocity - wp.velocity;
    slip = (rel - rel.dot(wp.n) * wp.n).norm();
    if (step == 10)
      early_slip = slip;
  }
  CHECK(early_slip > 0.5 * omega * R); // it started at rest against a moving wall
  CHECK(slip < 1e-4 * omega * R);
  CHECK(std::hypot(p.x[0][0], p.x[0][1]) == Approx(R - r).epsilon(1e-3)); // still on the wall
  CHECK(p.v[0].norm() > 0.1 * omega * (R - r));                           // and carried round
}

TEST_CASE("rough walls made of particles: fixed support and a kinematic conveyor", "[walls]") {
  using Sim = Simulation<DryFriction>;
  Sim::Params sp;
  sp.dt = 1e-5;
  Sim sim(friction_model(0.5), sp);
  auto& p = sim.particles();
  // A fixed sphere holds a free one stacked on it: their overlap is m g / k.
  p.add({0, 0, 0}, r, rho, Motion::fixed);
  p.add({0, 0, 2 * r}, r, rho);
  // A row of kinematic spheres moving at u carries a sphere lying in the groove between two of
  // them along with it.
  const double u = 0.02, h = 0.05;
  for (int q = -40; q <= 40; ++q)
    p.add({q * 2 * r, 0.0, h}, r, rho, Motion::kinematic, {u, 0, 0});
  p.add({r, 0, h + std::sqrt(3.0) * r}, r, rho);
  const Index rider = Index(p.size() - 1);
  sim.run(60000);
  const double overlap = 2 * r - (p.x[1] - p.x[0]).norm();
  CHECK(overlap == Approx(sphere_mass() * 9.81 / k).epsilon(1e-6));
  CHECK(p.x[0] == Vec3<double>(0, 0, 0));
  CHECK(p.v[rider][0] == Approx(u).epsilon(1e-4));
  CHECK(std::abs(p.v[rider][2]) < 1e-6);
}

TEST_CASE("walls evaluated range by range give evaluate()'s bits", "[walls]") {
  // Spheres of several sizes and overlaps on a floor and under a lid, several also touching a
  // rotating cylinder; the walls evaluated at once, and in three ranges of particles in reverse
  // order (their forces added afterwards, range by range in another order). Between calls some
  // spheres lift off and others land, so contacts stop and start acting. Forces, torques, springs
  // and the walls' loads agree bit for bit.
  using Walls3 = Walls<DryFriction, PlaneWall<>, CylinderWall<>>;
  const double lid = 6e-3;
  Walls3 whole, ranged;
  for (Walls3* w : {&whole, &ranged}) {
    w->add(PlaneWall<>(Vec3<double>(0, 0, 0), Vec3<double>(0, 0, 1)));
    w->add(PlaneWall<>(Vec3<double>(0, 0, lid), Vec3<double>(0, 0, -1)));
    w->add(CylinderWall<>(10e-3, Side::inside, 3.0));
  }
  Particles<> p;
  for (int k = 0; k < 60; ++k) {
    const double phi = 0.37 * k, rad = (k % 3 == 0) ? 10e-3 - 0.9 * r : 6e-3 * (k % 5) / 5.0;
    const double size = r * (0.8 + 0.1 * (k % 4)), sink = size * (0.9 + 0.02 * (k % 5));
    const double z = k % 2 == 0 ? sink : lid - sink; // on the floor or against the lid
    p.add(Vec3<double>(rad * std::cos(phi), rad * std::sin(phi), z), size, rho, Motion::free,
          Vec3<double>(1e-3 * std::sin(k), 1e-3 * std::cos(k), -1e-3));
  }
  std::vector<Index> order(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    order[k] = Index(p.size() - 1 - k); // contacts listed in another order than storage
  const DryFriction model = friction_model(0.5);
  Particles<> q = p;
  whole.rebuild(p, order, 0.6e-3);
  ranged.rebuild(q, order, 0.6e-3);
  REQUIRE(whole.contact_count() > 60);
  const std::size_t contacts_before = whole.contact_count();
  for (int call = 0; call < 4; ++call) {
    p.reset_forces(Vec3<double>(0, 0, -9.81));
    q.reset_forces(Vec3<double>(0, 0, -9.81));
    NoEvents none;
    whole.evaluate(model, p, 1e-5, none);
    ranged.prepare_ranges();
    const std::vector<Vec3<double>> reset = q.f;
    for (auto [b, e] : {std::pair<std::size_t, std::size_t>{41, 60}, {17, 41}, {0, 17}})
      ranged.evaluate_parts(model, q, 1e-5, none, b, e);
    CHECK(std::memcmp(reset.data(), q.f.data(), q.size() * sizeof(q.f[0])) == 0); // parts only
    for (auto [b, e] : {std::pair<std::size_t, std::size_t>{0, 17}, {41, 60}, {17, 41}})
      ranged.apply_parts(q, b, e);
    if (call % 2 == 0)
      ranged.sum_loads(); // otherwise loads() sums them
    CHECK(std::memcmp(p.f.data(), q.f.data(), p.size() * sizeof(p.f[0])) == 0);
    CHECK(std::memcmp(p.torque.data(), q.torque.data(), p.size() * sizeof(p.f[0])) == 0);
    for (int type = 0; type < 2; ++type) {
      const auto& a = type == 0 ? whole.loads<PlaneWall<>>() : whole.loads<CylinderWall<>>();
      const auto& b = type == 0 ? ranged.loads<PlaneWall<>>() : ranged.loads<CylinderWall<>>();
      REQUIRE(a.size() == b.size());
      for (std::size_t w = 0; w < a.size(); ++w) {
        CHECK(a[w].force.norm() > 0);
        CHECK(std::memcmp(a[w].force.data(), b[w].force.data(), 3 * sizeof(double)) == 0);
        CHECK(std::memcmp(a[w].torque.data(), b[w].torque.data(), 3 * sizeof(double)) == 0);
      }
    }
    const auto &ca = whole.contacts<CylinderWall<>>(), &cb = ranged.contacts<CylinderWall<>>();
    REQUIRE(ca.size() == cb.size());
    for (std::size_t k = 0; k < ca.size(); ++k)
      CHECK(std::get<1>(ca.state[k]).spring == std::get<1>(cb.state[k]).spring);
    for (Particles<>* s : {&p, &q}) // a fifth move 0.3 mm off their wall or into it
      for (std::size_t k = 0; k < s->size(); ++k)
        if (k % 5 == std::size_t(call))
          s->x[k].z() += (k % 2 == 0 ? 1.0 : -1.0) * (call % 2 == 0 ? 0.3e-3 : -0.3e-3);
  }
  // Loads asked for only after a rebuild (with a smaller skin: other lists) are still those of
  // the last evaluation: the rebuild sums the pieces' parts while they match the lists.
  NoEvents none;
  whole.evaluate(model, p, 1e-5, none);
  ranged.prepare_ranges();
  for (auto [b, e] : {std::pair<std::size_t, std::size_t>{0, 30}, {30, 60}})
    ranged.evaluate_parts(model, q, 1e-5, none, b, e);
  ranged.apply_parts(q, 0, q.size());
  whole.rebuild(p, order, 0.1e-3);
  ranged.rebuild(q, order, 0.1e-3);
  REQUIRE(ranged.contact_count() < contacts_before);
  for (int type = 0; type < 2; ++type) {
    const auto& a = type == 0 ? whole.loads<PlaneWall<>>() : whole.loads<CylinderWall<>>();
    const auto& b = type == 0 ? ranged.loads<PlaneWall<>>() : ranged.loads<CylinderWall<>>();
    for (std::size_t w = 0; w < a.size(); ++w) {
      CHECK(std::memcmp(a[w].force.data(), b[w].force.data(), 3 * sizeof(double)) == 0);
      CHECK(std::memcmp(a[w].torque.data(), b[w].torque.data(), 3 * sizeof(double)) == 0);
    }
  }
}

TEST_CASE("a wall's load sums its contacts' forces in list order", "[walls]") {
  // Spheres of several sizes and overlaps on a floor, no gravity: each particle's force is then
  // exactly its one wall force, and the floor's load must be minus their sum in list order, bit
  // for bit (the sum in reverse order differs here, so the order is tested). Between calls a
  // third lift off: their contacts must add nothing any more.
  using Floor = Walls<DryFriction, PlaneWall<>>;
  Floor floor;
  floor.add(PlaneWall<>(Vec3<double>(0, 0, 0), Vec3<double>(0, 0, 1)));
  Particles<> p;
  for (int k = 0; k < 40; ++k) {
    const double size = r * (0.7 + 0.013 * k), z = size * (0.97 - 0.0011 * k);
    p.add(Vec3<double>(3e-3 * (k % 7), 3e-3 * (k / 7), z), size, rho, Motion::free,
          Vec3<double>(1e-3 * std::sin(k), 1e-3 * std::cos(k), -1e-3));
  }
  std::vector<Index> order(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    order[k] = Index((7 * k) % p.size()); // contacts listed in another order than storage
  floor.rebuild(p, order, 0.6e-3);
  REQUIRE(floor.contact_count() == p.size());
  const auto& list = floor.contacts<PlaneWall<>>();
  for (int call = 0; call < 3; ++call) {
    p.reset_forces(Vec3<double>::Zero());
    NoEvents none;
    floor.evaluate(friction_model(0.5), p, 1e-5, none);
    Vec3<double> forward = Vec3<double>::Zero(), backward = Vec3<double>::Zero();
    for (std::size_t k = 0; k < list.size(); ++k)
      forward -= p.f[list.particle[k]];
    for (std::size_t k = list.size(); k-- > 0;)
      backward -= p.f[list.particle[k]];
    const Vec3<double> load = floor.loads<PlaneWall<>>()[0].force;
    CHECK(std::memcmp(load.data(), forward.data(), 3 * sizeof(double)) == 0);
    if (call == 0)
      CHECK(std::memcmp(backward.data(), forward.data(), 3 * sizeof(double)) != 0);
    for (std::size_t k = 0; k < p.size(); ++k)
      if (k % 3 == std::size_t(call))
        p.x[k].z() += 0.5e-3; // off the floor, still listed
  }
}

TEST_CASE("per-range event lists merge in slot order", "[walls]") {
  ContactEvents<double> a, b, c, merged;
  a.formed(0, 1.0);
  a.ruptured(5, 2.0);
  a.formed(5, 3.0); // two events of one contact stay in their order
  b.ruptured(2, 4.0);
  b.formed(9, 5.0);
  merged.formed(1, 0.5); // merged after what is already there
  merged.merge({a, b, c});
  std::vector<Index> slots;
  std::vector<double> volumes;
  for (const auto& e : merged) {
    slots.push_back(e.contact);
    volumes.push_back(e.volume);
  }
  CHECK(slots == std::vector<Index>{1, 0, 2, 5, 5, 9});
  CHECK(volumes == std::vector<double>{0.5, 1.0, 4.0, 2.0, 3.0, 5.0});
}
