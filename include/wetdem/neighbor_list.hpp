#pragma once
/// \file neighbor_list.hpp
/// Contact detection: a cell list finds, in O(N), all pairs closer than r_i + r_j + skin; the
/// neighbour list keeps them (and their contact history) until some particle has moved more than
/// skin/2, then is rebuilt. History survives every rebuild, and a pair that a law holds bonded (a
/// capillary bridge) stays listed until it ruptures, however far apart the pair has moved.
///
/// Pair order is cell by cell and, inside a cell, by particle id; each pair is stored with the
/// lower id first. Both depend only on positions and ids, so forces are summed in the same order
/// whatever the storage order of the particles.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "box.hpp"
#include "config.hpp"
#include "detail/cell_grid.hpp"
#include "detail/parallel.hpp"
#include "detail/simd.hpp"
#include "detail/state_store.hpp"
#include "detail/validate.hpp"
#include "particles.hpp"

WETDEM_NO_CONTRACTION_BEGIN

namespace wetdem {

namespace detail {
template <class D, class = void> struct rotating_domain : std::false_type {};
template <class D> struct rotating_domain<D, std::enable_if_t<D::rotates>> : std::true_type {};
template <class D, class = void> struct ghost_domain : std::false_type {};
template <class D> struct ghost_domain<D, std::enable_if_t<D::uses_ghosts>> : std::true_type {};
} // namespace detail

/// A candidate pair for the list: storage indices of both particles and the partner's image.
struct PairCandidate {
  Index i, j;
  ImageCode image;
};

/// Listed pairs with their history. Arrays are public for kernels and user loops.
template <class State> struct PairList {
  std::vector<Index> i, j;         ///< storage indices, id[i] < id[j]
  std::vector<ImageCode> image;    ///< which image of j interacts with i
  detail::StateStore<State> state; ///< per-pair history (nothing for stateless models)

  std::size_t size() const { return i.size(); }
  void clear() {
    i.clear();
    j.clear();
    image.clear();
    state.clear();
  }
  void resize(std::size_t n) {
    i.resize(n);
    j.resize(n);
    image.resize(n);
    state.resize(n);
  }
  void set(std::size_t k, Index a, Index b, ImageCode c, const State& s) {
    i[k] = a;
    j[k] = b;
    image[k] = c;
    state[k] = s;
  }
  void push(Index a, Index b, ImageCode c, const State& s) {
    i.push_back(a);
    j.push_back(b);
    image.push_back(c);
    state.push_back(s);
  }
  void swap(PairList& o) {
    i.swap(o.i);
    j.swap(o.j);
    image.swap(o.image);
    state.swap(o.state);
  }
};

/// For each particle, the list slots of its pairs in increasing slot order (compressed rows):
/// entries start[a] .. start[a+1]-1 of `entry` are the slots of particle a's pairs, two entries
/// per pair (one for each of its particles). The threaded kernel splits the list by it (split():
/// which particles straddle shares, which thread sums each, the pairs a thread evaluates again for
/// its own).
struct PairIncidence {
  std::vector<std::uint32_t> start, entry;

  /// The particle count it was built for.
  std::size_t particles() const { return start.empty() ? 0 : start.size() - 1; }

  template <class State> void build(const PairList<State>& list, std::size_t particles) {
    bounds_.clear();
    start.assign(particles + 1, 0);
    for (std::size_t k = 0; k < list.size(); ++k) {
      ++start[list.i[k] + 1];
      ++start[list.j[k] + 1];
    }
    for (std::size_t a = 0; a < particles; ++a)
      start[a + 1] += start[a];
    entry.resize(start[particles]);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < list.size(); ++k) {
      entry[fill[list.i[k]]++] = std::uint32_t(k);
      entry[fill[list.j[k]]++] = std::uint32_t(k);
    }
  }

