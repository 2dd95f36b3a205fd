// wetdem demo: what a capillary bridge does to a collision, then a pour into a box that is
// wetted (initial condition A) once it has relaxed.
//   wetdem_demo            two-sphere collisions and a pour of 3000 spheres
//   wetdem_demo --quick    the same with 600 spheres
// Prints what happened; writes nothing.

#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include <wetdem/wetdem.hpp>

using namespace wetdem;
using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
using Dry = ContactModel<LinearViscoelastic<>, SlidingFriction<>>;

namespace {

WillettCapillary<> bridges(double volume) {
  WillettCapillary<>::Params p;
  p.formation_volume = volume;
  return WillettCapillary<>(p);
}

SlidingFriction<> friction() {
  return SlidingFriction<>(SlidingFriction<>::for_normal(0.3, 120, 5e-3));
}

/// Two spheres of radius 1.1 mm meet head-on at relative speed `speed`; returns the final
/// relative speed (positive when they fly apart).
template <class Model> double collide(const Model& model, double speed, double* gap_out) {
  typename Simulation<Model>::Params sp;
  sp.dt = 1e-5;
  sp.gravity.setZero();
  Simulation<Model> sim(model, sp);
  auto& p = sim.particles();
  const double r = 1.1e-3;
  p.add({0, 0, 0}, r, 2000, Motion::free, {0.5 * speed, 0, 0});
  p.add({2 * r + 0.1e-3, 0, 0}, r, 2000, Motion::free, {-0.5 * speed, 0, 0});
  sim.run(20000);
  *gap_out = (p.x[1] - p.x[0]).norm() - 2 * r;
  return p.v[1][0] - p.v[0][0];
}

void collisions() {
  std::printf("1. Two spheres (r = 1.1 mm, k = 120 N/m, e = 0.74) meet head-on at 5 cm/s:\n");
  double gap = 0;
  const double dry = collide(Dry(LinearViscoelastic<>{}, friction()), 0.05, &gap);
  std::printf("   dry: they bounce apart at %.2f cm/s, %.2f mm apart after 0.2 s\n", dry * 100,
              gap * 1e3);
  const double wet = collide(Wet(LinearViscoelastic<>{}, bridges(20e-12), friction()), 0.05, &gap);
  std::printf("   wet (20 nl bridge): relative speed %.2e m/s, gap %.3f mm: they stick\n", wet,
              gap * 1e3);
}

void pour(int n) {
  const double r_min = 0.733e-3, width = 25e-3, dt = 1e-5;
  std::printf("\n2. %d spheres (radii %.2f-%.2f mm) rain dry into a %.0f mm box, periodic in x and "
              "y, relax, then get 50 nl films (initial condition A, V_max = 40 nl):\n",
              n, r_min * 1e3, 2 * r_min * 1e3, width * 1e3);
  using Sim = Simulation<Wet, Box<>, WallTypes<PlaneWall<>>, LiquidMigration<>>;
  Sim::Params sp;
  sp.dt = dt;
  sp.skin = 0.3e-3;
  Sim sim(Wet(LinearViscoelastic<>{}, WillettCapillary<>{}, friction()), sp,
          Box<>({0, 0, 0}, {width, width, 0}, true, true));
  sim.walls().add(PlaneWall<>({0, 0, 0}, {0, 0, 1}));
  auto& p = sim.particles();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> radius(r_min, 2 * r_min), jitter(-0.2e-3, 0.2e-3);
  const double pitch = 4.4 * r_min;
  const int per_side = int(width / pitch);
  for (int k = 0; int(p.size()) < n; ++k)
    for (int j = 0; j < per_side && int(p.size()) < n; ++j)
      for (int i = 0; i < per_side && int(p.size()) < n; ++i) {
        // One draw per statement: a call's arguments are evaluated in the compiler's order.
        const double r = radius(rng), dx = jitter(rng), dy = jitter(rng);
        p.add({(i + 0.5) * pitch + dx, (j + 0.5) * pitch + dy, (k + 1) * pitch}, r, 2000);
      }

  const auto start = std::chrono::steady_clock::now();
  // Potential energy above the resting height of each particle on the floor.
  auto e_pot = [&] {
    double e = 0;
    for (std::size_t k = 0; k < p.size(); ++k)
      e += p.m[k] * 9.81 * (p.x[k][2] - p.r[k]);
    return e;
  };
  std::size_t steps = 0;
  auto report = [&](const char* phase) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("   %-7s t = %.2f s  E_kin/E_pot = %.1e  (%.2e particle-steps/s)\n", phase,
                sim.time(), kinetic_energy(p) / e_pot(), double(p.size()) * double(steps) / secs);
  };
  while (steps < 200000) {
    sim.step();
    if (++steps % 5000 == 0) {
      report("pour");
      if (sim.time() > 0.2 && kinetic_energy(p) / e_pot() < 1e-3)
        break;
    }
  }

  sim.detect();
  const std::size_t formed = wet_films_then_bridges(sim.model(), p, sim.neighbors().pairs(),
                                                    sim.domain(), sim.liquid(), 50e-12, 42);
  const double total = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls()).total();
  std::printf("   wetted: %zu bridges formed at existing contacts, %.3f ul of liquid in all\n",
              formed, total * 1e9);
  std::size_t events = 0;
  for (int k = 0; k < 20000; ++k) {
    sim.step();
    ++steps;
    events += sim.pair_events().size() + sim.wall_events().size();
  }
  report("wet");

  const auto& pairs = sim.neighbors().pairs();
  std::size_t dry = 0, full = 0, wet = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto& b = Wet::state_of<WillettCapillary<>>(pairs.state[k]);
    if (!WillettCapillary<>::bonded(b))
      continue;
    b.volume == 0 ? ++dry : ++wet;
    full += b.volume >= 40e-12;
  }
  const auto balance = sim.liquid().balance<Wet>(pairs, sim.walls());
  double top = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    top = std::max(top, p.x[k][2] + p.r[k]);
  std::printf("   after 0.2 s wet: bed height %.1f mm; %zu wet bridges (%zu at V_max), %zu dry "
              "contacts; %zu bridge events\n",
              top * 1e3, wet, full, dry, events);
  std::printf("   liquid: %.1f %% in films, %.1f %% in particle bridges, %.1f %% in wall bridges; "
              "total changed by %.1e (relative)\n",
              100 * balance.films / total, 100 * balance.pair_bridges / total,
              100 * balance.wall_bridges / total, std::abs(balance.total() - total) / total);
}

} // namespace

int main(int argc, char** argv) {
  bool quick = false;
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--quick") == 0) {
      quick = true;
    } else if (std::strcmp(argv[k], "--help") == 0 || std::strcmp(argv[k], "-h") == 0) {
      std::printf("usage: wetdem_demo [--quick]\n");
      return 0;
    } else {
      std::fprintf(stderr, "wetdem_demo: unknown option '%s' (valid: --quick, --help)\n", argv[k]);
      return 2;
    }
  }
  collisions();
  pour(quick ? 600 : 3000);
  return 0;
}
