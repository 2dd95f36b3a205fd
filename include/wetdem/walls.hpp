#pragma once
/// \file walls.hpp
/// Boundary walls of several types, each with its own contact list, evaluated with the same
/// contact model as particle pairs. One list per wall type means no per-contact dispatch.
/// Wall contacts carry history (friction springs, bridges) across rebuilds exactly as pairs do,
/// and bonded particle-wall bridges stay listed until they rupture.

#include <array>
#include <limits>
#include <tuple>
#include <vector>

#include "config.hpp"
#include "contact.hpp"
#include "contact_model.hpp"
#include "detail/state_store.hpp"
#include "particles.hpp"
#include "plane_wall.hpp"

namespace wetdem {

namespace detail {
template <class W, class = void> struct has_near : std::false_type {};
template <class W>
struct has_near<W, std::void_t<decltype(std::declval<const W&>().near(
                       std::declval<const Vec3<typename W::scalar>&>(), typename W::scalar(),
                       typename W::scalar()))>> : std::true_type {};
} // namespace detail

/// Contacts of particles with the walls of one type.
template <class State> struct WallContactList {
  std::vector<Index> particle;     ///< storage index of the particle
  std::vector<std::uint32_t> wall; ///< index of the wall within its type
  detail::StateStore<State> state;

  std::size_t size() const { return particle.size(); }
  void clear() {
    particle.clear();
    wall.clear();
    state.clear();
  }
  void push(Index p, std::uint32_t w, const State& s) {
    particle.push_back(p);
    wall.push_back(w);
    state.push_back(s);
  }
  void swap(WallContactList& o) {
    particle.swap(o.particle);
    wall.swap(o.wall);
    state.swap(o.state);
  }
};

/// Net force and torque (about the origin) that particles exert on one wall during a step.
template <class T> struct WallLoad {
  Vec3<T> force = Vec3<T>::Zero();
  Vec3<T> torque = Vec3<T>::Zero();
};

template <class Model, class... WallTypes> class Walls {
public:
  using T = typename Model::scalar;
  using state_type = typename Model::state_type;
  using list_type = WallContactList<state_type>;
  static constexpr std::size_t types = sizeof...(WallTypes);
  template <class W>
  static constexpr std::size_t type_index = detail::index_of<W, WallTypes...>::value;

  /// Adds a wall; returns its index within its type.
  template <class W> std::size_t add(const W& wall) {
    auto& v = std::get<type_index<W>>(walls_);
    v.push_back(wall);
    loads_[type_index<W>].push_back({});
    return v.size() - 1;
  }
  template <class W> std::vector<W>& of_type() { return std::get<type_index<W>>(walls_); }
  template <class W> const std::vector<W>& of_type() const {
    return std::get<type_index<W>>(walls_);
  }
  template <class W> list_type& contacts() { return lists_[type_index<W>]; }
  template <class W> const list_type& contacts() const { return lists_[type_index<W>]; }
  /// Loads of the walls of type W during the last evaluation. After an evaluation in pieces
  /// (prepare_ranges) the first call sums them (sum_loads): not from several threads at once.
  template <class W> const std::vector<WallLoad<T>>& loads() const {
    settle_loads();
    return loads_[type_index<W>];
  }
  std::size_t contact_count() const {
    std::size_t n = 0;
    for (const auto& l : lists_)
      n += l.size();
    return n;
  }

  /// Calls fn(list, wall_count) for the contact list of each wall type, in type order; event
  /// slots of wall contacts number these lists one after another.
  template <class F> void each_contact_list(F&& fn) {
    for_each_type([&](auto& walls, auto& list, auto) { fn(list, walls.size()); });
  }
  template <class F> void each_contact_list(F&& fn) const {
    const_cast<Walls*>(this)->each_contact_list(
        [&](const list_type& l, std::size_t n) { fn(l, n); });
  }

  /// How far any wall surface has moved along its normal since the last rebuild.
  T travel() const { return travel_; }
  void set_travel(T t) { travel_ = t; }

  /// Calls fn(walls, contact list, loads) for each wall type in order (for checkpoints and
  /// output): the vector of walls of that type, their contacts and their last loads.
  template <class F> void each_type(F&& fn) {
    settle_loads();
    for_each_type(
        [&](auto& walls, auto& list, auto K) { fn(walls, list, loads_[decltype(K)::value]); });
  }
  template <class F> void each_type(F&& fn) const {
    const_cast<Walls*>(this)->each_type(
        [&](const auto& walls, const auto& list, const auto& loads) { fn(walls, list, loads); });
  }

  void move(T dt) {
    T fastest = T(0);
    for_each_type([&](auto& walls, auto&, auto) {
      for (auto& w : walls) {
        w.move(dt);
        fastest = std::max(fastest, w.normal_speed());
      }
    });
    travel_ += fastest * dt;
  }

  /// Rebuilds all wall lists, visiting particles in `order` (the neighbour list's traversal
  /// order) so that contacts are listed independently of storage order. `skin` is the whole
  /// distance beyond touching to cover (list skin plus law reach).
  void rebuild(const Particles<T>& p, const std::vector<Index>& order, T skin) {
    rebuild(p, order, skin, [](Index, state_type&) {});
  }

  /// As above; `turn(a, state)` is applied to the carried history of particle a's contacts
  /// (after a rotating domain turned particles, see NeighborList::turned()).
  template <class Turn>
  void rebuild(const Particles<T>& p, const std::vector<Index>& order, T skin, Turn&& turn) {
    settle_loads(); // the parts belong to the lists about to be replaced
    for_each_type(
        [&](auto& walls, auto& list, auto) { rebuild_type(p, order, skin, walls, list, turn); });
    travel_ = T(0);
  }

  /// Evaluates the model on all wall contacts, adding forces to particles and loads to walls.
  /// Event slots number the contacts of all wall types one after another.
  template <class Sink> void evaluate(const Model& model, Particles<T>& p, T dt, Sink& sink) {
    prepare_ranges();
    evaluate_parts(model, p, dt, sink, 0, p.size());
    apply_parts(p, 0, p.size());
    sum_loads();
  }

  /// evaluate() in pieces, for a parallel region: prepare_ranges() on one thread; then, for
  /// disjoint ranges of particles that together cover them all, evaluate_parts and later
  /// apply_parts on each, at once on several threads (each with a sink of its own; each range's
  /// events come in slot order). The loads are summed from the parts when first asked for
  /// (loads(), each_type(), or sum_loads() on one thread), and before a rebuild replaces the
  /// lists: a thread that sums them every step reads every other thread's parts, whose lines
  /// that thread must then fetch back before it writes them in the next step (the split-bottom
  /// demo's second thread took 23 us instead of 12 for its wall contacts).
  /// evaluate_parts reads positions, velocities and spins and writes only the contacts' history
  /// and their parts (force, torque): it may run while the pair forces are still being summed.
  /// apply_parts adds the parts to the particles' forces and torques. Forces, torques and loads
  /// are bitwise evaluate()'s: each particle's wall forces are added in list order (its contacts
  /// are only in its range's calls), and each wall's load is summed in list order by sum_loads.
  /// (A range left out would leave its contacts' parts from an earlier call in the loads.)
  void prepare_ranges() {
    for (std::size_t k = 0; k < types; ++k)
      parts_[k].resize(lists_[k].size());
    loads_pending_ = true;
  }
  /// The contacts of particles [begin, end) (after prepare_ranges).
  template <class Sink>
  void evaluate_parts(const Model& model, const Particles<T>& p, T dt, Sink& sink,
                      std::size_t begin, std::size_t end) {
    Index offset = 0;
    for_each_type([&](auto& walls, auto& list, auto K) {
      WETDEM_ASSERT(parts_[decltype(K)::value].size() == list.size()); // prepare_ranges first
      evaluate_type(model, p, dt, sink, offset, walls, list, parts_[decltype(K)::value], begin,
                    end);
      offset += Index(list.size());
    });
  }
  /// Adds the parts of the contacts of particles [begin, end) (after their evaluate_parts) to
  /// the particles' forces and torques, in list order.
  void apply_parts(Particles<T>& p, std::size_t begin, std::size_t end) const {
    for (std::size_t k = 0; k < types; ++k)
      for (std::size_t c = 0; c < lists_[k].size(); ++c) {
        const Index a = lists_[k].particle[c];
        if (a < begin || a >= end || !parts_[k][c].acts)
          continue;
        p.f[a] += parts_[k][c].force;
        if constexpr (Model::has_tangential)
          p.torque[a] += parts_[k][c].spin;
      }
  }
  /// Each wall's load from its contacts' parts, in list order (after every range).
  void sum_loads() const {
    loads_pending_ = false;
    for (std::size_t k = 0; k < types; ++k) {
      for (auto& l : loads_[k])
        l = WallLoad<T>{};
      WETDEM_ASSERT(parts_[k].size() == lists_[k].size());
      for (std::size_t c = 0; c < lists_[k].size(); ++c)
        if (parts_[k][c].acts) {
          WallLoad<T>& load = loads_[k][lists_[k].wall[c]];
          load.force -= parts_[k][c].force;
          load.torque -= parts_[k][c].torque;
        }
    }
  }

  /// Follows a storage permutation of the particles (slot k now holds old slot order[k]).
  void permute(const std::vector<Index>& order) {
    std::vector<Index> where(order.size());
    for (std::size_t k = 0; k < order.size(); ++k)
      where[order[k]] = Index(k);
    for (auto& l : lists_)
      for (auto& q : l.particle)
        q = where[q];
  }

private:
  void settle_loads() const {
    if (loads_pending_)
      sum_loads();
  }
  template <class F, std::size_t... K> void for_each_impl(F&& fn, std::index_sequence<K...>) {
    (fn(std::get<K>(walls_), lists_[K], std::integral_constant<std::size_t, K>{}), ...);
  }
  template <class F> void for_each_type(F&& fn) {
    for_each_impl(fn, std::index_sequence_for<WallTypes...>{});
  }

  template <class WV, class Turn>
  void rebuild_type(const Particles<T>& p, const std::vector<Index>& order, T skin, WV& walls,
                    list_type& list, Turn& turn) {
    list_type old;
    old.swap(list);
    index_old(old, p.size());
    WallPoint<T> wp;
    for (Index a : order)
      for (std::uint32_t w = 0; w < walls.size(); ++w)
        if (near(walls[w], p.x[a], p.r[a], skin, wp))
          list.push(a, w, carried(old, a, w, turn));
    if constexpr (!Model::stateless)
      for (std::size_t k = 0; k < old.size(); ++k)
        if (!matched_[k] && Model::bonded(old.state[k])) {
          state_type s = old.state[k];
          turn(old.particle[k], s);
          list.push(old.particle[k], old.wall[k], s);
        }
  }

  void index_old(const list_type& old, std::size_t n) {
    if constexpr (!Model::stateless) {
      head_.assign(n, none);
      next_.resize(old.size());
      matched_.assign(old.size(), 0);
      for (std::size_t k = old.size(); k-- > 0;) {
        next_[k] = head_[old.particle[k]];
        head_[old.particle[k]] = k;
      }
    }
  }

  template <class Turn>
  state_type carried(const list_type& old, Index a, std::uint32_t w, Turn& turn) {
    state_type s{};
    if constexpr (!Model::stateless) {
      for (std::size_t k = head_[a]; k != none; k = next_[k])
        if (old.wall[k] == w) {
          matched_[k] = 1;
          s = old.state[k];
          turn(a, s);
          break;
        }
    }
    return s;
  }

  /// A contact's force on its particle, its torque about the origin (for the load) and its
  /// torque about the particle's centre.
  struct Part {
    Vec3<T> force = Vec3<T>::Zero(), torque = Vec3<T>::Zero(), spin = Vec3<T>::Zero();
    bool acts = false;
  };

  template <class Sink, class WV>
  void evaluate_type(const Model& model, const Particles<T>& p, T dt, Sink& sink, Index offset,
                     const WV& walls, list_type& list, std::vector<Part>& parts, std::size_t begin,
                     std::size_t end) {
    WallPoint<T> wp;
    for (std::size_t k = 0; k < list.size(); ++k) {
      const Index a = list.particle[k];
      if (a < begin || a >= end)
        continue;
      parts[k].acts = false;
      auto& s = list.state[k];
      if (!walls[list.wall[k]].locate(p.x[a], p.r[a], infinity, wp)) {
        // The particle left the wall's side: any bond ends here, as at an infinite gap.
        if (Model::bonded(s))
          lost_contact(model, p, a, dt, s, sink, offset + k);
        Model::release(s);
        continue;
      }
      const T overlap = p.r[a] - wp.distance;
      if (overlap <= -model.reach() && !Model::bonded(s)) {
        Model::release(s);
        continue;
      }
      const Contact<T> c = wall_contact(p, a, wp, overlap, dt);
      ContactForce<T> f;
      EventRecorder<Sink> rec{sink, Index(offset + k)};
      model.evaluate(c, s, f, rec);
      const Vec3<T> F = f.tangential - f.normal * c.n;
      const Vec3<T> point = p.x[a] + wp.distance * c.n;
      parts[k].force = F;
      parts[k].torque = point.cross(F);
      if constexpr (Model::has_tangential)
        parts[k].spin = wp.distance * c.n.cross(f.tangential);
      parts[k].acts = true;
    }
  }

  template <class W>
  static bool near(const W& wall, const Vec3<T>& x, T r, T reach, WallPoint<T>& wp) {
    if constexpr (detail::has_near<W>::value)
      return wall.near(x, r, reach);
    else
      return wall.locate(x, r, reach, wp);
  }

  template <class Sink>
  static void lost_contact(const Model& model, const Particles<T>& p, Index a, T dt, state_type& s,
                           Sink& sink, std::size_t slot) {
    WallPoint<T> far{Vec3<T>(T(0), T(0), T(1)), infinity, Vec3<T>::Zero()};
    Contact<T> c = wall_contact(p, a, far, -infinity, dt);
    c.vrel.setZero();
    c.vn = T(0);
    ContactForce<T> f;
    EventRecorder<Sink> rec{sink, Index(slot)};
    model.evaluate(c, s, f, rec);
  }

  /// The contact point lies on the wall surface, at lever arm `distance` from the centre.
  static Contact<T> wall_contact(const Particles<T>& p, Index a, const WallPoint<T>& wp, T overlap,
                                 T dt) {
    Contact<T> c;
    c.n = wp.n;
    c.overlap = overlap;
    c.vrel = p.v[a] + wp.distance * p.w[a].cross(c.n) - wp.velocity;
    c.vn = c.vrel.dot(c.n);
    c.r_i = p.r[a];
    c.r_j = infinity;
    c.dt = dt;
    c.wall = true;
    return c;
  }

  static constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  static constexpr T infinity = std::numeric_limits<T>::infinity();

  std::tuple<std::vector<WallTypes>...> walls_;
  std::array<list_type, types> lists_;
  /// Summed from parts_ when asked for (settle_loads), hence mutable.
  mutable std::array<std::vector<WallLoad<T>>, types> loads_;
  std::array<std::vector<Part>, types> parts_; ///< per contact, for sum_loads
  mutable bool loads_pending_ = false;         ///< parts_ hold an evaluation loads_ do not yet
  T travel_ = T(0);
  std::vector<std::size_t> head_, next_;
  std::vector<char> matched_;
};

} // namespace wetdem
