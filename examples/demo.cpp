// wetdem demo: what a capillary bridge does to a collision, then a wet pour into a box.
//   wetdem_demo            two-sphere collisions and a pour of 3000 wet spheres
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
  std::printf("\n2. %d wet spheres (radii %.2f-%.2f mm, 20 nl bridges) rain into a %.0f mm box, "
              "periodic in x and y:\n",
              n, r_min * 1e3, 2 * r_min * 1e3, width * 1e3);
  Simulation<Wet, Box<>, WallTypes<PlaneWall<>>>::Params sp;
  sp.dt = dt;
  sp.skin = 0.3e-3;
  Simulation<Wet, Box<>, WallTypes<PlaneWall<>>> sim(
      Wet(LinearViscoelastic<>{}, bridges(20e-12), friction()), sp,
      Box<>({0, 0, 0}, {width, width, 0}, true, true));
  sim.walls().add(PlaneWall<>({0, 0, 0}, {0, 0, 1}));
  auto& p = sim.particles();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> radius(r_min, 2 * r_min), jitter(-0.2e-3, 0.2e-3);
  const double pitch = 4.4 * r_min;
  const int per_side = int(width / pitch);
  for (int k = 0; int(p.size()) < n; ++k)
    for (int j = 0; j < per_side && int(p.size()) < n; ++j)
      for (int i = 0; i < per_side && int(p.size()) < n; ++i)
        p.add({(i + 0.5) * pitch + jitter(rng), (j + 0.5) * pitch + jitter(rng), (k + 1) * pitch},
              radius(rng), 2000);

  const auto start = std::chrono::steady_clock::now();
  std::size_t formed = 0, ruptured = 0;
  double ratio = 1;
  int steps = 0;
  const double z0 = [&] {
    double z = 1e9;
    for (const auto& x : p.x)
      z = std::min(z, x[2]);
    return z;
  }();
  while (steps < 200000) {
    sim.step();
    ++steps;
    for (const auto& e : sim.pair_events())
      (e.kind == EventKind::formed ? formed : ruptured)++;
    if (steps % 5000 == 0) {
      double e_pot = gravitational_energy(p, sim.params().gravity);
      for (std::size_t k = 0; k < p.size(); ++k)
        e_pot -= p.m[k] * 9.81 * (z0 - p.r[k]);
      ratio = kinetic_energy(p) / std::max(e_pot, 1e-30);
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("   t = %.2f s  E_kin/E_pot = %.1e  bridges formed %zu, ruptured %zu  "
                  "(%.2e particle-steps/s)\n",
                  sim.time(), ratio, formed, ruptured, double(p.size()) * steps / secs);
      if (sim.time() > 0.2 && ratio < 1e-3)
        break;
    }
  }
  std::size_t touching = 0;
  for (std::size_t k = 0; k < sim.neighbors().pairs().size(); ++k)
    touching += Wet::state_of<WillettCapillary<>>(sim.neighbors().pairs().state[k]).rupture >= 0;
  double top = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    top = std::max(top, p.x[k][2] + p.r[k]);
  std::printf("   settled after %.2f s: bed height %.1f mm, %.2f bridges per particle, floor "
              "carries %.4f N of the bed's weight\n",
              sim.time(), top * 1e3, 2.0 * touching / double(p.size()),
              -sim.walls().loads<PlaneWall<>>()[0].force[2]);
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
