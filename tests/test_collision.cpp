// Binary collisions and conservation laws.
//
// 1. A head-on collision of two spheres under the linear spring-dashpot law, compared with the
//    analytic damped oscillator: restitution and contact duration, and their convergence in dt.
// 2. The undamped collision conserves kinetic energy.
// 3. A dense frictional cluster (dry and wet) conserves linear and angular momentum to round-off.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <utility>

#include <wetdem/wetdem.hpp>

#include "catch_compat.hpp"

namespace {

using wetdem::Vec3;
using V3 = Vec3<double>;
using Normal = wetdem::LinearViscoelastic<>;
using Friction = wetdem::SlidingFriction<>;
using Capillary = wetdem::WillettCapillary<>;

constexpr double kPi = 3.141592653589793238462643383279502884;
constexpr double kRho = 2000.0; // kg/m^3

double sphere_mass(double r) {
  return kRho * 4.0 / 3.0 * kPi * r * r * r;
}

// The damped linear oscillator m_eff d''(t) = -k d - gamma d'(t), started at d = 0 with d' = v0,
// written down here independently of the library.
struct Oscillator {
  double t_c; // half period of the damped oscillation: the contact duration
  double e;   // |d'(t_c)| / v0
};

Oscillator analytic(double k, double gamma, double m_eff) {
  const double b = gamma / (2.0 * m_eff);
  const double omega = std::sqrt(k / m_eff - b * b);
  const double t_c = kPi / omega;
  return {t_c, std::exp(-b * t_c)};
}

struct Collision {
  double restitution;  // separation / approach normal speed
  double duration;     // time with overlap > 0, crossings interpolated linearly between steps
  double energy_ratio; // kinetic energy after / before
};

// Two free spheres approach each other head-on along a generic direction in an open domain
// without gravity, driven by the Simulation. The centre of mass is at rest.
template <class Model>
Collision head_on(const Model& model, double r1, double r2, double v0, double dt, double t_c,
                  double delay) {
  using Sim = wetdem::Simulation<Model>;
  typename Sim::Params params;
  params.dt = dt;
  params.gravity = V3::Zero();
  Sim sim(model, params, wetdem::Box<>());

  const V3 n = V3(1.0, 2.0, -0.5).normalized(); // from sphere 1 to sphere 2
  const double m1 = sphere_mass(r1), m2 = sphere_mass(r2);
  // The spheres touch after `delay` [s] of free flight.
  const double gap = v0 * delay;
  const V3 origin(1e-3, -2e-3, 0.5e-3);
  auto& p = sim.particles();
  p.add(origin, r1, kRho, wetdem::Motion::free, V3(v0 * m2 / (m1 + m2) * n));
  p.add(origin + (r1 + r2 + gap) * n, r2, kRho, wetdem::Motion::free, V3(-v0 * m1 / (m1 + m2) * n));
  REQUIRE(p.m[0] == Approx(m1).epsilon(1e-14));
  REQUIRE(p.m[1] == Approx(m2).epsilon(1e-14));

  auto overlap = [&] { return r1 + r2 - (p.x[1] - p.x[0]).norm(); };
  const double approach = (p.v[0] - p.v[1]).dot(n);
  const double ke0 = wetdem::kinetic_energy(p);

  double t_prev = sim.time(), o_prev = overlap();
  REQUIRE(o_prev < 0.0);
  double t_in = -1.0, t_out = -1.0;
  const long max_steps = long(std::ceil(5.0 * t_c / dt)) + 10;
  for (long s = 0; s < max_steps && t_out < 0.0; ++s) {
    sim.step();
    const double t = sim.time(), o = overlap();
    if (t_in < 0.0 && o_prev <= 0.0 && o > 0.0)
      t_in = t_prev + (t - t_prev) * (-o_prev) / (o - o_prev);
    if (t_in >= 0.0 && o_prev > 0.0 && o <= 0.0)
      t_out = t_prev + (t - t_prev) * o_prev / (o_prev - o);
    t_prev = t;
    o_prev = o;
  }
  REQUIRE(t_in >= 0.0);
  REQUIRE(t_out > t_in);
  // After separation the spheres fly freely: velocities are final. Take two more steps to be sure.
  sim.run(2);
  REQUIRE(overlap() < 0.0);
  const double separation = (p.v[1] - p.v[0]).dot(n);
  // Head-on: no velocity across the line of centres appears.
  CHECK((p.v[1] - p.v[0] - separation * n).norm() < 1e-12 * v0);
  return {separation / approach, t_out - t_in, wetdem::kinetic_energy(p) / ke0};
}

} // namespace

