// One side of an A/B comparison of two wetdem source trees in one process (see ab.cpp and
// scripts/ab). Compiled twice, each time against another tree, with the namespaces renamed by
// macros so that both sides link into one program: -Dwetdem=wetdem_a -Dwetdem_bench=
// wetdem_bench_a -DAB_SUFFIX=_a (and _b). `#include <wetdem/...>` lines are not macro-expanded,
// so each side reads its own tree's headers.

#define AB_PASTE(a, b) a##b
#define AB_JOIN(a, b) AB_PASTE(a, b)
#define AB_SIDE(name) AB_JOIN(name, AB_SUFFIX)

#include <chrono>
#include <cstdint>
#include <type_traits>

#include "bench_scene.hpp"
#include "random_order.hpp"

namespace {

using namespace wetdem_bench;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The best time of `calls` of BM_ContactKernel's work (KernelScene::evaluate).
template <class Model> double best_of(KernelScene<Model>& scene, int calls) {
  double b = 1e9;
  for (int c = 0; c < calls; ++c) {
    const auto t0 = std::chrono::steady_clock::now();
    scene.evaluate();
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

} // namespace

/// The best time of `calls` kernel evaluations: which = 0 dry, 1 dry_friction, 2 wet_friction.
double AB_SIDE(kernel)(int which, int calls) {
  static KernelScene<Dry> dry(settled_bed());
  static KernelScene<DryFriction> friction(settled_bed());
  static KernelScene<WetFriction> wet(settled_bed());
  return which == 0   ? best_of(dry, calls)
         : which == 1 ? best_of(friction, calls)
                      : best_of(wet, calls);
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
