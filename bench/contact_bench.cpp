// Contact-model benchmarks on a dense, settled, polydisperse bed (bench_scene.hpp).
//
//   BM_ContactKernel/<composition>  one evaluate_pairs over the whole pair list (forces reset
//                                   first, list not rebuilt); items = touching contacts
//   BM_Step/<composition>           one Simulation::step of the bed with its floor (detection
//                                   when needed, forces, integration); items = particles
//   BM_StateBytes                   no timing: bytes of per-contact history of each composition
//
// Compositions: dry = LinearViscoelastic; dry_friction = + SlidingFriction; wet_friction =
// LinearViscoelastic + WillettCapillary + SlidingFriction with a 20 nl bridge on every contact.
// Run with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true for medians.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_scene.hpp"

namespace {

using namespace wetdem_bench;
using wetdem::Box;
using wetdem::ContactEvents;
using wetdem::NeighborList;
using wetdem::NoEvents;
using wetdem::Particles;
using wetdem::PlaneWall;
using wetdem::Simulation;

static_assert(Dry::state_bytes == 0, "a dry frictionless model must store no per-contact state");
static_assert(Dry::stateless && !DryFriction::stateless && !WetFriction::stateless);

/// The event sink Simulation uses for a model (events only when bridges can form).
template <class Model>
using SinkOf = std::conditional_t<Model::can_bond, ContactEvents<T>, NoEvents>;

/// CPU time of the calling thread [s] (the clock Google Benchmark's rates use by default); wall
/// time where the thread CPU clock is not available.
double thread_cpu_seconds() {
#if defined(CLOCK_THREAD_CPUTIME_ID)
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
#else
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
#endif
}

/// Nanoseconds of CPU time per item, computed explicitly so that the counter reads in ns in both
/// the console and the JSON output.
void per_item_ns(benchmark::State& state, const char* name, double cpu_seconds,
                 double items_per_iteration) {
  state.counters[name] = cpu_seconds * 1e9 / (double(state.iterations()) * items_per_iteration);
}

template <class Model> std::size_t bonded_pairs(const typename NeighborList<Model>::list_type& l) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < l.size(); ++k)
    n += Model::bonded(l.state[k]);
  return n;
}

template <class Model> void BM_ContactKernel(benchmark::State& state) {
  const Bed& bed = settled_bed();
  const Model model = make_model<Model>();
  const Box<T> box = bed.box();
  const T dt = time_step();

  Particles<T> p;
  for (std::size_t k = 0; k < bed.size(); ++k)
    p.add(bed.x[k], bed.r[k], density, wetdem::Motion::free, bed.v[k], bed.w[k]);
  NeighborList<Model, Box<T>> neighbors(skin, model.reach());
  neighbors.rebuild(p, box);
  auto& list = neighbors.pairs();
  SinkOf<Model> sink;

  // Warm-up: bridges form on every touching pair (formation volume 20 nl), friction springs get
  // their first elongation, and the data is brought into cache as in a running simulation.
  for (int k = 0; k < 3; ++k) {
    p.reset_forces(gravity);
    sink.clear();
    wetdem::evaluate_pairs(model, p, list, box, dt, sink);
  }
  const std::size_t touching = touching_pairs(p, list, box);
  if (Model::can_bond && bonded_pairs<Model>(list) < touching) {
    state.SkipWithError("bridges missing on touching pairs after warm-up");
    return;
  }

  const double t0 = thread_cpu_seconds();
  for (auto _ : state) {
    p.reset_forces(gravity);
    sink.clear();
    wetdem::evaluate_pairs(model, p, list, box, dt, sink);
    benchmark::DoNotOptimize(p.f.data());
    benchmark::ClobberMemory();
  }
  const double cpu = thread_cpu_seconds() - t0;

  state.SetItemsProcessed(state.iterations() * std::int64_t(touching));
  state.counters["pairs"] = double(list.size());
  state.counters["contacts_per_particle"] = 2.0 * double(touching) / double(p.size());
  if constexpr (Model::can_bond)
    state.counters["bridges"] = double(bonded_pairs<Model>(list));
  state.counters["state_bytes"] = double(Model::state_bytes);
  per_item_ns(state, "ns_per_contact", cpu, double(touching));
}

template <class Model> void BM_Step(benchmark::State& state) {
  const Bed& bed = settled_bed();
  using Sim = Simulation<Model, Box<T>, wetdem::WallTypes<PlaneWall<T>>>;
  Sim sim(make_model<Model>(), {time_step(), skin, gravity}, bed.box());
  load_bed(sim, bed);
  // Warm-up: lists are built and, for the wet bed, bridges form on the first step.
  sim.run(5);
  const std::vector<Vec3<T>> start = sim.particles().x;
  const std::size_t rebuilds = sim.neighbors().rebuilds();

  const double t0 = thread_cpu_seconds();
  for (auto _ : state) {
    sim.step();
  }
  const double cpu = thread_cpu_seconds() - t0;

  const auto& p = sim.particles();
  const Box<T> box = bed.box();
  // How far particles moved during the timing (nearest periodic image in x and y): the bulk of
  // the bed stays put; a few surface particles roll.
  std::vector<T> moved(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    Vec3<T> d = p.x[k] - start[k];
    for (int a = 0; a < 2; ++a)
      d[a] -= box.length(a) * std::round(d[a] / box.length(a));
    moved[k] = d.norm();
  }
  std::sort(moved.begin(), moved.end());
  state.SetItemsProcessed(state.iterations() * std::int64_t(p.size()));
  state.counters["pairs"] = double(sim.neighbors().pairs().size());
  state.counters["contacts_per_particle"] =
      2.0 * double(touching_pairs(p, sim.neighbors().pairs(), box)) / double(p.size());
  state.counters["rebuilds"] = double(sim.neighbors().rebuilds() - rebuilds);
  state.counters["move_median_um"] = moved[moved.size() / 2] * 1e6;
  state.counters["move_max_um"] = moved.back() * 1e6;
  per_item_ns(state, "ns_per_particle", cpu, double(p.size()));
}

void BM_StateBytes(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(state.iterations());
  state.counters["dry"] = double(Dry::state_bytes);
  state.counters["dry_friction"] = double(DryFriction::state_bytes);
  state.counters["wet_friction"] = double(WetFriction::state_bytes);
}

} // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;

  std::printf("per-contact state bytes: dry %zu, dry_friction %zu, wet_friction %zu\n",
              Dry::state_bytes, DryFriction::state_bytes, WetFriction::state_bytes);
  std::fflush(stdout);

  benchmark::RegisterBenchmark("BM_ContactKernel/dry", BM_ContactKernel<Dry>)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_ContactKernel/dry_friction", BM_ContactKernel<DryFriction>)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_ContactKernel/wet_friction", BM_ContactKernel<WetFriction>)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_Step/dry", BM_Step<Dry>)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Step/dry_friction", BM_Step<DryFriction>)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Step/wet_friction", BM_Step<WetFriction>)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_StateBytes", BM_StateBytes);

  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