TEST_CASE("library collision helpers agree with the analytic oscillator", "[collision]") {
  const Normal law(Normal::Params{120.0, 5e-3});
  for (const auto& radii : {std::pair<double, double>{1.1e-3, 1.1e-3}, {0.8e-3, 1.4e-3}}) {
    const double m1 = sphere_mass(radii.first), m2 = sphere_mass(radii.second);
    const double m_eff = m1 * m2 / (m1 + m2);
    const Oscillator ref = analytic(120.0, 5e-3, m_eff);
    CHECK(law.collision_time(m_eff) == Approx(ref.t_c).epsilon(1e-13));
    CHECK(law.restitution(m_eff) == Approx(ref.e).epsilon(1e-13));

    // from_collision inverts the relations: Table I values come back, and the law it builds has
    // the requested collision time and restitution.
    const Normal::Params back = Normal::from_collision(ref.t_c, ref.e, m_eff);
    CHECK(back.stiffness == Approx(120.0).epsilon(1e-12));
    CHECK(back.damping == Approx(5e-3).epsilon(1e-12));
    for (const double e : {0.1, 0.5, 0.9, 1.0}) {
      const double t_c = 4.3e-4;
      const Normal made(Normal::from_collision(t_c, e, m_eff));
      CHECK(made.collision_time(m_eff) == Approx(t_c).epsilon(1e-12));
      CHECK(made.restitution(m_eff) == Approx(e).epsilon(1e-12));
      // And the made law matches the independent formulas too.
      const Oscillator o = analytic(made.params().stiffness, made.params().damping, m_eff);
      CHECK(o.t_c == Approx(t_c).epsilon(1e-12));
      CHECK(o.e == Approx(e).epsilon(1e-12));
    }
  }
  // The equal pair of Table I: t_c = 6.80e-4 s, e = 0.737 (reference card).
  const double m = sphere_mass(1.1e-3);
  const Oscillator table = analytic(120.0, 5e-3, 0.5 * m);
  CHECK(table.t_c == Approx(6.80e-4).epsilon(5e-3));
  CHECK(table.e == Approx(0.737).epsilon(5e-3));
}

namespace {

// Collision outcomes over touch phases: the first touch falls at a fraction (q + 1/2)/kPhases of a
// step, q = 0..kPhases-1, as it would for collisions in a scene, which start anywhere in a step.
struct PhaseScan {
  double mean_e = 0, max_e = 0;   // signed mean and largest |e/e_ref - 1|
  double mean_t = 0, max_t = 0;   // the same for the contact duration
  double top_t = -1;              // largest signed t_c / t_c_ref - 1
  double mean_ke = 0, max_ke = 0; // the same for KE_after / KE_before - 1
};

constexpr int kPhases = 16;

template <class Model>
PhaseScan scan_phases(const Model& model, double r1, double r2, double dt, const Oscillator& ref) {
  const double v0 = 0.2; // m/s approach speed; peak overlap about 2 % of the smaller radius
  PhaseScan s;
  for (int q = 0; q < kPhases; ++q) {
    const double delay = (5.0 + (q + 0.5) / kPhases) * dt;
    const Collision c = head_on(model, r1, r2, v0, dt, ref.t_c, delay);
    const double de = c.restitution / ref.e - 1.0, dtc = c.duration / ref.t_c - 1.0;
    const double dke = c.energy_ratio - 1.0;
    s.mean_e += de / kPhases;
    s.mean_t += dtc / kPhases;
    s.mean_ke += dke / kPhases;
    s.max_e = std::max(s.max_e, std::abs(de));
    s.max_t = std::max(s.max_t, std::abs(dtc));
    s.top_t = std::max(s.top_t, dtc);
    s.max_ke = std::max(s.max_ke, std::abs(dke));
  }
  return s;
}

} // namespace

