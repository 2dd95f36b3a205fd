// Every public parameter is checked where it is given: a bad value throws std::invalid_argument
// whose message names the parameter, gives the value and states the valid range. One test case per
// parameter.

#include "catch_compat.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

const double nan_ = std::numeric_limits<double>::quiet_NaN();
const double inf_ = std::numeric_limits<double>::infinity();

/// Runs `make` and checks that it throws invalid_argument naming `name` with `value` and a range.
template <class F> void rejects(const std::string& name, const std::string& value, F&& make) {
  try {
    make();
    FAIL("no exception for " << name);
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("'" + name + "'") != std::string::npos);
    CHECK(m.find("= " + value) != std::string::npos);
    CHECK(m.find("valid range") != std::string::npos);
  }
}

using Dry = ContactModel<LinearViscoelastic<>>;
using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>>;

template <class Edit> LinearViscoelastic<>::Params normal(Edit e) {
  LinearViscoelastic<>::Params p;
  e(p);
  return p;
}
template <class Edit> SlidingFriction<>::Params friction(Edit e) {
  SlidingFriction<>::Params p;
  e(p);
  return p;
}
template <class Edit> WillettCapillary<>::Params capillary(Edit e) {
  WillettCapillary<>::Params p;
  e(p);
  return p;
}
template <class Edit> LiquidMigration<>::Params liquid(Edit e) {
  LiquidMigration<>::Params p;
  e(p);
  return p;
}
template <class Edit> Simulation<Dry>::Params driver(Edit e) {
  Simulation<Dry>::Params p;
  e(p);
  return p;
}

} // namespace

#define WETDEM_REJECTS_IN(name, where, value, ...)                                                 \
  TEST_CASE("parameter " name where " is validated", "[validation]") {                             \
    rejects(name, value, [&] { __VA_ARGS__; });                                                    \
  }
#define WETDEM_REJECTS(name, value, ...) WETDEM_REJECTS_IN(name, "", value, __VA_ARGS__)

// Contact laws
WETDEM_REJECTS("stiffness", "0", LinearViscoelastic<>(normal([](auto& p) { p.stiffness = 0; })))
WETDEM_REJECTS("damping", "-1", LinearViscoelastic<>(normal([](auto& p) { p.damping = -1; })))
WETDEM_REJECTS("collision_time", "0", LinearViscoelastic<>::from_collision(0, 0.5, 1e-5))
WETDEM_REJECTS("restitution", "1.5", LinearViscoelastic<>::from_collision(1e-3, 1.5, 1e-5))
WETDEM_REJECTS("effective_mass", "-1", LinearViscoelastic<>::from_collision(1e-3, 0.5, -1))
WETDEM_REJECTS("friction", "-0.1", SlidingFriction<>(friction([](auto& p) { p.friction = -0.1; })))
WETDEM_REJECTS("tangential_stiffness", "nan",
               SlidingFriction<>(friction([](auto& p) { p.stiffness = nan_; })))
WETDEM_REJECTS("tangential_damping", "-2",
               SlidingFriction<>(friction([](auto& p) { p.damping = -2; })))
WETDEM_REJECTS("surface_tension", "0",
               WillettCapillary<>(capillary([](auto& p) { p.surface_tension = 0; })))
WETDEM_REJECTS("contact_angle", "1.5707963267948966",
               WillettCapillary<>(capillary([](auto& p) { p.contact_angle = pi<double> / 2; })))
WETDEM_REJECTS("formation_volume", "-9.9999999999999998e-13",
               WillettCapillary<>(capillary([](auto& p) { p.formation_volume = -1e-12; })))
WETDEM_REJECTS("mean_radius", "0",
               WillettCapillary<>(capillary([](auto& p) { p.mean_radius = 0; })))
WETDEM_REJECTS("taper", "1.5", WillettCapillary<>(capillary([](auto& p) { p.taper = 1.5; })))
WETDEM_REJECTS("bridge volume", "-1", {
  WillettCapillary<>::state_type s;
  WillettCapillary<>().set_volume(s, -1.0, 1e-3, 1e-3, false);
})

