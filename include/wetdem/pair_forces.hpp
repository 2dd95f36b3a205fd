#pragma once
/// \file pair_forces.hpp
/// Contact-law evaluation over a pair list: the per-contact loop of every step.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <thread>
#include <type_traits>
#include <vector>

#include "contact.hpp"
#include "detail/pair_lanes8.hpp"
#include "detail/parallel.hpp"
#include "neighbor_list.hpp"
#include "particles.hpp"

WETDEM_NO_CONTRACTION_BEGIN

namespace wetdem {

/// Geometry and kinematics of the pair (i, image of j). The contact point sits in the middle of
/// the overlap, at lever arms a_i = r_i - delta/2 and a_j = r_j - delta/2 with a_i + a_j equal to
/// the centre distance, which makes contact torques conserve angular momentum exactly.
/// Spin enters vrel only in models with a tangential law: it has no normal component, so
/// normal-only models skip it.
template <bool WithSpin, class T, class Domain>
WETDEM_INLINE Contact<T> pair_contact(const Particles<T>& p, const Domain& dom, Index i, Index j,
                                      ImageCode code, const Vec3<T>& d, T dist2, T dt) {
  Contact<T> c;
  const T dist = std::sqrt(dist2);
  const T ri = p.r[i], rj = p.r[j];
  // Coincident centres have no normal; a fixed one keeps the push finite and deterministic.
  if (dist > T(0)) {
    c.n = d * (T(1) / dist);
  } else {
    c.n = Vec3<T>(T(0), T(0), T(1));
  }
  c.overlap = ri + rj - dist;
  c.vrel = p.v[i] - dom.image_vector(code, p.v[j]);
  if constexpr (WithSpin) {
    const T ai = ri - T(0.5) * c.overlap, aj = rj - T(0.5) * c.overlap;
    c.vrel += (ai * p.w[i] + aj * dom.image_vector(code, p.w[j])).cross(c.n);
  }
  c.vn = c.vrel.dot(c.n);
  c.r_i = ri;
  c.r_j = rj;
  c.dt = dt;
  c.wall = false;
  return c;
}

/// The contact point of a pair contact c of particle i: on the line of centres, at the lever arm
/// r_i - delta/2 from x_i (beyond x_i + r_i n across a gap, where delta < 0).
template <class T> Vec3<T> contact_point(const Vec3<T>& x_i, const Contact<T>& c) {
  return x_i + (c.r_i - T(0.5) * c.overlap) * c.n;
}

/// Pair k's contact (d = image of x_j - x_i, dist2 = |d|^2) and its force as they are now,
/// from a copy of its history: dt = 0, so no spring advances and no event is recorded. For
/// measurements between steps (stresses, torques); the step itself uses evaluate_pairs.
template <class Model, class T, class Domain>
ContactForce<T> pair_force_now(const Model& model, const Particles<T>& p,
                               const PairList<typename Model::state_type>& pairs, const Domain& dom,
                               std::size_t k, const Vec3<T>& d, T dist2, Contact<T>& c) {
  c = pair_contact<Model::has_tangential>(p, dom, pairs.i[k], pairs.j[k], pairs.image[k], d, dist2,
                                          T(0));
  auto copy = pairs.state[k];
  ContactForce<T> f;
  NoEvents none;
  EventRecorder<NoEvents> rec{none, Index(k)};
  model.evaluate(c, copy, f, rec);
  return f;
}

namespace detail {

/// A contact's force split between its particles: the force on i (j takes -F in the image
/// frame) and, with a tangential force, its torques on i and on j, n x f_t times each arm
/// r - overlap/2. The one-pair kernel and torque_from_free share it.
template <bool Tangential, class T>
WETDEM_INLINE void contact_shares(const Contact<T>& c, const ContactForce<T>& f, Vec3<T>& F,
                                  Vec3<T>& torque_i, Vec3<T>& torque_j) {
  F = f.tangential - f.normal * c.n;
  if constexpr (Tangential) {
    const Vec3<T> nt = c.n.cross(f.tangential);
    const T half = T(0.5) * c.overlap;
    torque_i = (c.r_i - half) * nt;
    torque_j = (c.r_j - half) * nt;
  } else {
    (void)torque_i;
    (void)torque_j;
  }
}

/// What pair k adds to its particles: the force on i (j receives -from_image_vector(F)) and, for
/// models with a tangential law, the torque on i and the torque on j in the image frame. Returns
/// false when the pair adds nothing (its surfaces are apart and no law holds it): its history is
/// released then and the outputs are left alone. Shared by the serial and the threaded kernel,
/// so both evaluate exactly the same arithmetic.
template <class Model, class T, class Domain, class Sink>
WETDEM_INLINE bool pair_contribution(const Model& model, const Particles<T>& p,
                                     PairList<typename Model::state_type>& list, const Domain& dom,
                                     std::size_t k, T dt, T reach, Sink& sink, Vec3<T>& F,
                                     Vec3<T>& torque_i, Vec3<T>& torque_j) {
  const Index i = list.i[k], j = list.j[k];
  const ImageCode code = list.image[k];
  auto& s = list.state[k];
  const Vec3<T> d = dom.image_position(code, p.x[j]) - p.x[i];
  const T dist2 = d.squaredNorm();
  T act = p.r[i] + p.r[j];
  if constexpr (Model::has_reach)
    act += reach;
  // Stateless contact-only models: evaluating a pair that does not touch changes nothing, so its
  // force is computed and zeroed instead of branched around (the branch on touching is
  // unpredictable in a packing and costs more than the arithmetic). With history (friction) the
  // branch is cheaper than the extra sqrt and division it saves.
  constexpr bool masked = Model::stateless && !Model::can_bond && !Model::has_reach;
  if constexpr (!masked) {
    if (dist2 >= act * act && !Model::bonded(s)) {
      Model::release(s);
      return false;
    }
  }
  const Contact<T> c = pair_contact<Model::has_tangential>(p, dom, i, j, code, d, dist2, dt);
  ContactForce<T> f;
  EventRecorder<Sink> rec{sink, Index(k)};
  if constexpr (masked) {
    model.touching_only(c, s, f, rec);
    contact_shares<Model::has_tangential>(c, f, F, torque_i, torque_j);
    const T on = dist2 < act * act ? T(1) : T(0);
    F = on * F;
    if constexpr (Model::has_tangential) { // a stateless tangential law's torques, likewise
      torque_i = on * torque_i;
      torque_j = on * torque_j;
    }
  } else {
    model.evaluate(c, s, f, rec);
    contact_shares<Model::has_tangential>(c, f, F, torque_i, torque_j);
  }
  return true;
}

/// Adds pair k's contribution to particle i (force F, torque ti).
template <class Model, class T>
WETDEM_INLINE void add_to_i(Particles<T>& p, Index i, const Vec3<T>& F, const Vec3<T>& ti) {
  p.f[i] += F;
  if constexpr (Model::has_tangential)
    p.torque[i] += ti;
}

/// Adds pair k's contribution to its partner j (-F and tj, turned back from the image frame).
template <class Model, class T, class Domain>
WETDEM_INLINE void add_to_j(Particles<T>& p, const Domain& dom, Index j, ImageCode code,
                            const Vec3<T>& F, const Vec3<T>& tj) {
  p.f[j] -= dom.from_image_vector(code, F);
  if constexpr (Model::has_tangential)
    p.torque[j] += dom.from_image_vector(code, tj);
}

} // namespace detail

namespace detail {

/// Slots [begin, end) on the one-pair path, adding to every particle except, when Skipping, those
/// flagged in `skip`. The model and domain are local copies: the compiler can then keep
/// parameters and image shifts in registers, since the force stores below cannot alias them
/// (with references it must assume they might, and reloads them every pair: about 5 % of a step).
template <bool Skipping, class Model, class T, class Domain, class Sink>
void pair_range(const Model model, Particles<T>& p, PairList<typename Model::state_type>& list,
                const Domain dom, std::size_t begin, std::size_t end, T dt, Sink& sink,
                const std::uint8_t* skip) {
  const T reach = model.reach();
  for (std::size_t k = begin; k < end; ++k) {
    Vec3<T> F, ti, tj;
    if (!detail::pair_contribution(model, p, list, dom, k, dt, reach, sink, F, ti, tj))
      continue;
    if (!(Skipping && skip[list.i[k]]))
      detail::add_to_i<Model>(p, list.i[k], F, ti);
    if (!(Skipping && skip[list.j[k]]))
      detail::add_to_j<Model>(p, dom, list.j[k], list.image[k], F, tj);
  }
}

/// The one-pair kernel: evaluate_pairs for every model.
template <class Model, class T, class Domain, class Sink>
void evaluate_pairs_scalar(const Model& model, Particles<T>& p,
                           PairList<typename Model::state_type>& list, const Domain& dom, T dt,
                           Sink& sink) {
  pair_range<false>(model, p, list, dom, 0, list.size(), dt, sink, nullptr);
}

#if WETDEM_HAS_LANES
/// The four-pair kernel on one thread (models with ContactModel::lanes_normal or
/// lanes_tangential in a Box of doubles).
template <class Model, class Domain, class Sink>
void evaluate_pairs_lanes(const Model& model, Particles<double>& p,
                          PairList<typename Model::state_type>& list, const Domain& box, double dt,
                          Sink& sink) {
  LaneStore& s = lane_scratch();
  const std::size_t np = p.size();
  s.resize(np, Model::has_tangential);
  s.set_shifts(box);
  s.pack(p, 0, np);
  lane_kernel(model, p, list, box, s, 0, list.size(), dt, sink);
  s.unpack(p, 0, np);
}
#endif

/// Whether evaluate_pairs takes the four-pair kernel for this model, scalar and domain here.
template <class Model, class T, class Domain> bool uses_lane_kernel() {
  return lane_kernel_fits<Model, T, Domain>::value && cpu_has_avx() && lanes_enabled();
}

} // namespace detail

/// Evaluates `model` on every listed pair and adds the forces and torques to the particles.
/// Events (bridge formation and rupture) go to `sink`, tagged with the pair's slot in the list.
/// Models with ContactModel::lanes_normal in a Box of doubles take the four-pair kernel where the
/// processor runs AVX (bitwise the same results, see detail/pair_lanes.hpp).
template <class Model, class T, class Domain, class Sink>
void evaluate_pairs(const Model& model, Particles<T>& p, PairList<typename Model::state_type>& list,
                    const Domain& dom, T dt, Sink& sink) {
#if WETDEM_HAS_LANES
  if constexpr (detail::lane_kernel_fits<Model, T, Domain>::value) {
    if (detail::cpu_has_avx() && detail::lanes_enabled() && list.size() > 0) {
      detail::evaluate_pairs_lanes(model, p, list, dom, dt, sink);
      return;
    }
  }
#endif
  detail::evaluate_pairs_scalar(model, p, list, dom, dt, sink);
}

/// Scratch of the threaded kernel: one event list per thread and the balance of the threads'
/// shares. Keep one per scene and pass it every step.
template <class T, class Sink> struct PairForceBuffers {
  std::vector<Sink> sinks;
  /// The threads' shares of the list, sized by their measured speed (results do not depend on
  /// them).
  detail::ShareBalance balance;

  void resize(int threads) { sinks.resize(std::size_t(threads)); }
};

namespace detail {

struct alignas(64) ReadyFlag {
  std::atomic<std::uint64_t> epoch{0};
  bool held = true; ///< a first(): whether the lists still hold (written before epoch)
};

/// Waits until `flag` is set for the current region: spinning for a while, then yielding the
/// CPU, so that with more threads than CPUs a thread waiting for one that lost its CPU does not
/// hold its own for a whole time slice (three threads on two CPUs took 4.9 times as long
/// without the yield).
inline void wait_for(const ReadyFlag& flag, std::uint64_t epoch) {
  for (int spins = 0; flag.epoch.load(std::memory_order_acquire) != epoch; ++spins) {
    if (spins < 2000)
      cpu_relax();
    else
      std::this_thread::yield();
  }
}

/// How the threads of pair_region order its phases without barriers: per share, each on a
/// cache line of its own, the region (epoch) whose first() on the share's range of particles
/// is complete (first, with its verdict), whose copy of the share's ghosts is (ready), and
/// whose evaluation of the share is (done). The calling thread's, as GhostCopies.
class RegionFlags {
public:
  /// Starts a region of n shares: flags of earlier regions no longer count.
  void open(int n) {
    if (shares_ < std::size_t(n)) {
      shares_ = std::size_t(n);
      first_.reset(new ReadyFlag[shares_]);
      ready_.reset(new ReadyFlag[shares_]);
      done_.reset(new ReadyFlag[shares_]);
    }
    ++epoch_;
  }
  void mark_first(int t, bool held) const {
    first_[std::size_t(t)].held = held;
    mark(first_, t);
  }
  void mark_ready(int t) const { mark(ready_, t); }
  void mark_done(int t) const { mark(done_, t); }
  /// Waits for every share's first(); whether all of them found the lists still holding.
  bool await_firsts(int n) const {
    bool held = true;
    for (int u = 0; u < n; ++u) {
      wait_for(first_[std::size_t(u)], epoch_);
      held = held && first_[std::size_t(u)].held;
    }
    return held;
  }
  void await_ready(int t) const { wait_for(ready_[std::size_t(t)], epoch_); }
  void await_done(int t) const { wait_for(done_[std::size_t(t)], epoch_); }

private:
  void mark(const std::unique_ptr<ReadyFlag[]>& flags, int t) const {
    flags[std::size_t(t)].epoch.store(epoch_, std::memory_order_release);
  }
  std::unique_ptr<ReadyFlag[]> first_, ready_, done_;
  std::size_t shares_ = 0;
  std::uint64_t epoch_ = 0; ///< the current region's number
};
inline RegionFlags& region_flags() {
  static thread_local RegionFlags flags;
  return flags;
}

/// The shares' copies of their ghosts (PairIncidence::ghosts), one per share, with the split
/// they were taken for: the calling thread's, taken by the thread that opens the parallel region
/// and shared with its team (so that two scenes run from two threads of a user's program keep
/// theirs apart).
template <class State> struct GhostCopies {
  std::vector<PairList<State>> lists;
  std::vector<std::size_t> split; ///< PairIncidence::split_id of each list's pairs
  /// Per share: its thread's time on it in this region (copying the next share's ghosts,
  /// evaluating), for the balance.
  std::vector<double> seconds;
};
template <class State> GhostCopies<State>& ghost_copies(int shares) {
  static thread_local GhostCopies<State> copies;
  if (copies.lists.size() < std::size_t(shares)) {
    copies.lists.resize(std::size_t(shares));
    copies.split.resize(std::size_t(shares), 0);
    copies.seconds.resize(std::size_t(shares), 0.0);
  }
  return copies;
}

/// Copies the ghosts of every share with their history as it is now: called ahead of any
/// thread writing the history the copies read (before the region's barrier, or with chained
/// ghosts by the one thread that writes it, before it does), so that evaluating
/// the copies later changes nothing of the real list and sees the history the pairs' own
/// threads see. The ghosts of share t lie in earlier shares, mostly in share t - 1, whose
/// thread copies them: it wrote their history in the last step, so it reads its own cache
/// lines, and share t's thread then reads one compact copy instead of the scattered slots from
/// the other core (two-thread wet step 0.92-0.97 of the time with each thread copying its own).
/// The pairs themselves (particles and image) change only with the split, and are copied only
/// then: writing them every step into lines the other core had read cost the dry step 18 us.
template <class State>
void copy_ghosts(const PairList<State>& list, const PairIncidence& inc, int nt,
                 GhostCopies<State>& copies, const RegionFlags& flags) {
  each_share(nt, [&](int before) {
    const std::size_t t = std::size_t(before) + 1;
    copies.seconds[std::size_t(before)] = 0.0;
    if (t >= std::size_t(nt))
      return;
    const double start = wall_seconds();
    PairList<State>& copy = copies.lists[t];
    const std::vector<std::uint32_t>& ghosts = inc.ghosts(int(t));
    if (copies.split[t] != inc.split_id()) {
      copy.resize(ghosts.size());
      for (std::size_t q = 0; q < ghosts.size(); ++q)
        copy.set(q, list.i[ghosts[q]], list.j[ghosts[q]], list.image[ghosts[q]],
                 list.state[ghosts[q]]);
      copies.split[t] = inc.split_id();
    } else if constexpr (!std::is_empty_v<State>) {
      for (std::size_t q = 0; q < ghosts.size(); ++q)
        copy.state[q] = list.state[ghosts[q]];
    }
    flags.mark_ready(int(t));
    copies.seconds[std::size_t(before)] = wall_seconds() - start;
  });
}

/// No first(): the region reads the particles as they are.
struct NoFirst {
  bool operator()(std::size_t, std::size_t, int) const { return true; }
};
/// What the caller of the threaded kernel runs on each thread's range of the particles
/// (share(np, t, nt)) inside its parallel region (evaluate_pairs explains each). It refers to
/// the caller's hooks: made for one call, never stored.
template <class First, class Beside, class Then> struct RangeHooks {
  static constexpr bool has_first = !std::is_same_v<First, NoFirst>;
  const First& first;
  const Beside& beside;
  const Then& then;
};

/// pair_region's part after the packing, on the calling thread's shares.
template <class State, class T, class Sink, class Run, class Finish, class Hooks>
void evaluate_shares(PairList<State>& list, const PairIncidence& inc, PairForceBuffers<T, Sink>& b,
                     int nt, const Run& run, const Finish& finish, const Hooks& hooks,
                     GhostCopies<State>& ghost_copy, const RegionFlags& flags, bool chained) {
  const std::size_t np = inc.particles();
  each_share(nt, [&](int t) {
    // Share 0 has no ghosts.
    if (chained && t > 0)
      flags.await_ready(t);
    const double start = wall_seconds();
    PairList<State>& ghosts = ghost_copy.lists[std::size_t(t)];
    NoEvents dropped;
    if (ghosts.size() > 0)
      run(t, ghosts, std::size_t(0), ghosts.size(), dropped, inc.skip(t, true));
    Sink& local = b.sinks[std::size_t(t)];
    local.clear();
    const std::size_t begin = inc.bounds()[std::size_t(t)];
    const std::size_t end = inc.bounds()[std::size_t(t) + 1];
    if (begin < end)
      run(t, list, begin, end, local, inc.skip(t, false));
    flags.mark_done(t);
    const Share mine = share(np, t, nt);
    hooks.beside(mine.begin, mine.end, t);
    ghost_copy.seconds[std::size_t(t)] += wall_seconds() - start;
  });
  each_share(nt, [&](int t) { finish(t, [&](int u) { flags.await_done(u); }); });
  each_share(nt, [&](int t) {
    b.balance.record(t, ghost_copy.seconds[std::size_t(t)],
                     inc.bounds()[std::size_t(t) + 1] - inc.bounds()[std::size_t(t)]);
    // Until every share is evaluated threads read the particles (the one-pair blocks of a lane
    // kernel read positions and velocities in place).
    const Share mine = share(np, t, nt);
    hooks.then(mine.begin, mine.end, t, [&] {
      for (int u = 0; u < nt; ++u)
        flags.await_done(u);
    });
  });
}

/// The threaded kernel's parallel region. Each thread, for its shares t: first (the caller's
/// pass over the share's range of the particles, if any); copy_ghosts (of share t + 1, first,
/// so that the next share's thread does not wait for this one's packing) and prepare(t) (the
/// lane kernel packs the share's own range of the particles), all before any thread writes
/// history; with a first(), a wait for every share's
/// (if one found the lists stale, the region ends here and returns false); pack_halo(t) (the lane
/// kernel packs the other ranges' particles the share reads); then (after a barrier, or with
/// chained ghosts, PairIncidence::ghosts_chained, each share waiting for its own ghosts' copy
/// alone: at a barrier both threads waited for the slower, 3-6 us per step) each share's ghosts
/// (events dropped; adding only to the straddling particles the share owns, or to the share's own
/// store) and its own slots (history kept, events to its sink), then beside(t) (the caller's work
/// that needs no pair force, such as the driver's wall contacts), all timed for the balance; then
/// finish(t, await), where await(u) waits until share u is evaluated (the lane kernel writes back
/// its range, first the particles its own store sums, then each other owner's once that owner is
/// done: no barrier that held every thread until the slowest finished); then then(t, settled) (the
/// caller's work on what finish(t) made final), where settled() waits until every share is
/// evaluated. beside() runs after the share is marked done, so nobody waits for it, and inside the
/// share's time, so the balance gives that thread fewer pairs; then() is not timed: on two threads
/// what it does comes after the write-back, which waits for the other share, and counted in (the
/// driver's walls were there once, all on thread 0 in a bed on a floor) it only made thread 0 wait
/// longer (two-thread wet step 1.3 % slower than without). first() is not timed either (it
/// covers an even split of the particles, whatever the pairs' shares). run(t, list, begin, end,
/// events, skip) evaluates slots of a list for share t; a kernel that adds to the particles
/// themselves must add to none that skip flags.
template <class State, class T, class Sink, class Prepare, class PackHalo, class Run, class Finish,
          class Hooks>
bool pair_region(PairList<State>& list, const PairIncidence& inc, PairForceBuffers<T, Sink>& b,
                 int nt, const Prepare& prepare, const PackHalo& pack_halo, const Run& run,
                 const Finish& finish, const Hooks& hooks) {
  constexpr bool has_first = Hooks::has_first;
  const std::size_t np = inc.particles();
  GhostCopies<State>& ghost_copy = ghost_copies<State>(nt);
  RegionFlags& flags = region_flags();
  flags.open(nt);
  // With chained ghosts the history a copy reads is written only by the copying thread itself,
  // after it copied: each thread then waits only for its own ghosts' copy (two threads: thread
  // 0 does not wait at all). Otherwise every copy must be taken before anyone writes history.
  const bool chained = inc.ghosts_chained();
  bool held = true; // the verdict of the first()s, as thread 0 read it
#ifdef _OPENMP
#pragma omp parallel num_threads(nt)
#endif
  {
    if constexpr (has_first)
      each_share(nt, [&](int t) {
        const Share mine = share(np, t, nt);
        flags.mark_first(t, hooks.first(mine.begin, mine.end, t));
      });
    // The copies before the packing: the next share's thread waits for them.
    copy_ghosts(list, inc, nt, ghost_copy, flags);
    each_share(nt, prepare);
    // Every thread reads the same verdicts, so all go on or all stop (the barrier below).
    const bool go = !has_first || flags.await_firsts(nt);
    if (thread_index() == 0)
      held = go;
    if (go) {
      each_share(nt, pack_halo);
#ifdef _OPENMP
      if (!chained) {
#pragma omp barrier
      }
#endif
      evaluate_shares(list, inc, b, nt, run, finish, hooks, ghost_copy, flags, chained);
    }
  }
  return held;
}

#if WETDEM_HAS_LANES
/// One share's private lane store and what it packs and writes back, for the split they were
/// derived from. Each thread evaluates on its own copy of what its pairs read, so that the
/// kernel's loads and stores stay in its core's caches: on the shared store of earlier versions
/// a thread read the records the other had just packed, and added to force records on lines
/// the other was writing; the virtual cores of docs/performance.md pass a line back and forth
/// in 90-650 ns, and at the slow end the two-thread pair region took as long as one thread's.
struct LaneShare {
  LaneStore store;
  std::vector<Share> halo; ///< runs of particles outside the share's range that its pairs read
  std::vector<Index> halo_owned; ///< the halo's particles whose sums this share holds
  std::vector<Share> runs;       ///< the share's range in runs of particles with the same owner
  std::vector<int> owner;        ///< per run: the share whose store holds the run's sums
  std::size_t split = 0;         ///< PairIncidence::split_id of halo, runs and owner
};
inline std::vector<LaneShare>& lane_shares(int shares) {
  static thread_local std::vector<LaneShare> all; // the calling thread's, as ghost_copies
  if (all.size() < std::size_t(shares))
    all.resize(std::size_t(shares));
  return all;
}

/// Appends particle a to the runs, extending the last one where a follows it and the last
/// run's key (keys: one per run) is `key`.
inline void extend_runs(std::vector<Share>& runs, std::vector<int>& keys, std::size_t a, int key) {
  if (!runs.empty() && runs.back().end == a && keys.back() == key) {
    ++runs.back().end;
  } else {
    runs.push_back({a, a + 1});
    keys.push_back(key);
  }
}

/// Share t's halo (the particles outside `mine` its slots and ghosts touch, in runs) and its
/// range in runs of one owner: the share of the particle's last pair (PairIncidence::split),
/// whose store sums all its pairs. Particles without pairs are in no run (their forces stay as
/// they are). `mark` is scratch of one byte per particle.
template <class State>
void derive_share(LaneShare& sh, const PairList<State>& list, const PairIncidence& inc, int t,
                  Share mine, std::vector<std::uint8_t>& mark) {
  const std::size_t np = inc.particles();
  const std::vector<std::size_t>& bounds = inc.bounds();
  mark.assign(np, 0);
  auto touch = [&](std::size_t k) { mark[list.i[k]] = mark[list.j[k]] = 1; };
  for (std::size_t k = bounds[std::size_t(t)]; k < bounds[std::size_t(t) + 1]; ++k)
    touch(k);
  for (std::uint32_t k : inc.ghosts(t))
    touch(k);
  auto owner = [&](std::size_t a) { // of a particle with pairs: its last pair's share
    return int(inc.share_of(inc.entry[inc.start[a + 1] - 1]));
  };
  std::vector<int> no_keys; // the halo's runs, of any owner
  sh.halo.clear();
  sh.halo_owned.clear();
  for (std::size_t a = 0; a < np; ++a)
    if (mark[a] && (a < mine.begin || a >= mine.end)) {
      extend_runs(sh.halo, no_keys, a, 0);
      if (owner(a) == t)
        sh.halo_owned.push_back(Index(a));
    }
  sh.runs.clear();
  sh.owner.clear();
  for (std::size_t a = mine.begin; a < mine.end; ++a)
    if (inc.start[a] != inc.start[a + 1])
      extend_runs(sh.runs, sh.owner, a, owner(a));
  sh.split = inc.split_id();
}

/// The four-pair kernel on nt threads (pair_region): each share's thread packs its range of the
/// particles and its halo into the share's own store (LaneShare), evaluates its ghosts and
/// slots there, adding to both particles of every pair, and then writes back its range, each
/// particle from its owner's store once the owner is done (its own store's first). No pack
/// reads a force another thread writes back first: a pack reads the forces of its own range
/// and of the halo particles its share owns, which their range's thread writes back only after
/// waiting for this share to be done. The owner's record sums exactly the
/// particle's pairs, in list order (the ghosts, which are its pairs in earlier shares, before
/// the share's own); what a store gathers for a particle another share owns is never read.
/// Each thread writes only its own range: written back by their owners, the particles of
/// runs that alternate between owners shared cache lines that both threads wrote at once
/// (the 90,000-sphere bed's two-thread step 9 % slower than with one shared store).
template <class Model, class Domain, class Sink, class Hooks>
bool evaluate_pairs_lanes(const Model& model, Particles<double>& p,
                          PairList<typename Model::state_type>& list, const Domain& box, double dt,
                          const PairIncidence& inc, PairForceBuffers<double, Sink>& b, int nt,
                          const Hooks& hooks) {
  std::vector<LaneShare>& shares = lane_shares(nt);
  const std::size_t np = p.size();
  return pair_region(
      list, inc, b, nt,
      [&](int t) {
        LaneShare& sh = shares[std::size_t(t)];
        const Share mine = share(np, t, nt);
        if (sh.split != inc.split_id()) {
          static thread_local std::vector<std::uint8_t> mark;
          derive_share(sh, list, inc, t, mine, mark);
        }
        LaneStore& s = sh.store;
        s.resize(np, Model::has_tangential);
        s.set_shifts(box);
        s.pack(p, mine.begin, mine.end);
      },
      [&](int t) {
        LaneShare& sh = shares[std::size_t(t)];
        for (const Share& run : sh.halo)
          sh.store.pack_motion(p, run.begin, run.end);
        for (Index a : sh.halo_owned)
          sh.store.pack_sums(p, a);
      },
      [&](int t, auto& pairs, std::size_t begin, std::size_t end, auto& events,
          const std::uint8_t*) {
        lane_kernel(model, p, pairs, box, shares[std::size_t(t)].store, begin, end, dt, events);
      },
      [&](int t, const auto& await) {
        const LaneShare& sh = shares[std::size_t(t)];
        for (std::size_t q = 0; q < sh.runs.size(); ++q)
          if (sh.owner[q] == t)
            sh.store.unpack(p, sh.runs[q].begin, sh.runs[q].end);
        for (std::size_t q = 0; q < sh.runs.size(); ++q)
          if (sh.owner[q] != t) {
            await(sh.owner[q]);
            shares[std::size_t(sh.owner[q])].store.unpack(p, sh.runs[q].begin, sh.runs[q].end);
          }
      },
      hooks);
}
#endif

} // namespace detail

namespace detail {
/// The threaded evaluate_pairs with its hooks (RangeHooks); false where first() found the lists
/// stale (nothing evaluated).
template <class Model, class T, class Domain, class Sink, class Hooks>
bool evaluate_pairs_hooked(const Model& model, Particles<T>& p,
                           NeighborList<Model, Domain>& neighbors, const Domain& dom, T dt,
                           Sink& sink, PairForceBuffers<T, Sink>& buffers, int threads,
                           const Hooks& hooks) {
  constexpr bool has_first = Hooks::has_first;
  auto& list = neighbors.pairs();
  const int nt = usable_threads(threads);
  if (nt == 1) {
    if constexpr (has_first)
      if (!hooks.first(std::size_t(0), p.size(), 0))
        return false;
    evaluate_pairs(model, p, list, dom, dt, sink);
    hooks.beside(std::size_t(0), p.size(), 0);
    hooks.then(std::size_t(0), p.size(), 0, [] {});
    return true;
  }
  const PairIncidence& inc = neighbors.incidence(p.size());
  auto& b = buffers;
  b.balance.prepare(nt);
  if (!inc.split_for(nt) || b.balance.pending())
    inc.split(b.balance.bounds(list.size(), nt));
  b.resize(nt);
  bool evaluated = false, done = false;
#if WETDEM_HAS_LANES
  if constexpr (lane_kernel_fits<Model, T, Domain>::value) {
    if (cpu_has_avx() && lanes_enabled()) {
      evaluated = evaluate_pairs_lanes(model, p, list, dom, dt, inc, b, nt, hooks);
      done = true;
    }
  }
#endif
  if (!done)
    evaluated = pair_region(
        list, inc, b, nt, [](int) {}, [](int) {},
        [&](int, auto& pairs, std::size_t begin, std::size_t end, auto& events,
            const std::uint8_t* skip) {
          pair_range<true>(model, p, pairs, dom, begin, end, dt, events, skip);
        },
        [&](int, const auto& await) { // a range's particles are summed by any share's thread
          for (int u = 0; u < nt; ++u)
            await(u);
        },
        hooks);
  if (!evaluated)
    return false;
  b.balance.update();
  for (const Sink& local : b.sinks)
    sink.append(local);
  return true;
}
} // namespace detail

/// The threaded kernel: `threads` threads evaluate contiguous shares of the pair list, sized by
/// each thread's measured speed (`buffers.balance`, detail::ShareBalance: even at first and
/// whenever the thread count changes; once per 16 calls, where the shares' times at the threads'
/// best speeds differ by more than 5 %, each share moves halfway toward the size its thread
/// would finish in step with the others). The split is set again after every list rebuild and
/// whenever the balance moves; a split set by hand (PairIncidence::split) holds until then.
/// Where shares end changes no result (below), so the balance costs no determinism. A particle
/// whose pairs all lie in one share is summed directly by that share's thread, in list order. A
/// particle whose pairs straddle shares (PairIncidence::straddling: those near a share's
/// boundary, a thin slice of the particles in cell order) belongs to the thread of its last
/// share, which first evaluates again the particle's pairs in earlier shares (on a copy of their
/// history taken before their thread writes it, PairIncidence::ghosts) and then its own, so that it
/// too sums all its pairs in list order, with nothing stored for another thread to read (the
/// lane kernels sum each share on the share's own copy of the particles it reads and write back
/// the particles it owns: detail::LaneShare). Every
/// particle's sum thus runs over its pairs in list order, as in the serial kernel: forces, torques,
/// contact history and the order of events are bitwise the same for any thread count and any
/// shares; with one thread (or without OpenMP) it is the serial kernel. (The lane kernels of
/// normal-only models add a zero for a pair that does not touch where another pair of its block
/// does, and which pairs share a block depends on the shares; a
/// zero leaves a sum unchanged bit for bit, since sums start from +0 or a nonzero value and so
/// are never -0, the one value that adding +0 would change.
/// Particles::reset_forces guarantees that start for any gravity. Forces a user sets by hand
/// before the kernel must not be -0 either: with the balance the shares depend on timing, and a
/// -0 could then differ even between two runs on the same thread count.)
template <class Model, class T, class Domain, class Sink>
void evaluate_pairs(const Model& model, Particles<T>& p, NeighborList<Model, Domain>& neighbors,
                    const Domain& dom, T dt, Sink& sink, PairForceBuffers<T, Sink>& buffers,
                    int threads) {
  evaluate_pairs(
      model, p, neighbors, dom, dt, sink, buffers, threads, [](std::size_t, std::size_t, int) {},
      [](std::size_t, std::size_t, int, const auto&) {});
}

/// The same, with then(begin, end, t, settled) called once for each of the threads' ranges of
/// the particles (contiguous, an even split, together all of them), on the thread of share t,
/// as soon as the pair forces and torques of particles [begin, end) are final, while other
/// threads may still be evaluating: for per-particle work that follows the pair forces in a
/// step (the driver's walls and second kick) inside the kernel's parallel region, instead of
/// in regions of its own after it. then() may add to the range's forces and torques at once;
/// before it changes anything else the kernel reads (positions, velocities, spins) it must call
/// settled(), which waits until no thread reads them any more. Calls for different ranges run
/// at once: then() must touch particles of its own range only (others' forces may still be
/// written back, their velocities already kicked), keep per-thread scratch by t (t < the
/// usable thread count, detail::usable_threads(threads)), start no threaded wetdem kernel
/// (the region's scratch is the calling thread's) and throw nothing (it runs inside an OpenMP
/// region). With one thread: then(0, p.size(), 0, settled) after the kernel.
template <class Model, class T, class Domain, class Sink, class Then>
void evaluate_pairs(const Model& model, Particles<T>& p, NeighborList<Model, Domain>& neighbors,
                    const Domain& dom, T dt, Sink& sink, PairForceBuffers<T, Sink>& buffers,
                    int threads, const Then& then) {
  evaluate_pairs(
      model, p, neighbors, dom, dt, sink, buffers, threads, [](std::size_t, std::size_t, int) {},
      then);
}

/// The same, with beside(begin, end, t) called before then() for the same range on the same
/// thread, possibly before the range's pair forces are final (right after the share's pairs
/// are evaluated, before they are written back): for work that reads the range's positions,
/// velocities and spins but neither reads nor writes forces or torques (the driver evaluates
/// its wall contacts there and adds their forces in then()). Its time counts toward the thread's
/// in the balance, which gives the thread fewer pairs in return; the same limits as then()
/// apply. With one thread: beside(0, p.size(), 0) after the kernel, then then().
template <class Model, class T, class Domain, class Sink, class Beside, class Then>
void evaluate_pairs(const Model& model, Particles<T>& p, NeighborList<Model, Domain>& neighbors,
                    const Domain& dom, T dt, Sink& sink, PairForceBuffers<T, Sink>& buffers,
                    int threads, const Beside& beside, const Then& then) {
  static_assert(std::is_void_v<std::invoke_result_t<const Beside&, std::size_t, std::size_t, int>>,
                "beside(begin, end, t) returns nothing (a first() that returns whether the lists "
                "hold goes before beside and then)");
  const detail::NoFirst no_first;
  detail::evaluate_pairs_hooked(
      model, p, neighbors, dom, dt, sink, buffers, threads,
      detail::RangeHooks<detail::NoFirst, Beside, Then>{no_first, beside, then});
}

/// The same, with first(begin, end, t) called for each thread's range before anything else, in
/// the kernel's parallel region (one region instead of two: the driver's first half of the
/// step, drift, skin check and force reset, runs there): first() may change anything of its own
/// range of the particles (positions, velocities, spins, forces, torques), and returns whether
/// the contact lists still hold for them. Where every call says so, the pairs are evaluated as
/// above (beside, then) and evaluate_pairs returns true; otherwise nothing else happens, no
/// event is recorded, and it returns false (the caller rebuilds the lists and evaluates again,
/// without a first()). first() runs on an even split, with no wait before it: it must touch its
/// own range only; the same limits as then() apply. With one thread: first(0, p.size(), 0),
/// then as above if it returned true.
template <class Model, class T, class Domain, class Sink, class First, class Beside, class Then>
[[nodiscard]] bool evaluate_pairs(const Model& model, Particles<T>& p,
                                  NeighborList<Model, Domain>& neighbors, const Domain& dom, T dt,
                                  Sink& sink, PairForceBuffers<T, Sink>& buffers, int threads,
                                  const First& first, const Beside& beside, const Then& then) {
  static_assert(
      std::is_convertible_v<std::invoke_result_t<const First&, std::size_t, std::size_t, int>,
                            bool>,
      "first(begin, end, t) returns whether the contact lists still hold");
  return detail::evaluate_pairs_hooked(
      model, p, neighbors, dom, dt, sink, buffers, threads,
      detail::RangeHooks<First, Beside, Then>{first, beside, then});
}

} // namespace wetdem

WETDEM_NO_CONTRACTION_END
