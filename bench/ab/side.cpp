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
#include <type_traits>

#include "bench_scene.hpp"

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
using StepSim = BedSim<WetFriction, wetdem::LiquidMigration<T>>;
StepSim step_bed(int threads, bool shuffled) {
  return step_scene<StepSim>(settled_bed(), threads,
                             shuffled ? Layout::shuffled : Layout::as_built);
}

/// BM_Step/dry's scene: the bed with its floor, frictionless, no liquid.
using DryStepSim = BedSim<Dry>;
DryStepSim dry_step_bed(int threads) {
  return step_scene<DryStepSim>(settled_bed(), threads, Layout::as_built);
}

/// The wet kernel on the wedge cloud (bench_scene.hpp: 4,014 spheres in the quick demo's wedge).
using WedgeScene = KernelScene<WetFriction, wetdem::Wedge<T>>;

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
    static WedgeScene cloud(wedge_cloud(), quick_wedge());
    return best_of(calls, [] { cloud.evaluate(); });
  }
  return best_of(calls, [] { wet.evaluate(); });
}

/// The best time of `calls` list rebuilds of the bed (wet_friction's history carried) on
/// `threads` threads: the cell search, the history's carry-over and the touching-first order.
double AB_SIDE(rebuild)(int calls, int threads) {
  static KernelScene<WetFriction> wet(settled_bed());
  return best_of(calls, [threads] { wet.neighbors.rebuild(wet.p, wet.domain, threads); });
}

/// The best time of `calls` list rebuilds of the wedge cloud on `threads` threads.
double AB_SIDE(rebuild_wedge)(int calls, int threads) {
  static WedgeScene cloud(wedge_cloud(), quick_wedge());
  return best_of(calls, [threads] { cloud.neighbors.rebuild(cloud.p, cloud.domain, threads); });
}

/// Seconds for `steps` steps of one scene (kept from call to call, so both sides run the same
/// physics step for step).
template <class Sim> double timed_steps(Sim& sim, int steps) {
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(std::uint64_t(steps));
  return seconds_since(t0);
}

/// Seconds for `steps` steps on `threads` threads (1 or 2; one scene each) of the wet bed in its
/// own storage order (scene 0), shuffled (1), or of the dry bed (2).
double AB_SIDE(step)(int threads, int steps, int scene) {
  static StepSim one = step_bed(1, false), two = step_bed(2, false),
                 one_shuffled = step_bed(1, true), two_shuffled = step_bed(2, true);
  static DryStepSim dry_one = dry_step_bed(1), dry_two = dry_step_bed(2);
  if (scene == 2)
    return timed_steps(threads == 1 ? dry_one : dry_two, steps);
  if (scene == 1)
    return timed_steps(threads == 1 ? one_shuffled : two_shuffled, steps);
  return timed_steps(threads == 1 ? one : two, steps);
}
