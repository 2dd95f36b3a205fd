#pragma once
/// \file liquid_migration.hpp
/// Liquid migration (paper Sec. II C): liquid lives either in a film on a particle (V_f) or in a
/// bridge on a contact (V_b, the volume of the WillettCapillary state) and moves only when bridges
/// form and rupture.
///   Formation (eq. 4): V_b = min(V_f^i + V_f^j, V_max), each film giving in proportion to what it
///     holds above the trapped volume V_min; empty films make a dry contact (V_b = 0).
///   Rupture (eq. 6): half of V_b goes to each side m in {i, j} and is shared equally over the
///     other wet bridges of m, V_b^mn <- min(V_b^mn + V_b/(2 N_c^m), V_max), the excess going to
///     the film of m; with no other wet bridge the half goes to the film of m. A particle-wall
///     bridge returns all its liquid to the particle.
///   V_max = beta r_p^3 (eq. 5).
/// Total liquid sum(V_f) + sum(V_b) is conserved to round-off.
///
/// Determinism. The events of one step are applied together, not one after another: all ruptures
/// first (each side's half is split over the bridges that still hold liquid after every rupture
/// of the step), then all formations (a particle forming n new bridges in a step offers each of
/// them V_f/n). Results therefore depend on which events happened, not on the order they were
/// found in, so they are the same for any storage order, thread count or list rebuild. Where a
/// bridge fed from both its ends overflows V_max, each end takes back its own share of the excess.
/// The authors' code instead applies events one by one in list order; RuleOrder::sequential does
/// that, in the (deterministic) order of the contact list.

#include <algorithm>
#include <string>
#include <type_traits>
#include <vector>

#include "contact_events.hpp"
#include "contact_model.hpp"
#include "detail/validate.hpp"
#include "neighbor_list.hpp"
#include "particles.hpp"
#include "willett_capillary.hpp"

