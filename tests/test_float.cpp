// The scalar type is a template parameter: the whole wet pipeline in single precision.

#include "catch_compat.hpp"

#include <wetdem/wetdem.hpp>

using namespace wetdem;

TEST_CASE("a wet scene runs in float: resting overlap and liquid to single precision", "[float]") {
  using F = float;
  using Wet = ContactModel<LinearViscoelastic<F>, WillettCapillary<F>, SlidingFriction<F>>;
  using Sim = Simulation<Wet, Box<F>, WallTypes<PlaneWall<F>>, LiquidMigration<F>>;
  Sim::Params sp;
  sp.dt = 1e-5f;
  Sim sim(Wet{}, sp);
  sim.walls().add(PlaneWall<F>({0, 0, 0}, {0, 0, 1}));
  auto& p = sim.particles();
  for (int k = 0; k < 20; ++k)
    p.add({F(0.0025f * (k % 5)), F(0.0025f * (k / 5)), F(0.0011f)}, 1.1e-3f, 2000.f);
  sim.detect();
  for (auto& v : sim.liquid().film)
    v = 50e-12f;
  sim.run(30000);
  const auto b = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls());
  CHECK(b.total() == Approx(20 * 50e-12).epsilon(1e-5));
  CHECK(b.wall_bridges > 0); // the spheres hang on wall bridges
  // Resting on the floor, pressed by weight plus the wall bridge's pull: (m g + f_c) / k.
  const auto& cap = sim.model().get<WillettCapillary<F>>();
  const F fc =
      2 * pi<F> * p.r[0] * cap.params().surface_tension * std::cos(cap.params().contact_angle);
  CHECK(p.r[0] - p.x[0][2] == Approx((p.m[0] * 9.81f + fc) / 120.f).epsilon(1e-3));
}