  /// Splits the list's slots into contiguous shares, one per thread (thread t takes slots
  /// bounds[t] .. bounds[t + 1] - 1), and marks the particles whose pairs straddle shares.
  /// Such a particle belongs to the thread of its last share: that thread evaluates again, before
  /// its own share, the particle's pairs that earlier shares hold (ghosts(t), in list order), and
  /// so sums all of the particle's pairs in list order by itself; the threads whose shares hold
  /// those pairs evaluate them too (and keep their history) but add nothing to the particle.
  /// Kept until the next build.
  void split(std::vector<std::size_t> bounds) const {
    const std::size_t pairs = entry.size() / 2;
    if (bounds.size() < 2 || bounds.front() != 0 || bounds.back() != pairs ||
        !std::is_sorted(bounds.begin(), bounds.end()))
      detail::invalid("bounds.size()", bounds.size(),
                      "threads + 1 entries, rising from 0 to the list's size");
    bounds_ = std::move(bounds);
    split_id_ = next_split_id();
    const std::size_t np = particles(), nt = bounds_.size() - 1;
    straddle_.assign(np, 0);
    skip_.assign(2 * nt * np, 0);
    ghosts_.assign(nt, {});
    for (std::size_t t = 0; t < nt; ++t) // ghosts add to nothing but the thread's own (below)
      std::fill_n(skip_.begin() + std::ptrdiff_t((2 * t + 1) * np), np, std::uint8_t(1));
    for (std::size_t a = 0; a < np; ++a) {
      if (start[a] == start[a + 1])
        continue;
      const std::size_t first = share_of(entry[start[a]]);
      const std::size_t last = share_of(entry[start[a + 1] - 1]);
      if (first == last)
        continue;
      straddle_[a] = 1;
      skip_[(2 * last + 1) * np + a] = 0;
      for (std::size_t t = 0; t < nt; ++t)
        skip_[2 * t * np + a] = t != last;
      for (std::uint32_t q = start[a]; q < start[a + 1]; ++q)
        if (share_of(entry[q]) != last)
          ghosts_[last].push_back(entry[q]);
    }
    chained_ = true;
    for (std::size_t t = 0; t < nt; ++t) { // a pair whose two particles both belong to t: once
      auto& g = ghosts_[t];
      std::sort(g.begin(), g.end());
      g.erase(std::unique(g.begin(), g.end()), g.end());
      if (t > 0 && !g.empty() && g.front() < bounds_[t - 1])
        chained_ = false;
    }
  }
  /// Whether every share's ghosts lie in the share just before it (the last split(); always
  /// with two shares; with three or more thin shares a particle's pairs often reach two shares
  /// back). The threaded kernel then lets each thread start its own share once the copy of its
  /// ghosts is taken, instead of waiting for all threads.
  bool ghosts_chained() const { return chained_; }
  /// A number no other split() gave, of any incidence: what was derived from this split (the
  /// threaded kernel's copies of the ghosts' pairs, the lane kernel's halos and owned runs) is
  /// still valid while it is the same.
  std::size_t split_id() const { return split_id_; }
  /// The share of the last split() that holds slot k (of empty shares at k, the last).
  std::size_t share_of(std::size_t k) const {
    return std::size_t(std::upper_bound(bounds_.begin(), bounds_.end() - 1, k) - bounds_.begin()) -
           1;
  }
  /// Whether split() was called for `threads` threads since the last build.
  bool split_for(int threads) const { return bounds_.size() == std::size_t(threads) + 1; }
  const std::vector<std::size_t>& bounds() const { return bounds_; }
  /// Per particle: 1 when its pairs lie in more than one share of the last split().
  const std::vector<std::uint8_t>& straddling() const { return straddle_; }
  /// Slots of earlier shares that thread t evaluates again for the straddling particles it owns,
  /// in list order.
  const std::vector<std::uint32_t>& ghosts(int t) const { return ghosts_[std::size_t(t)]; }
  /// Per particle, what thread t adds nothing to in its own share (1: a straddling particle of
  /// another thread) or, with ghosts = true, in its ghosts (1: every particle but its own
  /// straddling ones).
  const std::uint8_t* skip(int t, bool ghosts) const {
    return skip_.data() + (2 * std::size_t(t) + std::size_t(ghosts)) * particles();
  }

private:
  static std::size_t next_split_id() {
    static std::atomic<std::size_t> last{0};
    return ++last;
  }
  mutable std::size_t split_id_ = 0;
  mutable bool chained_ = true;
  mutable std::vector<std::size_t> bounds_;
  mutable std::vector<std::uint8_t> straddle_, skip_;
  mutable std::vector<std::vector<std::uint32_t>> ghosts_;
};

/// The skin criterion of NeighborList::needs_rebuild over ranges of particles, from any number
/// of threads at once (NeighborList::travel_check). Decided from the start (rebuild() true, the
/// ranges not read) when the particle count changed or walls moved half the skin.
template <class T> class TravelCheck {
public:
  /// decided: the answer is already "rebuild" (no range is read).
  TravelCheck(const Vec3<T>* x, const Vec3<T>* reference, T limit2, bool decided = false)
      : x_(x), ref_(reference), limit2_(limit2), moved_(decided) {}
  TravelCheck(const TravelCheck&) = delete;
  TravelCheck& operator=(const TravelCheck&) = delete;

  /// Checks particles [begin, end) (their positions as they are now).
  void operator()(std::size_t begin, std::size_t end) {
    if (moved_.load(std::memory_order_relaxed))
      return;
    // Written as "not within" so that a NaN travel counts as moved: the rebuild it causes then
    // names the particle (NeighborList::rebuild) instead of the run going on silently.
    for (std::size_t k = begin; k < end; ++k)
      if (!((x_[k] - ref_[k]).squaredNorm() <= limit2_)) {
        moved_.store(true, std::memory_order_relaxed);
        return;
      }
  }
  /// Whether some particle moved too far (after every range was checked).
  bool rebuild() const { return moved_.load(std::memory_order_relaxed); }

private:
  const Vec3<T>* x_;
  const Vec3<T>* ref_;
  T limit2_;
  std::atomic<bool> moved_;
};