namespace wetdem {

/// Which other contacts of a particle share the liquid of a ruptured bridge.
enum class RuptureShare : std::uint8_t {
  wet_bridges, ///< bridges holding liquid (V_b > 0): the authors' code, default
  all_contacts ///< every other bonded contact, dry ones included (the paper's N_c^m as written)
};

/// How the events of one step are applied.
enum class RuleOrder : std::uint8_t {
  simultaneous, ///< all ruptures, then all formations, each set at once: default
  sequential    ///< one event after another in contact-list order (the authors' code)
};

/// Where the liquid is.
template <class T> struct LiquidBalance {
  T films = T(0);        ///< in particle films
  T pair_bridges = T(0); ///< in particle-particle bridges
  T wall_bridges = T(0); ///< in particle-wall bridges
  T total() const { return films + pair_bridges + wall_bridges; }
};

/// The policy for scenes without liquid: no state, no work.
struct NoLiquid {
  template <class... A> void migrate(A&&...) {}
  void resize(std::size_t) {}
  void permute(const std::vector<Index>&) {}
};

template <class T = double> class LiquidMigration {
public:
  using scalar = T;
  using Capillary = WillettCapillary<T>;

  struct Params {
    T max_volume = T(40e-12); ///< V_max = beta r_p^3 [m^3]; default beta = 0.03, r_p = 1.1 mm
    T min_volume = T(0);      ///< V_min [m^3] trapped in a film, never given to a bridge
    RuptureShare share = RuptureShare::wet_bridges;
    /// Fraction of each side's half of a ruptured bridge that goes straight to that side's film
    /// instead of to its other bridges (0: the paper's rule).
    T to_film = T(0);
    RuleOrder order = RuleOrder::simultaneous;
  };

  /// V_max from eq. 5: beta r_p^3.
  static T max_volume_for(T beta, T mean_radius) {
    detail::require_positive("beta", beta);
    detail::require_positive("mean_radius", mean_radius);
    return beta * mean_radius * mean_radius * mean_radius;
  }

  LiquidMigration() : LiquidMigration(Params{}) {}
  explicit LiquidMigration(const Params& p) : p_(p) {
    detail::require_positive("max_volume", p.max_volume);
    detail::require_non_negative("min_volume", p.min_volume);
    detail::require_in("to_film", p.to_film, T(0), std::nextafter(T(1), T(2)), "0 <= to_film <= 1");
  }

  const Params& params() const { return p_; }

  /// Film volume per particle [m^3], indexed like the particle store.
  std::vector<T> film;

  void resize(std::size_t n) { film.resize(n, T(0)); }
  void permute(const std::vector<Index>& order) {
    resize(order.size());
    std::vector<T> out(order.size());
    for (std::size_t k = 0; k < order.size(); ++k)
      out[k] = film[order[k]];
    film.swap(out);
  }

  /// Applies the bridge events of one step. `walls` is a Walls<> (or any type with
  /// each_contact_list); events are those recorded by the force evaluation of this step. Steps
  /// with a wet rupture need the pairs of the particles that lost a bridge: this form finds
  /// them by building the list's PairIncidence (O(pairs)); pass one you keep (the next form) to
  /// make migration O(events).
  template <class Model, class WallSet>
  void migrate(const Model& model, const Particles<T>& p,
               PairList<typename Model::state_type>& pairs, WallSet& walls,
               const ContactEvents<T>& pair_events, const ContactEvents<T>& wall_events) {
    auto build = [&]() -> const PairIncidence& {
      own_.build(pairs, p.size());
      return own_;
    };
    migrate(model, p, pairs, build, walls, pair_events, wall_events);
  }
  /// The same with the pairs of each particle given: `rows` is a PairIncidence built from
  /// `pairs` as they are now, or a callable returning a reference to one, called only when the
  /// events hold a rupture (of a wet bridge, with RuleOrder::simultaneous). Simulation passes
  /// [&] { return neighbors.incidence(p.size()); }: NeighborList keeps one per list. The work
  /// is then in proportion to the events and the pairs of the particles they touch, not to the
  /// scene. Rows whose sizes do not fit the list and particles are refused before anything moves.
  template <class Model, class WallSet, class Rows>
  void migrate(const Model& model, const Particles<T>& p,
               PairList<typename Model::state_type>& pairs, Rows&& rows, WallSet& walls,
               const ContactEvents<T>& pair_events, const ContactEvents<T>& wall_events) {
    const PairIncidence* inc = nullptr;
    if (needs_rows(pair_events)) {
      inc = &incidence_of(rows);
      check_rows(*inc, pairs.size(), p.size());
    }
    apply<Model>(model, p, pairs, inc, walls, pair_events, wall_events);
  }

  /// Liquid in films, particle bridges and wall bridges.
  template <class Model, class WallSet>
  LiquidBalance<T> balance(const PairList<typename Model::state_type>& pairs,
                           const WallSet& walls) const {
    LiquidBalance<T> b;
    for (T v : film)
      b.films += v;
    for (std::size_t k = 0; k < pairs.size(); ++k)
      b.pair_bridges += bridge<Model>(pairs.state[k]).volume;
    walls.each_contact_list([&](const auto& list, std::size_t) {
      for (std::size_t k = 0; k < list.size(); ++k)
        b.wall_bridges += bridge<Model>(list.state[k]).volume;
    });
    return b;
  }

  /// Per particle: its share of bridge liquid (half of each particle bridge, all of each wall
  /// bridge); its film is `film`.
  template <class Model, class WallSet>
  std::vector<T> bridge_share(std::size_t n, const PairList<typename Model::state_type>& pairs,
                              const WallSet& walls) const {
    std::vector<T> share(n, T(0));
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const T half = T(0.5) * bridge<Model>(pairs.state[k]).volume;
      share[pairs.i[k]] += half;
      share[pairs.j[k]] += half;
    }
    walls.each_contact_list([&](const auto& list, std::size_t) {
      for (std::size_t k = 0; k < list.size(); ++k)
        share[list.particle[k]] += bridge<Model>(list.state[k]).volume;
    });
    return share;
  }

  /// Eq. 4 for one pair bridge now, from the films as they are (adds to what it holds, up to
  /// V_max). For set-up, e.g. initial condition A.
  template <class B>
  void form(const Capillary& cap, const Particles<T>& p, B& bridge_state, Index a, Index b) {
    if (!Capillary::bonded(bridge_state))
      cap.set_volume(bridge_state, T(0), p.r[a], p.r[b], false);
    fill_pair(cap, p, bridge_state, a, b, available(a), available(b));
  }

private:
  template <class Model, class WallSet>
  void apply(const Model& model, const Particles<T>& p, PairList<typename Model::state_type>& pairs,
             const PairIncidence* rows, WallSet& walls, const ContactEvents<T>& pair_events,
             const ContactEvents<T>& wall_events) {
    static_assert(Model::can_bond, "LiquidMigration needs a bridge law (WillettCapillary)");
    resize(p.size());
    const Capillary& cap = model.template get<Capillary>();
    wall_ruptures<Model>(walls, wall_events);
    if (p_.order == RuleOrder::simultaneous) {
      pair_ruptures_together<Model>(cap, p, pairs, rows, pair_events);
      formations_together<Model>(cap, p, pairs, walls, pair_events, wall_events);
    } else {
      sequential<Model>(cap, p, pairs, rows, walls, pair_events, wall_events);
    }
  }

