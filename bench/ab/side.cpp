// One side of an A/B comparison of two wetdem source trees in one process (see ab.cpp and
// scripts/ab). Compiled twice, each time against another tree, with the namespaces renamed by
// macros so that both sides link into one program: -Dwetdem=wetdem_a -Dwetdem_bench=
// wetdem_bench_a -DAB_SUFFIX=_a (and _b). `#include <wetdem/...>` lines are not macro-expanded,
// so each side reads its own tree's headers.

#define AB_PASTE(a, b) a##b
#define AB_JOIN(a, b) AB_PASTE(a, b)
#define AB_SIDE(name) AB_JOIN(name, AB_SUFFIX)

#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <type_traits>

#include "bench_scene.hpp"
#include "random_order.hpp"

namespace {

using namespace wetdem_bench;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The best time of `calls` calls of f().
template <class F> double best_of(int calls, const F& f) {
  double b = 1e9;
  for (int c = 0; c < calls; ++c) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    b = std::min(b, seconds_since(t0));
  }
  return b;
}

/// BM_Step/wet_friction's scene: the bed with its floor and liquid migration, films of 50 nl;
/// shuffled: storage in BM_Step/wet_friction_shuffled's random order, never sorted.
struct StepBed {
  using Sim = BedSim<WetFriction, wetdem::LiquidMigration<T>>;
  Sim sim;
  StepBed(int threads, bool shuffled) : sim(make_bed_sim<Sim>(settled_bed(), threads, 0)) {
    load_bed(sim, settled_bed());
    if (shuffled)
      sim.reorder(random_order(settled_bed().size(), 5));
    load_liquid(sim);
    sim.run(warmup_steps);
  }
};

/// A 30 deg wedge of the split-bottom cell at the quick demo's size (radii 14.7-110 mm, 12 mm
/// deep, 4,014 spheres on a jittered cubic lattice of 2.1 mm, radii as the bed's): what the
/// wedge's rebuild searches, with its rotated images across the seam.
struct WedgeCloud {
  WetFriction model = make_model<WetFriction>();
  wetdem::Wedge<T> wedge{wetdem::pi<T> / 6};
  wetdem::Particles<T> p;
  wetdem::NeighborList<WetFriction, wetdem::Wedge<T>> neighbors{skin, model.reach()};

  WedgeCloud() {
    std::mt19937_64 rng(11u);
    const T a = 2.1e-3, r_in = 14.7e-3, r_out = 110e-3, depth = 12e-3;
    for (T z = a / 2; z < depth; z += a)
      for (T y = a / 2; y < r_out; y += a)
        for (T x = a / 2; x < r_out; x += a) {
          const T rho = std::hypot(x, y), phi = std::atan2(y, x);
          if (rho < r_in + a / 2 || rho > r_out - a / 2 || phi > wedge.angle() - a / (2 * rho))
            continue;
          const Vec3<T> at(x + 0.1 * a * (uniform01(rng) - 0.5),
                           y + 0.1 * a * (uniform01(rng) - 0.5), z);
          p.add(at, r_min * (1 + uniform01(rng)), density);
        }
    neighbors.rebuild(p, wedge);
  }
  /// KernelScene::evaluate on the wedge: forces reset, then one evaluate_pairs.
  void evaluate() {
    p.reset_forces(gravity, 1, WetFriction::rotation);
    sink.clear();
    wetdem::evaluate_pairs(model, p, neighbors.pairs(), wedge, time_step(), sink);
  }
  wetdem::ContactEvents<T> sink;
};

} // namespace

/// The best time of `calls` kernel evaluations: which = 0 dry, 1 dry_friction, 2 wet_friction
/// (the bed), 3 wet_friction on the wedge cloud (its pairs across the seam included).
double AB_SIDE(kernel)(int which, int calls) {
  static KernelScene<Dry> dry(settled_bed());
  static KernelScene<DryFriction> friction(settled_bed());
  static KernelScene<WetFriction> wet(settled_bed());
  if (which == 0)
    return best_of(calls, [] { dry.evaluate(); });
  if (which == 1)
    return best_of(calls, [] { friction.evaluate(); });
  if (which == 3) {
    static WedgeCloud cloud;
    return best_of(calls, [] { cloud.evaluate(); });
  }
  return best_of(calls, [] { wet.evaluate(); });
}

/// The best time of `calls` list rebuilds of the bed (wet_friction's history carried) on
/// `threads` threads: the cell search, the history's carry-over and the touching-first order.
double AB_SIDE(rebuild)(int calls, int threads) {
  static KernelScene<WetFriction> wet(settled_bed());
  return best_of(calls, [threads] { wet.neighbors.rebuild(wet.p, wet.box, threads); });
}

/// The best time of `calls` list rebuilds of the wedge cloud on `threads` threads.
double AB_SIDE(rebuild_wedge)(int calls, int threads) {
  static WedgeCloud cloud;
  return best_of(calls, [threads] { cloud.neighbors.rebuild(cloud.p, cloud.wedge, threads); });
}

/// Seconds for `steps` steps of the wet bed on `threads` threads (1 or 2; one scene each per
/// storage order, kept from call to call, so both sides run the same physics step for step).
double AB_SIDE(step)(int threads, int steps, bool shuffled) {
  static StepBed one(1, false), two(2, false), one_shuffled(1, true), two_shuffled(2, true);
  StepBed& bed = shuffled ? (threads == 1 ? one_shuffled : two_shuffled) : threads == 1 ? one : two;
  const auto t0 = std::chrono::steady_clock::now();
  bed.sim.run(std::uint64_t(steps));
  return seconds_since(t0);
}