template <class Model, class Domain = Box<typename Model::scalar>> class NeighborList {
public:
  using T = typename Model::scalar;
  using state_type = typename Model::state_type;
  using list_type = PairList<state_type>;

  /// skin [m]: margin of travel before a rebuild is needed; > 0. reach [m]: widest gap across
  /// which the model acts without bonding (ContactModel::reach()), >= 0. Pairs closer than
  /// r_i + r_j + reach + skin are listed.
  explicit NeighborList(T skin, T reach = T(0)) : skin_(skin), reach_(reach) {
    detail::require_positive("skin", skin);
    detail::require_non_negative("reach", reach);
  }

  T skin() const { return skin_; }
  T reach() const { return reach_; }
  list_type& pairs() { return list_; }
  const list_type& pairs() const { return list_; }
  /// Particles in the traversal order of the last rebuild (cell by cell, by id in a cell).
  const std::vector<Index>& order() const { return order_; }
  std::size_t rebuilds() const { return rebuilds_; }
  /// The pairs of each particle (for the threaded kernel's split, and for liquid migration's
  /// receiving bridges: LiquidMigration::migrate's rows), built on first use after
  /// the list changed. Call it again after editing the list's indices by hand: it is rebuilt
  /// whenever the list size or the particle count changed, or after rebuild, assign, restore
  /// and permute.
  const PairIncidence& incidence(std::size_t particles) {
    if (!incidence_valid_ || incidence_.start.size() != particles + 1 ||
        incidence_.entry.size() != 2 * list_.size()) {
      incidence_.build(list_, particles);
      incidence_valid_ = true;
    }
    return incidence_;
  }
  /// Positions at the last rebuild (the skin criterion measures travel from them).
  const std::vector<Vec3<T>>& reference() const { return reference_; }

  /// Restores a saved list exactly (for checkpoints): pairs with history, the positions of the
  /// last rebuild and the rebuild count.
  void restore(list_type list, std::vector<Vec3<T>> reference, std::size_t rebuilds) {
    list_.swap(list);
    reference_.swap(reference);
    rebuilds_ = rebuilds;
    incidence_valid_ = false;
    turned_.clear();
    last_turned_.clear();
  }

  /// True when the list may miss a pair: some particle moved more than skin/2 since the last
  /// rebuild (minus `extra_travel`, how far walls moved), or the particle count changed.
  bool needs_rebuild(const Particles<T>& p, T extra_travel = T(0), int threads = 1) const {
    TravelCheck<T> check = travel_check(p, extra_travel);
    if (!check.rebuild())
      detail::for_shares(p.size(), detail::usable_threads(threads),
                         [&](std::size_t begin, std::size_t end) { check(begin, end); });
    return check.rebuild();
  }
  /// needs_rebuild() in pieces, for a pass over the particles that runs anyway (the integrator's:
  /// VelocityVerlet::first_half's `then`), which saves a sweep through the positions and, on
  /// several threads, a parallel region. Call it on every particle's range after the positions
  /// are final, then ask rebuild().
  TravelCheck<T> travel_check(const Particles<T>& p, T extra_travel = T(0)) const {
    const T limit = T(0.5) * skin_ - extra_travel;
    if (p.size() != reference_.size() || limit <= T(0))
      return TravelCheck<T>(nullptr, nullptr, T(0), true);
    return TravelCheck<T>(p.x.data(), reference_.data(), limit * limit);
  }

  /// Wraps periodic positions, bins particles and rebuilds the list, carrying history over. The
  /// cell search runs on `threads` threads (OpenMP), each over a contiguous run of cells; their
  /// pairs are joined in cell order, so the list is the same for any thread count.
  void rebuild(Particles<T>& p, const Domain& dom, int threads = 1) {
    require_finite_positions(p);
    if constexpr (detail::rotating_domain<Domain>::value)
      dom.wrap(p, turned_);
    else
      dom.wrap(p);
    const T cutoff = T(2) * p.max_radius() + reach_ + skin_;
    if constexpr (detail::ghost_domain<Domain>::value) {
      find_ghost_candidates(p, dom, cutoff, threads);
    } else {
      grid_.build(p.x, p.id, cutoff, dom);
      order_ = grid_.order();
      sort_items(p.x, p, order_);
      search_cells(threads, [&](std::size_t c, const SlotRun& run, auto& out) {
        pair_cells(dom, c, run, out);
      });
    }
    assign_carrying(p, dom, candidates_, detail::usable_threads(threads));
    turned_.clear();
    reference_ = p.x;
    ++rebuilds_;
  }

  /// Replaces the list by `candidates` (from any search, e.g. a user's own), carrying the history
  /// of pairs that stay and keeping every bonded pair that the candidates miss. Candidates must be
  /// unique unordered pairs; their orientation is normalised to id[i] < id[j] here.
  void assign(const Particles<T>& p, const Domain& dom, const std::vector<PairCandidate>& cand) {
    turned_.clear();
    assign_carrying(p, dom, cand, 1);
  }

  /// How each particle turned in the last wrap of a rotating domain (-1, 0, +1 per particle;
  /// empty when none did). Walls use it to turn their contact history too.
  const std::vector<std::int8_t>& turned() const { return last_turned_; }

  /// Follows a storage permutation of the particles (slot k now holds old slot order[k]): the
  /// pairs' indices, the positions of the last rebuild, the traversal order and the last wrap's
  /// turns. History and images stay with their pairs.
  void permute(const std::vector<Index>& order) {
    std::vector<Index> where(order.size());
    for (std::size_t k = 0; k < order.size(); ++k)
      where[order[k]] = Index(k);
    for (auto& a : list_.i)
      a = where[a];
    for (auto& b : list_.j)
      b = where[b];
    if (order_.size() == order.size())
      for (auto& a : order_)
        a = where[a];
    if (last_turned_.size() == order.size()) {
      std::vector<std::int8_t> turned(order.size());
      for (std::size_t k = 0; k < order.size(); ++k)
        turned[k] = last_turned_[order[k]];
      last_turned_.swap(turned);
    }
    incidence_valid_ = false;
    std::vector<Vec3<T>> ref(reference_.size());
    for (std::size_t k = 0; k < order.size() && k < ref.size(); ++k)
      ref[k] = reference_[order[k]];
    reference_.swap(ref);
  }

private:
  /// A position that is NaN or infinite (from a time step too large for some contact, or set
  /// from outside) would be binned nowhere and meet nothing: stop with the particle named.
  static void require_finite_positions(const Particles<T>& p) {
    for (std::size_t k = 0; k < p.size(); ++k)
      if (!p.x[k].allFinite()) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "wetdem: particle id " << p.id[k] << " (storage index " << k
            << ") has a non-finite position (" << p.x[k][0] << ", " << p.x[k][1] << ", "
            << p.x[k][2] << ") at a neighbour-list rebuild: a time step too large for its "
            << "contacts, or a NaN set from outside, produced it";
        throw std::runtime_error(msg.str());
      }
  }

  /// The new list: the candidates, each with the history of its old entry if it had one, then
  /// the bonded old entries no candidate matched, written in touching-first order. With nt > 1
  /// threads the candidates must be unique (pair and image), as the cell search's are: each then
  /// matches its old entry alone, so the list is the same for any thread count.
  void assign_carrying(const Particles<T>& p, const Domain& dom,
                       const std::vector<PairCandidate>& cand, int nt) {
    old_.swap(list_);
    incidence_valid_ = false;
    kept_.clear();
    if constexpr (!Model::stateless) {
      index_old(p.size());
      // Two passes, so that an entry seen through the same image is never taken by another image
      // of the same pair first: exact matches, then any remaining entry of the pair.
      source_.resize(cand.size());
      detail::for_shares(cand.size(), nt, [&](std::size_t begin, std::size_t end) {
        for (std::size_t q = begin; q < end; ++q) {
          const PairCandidate o = oriented(p, dom, cand[q]);
          source_[q] = find_old(dom, o.i, o.j, o.image, false);
        }
      });
      for (std::size_t q = 0; q < cand.size(); ++q)
        if (source_[q] == none_) {
          const PairCandidate o = oriented(p, dom, cand[q]);
          source_[q] = find_old(dom, o.i, o.j, o.image, true);
        }
      for (std::size_t k = 0; k < old_.size(); ++k)
        if (!matched_[k] && Model::bonded(old_.state[k]))
          kept_.push_back({k, kept_image(p, dom, k)});
    }
    last_turned_ = turned_;
    write_touching_first(p, dom, cand, nt);
    // old_ keeps its entries (overwritten at the next rebuild), so that resizing it then does
    // not clear memory first.
  }

  /// Writes the new list (entry e < cand.size(): candidate e; after them the kept bonded old
  /// entries) so that within each run of touch_chunk consecutive slots the pairs that touch (or
  /// that a law holds across a gap) come ahead of the others, each group in its own order. The
  /// pair kernels take four or eight slots at a time, and a block where none touches costs next
  /// to nothing, so most of the pairs that only the skin brought in then cost nothing; the runs
  /// are short enough to keep the cell order's locality. In a rotating domain the pairs seen
  /// across the seam go to the end of each run of seam_run slots (touching first again): a block
  /// holding one of them runs on the one-pair path, and spread through the list they sent a
  /// tenth of the split-bottom wedge's eight-pair blocks there. Depends only on positions, radii,
  /// history, images and the candidates' order, never on storage order or thread count.
  void write_touching_first(const Particles<T>& p, const Domain& dom,
                            const std::vector<PairCandidate>& cand, int nt) {
    const std::size_t n = cand.size() + kept_.size();
    group_.resize(n);
    list_.resize(n);
    // Run r's entries go to its own slots, so threads can take runs apart.
    detail::for_shares((n + seam_run - 1) / seam_run, nt, [&](std::size_t r0, std::size_t r1) {
      for (std::size_t e = r0 * seam_run; e < std::min(n, r1 * seam_run); ++e)
        group_[e] = group_of(p, dom, cand, e);
      for (std::size_t r = r0 * seam_run; r < std::min(n, r1 * seam_run); r += seam_run)
        write_run(p, dom, cand, r, std::min(n, r + seam_run));
    });
  }

  /// Writes entries [r, run_end) (one run of seam_run slots) to the same slots of the list.
  void write_run(const Particles<T>& p, const Domain& dom, const std::vector<PairCandidate>& cand,
                 std::size_t r, std::size_t run_end) {
    std::size_t out = r;
    auto take = [&](std::size_t from, std::size_t to, int g) {
      for (std::size_t e = from; e < to; ++e)
        if (group_[e] == g)
          set_entry(p, dom, cand, e, out++);
    };
    for (std::size_t c = r; c < run_end; c += touch_chunk) {
      const std::size_t end = std::min(run_end, c + touch_chunk);
      take(c, end, 0);
      take(c, end, 1);
    }
    if constexpr (detail::rotating_domain<Domain>::value) {
      take(r, run_end, 2);
      take(r, run_end, 3);
    }
  }

  /// Entry e's group: 0 touching, 1 not touching, 2 and 3 the same across a rotating seam.
  std::uint8_t group_of(const Particles<T>& p, const Domain& dom,
                        const std::vector<PairCandidate>& cand, std::size_t e) const {
    PairCandidate o;
    bool bonded = true;
    if (e < cand.size()) {
      o = oriented(p, dom, cand[e]);
      if constexpr (Model::stateless)
        bonded = false;
      else
        bonded = source_[e] != none_ && Model::bonded(old_.state[source_[e]]);
    } else {
      const Kept& k = kept_[e - cand.size()];
      o = {old_.i[k.entry], old_.j[k.entry], k.image};
    }
    bool touching = bonded; // a bond counts as touching: no distance needed (most wet pairs)
    if (!touching) {
      const Vec3<T> d = dom.image_position(o.image, p.x[o.j]) - p.x[o.i];
      const T act = p.r[o.i] + p.r[o.j] + reach_;
      touching = d.squaredNorm() < act * act;
    }
    bool seam = false;
    if constexpr (detail::rotating_domain<Domain>::value)
      seam = o.image != Domain::identity;
    return std::uint8_t(2 * int(seam) + int(!touching));
  }

  /// Writes entry e (as in write_touching_first) with its carried history to list slot `to`.
  void set_entry(const Particles<T>& p, const Domain& dom, const std::vector<PairCandidate>& cand,
                 std::size_t e, std::size_t to) {
    if (e >= cand.size()) {
      const Kept& k = kept_[e - cand.size()];
      list_.set(to, old_.i[k.entry], old_.j[k.entry], k.image,
                turn(dom, old_.i[k.entry], old_.state[k.entry]));
      return;
    }
    const PairCandidate o = oriented(p, dom, cand[e]);
    state_type s{};
    if constexpr (!Model::stateless)
      if (source_[e] != none_)
        s = turn(dom, o.i, old_.state[source_[e]]);
    list_.set(to, o.i, o.j, o.image, s);
  }

  /// The image code of old entry k after this rebuild's wrap: a rotating domain turned i by t_i
  /// and j by t_j, so the same image of j is now s - t_j + t_i turns away. Translating domains
  /// keep codes only up to the wrap; they return the old code (their kept pairs take the nearest
  /// image, which is the only one in range there).
  ImageCode moved_image(const Domain& dom, std::size_t k) const {
    if constexpr (detail::rotating_domain<Domain>::value) {
      if (turned_.empty())
        return old_.image[k];
      const int s =
          int(old_.image[k]) - int(Domain::identity) - turned_[old_.j[k]] + turned_[old_.i[k]];
      if (s >= -1 && s <= 1)
        return ImageCode(int(Domain::identity) + s);
      return ImageCode(255);
    } else {
      (void)dom;
      return old_.image[k];
    }
  }

  ImageCode kept_image(const Particles<T>& p, const Domain& dom, std::size_t k) const {
    if constexpr (detail::rotating_domain<Domain>::value) {
      const ImageCode c = moved_image(dom, k);
      if (c != ImageCode(255))
        return c;
    }
    return dom.nearest_image(p.x[old_.i[k]], p.x[old_.j[k]]);
  }

  /// History is kept in the frame of a pair's first particle: when a wrap turned that particle,
  /// its history turns with it.
  state_type turn(const Domain& dom, Index a, state_type s) const {
    if constexpr (detail::rotating_domain<Domain>::value) {
      if (!turned_.empty() && turned_[a] != 0)
        Model::rotate(s, dom.rotation(turned_[a]));
    } else {
      (void)dom;
      (void)a;
    }
    return s;
  }

  /// The candidate as listed: id[i] < id[j], the image that of j seen from i.
  static PairCandidate oriented(const Particles<T>& p, const Domain& dom, const PairCandidate& c) {
    if (p.id[c.i] < p.id[c.j])
      return c;
    return {c.j, c.i, dom.inverse(c.image)};
  }

  void index_old(std::size_t n) {
    head_.assign(n, none_);
    next_.resize(old_.size());
    matched_.assign(old_.size(), 0);
    for (std::size_t k = old_.size(); k-- > 0;) {
      next_[k] = head_[old_.i[k]];
      head_[old_.i[k]] = k;
    }
  }

  /// The unmatched old entry of pair (a, b) seen through `image` (or, if `any_image`, through
  /// any image: the image changes when a wrap moves a particle), marked matched; none_ if there is
  /// none. Matching each old entry once keeps a pair listed through two images (possible in very
  /// narrow wedges) from sharing, and so duplicating, one history. Without `any_image` only the
  /// entry of the same pair and image is read and marked, which lets threads match unique
  /// candidates side by side.
  std::size_t find_old(const Domain& dom, Index a, Index b, ImageCode image, bool any_image) {
    for (std::size_t k = head_[a]; k != none_; k = next_[k])
      if (old_.j[k] == b && (any_image || moved_image(dom, k) == image) && !matched_[k]) {
        matched_[k] = 1;
        return k;
      }
    return none_;
  }

  /// Grid slots [begin, end) of neighbour cells that follow each other in the grid's order and
  /// are seen through the same image; `own`: the run starts with the searched cell itself, whose
  /// slots after the searched one's are its partners.
  struct SlotRun {
    std::size_t begin, end;
    ImageCode code;
    bool own;
  };

  /// Fills candidates_ by calling pair_fn(cell, run, out) for every cell and the runs of slots
  /// of its forward half-stencil (neighbour cells next to each other along the grid's fastest
  /// axis joined into one run), in cell order. With several threads each takes a contiguous run
  /// of cells holding about the same number of particles, into a list of its own; the lists are
  /// joined in thread order, which is cell order.
  template <class PairFn> void search_cells(int threads, PairFn pair_fn) {
    const auto& dims = grid_.dims();
    const std::size_t cells = std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
    auto scan = [&](std::size_t c0, std::size_t c1, std::vector<PairCandidate>& out) {
      for (std::size_t c = c0; c < c1; ++c) {
        if (grid_.begin(c) == grid_.end(c))
          continue;
        const int cx = int(c % std::size_t(dims[0]));
        const int cy = int(c / std::size_t(dims[0]) % std::size_t(dims[1]));
        const int cz = int(c / (std::size_t(dims[0]) * std::size_t(dims[1])));
        SlotRun run{0, 0, ImageCode(0), false};
        std::size_t last = 0;
        bool open = false;
        for_stencil(cx, cy, cz, [&](std::size_t a, std::size_t b, ImageCode code) {
          if (open && b == last + 1 && code == run.code) {
            run.end = grid_.end(b);
          } else {
            if (open && run.begin < run.end)
              pair_fn(c, run, out);
            run = {grid_.begin(b), grid_.end(b), code, a == b};
            open = true;
          }
          last = b;
        });
        if (open && run.begin < run.end)
          pair_fn(c, run, out);
      }
    };
    candidates_.clear();
    const int nt = detail::usable_threads(threads);
    if (nt == 1) {
      scan(0, cells, candidates_);
      return;
    }
    parts_.resize(std::size_t(nt));
#ifdef _OPENMP
#pragma omp parallel num_threads(nt)
#endif
    detail::each_share(nt, [&](int t) {
      auto& out = parts_[std::size_t(t)].list;
      out.clear();
      scan(first_cell(cells, t, nt), first_cell(cells, t + 1, nt), out);
    });
    for (const auto& part : parts_)
      candidates_.insert(candidates_.end(), part.list.begin(), part.list.end());
  }

  /// The first cell of thread t's share: where the binned particles before it reach t/nt of all.
  std::size_t first_cell(std::size_t cells, int t, int nt) const {
    if (t >= nt)
      return cells;
    const std::size_t target = detail::share(grid_.order().size(), t, nt).begin;
    std::size_t lo = 0, hi = cells;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (grid_.begin(mid) < target)
        lo = mid + 1;
      else
        hi = mid;
    }
    return lo;
  }

  /// Calls fn(cell, neighbour cell, image code) for a cell and its forward half-stencil, wrapping
  /// periodic directions of the grid (the code says which periodic copy the neighbour is).
  /// (cx, cy, cz) are the cell's coordinates along the grid's axes, fastest first
  /// (CellGrid::axis gives their directions).
  template <class F> void for_stencil(int cx, int cy, int cz, F&& fn) const {
    const auto& dims = grid_.dims();
    const std::size_t c = cx + std::size_t(dims[0]) * (cy + std::size_t(dims[1]) * cz);
    for (int dz = 0; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dz == 0 && (dy < 0 || (dy == 0 && dx < 0)))
            continue;
          // k: grid axes; s: the periodic shift along each direction (x, y, z).
          int k[3] = {cx + dx, cy + dy, cz + dz}, s[3] = {0, 0, 0};
          bool outside = false;
          for (int g = 0; g < 3; ++g) {
            if (k[g] >= 0 && k[g] < dims[g])
              continue;
            if (grid_.periodic(g)) {
              const int shift = k[g] < 0 ? -1 : 1;
              s[grid_.axis(g)] = shift;
              k[g] -= shift * dims[g];
            } else {
              outside = true;
            }
          }
          if (outside)
            continue;
          const std::size_t nc = k[0] + std::size_t(dims[0]) * (k[1] + std::size_t(dims[1]) * k[2]);
          fn(c, nc, Box<T>::code(s[0], s[1]));
        }
  }

  /// The binned items' positions and radii in the grid's order (slot u: item order()[u]), so
  /// that the search reads them in sequence. `source[e]` is the particle of item e.
  template <class Source>
  void sort_items(const std::vector<Vec3<T>>& x, const Particles<T>& p, const Source& source) {
    const auto& ord = grid_.order();
    const std::size_t n = ord.size();
    for (auto* a : {&slot_x_, &slot_y_, &slot_z_, &slot_r_})
      a->resize(n);
    for (std::size_t u = 0; u < n; ++u) {
      const Vec3<T>& at = x[ord[u]];
      slot_x_[u] = at[0];
      slot_y_[u] = at[1];
      slot_z_[u] = at[2];
      slot_r_[u] = p.r[source[u]];
    }
  }

  /// hit(u, q) for each slot q of `run` (after u, in the run of u's own cell) whose item, moved
  /// by `shift`, lies within r_u + r_q + reach + skin of slot u's, for every slot u of cell c,
  /// in slot order. The distance tests of up to `batch` slots go first, as one loop the
  /// compiler vectorises (the same sums as (x_q + shift - x_u).squaredNorm() < reach^2, as
  /// the sign of the difference), then the hits are collected without a branch (a test passes
  /// about once in eight and would mispredict).
  template <class Hit>
  void for_near(std::size_t c, const SlotRun& run, const Vec3<T>& shift, Hit&& hit) const {
#if WETDEM_HAS_LANES512
    if constexpr (std::is_same_v<T, double>)
      if (detail::wide_lanes_usable()) {
        for_near8(c, run, shift, hit);
        return;
      }
#endif
    constexpr std::size_t batch = 32;
    const T* const sx = slot_x_.data();
    const T* const sy = slot_y_.data();
    const T* const sz = slot_z_.data();
    const T* const sr = slot_r_.data();
    const T hx = shift[0], hy = shift[1], hz = shift[2], reach = reach_, skin = skin_;
    for (std::size_t u = grid_.begin(c); u < grid_.end(c); ++u) {
      const T xu = sx[u], yu = sy[u], zu = sz[u], ru = sr[u];
      for (std::size_t q = run.own ? u + 1 : run.begin; q < run.end; q += batch) {
        const std::size_t m = std::min(batch, run.end - q);
        T gap[batch];
        for (std::size_t k = 0; k < m; ++k) {
          const T dx = (sx[q + k] + hx) - xu, dy = (sy[q + k] + hy) - yu;
          const T dz = (sz[q + k] + hz) - zu, within = ru + sr[q + k] + reach + skin;
          gap[k] = ((dx * dx + dy * dy) + dz * dz) - within * within;
        }
        std::uint32_t found[batch];
        std::size_t hits = 0;
        for (std::size_t k = 0; k < m; ++k) {
          found[hits] = std::uint32_t(q + k);
          hits += std::size_t(gap[k] < T(0));
        }
        for (std::size_t h = 0; h < hits; ++h)
          hit(u, std::size_t(found[h]));
      }
    }
  }

