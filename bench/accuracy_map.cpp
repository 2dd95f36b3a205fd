// What accuracy costs in time: sweeps the choices a user makes (time step, scalar type, skin) and
// prints, for each, the error against an independent reference and the wall time the choice
// costs per simulated second of a wet bed. CSV on stdout:
//   choice,value,scalar,metric,error,cost_s_per_sim_s
// metrics (errors relative unless said):
//   restitution    e of a head-on collision against exp(-gamma t_c / 2 m_eff), mean over 16
//                  phases of the touch within a step
//   duration       contact time against t_c = pi / sqrt(k/m_eff - (gamma/2m_eff)^2), same phases
//   energy_drift   largest |E(t) - E(0)| / E(0) of an undamped frictionless bed over 0.2 s
//   rupture        (gap at rupture - S_c) / S_c of a separating bridged pair, mean over phases
//   rupture_work   work done against a bridge from parting to rupture against the integral of
//                  eq. 1 over [0, S_c], force cut at S_c; rupture_work_taper: the same with
//                  WillettCapillary::Params::taper = 0.05 (and its own integral)
// cost: wall seconds per simulated second of a settled bed of 2,000 wet frictional spheres with
// liquid migration in a periodic box (one thread), for the same dt, scalar and skin.
// Plot with scripts/plot_accuracy.py.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <wetdem/wetdem.hpp>

