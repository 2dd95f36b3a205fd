#pragma once
/// \file pair_forces.hpp
/// Contact-law evaluation over a pair list: the per-contact loop of every step.

#include <cmath>
#include <cstdint>
#include <vector>

#include "contact.hpp"
#include "detail/pair_lanes8.hpp"
#include "detail/parallel.hpp"
#include "neighbor_list.hpp"
#include "particles.hpp"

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

namespace detail {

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
    const T on = dist2 < act * act ? T(1) : T(0);
    F = on * (f.tangential - f.normal * c.n);
  } else {
    model.evaluate(c, s, f, rec);
    F = f.tangential - f.normal * c.n;
  }
  if constexpr (Model::has_tangential) {
    const Vec3<T> nt = c.n.cross(f.tangential);
    const T half = T(0.5) * c.overlap;
    torque_i = (c.r_i - half) * nt;
    torque_j = (c.r_j - half) * nt;
  } else {
    (void)torque_i;
    (void)torque_j;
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

/// The one-pair kernel: evaluate_pairs for every model.
template <class Model, class T, class Domain, class Sink>
void evaluate_pairs_scalar(const Model& model_in, Particles<T>& p,
                           PairList<typename Model::state_type>& list, const Domain& dom_in, T dt,
                           Sink& sink) {
  // Local copies: the compiler can then keep parameters and image shifts in registers, since the
  // force stores below cannot alias them (with references it must assume they might, and reloads
  // them every pair: about 5 % of a step).
  const Model model = model_in;
  const Domain dom = dom_in;
  const std::size_t n = list.size();
  const T reach = model.reach();
  for (std::size_t k = 0; k < n; ++k) {
    Vec3<T> F, ti, tj;
    if (!detail::pair_contribution(model, p, list, dom, k, dt, reach, sink, F, ti, tj))
      continue;
    detail::add_to_i<Model>(p, list.i[k], F, ti);
    detail::add_to_j<Model>(p, dom, list.j[k], list.image[k], F, tj);
  }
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
  lane_kernel<false>(model, p, list, box, s, 0, list.size(), dt, sink, nullptr, nullptr, nullptr);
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

/// Scratch of the threaded kernel: the contributions of pairs with a straddling particle (force
/// on i; torques on i and j at 2k and 2k + 1, the slots PairIncidence's entries name), and one
/// event list per thread. Keep one per scene and pass it every step (it only grows).
template <class T, class Sink> struct PairForceBuffers {
  std::vector<Vec3<T>> force, torque;
  std::vector<Sink> sinks;
  /// The threads' shares of the list, sized by their measured speed (results do not depend on
  /// them).
  detail::ShareBalance balance;

  void resize(std::size_t pairs, int threads, bool torques) {
    grow(force, pairs);
    if (torques)
      grow(torque, 2 * pairs);
    sinks.resize(std::size_t(threads));
  }

private:
  /// Sized with a quarter to spare: lists grow by a few pairs at later rebuilds, and growing
  /// from an exact fit reallocated these megabytes (zeroed, new pages faulted in) at the first
  /// such rebuild: 9 ms once per run for the 10,000-sphere bed on two threads, which is 5 % of a
  /// 400-step benchmark run (nothing in a long run).
  static void grow(std::vector<Vec3<T>>& v, std::size_t n) {
    if (n > v.capacity())
      v.reserve(n + n / 4);
    v.resize(n);
  }
};

namespace detail {

/// Phase two of the threaded kernel for a straddling particle a: its pairs' contributions in
/// list order. In a
/// translating domain the partner's share is the force negated (a sign, no branch); a rotating
/// one turns it back from the image frame.
template <class Model, class T, class Domain, class State, class Sink>
WETDEM_INLINE void sum_pairs_of(Particles<T>& p, std::size_t a, const PairIncidence& inc,
                                const PairList<State>& list, const Domain& dom,
                                const PairForceBuffers<T, Sink>& b) {
  Vec3<T> f = p.f[a], torque = p.torque[a];
  for (std::uint32_t q = inc.start[a]; q < inc.start[a + 1]; ++q) {
    const std::uint32_t e = inc.entry[q];
    const std::size_t k = e >> 1;
    if constexpr (rotating_domain<Domain>::value) {
      if (e & 1u) {
        f -= dom.from_image_vector(list.image[k], b.force[k]);
        if constexpr (Model::has_tangential)
          torque += dom.from_image_vector(list.image[k], b.torque[e]);
      } else {
        f += b.force[k];
        if constexpr (Model::has_tangential)
          torque += b.torque[e];
      }
    } else {
      (void)dom;
      (void)list;
      const T sign = T(1) - T(2) * T(e & 1u);
      f += sign * b.force[k];
      if constexpr (Model::has_tangential)
        torque += b.torque[e];
    }
  }
  p.f[a] = f;
  if constexpr (Model::has_tangential)
    p.torque[a] = torque;
}

#if WETDEM_HAS_LANES
/// The four-pair kernel on nt threads: each packs its share of the particles, evaluates its share
/// of the pairs (straddling particles' contributions stored, events in its own sink), then
/// unpacks its particles and sums the stored contributions of its straddling ones, in list order
/// as everywhere.
template <class Model, class Domain, class Sink>
void evaluate_pairs_lanes(const Model& model, Particles<double>& p,
                          PairList<typename Model::state_type>& list, const Domain& box, double dt,
                          const PairIncidence& inc, PairForceBuffers<double, Sink>& b, int nt) {
  LaneStore& s = lane_scratch();
  const std::size_t np = p.size();
  s.resize(np, Model::has_tangential);
  s.set_shifts(box);
  const std::uint8_t* straddles = inc.straddling().data();
#ifdef _OPENMP
#pragma omp parallel num_threads(nt)
#endif
  {
    const int t = thread_index();
    const Share mine = share(np, t, nt);
    s.pack(p, mine.begin, mine.end);
    Sink& local = b.sinks[std::size_t(t)];
    local.clear();
#ifdef _OPENMP
#pragma omp barrier
#endif
    const std::size_t begin = inc.bounds()[std::size_t(t)], end = inc.bounds()[std::size_t(t) + 1];
    const double start = wall_seconds();
    lane_kernel<true>(model, p, list, box, s, begin, end, dt, local, straddles, b.force.data(),
                      Model::has_tangential ? b.torque.data() : nullptr);
    b.balance.record(t, wall_seconds() - start, end - begin);
#ifdef _OPENMP
#pragma omp barrier
#endif
    s.unpack(p, mine.begin, mine.end); // all of the share first: it writes ahead by one double
    for (std::size_t a = mine.begin; a < mine.end; ++a)
      if (straddles[a])
        sum_pairs_of<Model>(p, a, inc, list, box, b);
  }
}
#endif

} // namespace detail

/// The threaded kernel: `threads` threads evaluate contiguous shares of the pair list, sized by
/// each thread's measured speed (`buffers.balance`, detail::ShareBalance: even at first and
/// whenever the thread count changes; once per 16 calls, where the shares' times at the threads'
/// best speeds differ by more than 5 %, each share moves halfway toward the size its thread
/// would finish in step with the others). The split is set again after every list rebuild and
/// whenever the balance moves; a split set by hand (PairIncidence::split) holds until then.
/// Where shares end changes no result (below), so the balance costs no determinism. A particle
/// whose pairs all lie in one share is summed directly by that share's thread, in list order. A
/// particle whose pairs straddle two shares (PairIncidence::straddling: those near a share's
/// boundary, a thin slice of the particles in cell order) gets its pairs' contributions stored
/// (zero for a pair that adds nothing) and summed afterwards, again in list order
/// (NeighborList::incidence). Every particle's sum thus runs over its pairs in list order, as in
/// the serial kernel: forces, torques, contact history and the order of events are bitwise the
/// same for any thread count and any shares; with one thread (or without OpenMP) it is the serial
/// kernel. (A zero contribution leaves a sum unchanged bit for bit: sums start from +0 or a
/// nonzero value and so are never -0, the one value that adding +0 would change.
/// Particles::reset_forces guarantees that start for any gravity. Forces a user sets by hand
/// before the kernel must not be -0 either: which particles straddle depends on the shares, and
/// so, with the balance, on timing, and a -0 there could then differ even between two runs on
/// the same thread count.)
template <class Model, class T, class Domain, class Sink>
void evaluate_pairs(const Model& model_in, Particles<T>& p, NeighborList<Model, Domain>& neighbors,
                    const Domain& dom_in, T dt, Sink& sink, PairForceBuffers<T, Sink>& buffers,
                    int threads) {
  auto& list = neighbors.pairs();
  const int nt = detail::usable_threads(threads);
  if (nt == 1) {
    evaluate_pairs(model_in, p, list, dom_in, dt, sink);
    return;
  }
  const PairIncidence& inc = neighbors.incidence(p.size());
  const std::size_t n = list.size();
  buffers.balance.prepare(nt);
  if (!inc.split_for(nt) || buffers.balance.pending())
    inc.split(buffers.balance.bounds(n, nt));
  const std::uint8_t* straddles = inc.straddling().data();
  buffers.resize(n, nt, Model::has_tangential);
  auto& b = buffers;
#if WETDEM_HAS_LANES
  if constexpr (detail::lane_kernel_fits<Model, T, Domain>::value) {
    if (detail::cpu_has_avx() && detail::lanes_enabled()) {
      detail::evaluate_pairs_lanes(model_in, p, list, dom_in, dt, inc, b, nt);
      b.balance.update();
      for (const Sink& local : b.sinks)
        sink.append(local);
      return;
    }
  }
#endif
#ifdef _OPENMP
#pragma omp parallel num_threads(nt)
#endif
  {
    const Model model = model_in;
    const Domain dom = dom_in;
    const T reach = model.reach();
    const int t = detail::thread_index();
    Sink& local = b.sinks[std::size_t(t)];
    local.clear();
    const std::size_t end = inc.bounds()[std::size_t(t) + 1];
    const double start = detail::wall_seconds();
    for (std::size_t k = inc.bounds()[std::size_t(t)]; k < end; ++k) {
      Vec3<T> F = Vec3<T>::Zero(), ti = Vec3<T>::Zero(), tj = Vec3<T>::Zero();
      const bool adds =
          detail::pair_contribution(model, p, list, dom, k, dt, reach, local, F, ti, tj);
      const Index i = list.i[k], j = list.j[k];
      const bool si = straddles[i], sj = straddles[j];
      if (si || sj) {
        b.force[k] = F;
        if constexpr (Model::has_tangential) {
          b.torque[2 * k] = ti;
          b.torque[2 * k + 1] = tj;
        }
      }
      if (!adds)
        continue;
      if (!si)
        detail::add_to_i<Model>(p, i, F, ti);
      if (!sj)
        detail::add_to_j<Model>(p, dom, j, list.image[k], F, tj);
    }
    b.balance.record(t, detail::wall_seconds() - start, end - inc.bounds()[std::size_t(t)]);
  }
  b.balance.update();
  for (const Sink& local : b.sinks)
    sink.append(local);
  const std::size_t np = p.size();
  WETDEM_PARALLEL_FOR(nt)
  for (std::size_t a = 0; a < np; ++a)
    if (straddles[a])
      detail::sum_pairs_of<Model>(p, a, inc, list, dom_in, b);
}

} // namespace wetdem