#if WETDEM_HAS_LANES512
  /// for_near with eight slots per test in AVX-512 registers: the same operations on each lane
  /// (no FMA), so the same hits in the same order. The compiler's own loop takes two slots at a
  /// time (SSE2, the library's baseline). Hits are compressed into a list per sixteen slots
  /// without a branch, and handed on per batch: a call inside the loop would make the compiler
  /// keep the broadcast coordinates in memory (calls clobber every vector register).
  template <class Hit>
  WETDEM_AVX512 void for_near8(std::size_t c, const SlotRun& run, const Vec3<T>& shift,
                               Hit& hit) const {
    constexpr std::size_t batch = 32;
    const double *const sx = slot_x_.data(), *const sy = slot_y_.data();
    const double *const sz = slot_z_.data(), *const sr = slot_r_.data();
    const __m512d hx = _mm512_set1_pd(shift[0]), hy = _mm512_set1_pd(shift[1]);
    const __m512d hz = _mm512_set1_pd(shift[2]);
    const __m512d reach = _mm512_set1_pd(reach_), skin = _mm512_set1_pd(skin_);
    const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    for (std::size_t u = grid_.begin(c); u < grid_.end(c); ++u) {
      const __m512d xu = _mm512_set1_pd(sx[u]), yu = _mm512_set1_pd(sy[u]);
      const __m512d zu = _mm512_set1_pd(sz[u]), ru = _mm512_set1_pd(sr[u]);
      // Slots q .. q + 7 (fewer at the run's end: nothing past it is read) within reach of u.
      auto near8 = [&](std::size_t q) WETDEM_AVX512_LAMBDA {
        const std::size_t m = std::min<std::size_t>(8, run.end - q);
        const __mmask8 live = __mmask8((1u << m) - 1u);
        auto at = [&](const double* a)
                      WETDEM_AVX512_LAMBDA { return _mm512_maskz_loadu_pd(live, a + q); };
        const __m512d dx = _mm512_sub_pd(_mm512_add_pd(at(sx), hx), xu);
        const __m512d dy = _mm512_sub_pd(_mm512_add_pd(at(sy), hy), yu);
        const __m512d dz = _mm512_sub_pd(_mm512_add_pd(at(sz), hz), zu);
        const __m512d within = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(ru, at(sr)), reach), skin);
        const __m512d d2 = _mm512_add_pd(
            _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
        const __m512d gap = _mm512_sub_pd(d2, _mm512_mul_pd(within, within));
        return unsigned(_mm512_mask_cmp_pd_mask(live, gap, _mm512_setzero_pd(), _CMP_LT_OQ));
      };
      for (std::size_t q = run.own ? u + 1 : run.begin; q < run.end; q += batch) {
        std::uint32_t found[batch + 16];
        std::size_t hits = 0;
        for (std::size_t k = q; k < std::min(run.end, q + batch); k += 16) {
          const unsigned near = near8(k) | (k + 8 < run.end ? near8(k + 8) << 8 : 0u);
          const __m512i slots = _mm512_add_epi32(lane, _mm512_set1_epi32(int(k)));
          _mm512_storeu_si512(found + hits, _mm512_maskz_compress_epi32(__mmask16(near), slots));
          hits += std::size_t(__builtin_popcount(near));
        }
        for (std::size_t h = 0; h < hits; ++h)
          hit(u, std::size_t(found[h]));
      }
    }
  }