namespace {

using namespace wetdem;

template <class T> using Normal = LinearViscoelastic<T>;
template <class T> using DryModel = ContactModel<Normal<T>>;
template <class T>
using WetModel = ContactModel<Normal<T>, WillettCapillary<T>, SlidingFriction<T>>;

constexpr double rho = 2000, rp = 1.1e-3;

template <class T> T sphere_mass(T r) {
  return T(rho) * T(4) / T(3) * pi<T> * r * r * r;
}

/// t_c of a pair of mean spheres (the reference for dt fractions).
double collision_time() {
  return Normal<double>().collision_time(0.5 * sphere_mass(rp));
}

struct CollisionErrors {
  double restitution = 0, duration = 0;
};

/// A head-on collision of two mean spheres at 0.1 m/s, 16 touch phases within a step.
template <class T> CollisionErrors collision(double dt) {
  const Normal<T> law;
  const T m_eff = T(0.5) * sphere_mass(T(rp));
  const double e_exact = law.restitution(m_eff), tc_exact = law.collision_time(m_eff);
  CollisionErrors out;
  const int phases = 16;
  for (int ph = 0; ph < phases; ++ph) {
    Simulation<DryModel<T>> sim(DryModel<T>(law), {T(dt), T(1e-4), Vec3<T>::Zero()});
    const T v = T(0.05), gap = T(v * dt * (ph + 0.5) / phases) * T(2) + T(1e-7);
    sim.particles().add({T(0), T(0), T(0)}, T(rp), T(rho), Motion::free, {v, T(0), T(0)});
    sim.particles().add({T(2 * rp) + gap, T(0), T(0)}, T(rp), T(rho), Motion::free,
                        {-v, T(0), T(0)});
    double t_in = -1, t_out = -1;
    for (int s = 0; s < 100000 && t_out < 0; ++s) {
      sim.step();
      const auto& p = sim.particles();
      const bool touching = (p.x[1] - p.x[0]).norm() < T(2 * rp);
      if (touching && t_in < 0)
        t_in = double(sim.time());
      if (!touching && t_in >= 0)
        t_out = double(sim.time());
    }
    const auto& p = sim.particles();
    const double e = double(p.v[1][0] - p.v[0][0]) / double(2 * v);
    out.restitution += std::abs(e - e_exact) / e_exact / phases;
    out.duration += std::abs((t_out - t_in) - tc_exact) / tc_exact / phases;
  }
  return out;
}

/// Largest relative drift of the total energy of an undamped, frictionless bed of 300 spheres
/// falling onto a floor in a periodic box, over 0.2 s.
template <class T> double energy_drift(double dt) {
  typename Normal<T>::Params np;
  np.damping = 0;
  const DryModel<T> model{Normal<T>(np)};
  const Vec3<T> g(T(0), T(0), T(-9.81));
  const T L = T(0.02);
  Simulation<DryModel<T>, Box<T>, WallTypes<PlaneWall<T>>> sim(
      model, {T(dt), T(2e-4), g}, Box<T>({T(0), T(0), T(0)}, {L, L, T(0)}, true, true));
  sim.walls().add(PlaneWall<T>({T(0), T(0), T(0)}, {T(0), T(0), T(1)}));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  const double cell = 2.8 * rp;
  const int per = int(double(L) / cell);
  for (int k = 0; k < 300; ++k) {
    const int ix = k % per, iy = (k / per) % per, iz = k / (per * per);
    const double jx = 0.1 * rp * (2 * u(rng) - 1), jy = 0.1 * rp * (2 * u(rng) - 1);
    sim.particles().add(
        {T((ix + 0.5) * cell + jx), T((iy + 0.5) * cell + jy), T(2 * rp + iz * cell)},
        T(rp * (0.8 + 0.4 * u(rng))), T(rho));
  }
  auto energy = [&] {
    const auto& p = sim.particles();
    double e = double(kinetic_energy(p)) + double(gravitational_energy(p, g));
    const auto& l = sim.neighbors().pairs();
    for (std::size_t k = 0; k < l.size(); ++k) {
      const double d =
          double((sim.domain().image_position(l.image[k], p.x[l.j[k]]) - p.x[l.i[k]]).norm());
      e += double(model.template get<Normal<T>>().elastic_energy(p.r[l.i[k]] + p.r[l.j[k]] - T(d)));
    }
    for (std::size_t k = 0; k < p.size(); ++k)
      e += double(model.template get<Normal<T>>().elastic_energy(p.r[k] - p.x[k][2]));
    return e;
  };
  sim.detect();
  const double e0 = energy();
  double drift = 0;
  const int steps = int(0.2 / dt);
  for (int s = 0; s < steps; ++s) {
    sim.step();
    if (s % 20 == 0)
      drift = std::max(drift, std::abs(energy() - e0) / std::abs(e0));
  }
  return drift;
}

/// (gap at rupture - S_c) / S_c of two spheres with a 20 nl bridge pulled apart at 0.05 m/s.
template <class T> double rupture_error(double dt) {
  typename WillettCapillary<T>::Params cp;
  cp.formation_volume = T(20e-12);
  const WetModel<T> model{Normal<T>(), WillettCapillary<T>(cp), SlidingFriction<T>()};
  const double sc = double(model.template get<WillettCapillary<T>>().rupture_distance(T(20e-12)));
  double err = 0;
  const int phases = 8;
  for (int ph = 0; ph < phases; ++ph) {
    Simulation<WetModel<T>> sim(model, {T(dt), T(1e-4), Vec3<T>::Zero()});
    // Both spheres kinematic: the separation speed is exact, so only the step size matters.
    const T v = T(0.025);
    sim.particles().add({T(0), T(0), T(0)}, T(rp), T(rho), Motion::kinematic, {-v, T(0), T(0)});
    // Touching at the start whatever the phase (the bridge forms on touch), the touch ending at
    // a different point of a step for each phase.
    const double start = 2 * rp - 1e-6 - 2 * 0.025 * dt * (1.0 - double(ph) / phases);
    sim.particles().add({T(start), T(0), T(0)}, T(rp), T(rho), Motion::kinematic, {v, T(0), T(0)});
    double gap = -1;
    for (int s = 0; s < 100000 && gap < 0; ++s) {
      sim.step();
      for (const auto& e : sim.pair_events())
        if (e.kind == EventKind::ruptured)
          gap = double((sim.particles().x[1] - sim.particles().x[0]).norm()) - 2 * rp;
    }
    err += (gap - sc) / sc / phases;
  }
  return err;
}

/// The work of eq. 1 from touch to rupture, integral_0^S_c f(S) dS for a pair of mean spheres,
/// by composite Simpson's rule on the formula written out here (with the optional taper: f falls
/// linearly to 0 over the last fraction `taper` of S_c).
double exact_rupture_work(double volume, double taper) {
  const double theta = 20.0 * pi<double> / 180.0, sigma = 0.01, reff = rp;
  const double sc = (1 + theta / 2) * std::cbrt(volume);
  auto f = [&](double S) {
    const double s = S * std::sqrt(reff / volume);
    const double ramp = taper > 0 && S > (1 - taper) * sc ? (sc - S) / (taper * sc) : 1.0;
    return 2 * pi<double> * reff * sigma * std::cos(theta) / (1 + 1.05 * s + 2.5 * s * s) * ramp;
  };
  // Split where the taper starts (the ramp has a kink there); 2 x 20000 intervals.
  auto simpson = [&](double a, double b) {
    const int n = 20000;
    const double h = (b - a) / n;
    double sum = f(a) + f(b);
    for (int k = 1; k < n; ++k)
      sum += (k % 2 ? 4 : 2) * f(a + k * h);
    return sum * h / 3;
  };
  const double knee = (1 - taper) * sc;
  return simpson(0, knee) + (taper > 0 ? simpson(knee, sc) : 0.0);
}

/// Work done against a 20 nl bridge by two kinematic mean spheres pulled apart at a relative
/// speed of 0.05 m/s (0.025 m/s each), from
/// the moment the surfaces part to rupture, against exact_rupture_work: mean |relative error|
/// over 8 phases of the rupture within a step. The force cut at S_c leaves up to one step of
/// f(S_c) unaccounted (first order in dt); a taper removes that jump.
template <class T> double rupture_work_error(double dt, double taper) {
  const double volume = 20e-12, v = 0.025;
  typename WillettCapillary<T>::Params cp;
  cp.formation_volume = T(volume);
  cp.taper = T(taper);
  // The bridge law alone, so that the force read back is the capillary force, in overlap too.
  using Bridge = ContactModel<WillettCapillary<T>>;
  const Bridge model{WillettCapillary<T>(cp)};
  const double exact = exact_rupture_work(volume, taper);
  double err = 0;
  const int phases = 8;
  for (int ph = 0; ph < phases; ++ph) {
    Simulation<Bridge> sim(model, {T(dt), T(1e-4), Vec3<T>::Zero()});
    auto& p = sim.particles();
    p.add({T(0), T(0), T(0)}, T(rp), T(rho), Motion::kinematic, {T(-v), T(0), T(0)});
    // Overlapping by more than half a step's travel, so that the first force (found before the
    // first step, never summed below) acts wholly in overlap, where the work is not counted.
    const double start = 2 * rp - 1e-6 - v * dt - 2 * v * dt * (1.0 - double(ph) / phases);
    p.add({T(start), T(0), T(0)}, T(rp), T(rho), Motion::kinematic, {T(v), T(0), T(0)});
    // Velocity Verlet applies the force found at gap S_n over the travel from half a step before
    // to half a step after, [S_n - v dt, S_n + v dt] (both spheres move at v): the work is a
    // midpoint sum, its cells clipped at S = 0.
    double work = 0;
    bool ruptured = false;
    for (int s = 0; s < 100000 && !ruptured; ++s) {
      sim.step();
      for (const auto& e : sim.pair_events())
        ruptured = ruptured || e.kind == EventKind::ruptured;
      const double gap = double((p.x[1] - p.x[0]).norm()) - 2 * rp;
      work += double(-p.f[1][0]) * std::clamp(gap + v * dt, 0.0, 2 * v * dt);
    }
    err += std::abs(work - exact) / exact / phases;
  }
  return err;
}

/// The cost scene: 2,000 spheres settled on a floor in a periodic box (prepared once, in double,
/// with damping and drag), with their films.
struct SettledBed {
  std::vector<Vec3<double>> x;
  std::vector<double> r;
};

const SettledBed& settled_bed() {
  static const SettledBed bed = [] {
    const Vec3<double> g(0, 0, -9.81);
    const double L = 0.04;
    using Sim = Simulation<DryModel<double>, Box<double>, WallTypes<PlaneWall<double>>>;
    Normal<double>::Params np;
    np.damping = 0.025; // near-critical, to settle fast
    Sim sim(DryModel<double>(Normal<double>(np)), {collision_time() / 50, 2e-4, g},
            Box<double>({0, 0, 0}, {L, L, 0}, true, true));
    sim.walls().add(PlaneWall<double>({0, 0, 0}, {0, 0, 1}));
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> u(0, 1);
    const double cell = 2.5 * rp;
    const int per = int(L / cell);
    for (int k = 0; k < 2000; ++k) {
      const int ix = k % per, iy = (k / per) % per, iz = k / (per * per);
      // Jittered sideways, so that the columns of the lattice topple and pack.
      const double jx = 0.1 * rp * (2 * u(rng) - 1), jy = 0.1 * rp * (2 * u(rng) - 1);
      sim.particles().add({(ix + 0.5) * cell + jx, (iy + 0.5) * cell + jy, 1.2 * rp + iz * cell},
                          rp * (0.8 + 0.4 * u(rng)), rho);
    }
    sim.run(9000); // the lattice falls (about 0.08 s) and packs
    for (int s = 0; s < 4000; ++s) {
      sim.step();
      for (auto& v : sim.particles().v)
        v *= 0.995; // then calms down
    }
    return SettledBed{sim.particles().x, sim.particles().r};
  }();
  return bed;
}

/// Wall seconds per simulated second of the settled bed with wet frictional contacts, 50 nl films
/// and liquid migration (one thread; 600 steps timed after 300): the same scene for every dt,
/// scalar type and skin, so that only the choice changes the cost.
template <class T> double cost(double dt, double skin) {
  const Vec3<T> g(T(0), T(0), T(-9.81));
  const T L = T(0.04);
  using Sim = Simulation<WetModel<T>, Box<T>, WallTypes<PlaneWall<T>>, LiquidMigration<T>>;
  Sim sim(WetModel<T>(), {T(dt), T(skin), g}, Box<T>({T(0), T(0), T(0)}, {L, L, T(0)}, true, true));
  sim.walls().add(PlaneWall<T>({T(0), T(0), T(0)}, {T(0), T(0), T(1)}));
  const SettledBed& bed = settled_bed();
  for (std::size_t k = 0; k < bed.x.size(); ++k)
    sim.particles().add(bed.x[k].cast<T>(), T(bed.r[k]), T(rho));
  sim.detect();
  for (auto& f : sim.liquid().film)
    f = T(50e-12);
  sim.invalidate();
  sim.run(300);
  const auto t0 = std::chrono::steady_clock::now();
  const int steps = 600;
  sim.run(steps);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  static bool told = false;
  if (!told) {
    told = true;
    double top = 0;
    for (const auto& x : sim.particles().x)
      top = std::max(top, double(x[2]));
    std::fprintf(stderr, "cost scene: %zu spheres, %zu listed pairs, bed top %.1f mm\n",
                 sim.particles().size(), sim.neighbors().pairs().size(), top * 1e3);
  }
  return wall / (steps * dt);
}

void row(const char* choice, const std::string& value, const char* scalar, const char* metric,
         double error, double cost_per_s) {
  std::printf("%s,%s,%s,%s,%.6g,%.6g\n", choice, value.c_str(), scalar, metric, error, cost_per_s);
  std::fflush(stdout);
}

template <class T> void time_step_sweep(const char* scalar) {
  const double tc = collision_time();
  for (int n : {10, 20, 50, 100, 200}) {
    const double dt = tc / n;
    const std::string v = "t_c/" + std::to_string(n);
    const double c = cost<T>(dt, 2e-4);
    const auto col = collision<T>(dt);
    row("dt", v, scalar, "restitution", col.restitution, c);
    row("dt", v, scalar, "duration", col.duration, c);
    row("dt", v, scalar, "energy_drift", energy_drift<T>(dt), c);
    row("dt", v, scalar, "rupture", rupture_error<T>(dt), c);
    row("dt", v, scalar, "rupture_work", rupture_work_error<T>(dt, 0.0), c);
    row("dt", v, scalar, "rupture_work_taper", rupture_work_error<T>(dt, 0.05), c);
  }
}

} // namespace