// Measured (Release, 16 touch phases per step size; errors relative to the analytic oscillator):
//
//   pair (mm)   dt          mean e err  max |e err|  t_c err (all phases alike)
//   1.1 + 1.1   t_c/25      -1.2e-3     2.0e-2       -6.8e-3
//               t_c/50      -5.5e-4     9.6e-3       -3.2e-3
//               t_c/50.37   -6.0e-4     1.1e-2       -3.2e-3
//               t_c/100     -6.4e-4     4.8e-3       -1.6e-3
//               t_c/200     -3.2e-4     2.4e-3       -7.7e-4
//   0.8 + 1.4   t_c/25      -3.2e-3     2.3e-2       -8.2e-3
//               t_c/50      -1.5e-3     1.1e-2       -3.9e-3
//               t_c/50.37   -1.6e-3     1.4e-2       -3.9e-3
//               t_c/100     -7.5e-4     5.5e-3       -1.9e-3
//               t_c/200     -3.7e-4     2.7e-3       -9.5e-4
//
// Observed order: 1 in dt (each halving of dt halves the errors; the phase mean of e is noisier).
// Two first-order sources, with b = gamma / (2 m_eff):
// (a) the dashpot jumps by gamma v at first touch and at separation (the unclamped law pulls while
//     separating), and Verlet samples the force at step ends, so a single collision's impulse is
//     off by up to gamma v dt / 2 at each end depending on where in a step the touch falls. Over
//     phases this averages out; per collision it scatters e by up to b dt (1 + 1/e).
// (b) forces see the half-step velocity: the dashpot lags by dt/2, which stiffens the contact by
//     b dt (relative) and shortens t_c by b dt / 2 (-0.30 % and -0.38 % at t_c/50 for the two
//     pairs; measured -0.32 % and -0.39 %).
// So the phase-averaged restitution and the contact duration meet 0.5 % at t_c/50, but a single
// collision's restitution does not (up to 1.1-1.4 % at t_c/50): that is the resolution of a fixed
// step scheme with a dashpot that switches on and off discontinuously.
TEST_CASE("head-on damped collision: restitution and contact duration converge", "[collision]") {
  using Model = wetdem::ContactModel<Normal>;
  const double k = 120.0, gamma = 5e-3; // Table I
  const Model model{Normal(Normal::Params{k, gamma})};

  for (const auto& radii : {std::pair<double, double>{1.1e-3, 1.1e-3}, {0.8e-3, 1.4e-3}}) {
    const double m1 = sphere_mass(radii.first), m2 = sphere_mass(radii.second);
    const double m_eff = m1 * m2 / (m1 + m2);
    const Oscillator ref = analytic(k, gamma, m_eff);
    const double b = gamma / (2.0 * m_eff);
    CAPTURE(radii.first, radii.second, ref.t_c, ref.e);

    const double factors[] = {25, 50, 50.37, 100, 200};
    PhaseScan s[5];
    for (int q = 0; q < 5; ++q) {
      const double dt = ref.t_c / factors[q];
      s[q] = scan_phases(model, radii.first, radii.second, dt, ref);
      CAPTURE(factors[q], s[q].mean_e, s[q].max_e, s[q].mean_t, s[q].max_t);
      // Every single collision stays within the resolution bound (a) above plus a 10 % margin.
      CHECK(s[q].max_e < 1.1 * b * dt * (1.0 + 1.0 / ref.e));
      // The contact is shortened by the dashpot lag (b), -b dt / 2 to leading order, whatever
      // the phase.
      CHECK(s[q].mean_t / (-0.5 * b * dt) == Approx(1.0).margin(0.15));
      CHECK(s[q].top_t < 0.0);
    }
    // Within 0.5 % at the production step dt = t_c/50.
    CHECK(std::abs(s[1].mean_e) < 5e-3);
    CHECK(s[1].max_t < 5e-3);
    // Refining the step reduces the errors (t_c/200 against t_c/25).
    CHECK(std::abs(s[4].mean_e) < std::abs(s[0].mean_e));
    CHECK(s[4].max_e < s[0].max_e);
    CHECK(s[4].max_t < s[0].max_t);
    // ... at the first order observed: a 4x smaller step cuts them about 4x.
    CHECK(s[4].max_e < 0.3 * s[1].max_e);
    CHECK(s[4].max_t < 0.3 * s[1].max_t);
  }
}