#endif

  /// Translating domains: an image is the partner moved by image_position(code, 0).
  void pair_cells(const Domain& dom, std::size_t c, const SlotRun& run,
                  std::vector<PairCandidate>& out) const {
    const auto& ord = grid_.order();
    const Vec3<T> shift = dom.image_position(run.code, Vec3<T>::Zero());
    for_near(c, run, shift, [&](std::size_t u, std::size_t q) {
      out.push_back({ord[u], ord[q], run.code});
    });
  }

  /// Rotating domains with a seam: real particles and rotated images of those within one cutoff
  /// of a face are binned together in an open grid; a pair of a real particle and an image is a
  /// pair across the seam. Each such pair shows up from both sides and is kept from the side of
  /// its lower id.
  void find_ghost_candidates(const Particles<T>& p, const Domain& dom, T cutoff, int threads) {
    ext_x_.clear();
    ext_key_.clear();
    ext_src_.clear();
    ext_code_.clear();
    auto push = [&](Index a, ImageCode c) {
      ext_x_.push_back(dom.image_position(c, p.x[a]));
      ext_key_.push_back((std::uint64_t(p.id[a]) << 2) | c);
      ext_src_.push_back(a);
      ext_code_.push_back(c);
    };
    for (Index a = 0; a < p.size(); ++a)
      push(a, Domain::identity);
    if (dom.has_seam())
      for (Index a = 0; a < p.size(); ++a) {
        const bool first = dom.near_first_face(p.x[a], cutoff);
        const bool second = dom.near_second_face(p.x[a], cutoff);
        // Within one cutoff of both faces a particle could meet its own image, or a partner
        // through two turns of the seam: the wedge is too narrow there.
        if (first && second)
          detail::invalid("wedge width at the radius of a particle",
                          dom.angle() * std::hypot(p.x[a][0], p.x[a][1]),
                          ">= 2 interaction cutoffs (2 r_max + reach + skin) everywhere; widen "
                          "the wedge or keep particles further from the axis");
        if (first)
          push(a, ImageCode(2));
        if (second)
          push(a, ImageCode(0));
      }
    grid_.build(ext_x_, ext_key_, cutoff, Box<T>());
    slot_src_.resize(grid_.order().size());
    for (std::size_t u = 0; u < slot_src_.size(); ++u)
      slot_src_[u] = ext_src_[grid_.order()[u]];
    sort_items(ext_x_, p, slot_src_);
    order_.clear();
    for (Index e : grid_.order())
      if (ext_code_[e] == Domain::identity)
        order_.push_back(ext_src_[e]);
    search_cells(threads, [&](std::size_t c, const SlotRun& run, auto& out) {
      pair_ghost_cells(p, c, run, out);
    });
  }

  void pair_ghost_cells(const Particles<T>& p, std::size_t c, const SlotRun& run,
                        std::vector<PairCandidate>& out) const {
    const auto& ord = grid_.order();
    for_near(c, run, Vec3<T>::Zero(), [&](std::size_t u, std::size_t q) {
      const Index e = ord[u], f = ord[q];
      const bool real_e = ext_code_[e] == Domain::identity;
      const bool real_f = ext_code_[f] == Domain::identity;
      const Index a = ext_src_[e], b = ext_src_[f];
      if ((!real_e && !real_f) || a == b)
        return;
      if (real_e && real_f)
        out.push_back({a, b, Domain::identity});
      else if (real_e && p.id[a] < p.id[b])
        out.push_back({a, b, ext_code_[f]});
      else if (real_f && p.id[b] < p.id[a])
        out.push_back({b, a, ext_code_[e]});
    });
  }

  static constexpr std::size_t none_ = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> source_;
  static constexpr std::size_t touch_chunk = 64;
  /// Runs (of touch_chunk runs) at whose end a rotating domain's seam pairs go.
  static constexpr std::size_t seam_run = 8 * touch_chunk;
  T skin_, reach_;
  std::vector<Index> order_;
  std::vector<std::int8_t> turned_, last_turned_;
  std::vector<Vec3<T>> ext_x_;
  std::vector<std::uint64_t> ext_key_;
  std::vector<Index> ext_src_;
  std::vector<ImageCode> ext_code_;
  std::vector<T> slot_x_, slot_y_, slot_z_, slot_r_; ///< sort_items: by grid slot
  std::vector<Index> slot_src_;                      ///< a ghost search's particle per slot
  list_type list_, old_;
  std::vector<std::uint8_t> group_; ///< write_touching_first: each entry's group
  /// A bonded old entry that no candidate matched (kept in the list) and its image now.
  struct Kept {
    std::size_t entry;
    ImageCode image;
  };
  std::vector<Kept> kept_;
  detail::CellGrid<T> grid_;
  std::vector<PairCandidate> candidates_;
  /// A thread's candidates in a threaded search, on a cache line of its own: side by side, the
  /// two vectors' end pointers, moved at every push, shared a line, and the threaded search was
  /// slower than one thread.
  struct alignas(64) Part {
    std::vector<PairCandidate> list;
  };
  std::vector<Part> parts_;
  std::vector<Vec3<T>> reference_;
  std::vector<std::size_t> head_, next_;
  std::vector<char> matched_;
  std::size_t rebuilds_ = 0;
  PairIncidence incidence_;
  bool incidence_valid_ = false;
};

} // namespace wetdem

WETDEM_NO_CONTRACTION_END