  /// Particles flagged during one step's migration, listed so that the flags are cleared in
  /// proportion to their number (at the next use, so that an exception leaves nothing stale).
  struct Marks {
    std::vector<std::uint32_t> count; ///< per particle, 0 unless listed
    std::vector<Index> list;          ///< the particles with count > 0, in order of marking
    void start(std::size_t n) {
      if (count.size() != n) {
        count.assign(n, 0);
      } else {
        for (Index m : list)
          count[m] = 0;
      }
      list.clear();
    }
    void add(Index m) {
      if (count[m] == 0)
        list.push_back(m);
      ++count[m];
    }
  };

  template <class Model, class S> static auto& bridge(S& s) {
    return Model::template state_of<Capillary>(s);
  }

  T available(Index i) const { return std::max(film[i] - p_.min_volume, T(0)); }

  /// Wall contact lists in event-slot order, for mapping a wall event to its contact.
  template <class WallSet, class F> static void wall_slot(WallSet& walls, Index slot, F&& fn) {
    Index offset = 0;
    bool done = false;
    walls.each_contact_list([&](auto& list, std::size_t) {
      if (!done && slot < offset + list.size()) {
        fn(list, slot - offset);
        done = true;
      }
      offset += Index(list.size());
    });
  }

  template <class Model, class WallSet>
  void wall_ruptures(WallSet& walls, const ContactEvents<T>& events) {
    for (const auto& e : events)
      if (e.kind == EventKind::ruptured)
        wall_slot(walls, e.contact,
                  [&](auto& list, std::size_t k) { film[list.particle[k]] += e.volume; });
  }

  /// Whether a bonded contact receives liquid from a neighbour's rupture.
  template <class Model> bool receives(const typename Model::state_type& s) const {
    const auto& b = bridge<Model>(s);
    return Capillary::bonded(b) && (p_.share == RuptureShare::all_contacts || b.volume > T(0));
  }

  /// Whether the step's events need the pairs of each particle (receivers()).
  bool needs_rows(const ContactEvents<T>& events) const {
    return std::any_of(events.begin(), events.end(), [&](const auto& e) {
      return e.kind == EventKind::ruptured &&
             (p_.order == RuleOrder::sequential || e.volume > T(0));
    });
  }
  template <class Rows> static const PairIncidence& incidence_of(Rows& rows) {
    if constexpr (std::is_invocable_v<Rows&>) {
      using Result = std::invoke_result_t<Rows&>;
      static_assert(std::is_lvalue_reference_v<Result> &&
                        std::is_same_v<std::decay_t<Result>, PairIncidence>,
                    "rows: a callable must return a reference to a PairIncidence it keeps");
      return rows();
    } else {
      static_assert(std::is_same_v<std::decay_t<Rows>, PairIncidence>,
                    "rows: a PairIncidence or a callable returning a reference to one");
      return rows;
    }
  }
  static void check_rows(const PairIncidence& rows, std::size_t pairs, std::size_t particles) {
    if (rows.start.size() != particles + 1)
      detail::invalid("rows.start.size()", rows.start.size(),
                      ("the particle count + 1 = " + std::to_string(particles + 1) +
                       " (rows built for the current particles)")
                          .c_str());
    if (rows.entry.size() != 2 * pairs)
      detail::invalid("rows.entry.size()", rows.entry.size(),
                      ("twice the pair count = " + std::to_string(2 * pairs) +
                       " (rows built for the current list)")
                          .c_str());
  }

  /// Receiving contacts of every particle that lost a bridge this step (ruptured_.list), each
  /// particle's in list order: adjacent_[first_[m]] .. adjacent_[first_[m] + degree_[m] - 1].
  /// `rows`: the list's incidence, which migrate() fetched for every step with a rupture.
  template <class Model>
  void receivers(const Particles<T>& p, const PairList<typename Model::state_type>& pairs,
                 const PairIncidence* rows) {
    if (ruptured_.list.empty())
      return;
    const PairIncidence& inc = *rows;
    degree_.resize(p.size());
    first_.resize(p.size());
    adjacent_.clear();
    for (Index m : ruptured_.list) {
      first_[m] = adjacent_.size();
      for (std::uint32_t q = inc.start[m]; q < inc.start[m + 1]; ++q)
        if (receives<Model>(pairs.state[inc.entry[q]]))
          adjacent_.push_back(inc.entry[q]);
      degree_[m] = adjacent_.size() - first_[m];
    }
  }