// Without damping the force k delta is continuous at touch; only its slope jumps. Measured
// |KE_after / KE_before - 1| over 16 touch phases (same for both pairs: the problem scales with
// t_c):
//   dt = t_c/50 exactly:  max 3.1e-5, mean -2.7e-7
//   dt = t_c/50.37:       max 8.1e-4, mean -4.0e-7
//   dt = t_c/200.37:      max 5.2e-5, mean -1.1e-8
// With t_c a whole number of steps the slope jumps at entry and exit fall at the same phase of a
// step and their errors nearly cancel, so 1e-4 holds at t_c/50. For a generic t_c/dt (a
// polydisperse scene) a single collision's energy error is second order, about 2 (dt/t_c)^2 (the
// ratio 8.1e-4 / 5.2e-5 = 16 for a 4x smaller step), so 1e-4 per collision needs dt <= t_c/145;
// over phases the error averages to zero (no systematic gain or loss, even near t_c/50).
TEST_CASE("undamped head-on collision conserves kinetic energy", "[collision]") {
  using Model = wetdem::ContactModel<Normal>;
  const Model model{Normal(Normal::Params{120.0, 0.0})};
  for (const auto& radii : {std::pair<double, double>{1.1e-3, 1.1e-3}, {0.8e-3, 1.4e-3}}) {
    const double m1 = sphere_mass(radii.first), m2 = sphere_mass(radii.second);
    const Oscillator ref = analytic(120.0, 0.0, m1 * m2 / (m1 + m2));
    REQUIRE(ref.e == 1.0);
    CAPTURE(radii.first, radii.second);

    // dt = t_c/50: every collision, whatever its touch phase, keeps the energy within 1e-4.
    const PhaseScan at50 = scan_phases(model, radii.first, radii.second, ref.t_c / 50, ref);
    CAPTURE(at50.max_ke, at50.mean_ke);
    CHECK(at50.max_ke < 1e-4);

    // Generic t_c/dt near 50: no systematic energy change over phases ...
    const PhaseScan near50 = scan_phases(model, radii.first, radii.second, ref.t_c / 50.37, ref);
    CAPTURE(near50.max_ke, near50.mean_ke);
    CHECK(std::abs(near50.mean_ke) < 1e-5);
    // ... and the single-collision error is second order: 1e-4 holds at t_c/200.37.
    const PhaseScan near200 = scan_phases(model, radii.first, radii.second, ref.t_c / 200.37, ref);
    CAPTURE(near200.max_ke, near200.mean_ke);
    CHECK(near200.max_ke < 1e-4);
    CHECK(near200.max_ke < near50.max_ke / 10.0);
  }
}

namespace {

// Deterministic uniform numbers in [lo, hi): the raw mt19937_64 sequence is fixed by the
// standard, unlike std::uniform_real_distribution.
struct Uniform {
  std::mt19937_64 gen;
  explicit Uniform(std::uint64_t seed) : gen(seed) {}
  double operator()(double lo, double hi) {
    return lo + (hi - lo) * double(gen() >> 11) * 0x1.0p-53;
  }
};

struct ClusterRun {
  double dP_rel = 0;              // max over the run of |P - P0| / sum m|v|
  double dL_rel = 0;              // max over the run of |L - L0| / (sum m|x||v| + sum I|w|)
  double spin_change_rel = 0;     // |spin(end) - spin(0)| / sum I|w| (initial)
  double ke_ratio = 0;            // KE(end) / KE(0)
  std::size_t touched_pairs = 0;  // distinct pairs that overlapped at some step
  std::size_t contact_steps = 0;  // sum over steps of the number of overlapping pairs
  std::size_t bridges_formed = 0; // capillary bridges formed (wet model)
  std::size_t bridges_ruptured = 0;
  std::size_t bridged_apart_steps = 0; // bridged pairs with a positive gap, summed over steps
};

// ~125 polydisperse spheres (radii uniform in [r_min, 2 r_min]) on a jittered lattice, without
// overlap, all moving towards the centre with random extra velocity and spin. Open domain, no
// gravity, no walls: a closed system. The cluster centre is off the origin, about which L is taken.
template <class Model> ClusterRun collapse_cluster(const Model& model, long steps) {
  using Sim = wetdem::Simulation<Model>;
  const double r_min = 0.73e-3, r_max = 2.0 * r_min;
  const double m_min = sphere_mass(r_min);
  // The lightest pair sets the step: dt = t_c(m_min/2) / 50.
  const double dt = analytic(120.0, 5e-3, 0.5 * m_min).t_c / 50.0;
  typename Sim::Params params;
  params.dt = dt;
  params.gravity = V3::Zero();
  Sim sim(model, params, wetdem::Box<>());
  auto& p = sim.particles();

  Uniform u(20240607);
  const V3 centre(3.1e-3, -1.7e-3, 2.3e-3);
  const int n_side = 5;
  const double spacing = 2.0 * r_max + 0.4e-3, jitter = 0.15e-3;
  for (int a = 0; a < n_side; ++a)
    for (int b = 0; b < n_side; ++b)
      for (int c = 0; c < n_side; ++c) {
        const V3 site = centre + spacing * V3(a - 2.0, b - 2.0, c - 2.0);
        const V3 x = site + V3(u(-jitter, jitter), u(-jitter, jitter), u(-jitter, jitter));
        const V3 inward = site == centre ? V3::Zero() : V3((centre - site).normalized());
        const V3 v = 0.3 * inward + V3(u(-0.1, 0.1), u(-0.1, 0.1), u(-0.1, 0.1));
        const V3 w(u(-100.0, 100.0), u(-100.0, 100.0), u(-100.0, 100.0));
        p.add(x, u(r_min, r_max), kRho, wetdem::Motion::free, v, w);
      }
  // No initial overlap (brute force).
  double min_gap = 1.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      min_gap = std::min(min_gap, (p.x[i] - p.x[j]).norm() - p.r[i] - p.r[j]);
  REQUIRE(min_gap > 0.0);

  auto spin = [&] {
    V3 s = V3::Zero();
    for (std::size_t i = 0; i < p.size(); ++i)
      s += p.inertia(wetdem::Index(i)) * p.w[i];
    return s;
  };
  double p_scale = 0, l_scale = 0, spin_scale = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p_scale += p.m[i] * p.v[i].norm();
    spin_scale += p.inertia(wetdem::Index(i)) * p.w[i].norm();
    l_scale += p.m[i] * p.x[i].norm() * p.v[i].norm();
  }
  l_scale += spin_scale;
  const V3 P0 = wetdem::linear_momentum(p), L0 = wetdem::angular_momentum(p), S0 = spin();
  const double ke0 = wetdem::kinetic_energy(p);