int main(int argc, char** argv) {
  // --work: only the rupture-work rows, without the cost (a quick look at the taper).
  if (argc > 1 && std::string(argv[1]) == "--work") {
    for (int n : {10, 20, 50, 100, 200})
      std::printf("t_c/%d cut %.3e taper %.3e\n", n,
                  rupture_work_error<double>(collision_time() / n, 0.0),
                  rupture_work_error<double>(collision_time() / n, 0.05));
    return 0;
  }
  std::printf("choice,value,scalar,metric,error,cost_s_per_sim_s\n");
  time_step_sweep<double>("double");
  time_step_sweep<float>("float");
  // Skin: results do not depend on it (the list is rebuilt before any pair can be missed), only
  // the cost does; the error column is 0 by construction (checked in the tests).
  const double dt = collision_time() / 50;
  for (double s : {0.02, 0.05, 0.1, 0.2, 0.4}) {
    char v[32];
    std::snprintf(v, sizeof v, "%g r_p", s);
    row("skin", v, "double", "none", 0.0, cost<double>(dt, s * rp));
  }
  // What the taper changes in the model itself: the work to rupture of a 20 nl bridge.
  row("taper", "0.05", "double", "work_change",
      exact_rupture_work(20e-12, 0.05) / exact_rupture_work(20e-12, 0.0) - 1, 0.0);
  return 0;
}