  template <class Model>
  void mark_ruptures(const Particles<T>& p, const PairList<typename Model::state_type>& pairs,
                     const ContactEvents<T>& events) {
    ruptured_.start(p.size());
    for (const auto& e : events)
      if (e.kind == EventKind::ruptured) {
        ruptured_.add(pairs.i[e.contact]);
        ruptured_.add(pairs.j[e.contact]);
      }
  }
  bool marked(Index m) const { return ruptured_.count[m] != 0; }

  template <class Model>
  void pair_ruptures_together(const Capillary& cap, const Particles<T>& p,
                              PairList<typename Model::state_type>& pairs,
                              const PairIncidence* rows, const ContactEvents<T>& events) {
    // Ruptures of empty bridges move nothing; a step without a wet rupture skips all the work.
    if (!needs_rows(events))
      return;
    mark_ruptures<Model>(p, pairs, events);
    receivers<Model>(p, pairs, rows);
    // give_[m]: what each receiving contact of m gets from m's ruptured bridges this step.
    give_.resize(p.size());
    for (Index m : ruptured_.list)
      give_[m] = T(0);
    for (const auto& e : events) {
      if (e.kind != EventKind::ruptured)
        continue;
      for (Index m : {pairs.i[e.contact], pairs.j[e.contact]}) {
        const T half = T(0.5) * e.volume;
        const T direct = p_.to_film * half;
        const std::size_t n = degree_[m];
        if (n == 0) {
          film[m] += half;
        } else {
          film[m] += direct;
          give_[m] += (half - direct) / T(n);
        }
      }
    }
    // Settle every receiving bridge once, in list order (so overflow reaches films in an order
    // independent of storage): the receivers of all marked particles, sorted, each slot once.
    settle_.assign(adjacent_.begin(), adjacent_.end());
    std::sort(settle_.begin(), settle_.end());
    settle_.erase(std::unique(settle_.begin(), settle_.end()), settle_.end());
    for (std::size_t k : settle_) {
      const Index a = pairs.i[k], b = pairs.j[k];
      const T from_a = marked(a) ? give_[a] : T(0), from_b = marked(b) ? give_[b] : T(0);
      if (!(from_a + from_b > T(0)))
        continue;
      auto& s = bridge<Model>(pairs.state[k]);
      const T total = s.volume + from_a + from_b;
      if (total > p_.max_volume) {
        const T excess = total - p_.max_volume;
        const T to_a = excess * (from_a / (from_a + from_b));
        film[a] += to_a;
        film[b] += excess - to_a;
        cap.set_volume(s, p_.max_volume, p.r[a], p.r[b], false);
      } else {
        cap.set_volume(s, total, p.r[a], p.r[b], false);
      }
    }
  }

  template <class Model, class WallSet>
  void formations_together(const Capillary& cap, const Particles<T>& p,
                           PairList<typename Model::state_type>& pairs, WallSet& walls,
                           const ContactEvents<T>& pair_events,
                           const ContactEvents<T>& wall_events) {
    // New bridges between empty films stay dry: a step without a fillable one moves nothing
    // (in a sheared bed most films soon are empty).
    bool fillable = false;
    for (const auto& e : pair_events)
      fillable |= e.kind == EventKind::formed &&
                  (available(pairs.i[e.contact]) > T(0) || available(pairs.j[e.contact]) > T(0));
    for (const auto& e : wall_events)
      if (e.kind == EventKind::formed)
        wall_slot(walls, e.contact, [&](auto& list, std::size_t k) {
          fillable |= available(list.particle[k]) > T(0);
        });
    if (!fillable)
      return;
    formed_.start(p.size());
    for (const auto& e : pair_events)
      if (e.kind == EventKind::formed) {
        formed_.add(pairs.i[e.contact]);
        formed_.add(pairs.j[e.contact]);
      }
    for (const auto& e : wall_events)
      if (e.kind == EventKind::formed)
        wall_slot(walls, e.contact,
                  [&](auto& list, std::size_t k) { formed_.add(list.particle[k]); });
    if (formed_.list.empty())
      return;
    offer_.resize(p.size());
    for (Index m : formed_.list)
      offer_[m] = available(m) / T(formed_.count[m]);
    for (const auto& e : pair_events)
      if (e.kind == EventKind::formed)
        fill_pair(cap, p, bridge<Model>(pairs.state[e.contact]), pairs.i[e.contact],
                  pairs.j[e.contact], offer_[pairs.i[e.contact]], offer_[pairs.j[e.contact]]);
    for (const auto& e : wall_events)
      if (e.kind == EventKind::formed)
        wall_slot(walls, e.contact, [&](auto& list, std::size_t k) {
          const Index a = list.particle[k];
          fill_wall<Model>(cap, p, bridge<Model>(list.state[k]), a, offer_[a]);
        });
  }