  ClusterRun out;
  std::set<std::pair<wetdem::ParticleId, wetdem::ParticleId>> touched;
  for (long s = 0; s < steps; ++s) {
    sim.step();
    const auto& list = sim.neighbors().pairs();
    for (std::size_t k = 0; k < list.size(); ++k) {
      const auto i = list.i[k], j = list.j[k];
      const double overlap = p.r[i] + p.r[j] - (p.x[j] - p.x[i]).norm();
      if (overlap > 0.0) {
        ++out.contact_steps;
        touched.insert({p.id[i], p.id[j]});
      }
      if constexpr (Model::can_bond) {
        const auto& bridge = Model::template state_of<Capillary>(list.state[k]);
        if (Capillary::bonded(bridge) && overlap < 0.0)
          ++out.bridged_apart_steps;
      }
    }
    if constexpr (Model::can_bond) {
      for (const auto& ev : sim.pair_events()) {
        if (ev.kind == wetdem::EventKind::formed)
          ++out.bridges_formed;
        if (ev.kind == wetdem::EventKind::ruptured)
          ++out.bridges_ruptured;
      }
    }
    out.dP_rel = std::max(out.dP_rel, (wetdem::linear_momentum(p) - P0).norm() / p_scale);
    out.dL_rel = std::max(out.dL_rel, (wetdem::angular_momentum(p) - L0).norm() / l_scale);
  }
  out.spin_change_rel = (spin() - S0).norm() / spin_scale;
  out.ke_ratio = wetdem::kinetic_energy(p) / ke0;
  out.touched_pairs = touched.size();
  return out;
}

} // namespace

// Measured (Release): dry |dP| 3e-16, |dL| 5e-15 (relative, maximum over the run), 353 distinct
// pairs touched, spin changed by 24 % of sum I|w|, KE fell to 21 %; wet |dP| 3e-16, |dL| 3e-15,
// 343 pairs touched, 362 bridges formed and 262 ruptured. Putting the torque lever arm at r_i
// instead of r_i - delta/2 raises |dL| to 5e-5, so the bound detects lever-arm errors.
TEST_CASE("dry frictional cluster conserves linear and angular momentum", "[collision]") {
  using Model = wetdem::ContactModel<Normal, Friction>;
  const Model model{Normal(Normal::Params{120.0, 5e-3}),
                    Friction(Friction::for_normal(0.5, 120.0, 5e-3))};
  const ClusterRun run = collapse_cluster(model, 4000);
  CAPTURE(run.dP_rel, run.dL_rel, run.spin_change_rel, run.ke_ratio, run.touched_pairs,
          run.contact_steps);
  // Pair forces are equal and opposite and act at one common contact point, and Verlet kicks all
  // particles with forces from the same positions: P and L change only by round-off.
  CHECK(run.dP_rel < 1e-12);
  CHECK(run.dL_rel < 1e-12);
  // The test has teeth: many collisions, friction exchanged spin with orbital motion, and the
  // collisions dissipated energy.
  CHECK(run.touched_pairs >= 100);
  CHECK(run.spin_change_rel > 1e-3);
  CHECK(run.ke_ratio < 0.9);
}