// Liquid
WETDEM_REJECTS("max_volume", "0", LiquidMigration<>(liquid([](auto& p) { p.max_volume = 0; })))
WETDEM_REJECTS("min_volume", "-1", LiquidMigration<>(liquid([](auto& p) { p.min_volume = -1; })))
WETDEM_REJECTS("to_film", "2", LiquidMigration<>(liquid([](auto& p) { p.to_film = 2; })))
WETDEM_REJECTS("beta", "0", LiquidMigration<>::max_volume_for(0.0, 1e-3))
WETDEM_REJECTS("film_volume", "-1", {
  Particles<> p;
  NeighborList<Wet> nl(1e-4);
  LiquidMigration<> l;
  wet_films_then_bridges(Wet(), p, nl.pairs(), Box<>(), l, -1.0, 1u);
})
WETDEM_REJECTS("total_liquid", "0", {
  Particles<> p;
  NeighborList<Wet> nl(1e-4);
  LiquidMigration<> l;
  spread_over_pairs(Wet(), p, nl, Box<>(), l, 0.0);
})

// Driver and detection
WETDEM_REJECTS("dt", "0", Simulation<Dry>(Dry(), driver([](auto& p) { p.dt = 0; })))
WETDEM_REJECTS("threads", "0", Simulation<Dry>(Dry(), driver([](auto& p) { p.threads = 0; })))
WETDEM_REJECTS("sort_every", "-1",
               Simulation<Dry>(Dry(), driver([](auto& p) { p.sort_every = -1; })))
WETDEM_REJECTS("gravity", "inf",
               Simulation<Dry>(Dry(), driver([](auto& p) { p.gravity[2] = inf_; })))
WETDEM_REJECTS("skin", "0", NeighborList<Dry>(0.0))
WETDEM_REJECTS("reach", "-1", NeighborList<Dry>(1e-4, -1.0))
WETDEM_REJECTS_IN("formation_volume", " (with liquid migration)", "9.9999999999999998e-13", {
  using W = ContactModel<LinearViscoelastic<>, WillettCapillary<>>;
  WillettCapillary<>::Params cp;
  cp.formation_volume = 1e-12;
  Simulation<W, Box<>, WallTypes<>, LiquidMigration<>> sim(
      W(LinearViscoelastic<>(), WillettCapillary<>(cp)), {});
})

// Particles
WETDEM_REJECTS("radius", "0", Particles<>().add({0, 0, 0}, 0.0, 2000.0))
WETDEM_REJECTS("density", "-5", Particles<>().add({0, 0, 0}, 1e-3, -5.0))
WETDEM_REJECTS("mass", "0", Particles<>().add_with_mass({0, 0, 0}, 1e-3, 0.0))
WETDEM_REJECTS("position", "nan", Particles<>().add({0, nan_, 0}, 1e-3, 2000.0))
WETDEM_REJECTS("velocity", "inf",
               Particles<>().add({0, 0, 0}, 1e-3, 2000.0, Motion::free, {0, 0, inf_}))
WETDEM_REJECTS("angular_velocity", "nan",
               Particles<>().add({0, 0, 0}, 1e-3, 2000.0, Motion::free, {0, 0, 0}, {nan_, 0, 0}))

// Domains and walls
WETDEM_REJECTS("box.hi.x - box.lo.x", "0", Box<>({0, 0, 0}, {0, 1, 1}, true, false))
WETDEM_REJECTS("box.hi.y - box.lo.y", "-1", Box<>({0, 1, 0}, {1, 0, 1}, false, true))
WETDEM_REJECTS("wedge.angle", "7", Wedge<>(7.0))
WETDEM_REJECTS("plane_wall.normal length", "0", PlaneWall<>({0, 0, 0}, {0, 0, 0}))
WETDEM_REJECTS("cylinder.radius", "-1", CylinderWall<>(-1.0, Side::inside))
WETDEM_REJECTS("cylinder.omega", "nan", CylinderWall<>(0.1, Side::inside, nan_))
WETDEM_REJECTS("annulus.height", "inf", AnnulusWall<>(inf_, 0.0, 1.0))
WETDEM_REJECTS("annulus.inner_radius", "-1", AnnulusWall<>(0.0, -1.0, 1.0))
WETDEM_REJECTS("annulus.outer_radius", "0.5", AnnulusWall<>(0.0, 1.0, 0.5))
WETDEM_REJECTS("annulus.omega", "inf", AnnulusWall<>(0.0, 0.0, 1.0, inf_))

// Analysis
WETDEM_REJECTS("alpha", "-0.5", {
  CylindricalFields<> f;
  shear_band(f, -0.5);
})
WETDEM_REJECTS("duration", "-1", {
  CylindricalFields<> f;
  std::vector<double> s;
  accumulate_strain(s, f, -1.0);
})
WETDEM_REJECTS("bins", "0", BridgeHistogram<>(1e-12, 0))
