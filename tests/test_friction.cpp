// Sliding friction against rigid-body mechanics: a sphere on an infinite plane wall under gravity.
//
// One free sphere (r = 1.1 mm, density 2000) rests on the plane z = 0. The normal contact is a
// linear spring-dashpot (k = 120 N/m, gamma = 5e-3 kg/s), the tangential one the default
// SlidingFriction for it (k_t = 2/7 k, gamma_t = 2/7 gamma) with mu = 0.3, and dt is t_c / 50 of
// the particle-wall contact (m_eff = m). The expected values come from the equations of a rigid
// sphere with Coulomb friction, worked out in the test:
//   - launched with speed v0 and no spin it slides, decelerating at mu g, while the slip speed
//     falls at (7/2) mu g; it rolls from t = 2 v0 / (7 mu g) on at (5/7) v0;
//   - on an incline of angle alpha it rolls with (5/7) g sin(alpha) when tan(alpha) < 7 mu / 2
//     and otherwise slides with g (sin(alpha) - mu cos(alpha));
//   - with a capillary bridge the Coulomb cap uses the repulsive normal force by default,
//     m g + f_c at rest, and the total (net) normal force m g with CoulombCap::net.

#include <wetdem/wetdem.hpp>

#include <cmath>
#include <cstddef>
#include <vector>

#include "catch_compat.hpp"