// A frictionless scene runs with Rotation::off (ContactModel::rotation): no torques are reset and
// no spins kicked. Its physics says the same: central forces exert no torque about a sphere's
// centre, so every spin must stay exactly what it was, while momentum is conserved as before.
TEST_CASE("frictionless cluster keeps every spin and conserves momentum", "[collision]") {
  using Model = wetdem::ContactModel<Normal>;
  STATIC_REQUIRE(Model::rotation == wetdem::Rotation::off);
  STATIC_REQUIRE(wetdem::ContactModel<Normal, Friction>::rotation == wetdem::Rotation::on);
  const ClusterRun run = collapse_cluster(Model{Normal(Normal::Params{120.0, 5e-3})}, 4000);
  CAPTURE(run.dP_rel, run.dL_rel, run.spin_change_rel, run.ke_ratio, run.touched_pairs);
  CHECK(run.spin_change_rel == 0.0);
  CHECK(run.dP_rel < 1e-12);
  CHECK(run.dL_rel < 1e-12);
  CHECK(run.touched_pairs >= 100);
  CHECK(run.ke_ratio < 0.9);
}

// What Rotation::off skips, on the building blocks: reset_forces leaves torques as they are,
// the kick leaves spins alone; with Rotation::on both act (w += h tau / I).
TEST_CASE("Rotation::off leaves torques and spins alone, Rotation::on updates them",
          "[collision]") {
  wetdem::Particles<> p;
  p.add(V3(0.0, 0.0, 0.0), 1e-3, kRho, wetdem::Motion::free, V3(0.1, 0.0, 0.0), V3(1.0, 2.0, 3.0));
  const V3 g(0.0, 0.0, -9.81), tau(1e-9, -2e-9, 3e-9), w0 = p.w[0];
  const double h = 1e-5;
  p.torque[0] = tau;
  p.reset_forces(g, 1, wetdem::Rotation::off);
  CHECK(p.torque[0] == tau);
  CHECK(p.f[0] == p.m[0] * g);
  wetdem::VelocityVerlet<>::kick(p, h, 1, wetdem::Rotation::off);
  CHECK(p.w[0] == w0);
  CHECK(p.v[0].isApprox(V3(0.1, 0.0, -9.81 * h), 1e-14));
  wetdem::VelocityVerlet<>::kick(p, h, 1, wetdem::Rotation::on);
  CHECK(p.w[0].isApprox(w0 + (h / p.inertia(0)) * tau, 1e-14));
  p.reset_forces(g);
  CHECK(p.torque[0] == V3::Zero());
}

// The driver itself runs a frictionless scene with Rotation::off: a torque put on the particles
// by hand is neither cleared by the force reset nor applied to the spins, through a collision.
TEST_CASE("Simulation of a frictionless scene neither clears nor applies torques", "[collision]") {
  using Model = wetdem::ContactModel<Normal>;
  using Sim = wetdem::Simulation<Model>;
  Sim::Params params;
  params.dt = analytic(120.0, 5e-3, 0.5 * sphere_mass(1e-3)).t_c / 50.0;
  params.gravity = V3::Zero();
  Sim sim(Model{Normal(Normal::Params{120.0, 5e-3})}, params, wetdem::Box<>());
  auto& p = sim.particles();
  p.add(V3(-1.2e-3, 0.0, 0.0), 1e-3, kRho, wetdem::Motion::free, V3(0.1, 0.0, 0.0),
        V3(5.0, -3.0, 2.0));
  p.add(V3(1.2e-3, 0.0, 0.0), 1e-3, kRho, wetdem::Motion::free, V3(-0.1, 0.0, 0.0),
        V3(-1.0, 4.0, 7.0));
  const V3 marker[2] = {V3(1e-6, 2e-6, 3e-6), V3(-4e-6, 5e-6, -6e-6)};
  const V3 w0[2] = {p.w[0], p.w[1]};
  p.torque[0] = marker[0];
  p.torque[1] = marker[1];
  for (int s = 0; s < 2000; ++s)
    sim.step();
  CHECK(p.v[0][0] < 0.0); // they collided and rebounded
  CHECK(p.v[1][0] > 0.0);
  for (int a = 0; a < 2; ++a) {
    CHECK(p.torque[a] == marker[a]);
    CHECK(p.w[a] == w0[a]);
  }
}

