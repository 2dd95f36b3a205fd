// Contact-model benchmarks on a dense, settled, polydisperse bed (bench_scene.hpp).
//
//   BM_ContactKernel/<composition>  one evaluate_pairs over the whole pair list (forces reset
//                                   first, torques too where the model has them, as in a step;
//                                   list not rebuilt); items = touching contacts
//   BM_ContactKernel/<dry|dry_friction>_independent/real_time/threads:2
//                                   two threads, each evaluating its own copy (nothing shared):
//                                   the most two threads of this machine can give; items summed
//   BM_ContactKernel/dry_friction_handwritten
//                                   the same with a hand-written pair loop
//   BM_Step/<composition>           one Simulation::step of the bed with its floor (detection
//                                   when needed, forces, liquid migration, integration);
//                                   items = particles; a fixed number of steps per repetition
//   BM_Step/<composition>_threads:2 the same with Simulation::Params::threads = 2 (rates from
//                                   wall-clock time)
//   BM_Step/wet_friction_shuffled   the wet step with particles stored in a random order
//   BM_Step/wet_friction_shuffled_sorted
//                                   the same order, sorted into cell order by the simulation at
//                                   every list rebuild (Simulation::Params::sort_every = 1)
//   BM_Step/wet_friction_large, _large_shuffled, _large_shuffled_sorted
//                                   the three storage orders on the bed tiled 3 x 3 (90,000
//                                   spheres, beyond the caches); 100 steps per repetition
//   BM_Step/wet_friction_large_threads:2
//                                   the large bed on two threads (memory-bound, unlike the
//                                   small bed; the share boundary is one layer of particles
//                                   in both)
//   BM_Step/dry_friction_handwritten
//                                   the dry frictional step written out by hand (plain arrays,
//                                   own contact law, floor and integrator; the library's
//                                   NeighborList only finds candidate pairs); its physics is
//                                   checked against the library's once (positions and velocities
//                                   after 200 steps must agree to 1e-9 relative)
//   BM_Migration/wet_friction       the steps of BM_Step/wet_friction; the time reported is only
//                                   that of LiquidMigration::migrate, with its share of the step
//   BM_KernelFloor/gather_scatter   the dry kernel's loads and force stores with a trivial force
//                                   in place of the law: the memory floor of the kernel
//   BM_StateBytes                   no timing: bytes of per-contact history of each composition
//   BM_Machine/peak_flops           the machine's double-precision peak with the library's flags
//   BM_Machine/core_to_core         the time one cache line takes from one core to the other
//   BM_Machine/triad/<n>            STREAM triad bandwidth, n = 8k doubles (cache), 8M (DRAM)
//
// Compositions: dry = LinearViscoelastic; dry_friction = + SlidingFriction (no liquid);
// wet_friction = LinearViscoelastic + WillettCapillary + SlidingFriction. The wet kernel has a
// 20 nl bridge on every contact; the wet step runs with LiquidMigration<> (V_max = 40 nl), its
// bridges formed empty and filled from 50 nl films (initial condition A).
// Run with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true for medians.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <random>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_scene.hpp"
#include "random_order.hpp"

namespace {

using namespace wetdem_bench;
using wetdem::Box;
using wetdem::NeighborList;
using wetdem::Particles;

static_assert(Dry::state_bytes == 0, "a dry frictionless model must store no per-contact state");
static_assert(Dry::stateless && !DryFriction::stateless && !WetFriction::stateless);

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
  KernelScene<Model> scene(settled_bed());
  const auto& p = scene.p;
  const auto& list = scene.neighbors.pairs();
  const std::size_t touching = touching_pairs(p, list, scene.domain);
  if (Model::can_bond && bonded_pairs<Model>(list) < touching) {
    state.SkipWithError("bridges missing on touching pairs after warm-up");
    return;
  }

  const double t0 = thread_cpu_seconds();
  for (auto _ : state) {
    scene.evaluate();
    benchmark::DoNotOptimize(p.f.data());
    benchmark::ClobberMemory();
  }
  const double cpu = thread_cpu_seconds() - t0;