namespace {

using namespace wetdem;
using V = Vec3<double>;

constexpr double radius = 1.1e-3;   // [m]
constexpr double density = 2000.0;  // [kg/m^3]
constexpr double stiffness = 120.0; // [N/m]
constexpr double damping = 5e-3;    // [kg/s]
constexpr double mu = 0.3;
constexpr double g = 9.81; // [m/s^2]

using DryModel = ContactModel<LinearViscoelastic<>, SlidingFriction<>>;
using WetModel = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
template <class Model> using Scene = Simulation<Model, Box<>, WallTypes<PlaneWall<>>>;

double sphere_mass() {
  return density * 4.0 / 3.0 * pi<double> * radius * radius * radius;
}

LinearViscoelastic<> normal_law() {
  LinearViscoelastic<>::Params p;
  p.stiffness = stiffness;
  p.damping = damping;
  return LinearViscoelastic<>(p);
}

/// The default tangential law for the normal law above (its Coulomb cap left at the default).
SlidingFriction<> friction_law() {
  return SlidingFriction<>(SlidingFriction<>::for_normal(mu, stiffness, damping));
}

SlidingFriction<> friction_law(CoulombCap cap) {
  auto p = SlidingFriction<>::for_normal(mu, stiffness, damping);
  p.cap = cap;
  return SlidingFriction<>(p);
}

/// dt = t_c / 50 of the particle-wall contact, whose effective mass is the sphere's mass.
double time_step() {
  return normal_law().collision_time(sphere_mass()) / 50.0;
}

/// A scene with the plane z = 0 (normal +z) and one free sphere whose lowest point is at depth
/// `overlap` below the plane.
template <class Model>
Scene<Model> make_scene(const Model& model, const V& gravity, double overlap) {
  typename Scene<Model>::Params sp;
  sp.dt = time_step();
  sp.gravity = gravity;
  Scene<Model> sim(model, sp);
  sim.walls().add(PlaneWall<>(V::Zero(), V(0, 0, 1)));
  sim.particles().add(V(0, 0, radius - overlap), radius, density);
  return sim;
}

/// Velocity of the sphere's contact point relative to the (resting) plane: v + d w x n with n
/// the unit normal from the centre to the plane and d the centre-plane distance.
template <class Model> V slip_velocity(const Scene<Model>& sim) {
  const auto& p = sim.particles();
  const V n(0, 0, -1);
  return p.v[0] + p.x[0].z() * p.w[0].cross(n);
}

template <class Model> double overlap_of(const Scene<Model>& sim) {
  return radius - sim.particles().x[0].z();
}

/// Least-squares slope of y(t).
double fitted_slope(const std::vector<double>& t, const std::vector<double>& y) {
  const double n = double(t.size());
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    st += t[k];
    sy += y[k];
    stt += t[k] * t[k];
    sty += t[k] * y[k];
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

/// Steps a scene for `duration` seconds.
template <class Model> void run_for(Scene<Model>& sim, double duration) {
  sim.run(std::uint64_t(std::ceil(duration / sim.params().dt)));
}

/// What a horizontal launch on the flat plane produced.
struct LaunchRecord {
  double slide_slope = 0;      ///< fitted dv_x/dt while sliding [m/s^2]
  double roll_time = -1;       ///< time after launch when the slip speed first reaches 0 [s]
  double roll_speed = 0;       ///< centre speed once rolling, averaged [m/s]
  double roll_slip = 0;        ///< largest |slip speed| over the averaging window [m/s]
  bool slip_decreasing = true; ///< the slip speed fell at every step before rolling began
};

/// Launches the resting sphere along +x with speed v0 and no spin, fits v_x(t) over the
/// window [0.1, 0.9] of the expected sliding time, and averages the speed over the last 10 ms of
/// `roll_duration` seconds of rolling.
template <class Model>
LaunchRecord launch(Scene<Model>& sim, double v0, double expected_roll_time, double roll_duration) {
  auto& p = sim.particles();
  p.v[0] = V(v0, 0, 0);
  p.w[0] = V::Zero();
  sim.invalidate();
  const double t0 = sim.time();
  LaunchRecord rec;
  std::vector<double> ts, vs;
  double last_slip = slip_velocity(sim).x();
  const double t_end = expected_roll_time + roll_duration;
  double speed_sum = 0;
  int speed_count = 0;
  while (sim.time() - t0 < t_end) {
    sim.step();
    const double t = sim.time() - t0;
    const double slip = slip_velocity(sim).x();
    if (rec.roll_time < 0) {
      if (slip <= 0) {
        // Interpolate the zero crossing between the last two steps.
        rec.roll_time = t - sim.params().dt * slip / (slip - last_slip);
      } else if (slip >= last_slip) {
        rec.slip_decreasing = false;
      }
    }
    last_slip = slip;
    if (t > 0.1 * expected_roll_time && t < 0.9 * expected_roll_time) {
      ts.push_back(t);
      vs.push_back(p.v[0].x());
    }
    if (t > t_end - 0.01) {
      speed_sum += p.v[0].x();
      ++speed_count;
      rec.roll_slip = std::max(rec.roll_slip, std::abs(slip));
    }
  }
  rec.slide_slope = fitted_slope(ts, vs);
  rec.roll_speed = speed_sum / speed_count;
  return rec;
}

} // namespace

TEST_CASE("sphere on a plane rests at the overlap m g / k", "[friction]") {
  const double m = sphere_mass();
  // Released just touching, it oscillates about the equilibrium overlap and settles there.
  auto sim = make_scene(DryModel(normal_law(), friction_law()), V(0, 0, -g), 0.0);
  run_for(sim, 0.08);
  const double expected = m * g / stiffness;
  CAPTURE(overlap_of(sim), expected);
  CHECK_THAT(overlap_of(sim), WithinRel(expected, 0.01));
  // At rest: the vertical speed is far below the free-fall speed over one collision time.
  CHECK(std::abs(sim.particles().v[0].z()) < 1e-6 * g * time_step() * 50.0);
  // The lateral state is untouched by a vertical settle.
  CHECK(sim.particles().x[0].head<2>().norm() == 0.0);
  CHECK(sim.particles().w[0].norm() == 0.0);
}

TEST_CASE("sphere launched on a plane slides at mu g, then rolls at 5/7 v0", "[friction]") {
  const double m = sphere_mass();
  auto sim = make_scene(DryModel(normal_law(), friction_law()), V(0, 0, -g), m * g / stiffness);
  run_for(sim, 0.02); // lets the discrete contact come to rest
  REQUIRE_THAT(overlap_of(sim), WithinRel(m * g / stiffness, 0.01));

  const double v0 = 0.2; // [m/s]
  const double t_roll = 2.0 * v0 / (7.0 * mu * g);
  const auto rec = launch(sim, v0, t_roll, 0.06);
  CAPTURE(rec.slide_slope, -mu * g, rec.roll_time, t_roll, rec.roll_speed, 5.0 / 7.0 * v0,
          rec.roll_slip);

  CHECK(rec.slip_decreasing);
  CHECK_THAT(-rec.slide_slope, WithinRel(mu * g, 0.01));
  REQUIRE(rec.roll_time > 0);
  CHECK_THAT(rec.roll_time, WithinRel(t_roll, 0.01));
  CHECK_THAT(rec.roll_speed, WithinRel(5.0 / 7.0 * v0, 0.01));
  // Rolling without slipping: the contact point is (nearly) at rest.
  CHECK(rec.roll_slip < 1e-3 * v0);
  // Angular momentum about the contact point was conserved: omega d = v.
  const auto& p = sim.particles();
  CHECK_THAT(p.w[0].y() * p.x[0].z(), WithinRel(p.v[0].x(), 1e-3));
}

TEST_CASE("sphere on an incline rolls or slides as rigid-body mechanics predicts", "[friction]") {
  const double m = sphere_mass();
  // Gravity tilted by alpha about y: the slope runs down along +x. The sphere starts at rest at
  // its equilibrium overlap m g cos(alpha) / k; rates are taken between t1 and t2.
  struct Incline {
    double acceleration; ///< (v_x(t2) - v_x(t1)) / (t2 - t1) [m/s^2]
    double spin_rate;    ///< (w_y(t2) - w_y(t1)) / (t2 - t1) [rad/s^2]
    double slip1, slip2; ///< slip speed at t1 and t2 [m/s]
    double speed2;       ///< v_x(t2) [m/s]
  };
  auto run_incline = [&](double alpha, double t1, double t2) {
    const V gravity(g * std::sin(alpha), 0, -g * std::cos(alpha));
    const double rest = m * g * std::cos(alpha) / stiffness;
    auto sim = make_scene(DryModel(normal_law(), friction_law()), gravity, rest);
    const auto& p = sim.particles();
    run_for(sim, t1);
    const double ta = sim.time(), va = p.v[0].x(), wa = p.w[0].y();
    const double slip1 = slip_velocity(sim).x();
    run_for(sim, t2 - t1);
    const double tb = sim.time();
    CHECK_THAT(overlap_of(sim), WithinRel(rest, 0.01));
    return Incline{(p.v[0].x() - va) / (tb - ta), (p.w[0].y() - wa) / (tb - ta), slip1,
                   slip_velocity(sim).x(), p.v[0].x()};
  };

  SECTION("tan(alpha) < 7 mu / 2: rolling without slipping at 5/7 g sin(alpha)") {
    const double alpha = 20.0 * pi<double> / 180.0;
    REQUIRE(std::tan(alpha) < 3.5 * mu);
    const auto r = run_incline(alpha, 0.03, 0.13);
    const double expected = 5.0 / 7.0 * g * std::sin(alpha);
    CAPTURE(r.acceleration, expected, r.slip1, r.slip2, r.speed2);
    CHECK_THAT(r.acceleration, WithinRel(expected, 0.01));
    // Static friction holds the contact point: the slip stays tiny compared with the speed.
    CHECK(std::abs(r.slip2) < 1e-3 * r.speed2);
  }

  SECTION("tan(alpha) > 7 mu / 2: sliding at g (sin(alpha) - mu cos(alpha))") {
    const double alpha = 60.0 * pi<double> / 180.0;
    REQUIRE(std::tan(alpha) > 3.5 * mu);
    const auto r = run_incline(alpha, 0.01, 0.06);
    const double expected = g * (std::sin(alpha) - mu * std::cos(alpha));
    // Friction mu m g cos(alpha) at lever arm ~r spins the sphere up at 5 mu g cos(alpha) / (2 r).
    const double expected_spin = 2.5 * mu * g * std::cos(alpha) / radius;
    CAPTURE(r.acceleration, expected, r.spin_rate, expected_spin, r.slip1, r.slip2);
    CHECK_THAT(r.acceleration, WithinRel(expected, 0.01));
    CHECK_THAT(r.spin_rate, WithinRel(expected_spin, 0.01));
    // It keeps slipping, faster and faster.
    CHECK(r.slip1 > 0);
    CHECK(r.slip2 > r.slip1);
  }
}

TEST_CASE("Coulomb cap of a wet contact uses the repulsive normal force by default", "[friction]") {
  const double m = sphere_mass();
  WillettCapillary<>::Params cp;
  cp.formation_volume = 30e-12; // 30 nl
  const WillettCapillary<> bridge(cp);
  // Bridge force while touching a wall (r_eff = r by default), computed here from the card.
  const double f_c = 2.0 * pi<double> * radius * cp.surface_tension * std::cos(cp.contact_angle);

  const double v0 = 0.2; // [m/s]
  struct Wet {
    double rest_overlap; ///< overlap after settling [m]
    double deceleration; ///< fitted -dv_x/dt while sliding [m/s^2]
    double roll_speed;   ///< speed once rolling [m/s]
  };
  auto measure = [&](const SlidingFriction<>& friction, double expected_deceleration) {
    // Released just touching: the bridge forms on contact and the sphere settles under m g + f_c.
    auto sim = make_scene(WetModel(normal_law(), bridge, friction), V(0, 0, -g), 0.0);
    run_for(sim, 0.08);
    const double rest = overlap_of(sim);
    const double t_roll = 2.0 * v0 / (7.0 * expected_deceleration);
    const auto rec = launch(sim, v0, t_roll, 0.03);
    REQUIRE(sim.walls().contact_count() == 1);
    return Wet{rest, -rec.slide_slope, rec.roll_speed};
  };

  SECTION("repulsive (default): deceleration mu (m g + f_c) / m") {
    // The law as a user gets it, cap not set.
    REQUIRE(friction_law().params().cap == CoulombCap::repulsive);
    const double expected = mu * (m * g + f_c) / m;
    const auto r = measure(friction_law(), expected);
    CAPTURE(f_c, m * g, r.rest_overlap, (m * g + f_c) / stiffness, r.deceleration, expected);
    CHECK_THAT(r.rest_overlap, WithinRel((m * g + f_c) / stiffness, 0.01));
    CHECK_THAT(r.deceleration, WithinRel(expected, 0.01));
    CHECK_THAT(r.roll_speed, WithinRel(5.0 / 7.0 * v0, 0.01));
  }

  SECTION("net: deceleration mu g") {
    const double expected = mu * g;
    const auto r = measure(friction_law(CoulombCap::net), expected);
    CAPTURE(f_c, m * g, r.rest_overlap, (m * g + f_c) / stiffness, r.deceleration, expected);
    CHECK_THAT(r.rest_overlap, WithinRel((m * g + f_c) / stiffness, 0.01));
    CHECK_THAT(r.deceleration, WithinRel(expected, 0.01));
    CHECK_THAT(r.roll_speed, WithinRel(5.0 / 7.0 * v0, 0.01));
  }
}