TEST_CASE("wet frictional cluster conserves linear and angular momentum", "[collision]") {
  using Model = wetdem::ContactModel<Normal, Capillary, Friction>;
  Capillary::Params wet;
  wet.formation_volume = 20e-12; // 20 nl per bridge
  const Model model{Normal(Normal::Params{120.0, 5e-3}), Capillary(wet),
                    Friction(Friction::for_normal(0.5, 120.0, 5e-3))};
  const ClusterRun run = collapse_cluster(model, 4000);
  CAPTURE(run.dP_rel, run.dL_rel, run.spin_change_rel, run.ke_ratio, run.touched_pairs,
          run.contact_steps, run.bridges_formed, run.bridges_ruptured, run.bridged_apart_steps);
  CHECK(run.dP_rel < 1e-12);
  CHECK(run.dL_rel < 1e-12);
  CHECK(run.touched_pairs >= 100);
  CHECK(run.spin_change_rel > 1e-3);
  // Bridges formed, pulled across gaps (the non-touching branch of the law acted) and ruptured.
  CHECK(run.bridges_formed >= run.touched_pairs);
  CHECK(run.bridged_apart_steps > 1000);
  CHECK(run.bridges_ruptured > 0);
}

// Velocity Verlet under a constant force is exact: from rest, v(t) = g t and z(t) = z0 + g t^2
// / 2 after any number of steps, the first included (whose kick needs gravity in the forces
// before anything moves). And invalidate() recomputes the forces at the same positions: an
// undamped frictionless collision (forces of positions alone) stepped with it in between ends
// where one stepped without it does. (With damping it would not: a step's forces see the
// half-step velocities, the recomputed ones the full-step velocities.)
TEST_CASE("the driver's first step falls with gravity and invalidate() changes no force",
          "[collision]") {
  using Model = wetdem::ContactModel<Normal>;
  using Sim = wetdem::Simulation<Model>;
  Sim::Params params;
  params.dt = 1e-5;
  params.gravity = V3(0.0, 0.0, -9.81);
  Sim fall(Model{Normal(Normal::Params{120.0, 5e-3})}, params, wetdem::Box<>());
  fall.particles().add(V3(0.0, 0.0, 0.01), 1e-3, kRho);
  fall.step();
  fall.step();
  const double t = 2 * params.dt;
  CHECK(fall.particles().v[0][2] == Approx(-9.81 * t).epsilon(1e-12));
  CHECK(fall.particles().x[0][2] == Approx(0.01 - 0.5 * 9.81 * t * t).epsilon(1e-12));

  params.gravity = V3::Zero();
  params.dt = analytic(120.0, 5e-3, 0.5 * sphere_mass(1e-3)).t_c / 50.0;
  auto pair = [&] {
    Sim sim(Model{Normal(Normal::Params{120.0, 0.0})}, params, wetdem::Box<>());
    sim.particles().add(V3(-1.02e-3, 0.0, 0.0), 1e-3, kRho, wetdem::Motion::free,
                        V3(0.1, 0.0, 0.0));
    sim.particles().add(V3(1.02e-3, 0.0, 0.0), 1e-3, kRho, wetdem::Motion::free,
                        V3(-0.1, 0.0, 0.0));
    return sim;
  };
  Sim plain = pair(), again = pair();
  for (int s = 0; s < 30; ++s) {
    plain.step();
    again.step();
    again.invalidate();
  }
  for (int a = 0; a < 2; ++a) {
    CHECK(again.particles().x[a][0] == Approx(plain.particles().x[a][0]).epsilon(1e-12));
    CHECK(again.particles().v[a][0] == Approx(plain.particles().v[a][0]).epsilon(1e-12));
  }
  CHECK(plain.particles().v[0][0] < 0.09); // they touched
}
