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

namespace {

using namespace wetdem_bench;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// BM_ContactKernel's work: the bed's forces reset, then one evaluate_pairs on one thread.
template <class Model> struct KernelBed {
  using Sink = std::conditional_t<Model::can_bond, wetdem::ContactEvents<T>, wetdem::NoEvents>;
  Model model = make_model<Model>();
  wetdem::Particles<T> p;
  wetdem::NeighborList<Model, wetdem::Box<T>> neighbors{skin, model.reach()};
  Sink sink;
  wetdem::Box<T> box = settled_bed().box();

  KernelBed() {
    const Bed& bed = settled_bed();
    for (std::size_t k = 0; k < bed.size(); ++k)
      p.add(bed.x[k], bed.r[k], density, wetdem::Motion::free, bed.v[k], bed.w[k]);
    neighbors.rebuild(p, box);
    for (int k = 0; k < 3; ++k)
      once();
  }
  void once() {
    p.reset_forces(gravity, 1, Model::rotation);
    sink.clear();
    wetdem::evaluate_pairs(model, p, neighbors.pairs(), box, time_step(), sink);
  }
  double best(int calls) {
    double b = 1e9;
    for (int c = 0; c < calls; ++c) {
      const auto t0 = std::chrono::steady_clock::now();
      once();
      b = std::min(b, seconds_since(t0));
    }
    return b;
  }
};

/// BM_Step/wet_friction's scene: the bed with its floor and liquid migration, films of 50 nl.
struct StepBed {
  using Sim =
      wetdem::Simulation<WetFriction, wetdem::Box<T>, wetdem::WallTypes<wetdem::PlaneWall<T>>,
                         wetdem::LiquidMigration<T>>;
  Sim sim;
  explicit StepBed(int threads)
      : sim(migrating_wet_model(), {time_step(), skin, gravity, threads, 0}, settled_bed().box(),
            table_migration()) {
    load_bed(sim, settled_bed());
    sim.detect();
    wetdem::wet_films_then_bridges(sim.model(), sim.particles(), sim.neighbors().pairs(),
                                   sim.domain(), sim.liquid(), film_volume, 7u);
    sim.invalidate();
    sim.run(5);
  }
};

} // namespace

/// The best time of `calls` kernel evaluations: which = 0 dry, 1 dry_friction, 2 wet_friction.
double AB_SIDE(kernel)(int which, int calls) {
  static KernelBed<Dry> dry;
  static KernelBed<DryFriction> friction;
  static KernelBed<WetFriction> wet;
  return which == 0 ? dry.best(calls) : which == 1 ? friction.best(calls) : wet.best(calls);
}

/// Seconds for `steps` steps of the wet bed on `threads` threads (1 or 2; one scene each, kept
/// from call to call, so both sides run the same physics step for step).
double AB_SIDE(step)(int threads, int steps) {
  static StepBed one(1), two(2);
  StepBed& bed = threads == 1 ? one : two;
  const auto t0 = std::chrono::steady_clock::now();
  bed.sim.run(std::uint64_t(steps));
  return seconds_since(t0);
}
