// A user's own time loop, built from wetdem's building blocks instead of the Simulation driver:
// wet, frictional spheres rain into a box that is periodic in x and y and closed by a floor.
// Each step runs the stages in the library's one-way order: detect, forces, (liquid), integrate.
// The loop is the place to add one's own physics, output or control between the stages.

#include <cstdio>
#include <random>

#include <wetdem/wetdem.hpp>

using namespace wetdem;
using Model = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;

int main() {
  const double r_min = 0.73e-3, width = 12e-3, dt = 1e-5, skin = 0.3e-3;
  const Vec3<double> gravity(0, 0, -9.81);

  WillettCapillary<>::Params wet;
  wet.formation_volume = 20e-12; // every new bridge holds 20 nl
  const Model model(LinearViscoelastic<>{}, WillettCapillary<>(wet),
                    SlidingFriction<>(SlidingFriction<>::for_normal(0.3, 120, 5e-3)));

  // Particles on a loose lattice above the floor, radii uniform in [r_min, 2 r_min].
  Particles<> p;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> radius(r_min, 2 * r_min), jitter(-0.1e-3, 0.1e-3);
  const double pitch = 4.5 * r_min;
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        // One draw per statement: a call's arguments are evaluated in the compiler's order.
        const double r = radius(rng), dx = jitter(rng), dy = jitter(rng);
        p.add({(i + 0.5) * pitch + dx, (j + 0.5) * pitch + dy, (k + 1.0) * pitch}, r, 2000);
      }

  const Box<> box({0, 0, 0}, {width, width, 0}, true, true);
  NeighborList<Model> neighbors(skin);
  Walls<Model, PlaneWall<>> walls;
  walls.add(PlaneWall<>({0, 0, 0}, {0, 0, 1}));
  ContactEvents<double> pair_events, wall_events;
  std::size_t formed = 0, ruptured = 0;

  auto forces = [&] {
    if (neighbors.needs_rebuild(p, walls.travel())) {
      neighbors.rebuild(p, box);
      walls.rebuild(p, neighbors.order(), skin);
    }
    p.reset_forces(gravity);
    pair_events.clear();
    wall_events.clear();
    evaluate_pairs(model, p, neighbors.pairs(), box, dt, pair_events);
    walls.evaluate(model, p, dt, wall_events);
    for (const auto& e : pair_events)
      (e.kind == EventKind::formed ? formed : ruptured)++;
  };

  forces();
  for (int step = 1; step <= 40000; ++step) {
    VelocityVerlet<>::first_half(p, dt);
    walls.move(dt);
    forces();
    VelocityVerlet<>::second_half(p, dt);
    if (step % 10000 == 0)
      std::printf("t = %.2f s  E_kin = %.3e J  pairs listed = %zu  bridges formed = %zu, "
                  "ruptured = %zu\n",
                  step * dt, kinetic_energy(p), neighbors.pairs().size(), formed, ruptured);
  }
  double lowest = 1;
  for (const auto& x : p.x)
    lowest = std::min(lowest, x[2]);
  std::printf(
      "the bed settled: lowest centre at z = %.3f mm; the floor carries %.4f N, the "
      "bed weighs %.4f N\n",
      lowest * 1e3, -walls.loads<PlaneWall<>>()[0].force[2], -gravity[2] * [&] {
        double m = 0;
        for (double mi : p.m)
          m += mi;
        return m;
      }());
  return 0;
}