  state.SetItemsProcessed(state.iterations() * std::int64_t(touching));
  // With ->Threads(n) every thread runs its own copy and the framework sums counters over the
  // threads: the first thread's counters stand for all (its own time per contact).
  if (state.thread_index() != 0)
    return;
  state.counters["pairs"] = double(list.size());
  state.counters["contacts_per_particle"] = 2.0 * double(touching) / double(p.size());
  if constexpr (Model::can_bond)
    state.counters["bridges"] = double(bonded_pairs<Model>(list));
  state.counters["state_bytes"] = double(Model::state_bytes);
  per_item_ns(state, "ns_per_contact", cpu, double(touching));
}

/// The memory floor of the dry kernel: the same loop over the same list with the same loads
/// (indices, image, both positions, radii and velocities) and the same force stores, but a
/// trivial force in place of the contact law (no square root, no division, no mask). What the
/// dry kernel costs above this is arithmetic; this part only a change of data layout (SIMD loads
/// of packed positions) can lower.
void BM_KernelFloor(benchmark::State& state) {
  const Bed& bed = settled_bed();
  const Box<T> box = bed.box();
  Particles<T> p;
  load_particles(p, bed);
  NeighborList<Dry, Box<T>> neighbors(skin);
  neighbors.rebuild(p, box);
  const auto& list = neighbors.pairs();
  const std::size_t touching = touching_pairs(p, list, box);
  const T c = T(1e-3);
  auto pass = [&] {
    p.reset_forces(gravity, 1, Dry::rotation);
    for (std::size_t k = 0; k < list.size(); ++k) {
      const wetdem::Index i = list.i[k], j = list.j[k];
      const Vec3<T> d = box.image_position(list.image[k], p.x[j]) - p.x[i];
      const Vec3<T> F = (c * (p.r[i] + p.r[j])) * d + c * (p.v[i] - p.v[j]);
      p.f[i] += F;
      p.f[j] -= F;
    }
  };
  pass();
  const double t0 = thread_cpu_seconds();
  for (auto _ : state) {
    pass();
    benchmark::DoNotOptimize(p.f.data());
    benchmark::ClobberMemory();
  }
  const double cpu = thread_cpu_seconds() - t0;
  state.SetItemsProcessed(state.iterations() * std::int64_t(touching));
  state.counters["pairs"] = double(list.size());
  per_item_ns(state, "ns_per_contact", cpu, double(touching));
}

// ---------------------------------------------------------------------------------------------
// The machine's roofs (docs/performance.md, roofline)
// ---------------------------------------------------------------------------------------------

/// Peak double-precision arithmetic with the library's flags (no -march: SSE2, no FMA): 32
/// independent multiply-add chains, so that latency never waits. items = flops (2 per update).
void BM_Machine_peak_flops(benchmark::State& state) {
  constexpr int chains = 32;
  double acc[chains];
  for (int k = 0; k < chains; ++k)
    acc[k] = 1.0 + 1e-3 * k;
  const double m = 0.999999, c = 1e-7;
  const long rounds = 1 << 16;
  for (auto _ : state) {
    for (long r = 0; r < rounds; ++r)
      for (int k = 0; k < chains; ++k)
        acc[k] = acc[k] * m + c;
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(state.iterations() * rounds * chains * 2);
}

/// How long a cache line takes to move from one core to another: two threads take turns
/// advancing one shared counter, each spinning until it sees the other's step, so that every
/// step is one handover of the line. items = handovers; ns_one_way = wall time per handover.
/// What the threaded kernel pays for each line that both threads write or one writes and the
/// other reads in the same step (docs/performance.md, Threads).
void BM_Machine_core_to_core(benchmark::State& state) {
  alignas(64) std::atomic<std::int64_t> turn{0};
  std::thread partner([&turn] {
    for (std::int64_t next = 1;; next += 2) {
      std::int64_t seen;
      while ((seen = turn.load(std::memory_order_acquire)) != next)
        if (seen < 0)
          return;
      turn.store(next + 1, std::memory_order_release);
    }
  });
  constexpr std::int64_t rounds = 20000;
  std::int64_t mine = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state)
    for (std::int64_t r = 0; r < rounds; ++r, mine += 2) {
      turn.store(mine + 1, std::memory_order_release);
      while (turn.load(std::memory_order_acquire) != mine + 2) {
      }
    }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  turn.store(-1, std::memory_order_release);
  partner.join();
  state.SetItemsProcessed(state.iterations() * 2 * rounds);
  state.counters["ns_one_way"] = wall * 1e9 / double(state.iterations() * 2 * rounds);
}