  /// Eq. 4 for one pair bridge, with films offering oa and ob.
  template <class B>
  void fill_pair(const Capillary& cap, const Particles<T>& p, B& s, Index a, Index b, T oa, T ob) {
    const T room = std::max(p_.max_volume - s.volume, T(0));
    const T offered = oa + ob;
    if (offered > T(0) && room > T(0)) {
      const T take = std::min(offered, room);
      // Neither film gives more than it offered, and the bridge never ends above V_max: what
      // rounding would put beyond either goes back to film a.
      // available() again: a particle forming several bridges in one step offers each V_f/n,
      // and n rounded shares could otherwise take an ulp more than the film holds.
      const T take_a = std::min({take * (oa / offered), oa, available(a)});
      const T take_b = std::min({take - take_a, ob, available(b)});
      film[a] -= take_a;
      film[b] -= take_b;
      const T filled = s.volume + (take_a + take_b);
      const T kept = std::min(filled, p_.max_volume);
      film[a] += filled - kept;
      cap.set_volume(s, kept, p.r[a], p.r[b], false);
    }
  }

  template <class Model, class B>
  void fill_wall(const Capillary& cap, const Particles<T>& p, B& s, Index a, T oa) {
    const T take = std::min({oa, std::max(p_.max_volume - s.volume, T(0)), available(a)});
    if (take > T(0)) {
      film[a] -= take;
      const T filled = s.volume + take, kept = std::min(filled, p_.max_volume);
      film[a] += filled - kept;
      cap.set_volume(s, kept, p.r[a], T(0), true);
    }
  }

  /// The authors' rule: events one by one in contact-list order (walls after pairs).
  template <class Model, class WallSet>
  void sequential(const Capillary& cap, const Particles<T>& p,
                  PairList<typename Model::state_type>& pairs, const PairIncidence* rows,
                  WallSet& walls, const ContactEvents<T>& pair_events,
                  const ContactEvents<T>& wall_events) {
    mark_ruptures<Model>(p, pairs, pair_events);
    receivers<Model>(p, pairs, rows);
    for (const auto& e : pair_events) {
      const Index a = pairs.i[e.contact], b = pairs.j[e.contact];
      if (e.kind == EventKind::formed) {
        fill_pair(cap, p, bridge<Model>(pairs.state[e.contact]), a, b, available(a), available(b));
        continue;
      }
      for (Index m : {a, b})
        share_one<Model>(cap, p, pairs, m, T(0.5) * e.volume);
    }
    for (const auto& e : wall_events)
      if (e.kind == EventKind::formed)
        wall_slot(walls, e.contact, [&](auto& list, std::size_t k) {
          const Index m = list.particle[k];
          fill_wall<Model>(cap, p, bridge<Model>(list.state[k]), m, available(m));
        });
  }

  template <class Model>
  void share_one(const Capillary& cap, const Particles<T>& p,
                 PairList<typename Model::state_type>& pairs, Index m, T half) {
    const std::size_t begin = first_[m], end = begin + degree_[m];
    std::size_t n = 0;
    for (std::size_t q = begin; q < end; ++q)
      n += receives<Model>(pairs.state[adjacent_[q]]);
    if (n == 0) {
      film[m] += half;
      return;
    }
    const T direct = p_.to_film * half;
    film[m] += direct;
    const T each = (half - direct) / T(n);
    for (std::size_t q = begin; q < end; ++q) {
      const std::size_t k = adjacent_[q];
      auto& s = bridge<Model>(pairs.state[k]);
      if (!receives<Model>(pairs.state[k]))
        continue;
      const T total = s.volume + each;
      const T kept = std::min(total, p_.max_volume);
      film[m] += total - kept;
      cap.set_volume(s, kept, p.r[pairs.i[k]], p.r[pairs.j[k]], false);
    }
  }

  Params p_;
  PairIncidence own_;
  Marks ruptured_, formed_; ///< ends of this step's ruptured and of its new bridges
  std::vector<std::size_t> degree_, first_, adjacent_, settle_;
  std::vector<T> give_, offer_;
};

} // namespace wetdem