/// STREAM triad a = b + s c over three arrays of n doubles; bytes counted as STREAM does (3 x 8
/// per element: two loads, one store). n = 8k (all in L1/L2) and n = 8M (in DRAM).
void BM_Machine_triad(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  const double s = 0.5;
  for (auto _ : state) {
    double* pa = a.data();
    const double *pb = b.data(), *pc = c.data();
    for (std::size_t k = 0; k < n; ++k)
      pa[k] = pb[k] + s * pc[k];
    benchmark::DoNotOptimize(a.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(state.iterations() * std::int64_t(n) * 24);
}

// ---------------------------------------------------------------------------------------------
// Step benchmarks
// ---------------------------------------------------------------------------------------------

/// Steps per repetition of every BM_Step / BM_Migration run. Fixed (not chosen by the framework)
/// so that every repetition, and the library and hand-written runs of the same scene, do exactly
/// the same physics, list rebuilds included.
constexpr benchmark::IterationCount step_iterations = 400;
/// The same for the 90,000-sphere bed (about 15 ms per step).
constexpr benchmark::IterationCount large_step_iterations = 100;
/// Counters common to the step benchmarks. `start`/`end`: positions at the start and end of the
/// timing; `contacts`: touching particle and floor contacts at the start of the timing.
void step_counters(benchmark::State& state, double cpu, const std::vector<Vec3<T>>& start,
                   const std::vector<Vec3<T>>& end, const Box<T>& box, std::size_t pairs,
                   std::size_t pair_contacts, std::size_t floor_contacts, std::size_t rebuilds) {
  // How far particles moved during the timing (nearest periodic image in x and y): the bulk of
  // the bed stays put; a few surface particles roll.
  std::vector<T> moved(end.size());
  for (std::size_t k = 0; k < end.size(); ++k) {
    Vec3<T> d = end[k] - start[k];
    for (int a = 0; a < 2; ++a)
      d[a] -= box.length(a) * std::round(d[a] / box.length(a));
    moved[k] = d.norm();
  }
  std::sort(moved.begin(), moved.end());
  const double n = double(end.size());
  state.SetItemsProcessed(state.iterations() * std::int64_t(end.size()));
  state.counters["pairs"] = double(pairs);
  state.counters["contacts_per_particle"] = 2.0 * double(pair_contacts) / n;
  state.counters["rebuilds"] = double(rebuilds);
  state.counters["move_median_um"] = moved[moved.size() / 2] * 1e6;
  state.counters["move_max_um"] = moved.back() * 1e6;
  per_item_ns(state, "ns_per_particle", cpu, n);
  // Per touching contact (particle pairs and floor), the whole step's cost included.
  per_item_ns(state, "ns_per_contact", cpu, double(pair_contacts + floor_contacts));
}

/// Positions indexed by particle id (storage order may change during a run).
std::vector<Vec3<T>> positions_by_id(const Particles<T>& p) {
  std::vector<Vec3<T>> x(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    x[p.id[k]] = p.x[k];
  return x;
}

/// One step of the bed per iteration. With threads > 1 the rates use wall-clock time (the
/// benchmark is registered with UseRealTime), since the calling thread's CPU time would miss the
/// other threads' work.
template <class Sim>
void BM_Step(benchmark::State& state, int threads, Layout layout = Layout::as_built,
             bool large = false) {
  Sim sim = step_scene<Sim>(large ? large_bed() : settled_bed(), threads, layout);
  const std::vector<Vec3<T>> start = positions_by_id(sim.particles());
  const std::size_t rebuilds = sim.neighbors().rebuilds();
  const std::size_t pair_contacts =
      touching_pairs(sim.particles(), sim.neighbors().pairs(), sim.domain());
  const std::size_t floor_contacts = touching_floor(sim.particles());

  const double t0 = thread_cpu_seconds();
  const auto wall0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    sim.step();
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu = threads > 1 ? wall : thread_cpu_seconds() - t0;
  state.counters["threads"] = double(threads);

  step_counters(state, cpu, start, positions_by_id(sim.particles()), sim.domain(),
                sim.neighbors().pairs().size(), pair_contacts, floor_contacts,
                sim.neighbors().rebuilds() - rebuilds);
  using Model = typename Sim::model_type;
  if constexpr (Model::can_bond)
    state.counters["bridges"] = double(bonded_pairs<Model>(sim.neighbors().pairs()));
}

// ---------------------------------------------------------------------------------------------
// Liquid migration, timed inside the step
// ---------------------------------------------------------------------------------------------

/// LiquidMigration<> that also measures how long its migrate() calls take (steady clock, under
/// 0.1 us per reading; migrate() runs only in steps with bridge events).
class TimedMigration : public wetdem::LiquidMigration<T> {
public:
  using Base = wetdem::LiquidMigration<T>;
  explicit TimedMigration(const Base& base) : Base(base) {}

  template <class... A> void migrate(A&&... a) {
    const auto t0 = std::chrono::steady_clock::now();
    Base::migrate(std::forward<A>(a)...);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++calls;
  }

  double seconds = 0;
  std::size_t calls = 0;
};

/// Same scene and steps as BM_Step/wet_friction; the time reported (manual time) is only the time
/// spent in LiquidMigration::migrate; counters give its share of the whole step.
void BM_Migration(benchmark::State& state) {
  const Bed& bed = settled_bed();
  using Sim = BedSim<WetFriction, TimedMigration>;
  Sim sim(migrating_wet_model(), {time_step(), skin, gravity}, bed.box(),
          TimedMigration(table_migration()));
  load_bed(sim, bed);
  load_liquid(sim);
  sim.run(warmup_steps);
  sim.liquid().seconds = 0;
  sim.liquid().calls = 0;

  std::size_t events = 0;
  const double t0 = thread_cpu_seconds();
  for (auto _ : state) {
    const double before = sim.liquid().seconds;
    sim.step();
    state.SetIterationTime(sim.liquid().seconds - before);
    events += sim.pair_events().size() + sim.wall_events().size();
  }
  const double cpu = thread_cpu_seconds() - t0; // whole steps (the thread clock is slow to read)

  const double steps = double(state.iterations());
  state.counters["migrate_calls_per_step"] = double(sim.liquid().calls) / steps;
  state.counters["events_per_step"] = double(events) / steps;
  state.counters["step_us"] = 1e6 * cpu / steps;
  state.counters["migrate_us_per_step"] = 1e6 * sim.liquid().seconds / steps;
  state.counters["migration_share_pct"] = 100.0 * sim.liquid().seconds / cpu;
}

// ---------------------------------------------------------------------------------------------
// The dry frictional step written by hand
// ---------------------------------------------------------------------------------------------

/// The dry frictional bed of BM_Step/dry_friction stepped by a plain loop: own particle arrays,
/// own contact history, the contact law, the floor and velocity Verlet written out; only the
/// candidate search reuses the library's (stateless) NeighborList. Same physics and the same
/// floating-point operations as the library's composition, so the comparison measures what the
/// composition (laws as separate classes, Contact/ContactForce structs, separate integrator
/// loops, wall lists of any wall type) costs per step.
namespace hand {

struct V {
  double x, y, z;
};
inline V operator+(const V& a, const V& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline V operator-(const V& a, const V& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V operator*(double s, const V& a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double dot(const V& a, const V& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V cross(const V& a, const V& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

class DryFrictionBed {
public:
  explicit DryFrictionBed(const Bed& bed)
      : dt_(time_step()), box_(bed.box()),
        detect_list_(skin), floor_point_{0, 0, 0}, floor_normal_{0, 0, 1}, floor_velocity_{0, 0,
                                                                                           0} {
    kn_ = stiffness;
    gn_ = damping;
    kt_ = T(2) / T(7) * stiffness;
    gt_ = T(2) / T(7) * damping;
    inv_kt_ = T(1) / kt_;
    mu_ = friction;
    g_ = {gravity[0], gravity[1], gravity[2]};
    const std::size_t n = bed.size();
    x_.resize(n);
    v_.resize(n);
    w_.resize(n);
    f_.resize(n);
    t_.resize(n);
    r_ = bed.r;
    m_.resize(n);
    inv_m_.resize(n);
    inv_I_.resize(n);
    floor_spring_.assign(n, V{0, 0, 0});
    for (std::size_t k = 0; k < n; ++k) {
      x_[k] = {bed.x[k][0], bed.x[k][1], bed.x[k][2]};
      v_[k] = {bed.v[k][0], bed.v[k][1], bed.v[k][2]};
      w_[k] = {bed.w[k][0], bed.w[k][1], bed.w[k][2]};
      const T r = r_[k];
      m_[k] = density * T(4) / T(3) * wetdem::pi<T> * r * r * r;
      inv_m_[k] = T(1) / m_[k];
      inv_I_[k] = T(1) / (T(2) / T(5) * m_[k] * r * r);
      // The detection store: only positions and radii are used, for the cell search.
      detect_.add(bed.x[k], r, density);
    }
    for (int sy = -1; sy <= 1; ++sy)
      for (int sx = -1; sx <= 1; ++sx)
        shift_[(sx + 1) + 3 * (sy + 1)] = {T(sx) * box_.length(0), T(sy) * box_.length(1), T(0)};
    // Forces at the start positions (dt = 0 for the springs), as velocity Verlet needs them.
    detect();
    reset_forces();
    pair_forces(T(0));
    floor_forces(T(0));
  }

  /// One velocity Verlet step: kick, drift, displacement check and force reset in one pass;
  /// detection when some particle moved more than skin/2; forces; the second kick.
  void step() {
    const T h = T(0.5) * dt_, dt = dt_;
    const T limit = T(0.5) * skin, limit2 = limit * limit;
    bool rebuild = false;
    const std::size_t n = x_.size();
    for (std::size_t k = 0; k < n; ++k) {
      const T hm = h * inv_m_[k], hi = h * inv_I_[k];
      v_[k] = v_[k] + hm * f_[k];
      w_[k] = w_[k] + hi * t_[k];
      x_[k] = x_[k] + dt * v_[k];
      const V d = x_[k] - xref_[k];
      rebuild |= dot(d, d) > limit2;
      f_[k] = m_[k] * g_;
      t_[k] = {0, 0, 0};
    }
    if (rebuild)
      detect();
    pair_forces(dt);
    floor_forces(dt);
    for (std::size_t k = 0; k < n; ++k) {
      const T hm = h * inv_m_[k], hi = h * inv_I_[k];
      v_[k] = v_[k] + hm * f_[k];
      w_[k] = w_[k] + hi * t_[k];
    }
  }

  /// Forces and torques back to gravity alone.
  void reset_forces() {
    for (std::size_t k = 0; k < x_.size(); ++k) {
      f_[k] = m_[k] * g_;
      t_[k] = {0, 0, 0};
    }
  }

  /// Forces and torques of the listed particle pairs.
  void pair_forces(T dt) {
    for (Pair& q : pairs_) {
      const std::uint32_t i = q.i, j = q.j;
      const V d = (x_[j] + shift_[q.image]) - x_[i];
      const T dist2 = dot(d, d);
      const T ri = r_[i], rj = r_[j], rs = ri + rj;
      if (dist2 >= rs * rs) {
        q.spring = {0, 0, 0};
        continue;
      }
      const T dist = std::sqrt(dist2);
      const V n = dist > T(0) ? (T(1) / dist) * d : V{0, 0, 1};
      const T overlap = rs - dist;
      if (!(overlap > T(0))) { // rounding at exact touch
        q.spring = {0, 0, 0};
        continue;
      }
      const T ai = ri - T(0.5) * overlap, aj = rj - T(0.5) * overlap;
      const V vrel = (v_[i] - v_[j]) + cross(ai * w_[i] + aj * w_[j], n);
      V F, ft;
      contact_law(n, overlap, vrel, dt, q.spring, F, ft);
      f_[i] = f_[i] + F;
      f_[j] = f_[j] - F;
      const V nt = cross(n, ft);
      t_[i] = t_[i] + ai * nt;
      t_[j] = t_[j] + aj * nt;
    }
  }

  /// Forces and torques of the floor candidates (lever arm: the centre's height).
  void floor_forces(T dt) {
    const V n = V{0, 0, 0} - floor_normal_; // from the centre towards the floor
    for (const std::uint32_t a : floor_) {
      const T h = dot(x_[a] - floor_point_, floor_normal_);
      const T overlap = r_[a] - h;
      if (h < -r_[a] || !(overlap > T(0))) {
        floor_spring_[a] = {0, 0, 0};
        continue;
      }
      const V vrel = (v_[a] + h * cross(w_[a], n)) - floor_velocity_;
      V F, ft;
      contact_law(n, overlap, vrel, dt, floor_spring_[a], F, ft);
      f_[a] = f_[a] + F;
      t_[a] = t_[a] + h * cross(n, ft);
    }
  }

  std::size_t size() const { return x_.size(); }
  std::size_t pairs() const { return pairs_.size(); }
  std::size_t rebuilds() const { return rebuilds_; }
  const V* force_data() const { return f_.data(); }
  std::vector<Vec3<T>> positions() const { return to_vec3(x_); }
  std::vector<Vec3<T>> velocities() const { return to_vec3(v_); }
  std::size_t touching_pairs() const {
    std::size_t c = 0;
    for (const Pair& q : pairs_) {
      const V d = (x_[q.j] + shift_[q.image]) - x_[q.i];
      const T rs = r_[q.i] + r_[q.j];
      c += dot(d, d) < rs * rs;
    }
    return c;
  }

private:
  struct Pair {
    std::uint32_t i, j, image; ///< storage indices; which periodic image of j
    V spring;                  ///< tangential elongation xi
  };

  static std::vector<Vec3<T>> to_vec3(const std::vector<V>& a) {
    std::vector<Vec3<T>> out(a.size());
    for (std::size_t k = 0; k < a.size(); ++k)
      out[k] = Vec3<T>(a[k].x, a[k].y, a[k].z);
    return out;
  }

  /// Candidate pairs (cell search), the springs of pairs that stay, the floor candidates.
  void detect() {
    const std::size_t n = x_.size();
    for (std::size_t k = 0; k < n; ++k)
      detect_.x[k] = Vec3<T>(x_[k].x, x_[k].y, x_[k].z);
    detect_list_.rebuild(detect_, box_); // wraps periodic positions
    for (std::size_t k = 0; k < n; ++k)
      x_[k] = {detect_.x[k][0], detect_.x[k][1], detect_.x[k][2]};
    xref_ = x_;

    // Old pairs grouped by their first particle, to carry the springs over.
    old_.swap(pairs_);
    head_.assign(n + 1, 0);
    for (const Pair& q : old_)
      ++head_[q.i + 1];
    for (std::size_t k = 0; k < n; ++k)
      head_[k + 1] += head_[k];
    by_i_.resize(old_.size());
    fill_.assign(head_.begin(), head_.end() - 1);
    for (std::size_t q = 0; q < old_.size(); ++q)
      by_i_[fill_[old_[q].i]++] = std::uint32_t(q);

    const auto& list = detect_list_.pairs();
    pairs_.resize(list.size());
    for (std::size_t q = 0; q < list.size(); ++q) {
      Pair& p = pairs_[q];
      p.i = list.i[q];
      p.j = list.j[q];
      p.image = list.image[q];
      p.spring = {0, 0, 0};
      for (std::size_t u = head_[p.i]; u < head_[p.i + 1]; ++u)
        if (old_[by_i_[u]].j == p.j) {
          p.spring = old_[by_i_[u]].spring;
          break;
        }
    }

    // Floor candidates: centre within r + skin above the plane (and not past it by more than r);
    // a particle that leaves the candidates loses its spring.
    floor_.clear();
    listed_.assign(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const T h = dot(x_[k] - floor_point_, floor_normal_);
      if (!(h > r_[k] + skin || h < -r_[k])) {
        floor_.push_back(std::uint32_t(k));
        listed_[k] = 1;
      }
    }
    for (std::size_t k = 0; k < n; ++k)
      if (!listed_[k])
        floor_spring_[k] = {0, 0, 0};
    ++rebuilds_;
  }

  /// Normal spring-dashpot, tangential spring with history and a Coulomb cap on the repulsive
  /// force: the force on i (F) and its tangential part (for the torques) of a touching contact.
  void contact_law(const V& n, T overlap, const V& vrel, T dt, V& spring, V& F, V& ft) const {
    const T vn = dot(vrel, n);
    const T fn = kn_ * overlap + gn_ * vn;
    const V vt = vrel - vn * n;
    spring = spring - dot(spring, n) * n;
    spring = spring + dt * vt;
    ft = (-kt_) * spring - gt_ * vt;
    const T cap = mu_ * std::max(fn, T(0));
    const T ft2 = dot(ft, ft);
    if (ft2 > cap * cap) { // sliding: force onto the cap, spring reset to match it
      ft = (cap / std::sqrt(ft2)) * ft;
      spring = inv_kt_ * (V{0, 0, 0} - (ft + gt_ * vt));
    }
    F = ft - fn * n;
  }

  T dt_, kn_, gn_, kt_, gt_, inv_kt_, mu_;
  V g_;
  Box<T> box_;
  std::vector<V> x_, v_, w_, f_, t_, xref_;
  std::vector<T> r_, m_, inv_m_, inv_I_;
  V shift_[9];
  std::vector<Pair> pairs_, old_;
  std::vector<std::size_t> head_, fill_;
  std::vector<std::uint32_t> by_i_;
  Particles<T> detect_;
  NeighborList<Dry, Box<T>> detect_list_;
  V floor_point_, floor_normal_, floor_velocity_;
  std::vector<std::uint32_t> floor_;
  std::vector<char> listed_;
  std::vector<V> floor_spring_;
  std::size_t rebuilds_ = 0;
};

} // namespace hand

/// Library and hand-written runs of the dry frictional bed compared after `steps` steps from
/// the same start (done once per process).
struct HandCheck {
  int steps = 0;
  double max_dx = 0;   ///< largest position difference [m]
  double max_dv = 0;   ///< largest velocity difference [m/s]
  double max_move = 0; ///< largest displacement over the run (library) [m]
  double max_v = 0;    ///< largest speed at the end (library) [m/s]
  std::size_t identical = 0;
  bool ok() const { return max_dx <= 1e-9 * max_move && max_dv <= 1e-9 * max_v; }
};

const HandCheck& hand_check() {
  static const HandCheck check = [] {
    HandCheck c;
    c.steps = 200;
    const Bed& bed = settled_bed();
    auto sim = make_bed_sim<BedSim<DryFriction>>(bed, 1, 0);
    load_bed(sim, bed);
    hand::DryFrictionBed hw(bed);
    sim.run(std::uint64_t(c.steps));
    for (int s = 0; s < c.steps; ++s)
      hw.step();
    const auto& p = sim.particles();
    const std::vector<Vec3<T>> hx = hw.positions(), hv = hw.velocities();
    const Box<T> box = bed.box();
    for (std::size_t k = 0; k < p.size(); ++k) {
      Vec3<T> d = hx[k] - p.x[k], m = p.x[k] - bed.x[k];
      for (int a = 0; a < 2; ++a) {
        d[a] -= box.length(a) * std::round(d[a] / box.length(a));
        m[a] -= box.length(a) * std::round(m[a] / box.length(a));
      }
      c.max_dx = std::max(c.max_dx, d.norm());
      c.max_dv = std::max(c.max_dv, (hv[k] - p.v[k]).norm());
      c.max_move = std::max(c.max_move, m.norm());
      c.max_v = std::max(c.max_v, p.v[k].norm());
      c.identical += hx[k] == p.x[k] && hv[k] == p.v[k];
    }
    std::printf("hand-written check after %d steps: max |dx| %.3g m (%.3g of the largest "
                "displacement %.3g m), max |dv| %.3g m/s (%.3g of the largest speed), %zu of %zu "
                "particles bit-identical: %s\n",
                c.steps, c.max_dx, c.max_dx / c.max_move, c.max_move, c.max_dv, c.max_dv / c.max_v,
                c.identical, p.size(), c.ok() ? "agree" : "DISAGREE");
    std::fflush(stdout);
    return c;
  }();
  return check;
}

void BM_StepHandwritten(benchmark::State& state) {
  if (!hand_check().ok()) {
    state.SkipWithError("hand-written loop disagrees with the library");
    return;
  }
  const Bed& bed = settled_bed();
  hand::DryFrictionBed hw(bed);
  for (int s = 0; s < warmup_steps; ++s)
    hw.step();
  const std::vector<Vec3<T>> start = hw.positions();
  const std::size_t rebuilds = hw.rebuilds();
  const std::size_t pair_contacts = hw.touching_pairs();
  std::size_t floor_contacts = 0;
  for (std::size_t k = 0; k < start.size(); ++k)
    floor_contacts += start[k][2] < bed.r[k];

  const double t0 = thread_cpu_seconds();
  for (auto _ : state) {
    hw.step();
  }
  const double cpu = thread_cpu_seconds() - t0;

  step_counters(state, cpu, start, hw.positions(), bed.box(), hw.pairs(), pair_contacts,
                floor_contacts, hw.rebuilds() - rebuilds);
}

/// BM_ContactKernel/dry_friction with the hand-written pair loop: forces reset, then all pairs.
void BM_ContactKernelHandwritten(benchmark::State& state) {
  if (!hand_check().ok()) {
    state.SkipWithError("hand-written loop disagrees with the library");
    return;
  }
  hand::DryFrictionBed hw(settled_bed());
  const T dt = time_step();
  for (int k = 0; k < 3; ++k) {
    hw.reset_forces();
    hw.pair_forces(dt);
  }
  const std::size_t touching = hw.touching_pairs();

  const double t0 = thread_cpu_seconds();
  for (auto _ : state) {
    hw.reset_forces();
    hw.pair_forces(dt);
    benchmark::DoNotOptimize(hw.force_data());
    benchmark::ClobberMemory();
  }
  const double cpu = thread_cpu_seconds() - t0;

  state.SetItemsProcessed(state.iterations() * std::int64_t(touching));
  state.counters["pairs"] = double(hw.pairs());
  state.counters["contacts_per_particle"] = 2.0 * double(touching) / double(hw.size());
  state.counters["state_bytes"] = double(DryFriction::state_bytes);
  per_item_ns(state, "ns_per_contact", cpu, double(touching));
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
  benchmark::RegisterBenchmark("BM_ContactKernel/dry_friction_handwritten",
                               BM_ContactKernelHandwritten)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_ContactKernel/wet_friction", BM_ContactKernel<WetFriction>)
      ->Unit(benchmark::kMicrosecond);
  // The machine's own two-thread ceiling: each thread evaluates its own copy of the bed, nothing
  // shared; items_per_second is the sum over both.
  benchmark::RegisterBenchmark("BM_ContactKernel/dry_independent", BM_ContactKernel<Dry>)
      ->Unit(benchmark::kMicrosecond)
      ->Threads(2)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_ContactKernel/dry_friction_independent",
                               BM_ContactKernel<DryFriction>)
      ->Unit(benchmark::kMicrosecond)
      ->Threads(2)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_KernelFloor/gather_scatter", BM_KernelFloor)
      ->Unit(benchmark::kMicrosecond);
  using WetSim = BedSim<WetFriction, wetdem::LiquidMigration<T>>;
  auto step = [](const char* name, auto fn, int threads, Layout layout = Layout::as_built,
                 bool large = false) {
    auto* b = benchmark::RegisterBenchmark(
        name, [fn, threads, layout, large](benchmark::State& s) { fn(s, threads, layout, large); });
    b->Unit(benchmark::kMillisecond)->Iterations(large ? large_step_iterations : step_iterations);
    if (threads > 1)
      b->UseRealTime();
  };
  step("BM_Step/dry", BM_Step<BedSim<Dry>>, 1);
  step("BM_Step/dry_friction", BM_Step<BedSim<DryFriction>>, 1);
  benchmark::RegisterBenchmark("BM_Step/dry_friction_handwritten", BM_StepHandwritten)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(step_iterations);
  step("BM_Step/wet_friction", BM_Step<WetSim>, 1);
  step("BM_Step/wet_friction_shuffled", BM_Step<WetSim>, 1, Layout::shuffled);
  step("BM_Step/wet_friction_shuffled_sorted", BM_Step<WetSim>, 1, Layout::shuffled_sorted);
  step("BM_Step/wet_friction_large", BM_Step<WetSim>, 1, Layout::as_built, true);
  step("BM_Step/wet_friction_large_shuffled", BM_Step<WetSim>, 1, Layout::shuffled, true);
  step("BM_Step/wet_friction_large_shuffled_sorted", BM_Step<WetSim>, 1, Layout::shuffled_sorted,
       true);
  step("BM_Step/dry_threads:2", BM_Step<BedSim<Dry>>, 2);
  step("BM_Step/dry_friction_threads:2", BM_Step<BedSim<DryFriction>>, 2);
  step("BM_Step/wet_friction_threads:2", BM_Step<WetSim>, 2);
  step("BM_Step/wet_friction_large_threads:2", BM_Step<WetSim>, 2, Layout::as_built, true);
  benchmark::RegisterBenchmark("BM_Migration/wet_friction", BM_Migration)
      ->Unit(benchmark::kMicrosecond)
      ->Iterations(step_iterations)
      ->UseManualTime();
  benchmark::RegisterBenchmark("BM_StateBytes", BM_StateBytes);
  benchmark::RegisterBenchmark("BM_Machine/peak_flops", BM_Machine_peak_flops)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_Machine/core_to_core", BM_Machine_core_to_core)->UseRealTime();
  benchmark::RegisterBenchmark("BM_Machine/triad", BM_Machine_triad)
      ->Arg(8 << 10)
      ->Arg(8 << 20)
      ->Unit(benchmark::kMicrosecond);

  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
