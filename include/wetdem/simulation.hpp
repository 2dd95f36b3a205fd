#pragma once
/// \file simulation.hpp
/// The convenience driver: one scene composed from the building blocks, stepped in the fixed
/// order detect -> forces -> liquid migration -> integrate. A user who wants another order, or
/// extra physics between the stages, writes the same dozen lines in their own loop (docs/api.md).

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>

#include "box.hpp"
#include "contact_events.hpp"
#include "contact_model.hpp"
#include "liquid_migration.hpp"
#include "neighbor_list.hpp"
#include "pair_forces.hpp"
#include "particles.hpp"
#include "velocity_verlet.hpp"
#include "walls.hpp"

namespace wetdem {

/// The wall types of a scene, e.g. WallTypes<PlaneWall<>>.
template <class... Ws> struct WallTypes {};

namespace detail {
template <class Model, class List> struct walls_for;
template <class Model, class... Ws> struct walls_for<Model, WallTypes<Ws...>> {
  using type = Walls<Model, Ws...>;
};
} // namespace detail

/// Simulation<Model, Domain, WallTypes<...>, Liquid>: Model a ContactModel, Domain a Box (or
/// another domain), the wall types of the scene, and a liquid policy (NoLiquid or
/// LiquidMigration<>).
template <class Model, class Domain = Box<typename Model::scalar>, class WallList = WallTypes<>,
          class Liquid = NoLiquid>
class Simulation {
public:
  using T = typename Model::scalar;
  using model_type = Model;
  using walls_type = typename detail::walls_for<Model, WallList>::type;
  /// Scenes whose laws never bond report no events and pay nothing for them.
  using sink_type = std::conditional_t<Model::can_bond, ContactEvents<T>, NoEvents>;
  static_assert(std::is_same_v<Liquid, NoLiquid> || Model::can_bond,
                "liquid migration needs a bridge law (WillettCapillary) in the model");

  struct Params {
    T dt = T(1e-5);                                  ///< time step [s]
    T skin = T(2e-4);                                ///< neighbour-list skin [m]
    Vec3<T> gravity = Vec3<T>(T(0), T(0), T(-9.81)); ///< [m/s^2]
    /// Threads (OpenMP) for the pair forces, the cell search, the integrator and the force
    /// reset. Results are bitwise the same for any count; without OpenMP it is ignored.
    int threads = 1;
    /// Sorts particle storage into the cell order of the contact search at every `sort_every`-th
    /// list rebuild (0: never), so that neighbours sit close in memory. Results do not change
    /// (docs/api.md, Sec. 11), but storage indices do: address particles by id across steps.
    int sort_every = 0;
  };

  Simulation(const Model& model, const Params& params, const Domain& domain = Domain(),
             const Liquid& liquid = Liquid())
      : model_(model), wall_model_(model), params_(params), domain_(domain), liquid_(liquid),
        neighbors_(params.skin, model.reach()) {
    detail::require_positive("dt", params.dt);
    if (params.threads < 1)
      detail::invalid("threads", params.threads, ">= 1");
    if (params.sort_every < 0)
      detail::invalid("sort_every", params.sort_every, ">= 0 (0: never sort)");
    for (int d = 0; d < 3; ++d)
      detail::require_finite("gravity", params.gravity[d]);
    if constexpr (!std::is_same_v<Liquid, NoLiquid>) {
      // With migration, bridges get their liquid from films; a fixed formation volume would
      // create liquid from nothing.
      const T v0 = model.template get<WillettCapillary<T>>().params().formation_volume;
      if (v0 != T(0))
        detail::invalid("formation_volume", v0, "0 when a liquid-migration policy fills bridges");
    }
  }

  Particles<T>& particles() { return particles_; }
  const Particles<T>& particles() const { return particles_; }
  const Model& model() const { return model_; }
  /// The model of particle-wall contacts: the particle model unless set otherwise (walls often
  /// differ from the particles, e.g. in friction). Same laws, other parameters.
  const Model& wall_model() const { return wall_model_; }
  void set_wall_model(const Model& m) { wall_model_ = m; }
  const Domain& domain() const { return domain_; }
  Liquid& liquid() { return liquid_; }
  const Liquid& liquid() const { return liquid_; }
  NeighborList<Model, Domain>& neighbors() { return neighbors_; }
  const NeighborList<Model, Domain>& neighbors() const { return neighbors_; }
  walls_type& walls() { return walls_; }
  const walls_type& walls() const { return walls_; }
  const sink_type& pair_events() const { return pair_events_; }
  const sink_type& wall_events() const { return wall_events_; }
  const Params& params() const { return params_; }
  T time() const { return time_; }
  std::uint64_t steps() const { return steps_; }
  /// Whether the forces in the particle store belong to the current positions (so the next step
  /// does not evaluate them first).
  bool primed() const { return primed_; }
  /// Restores the clock of a saved run (for checkpoints).
  void restore_clock(T time, std::uint64_t steps, bool primed) {
    time_ = time;
    steps_ = steps;
    primed_ = primed;
  }

  /// Advances one time step. The first step (and the first after invalidate()) first evaluates
  /// the forces at the current positions, with dt = 0 for contact history, since velocity Verlet
  /// needs the forces at the start of the step.
  void step() {
    pair_events_.clear();
    wall_events_.clear();
    if (!primed_) {
      check_time_step();
      particles_.reset_forces(params_.gravity, params_.threads, Model::rotation);
      compute_forces(true, T(0));
    }
    // Walls move first (they do not depend on the particles): the skin check then knows their
    // travel, and runs with the force reset in the integrator's pass, chunk by chunk (fused:
    // one sweep instead of three). Unless the lists are known to be stale already, that pass
    // runs in the pair kernel's parallel region, on each thread's range (one region instead of
    // two); where it finds them stale, the kernel stops and the lists are rebuilt first.
    walls_.move(params_.dt);
    TravelCheck<T> travel = neighbors_.travel_check(particles_, walls_.travel());
    auto reset = [&](std::size_t begin, std::size_t end) {
      travel(begin, end);
      particles_.reset_forces(params_.gravity, begin, end, Model::rotation);
    };
    bool held = false; // whether the lists hold after the drift (then the forces are done)
    if (travel.rebuild())
      VelocityVerlet<T>::first_half(particles_, params_.dt, params_.threads, Model::rotation,
                                    reset);
    else
      held = compute_forces(false, params_.dt, true, [&](std::size_t begin, std::size_t end, int) {
        VelocityVerlet<T>::first_half(particles_, params_.dt, begin, end, Model::rotation, reset);
        return !travel.rebuild();
      });
    if (!held)
      rebuild_forces();
    time_ += params_.dt;
    ++steps_;
  }

  void run(std::uint64_t n) {
    for (std::uint64_t k = 0; k < n; ++k)
      step();
  }

  /// Largest stable dt for the current particles: the contact law's limit for a pair of the two
  /// lightest free particles (m_eff = m_min / 2; m_min for a lone free particle) and the wall
  /// law's for the lightest against a wall (m_eff = m_min); infinite without free particles.
  T critical_time_step() const {
    T m_min = std::numeric_limits<T>::infinity();
    std::size_t free = 0;
    for (std::size_t k = 0; k < particles_.size(); ++k)
      if (particles_.inv_m[k] > T(0)) {
        m_min = std::min(m_min, particles_.m[k]);
        ++free;
      }
    if (!std::isfinite(m_min))
      return m_min;
    // A lone free particle meets only walls and fixed or kinematic particles (m_eff = m).
    const T pair_mass = free > 1 ? T(0.5) * m_min : m_min;
    return std::min(model_.critical_time_step(pair_mass), wall_model_.critical_time_step(m_min));
  }

  /// Makes the next step rebuild lists and recompute forces first (after the user edits
  /// particles, or sets liquid up).
  void invalidate() { primed_ = false; }

  /// Rebuilds the contact lists now (e.g. before setting up initial liquid on them).
  void detect() {
    neighbors_.rebuild(particles_, domain_, params_.threads);
    const T reach = params_.skin + model_.reach();
    if constexpr (detail::rotating_domain<Domain>::value) {
      const auto& turned = neighbors_.turned();
      walls_.rebuild(particles_, neighbors_.order(), reach, [&](Index a, auto& s) {
        if (!turned.empty() && turned[a] != 0)
          Model::rotate(s, domain_.rotation(turned[a]));
      });
    } else {
      walls_.rebuild(particles_, neighbors_.order(), reach);
    }
    liquid_.resize(particles_.size());
    if (params_.sort_every > 0 && neighbors_.rebuilds() % std::size_t(params_.sort_every) == 0)
      reorder(neighbors_.order());
  }

  /// Reorders particle storage (slot k takes old slot order[k]), carrying contact history and
  /// liquid along. Results do not change: contact order depends on ids and positions only.
  /// (By value: the order may be the neighbour list's own, which the permutation rewrites.)
  void reorder(std::vector<Index> order) {
    particles_.permute(order);
    neighbors_.permute(order);
    walls_.permute(order);
    liquid_.permute(order);
  }

private:
  /// Refuses a time step at or above the stability limit, before anything moves.
  void check_time_step() const {
    const T limit = critical_time_step();
    if (params_.dt >= limit) {
      std::ostringstream range;
      range.precision(6);
      range << "< " << limit << " s, the stability limit of velocity Verlet for the stiffest "
            << "contact (the two lightest particles); aim for limit / 10 or less";
      detail::invalid("dt", params_.dt, range.str().c_str());
    }
  }

  /// The step's forces and kick after a rebuild.
  void rebuild_forces() {
    // Slots of events recorded before a rebuild would point at the wrong contacts.
    pair_events_.clear();
    wall_events_.clear();
    compute_forces(true, params_.dt, true);
  }

  /// Forces at the current positions, added to the reset ones (gravity); events are appended to
  /// this step's lists and handed to the liquid policy. With `kick`, the step's second half too:
  /// each thread evaluates its range's wall contacts as soon as its pairs are evaluated (timed
  /// with them, so the balance gives it fewer pairs), and adds their forces and kicks the range
  /// as soon as its pair forces are final, inside the pair kernel's parallel region (walls and
  /// kick took two more regions after it, and the walls ran on one thread). The liquid policy,
  /// which reads the events and changes only liquid, follows. With a `first` (see
  /// evaluate_pairs), false where it found the lists stale: nothing else happened then.
  template <class First = detail::NoFirst>
  bool compute_forces(bool rebuild, T dt, bool kick = false, const First& first = First{}) {
    if (rebuild)
      detect();
    const std::size_t pair_seen = pair_events_.size(), wall_seen = wall_events_.size();
    walls_.prepare_ranges();
    wall_sinks_.resize(std::size_t(detail::usable_threads(params_.threads)));
    for (sink_type& s : wall_sinks_)
      s.clear();
    const bool evaluated = evaluate_pairs(
        model_, particles_, neighbors_, domain_, dt, pair_events_, pair_buffers_, params_.threads,
        first,
        [&](std::size_t begin, std::size_t end, int t) {
          walls_.evaluate_parts(wall_model_, particles_, dt, wall_sinks_[std::size_t(t)], begin,
                                end);
        },
        [&](std::size_t begin, std::size_t end, int, const auto& settled) {
          walls_.apply_parts(particles_, begin, end);
          if (kick) {
            settled(); // other threads may still read these velocities
            VelocityVerlet<T>::second_half(particles_, params_.dt, begin, end, Model::rotation);
          }
        });
    if (!evaluated)
      return false;
    // The walls' loads are summed when asked for (Walls::prepare_ranges explains why).
    wall_events_.merge(wall_sinks_);
    if (pair_events_.size() > pair_seen || wall_events_.size() > wall_seen) {
#ifndef NDEBUG
      const T before = liquid_total() + ruptured_volume(pair_seen, wall_seen);
#endif
      migrate_new(pair_seen, wall_seen);
#ifndef NDEBUG
      // Debug builds check that migration conserved liquid; Release builds skip the O(N) sums.
      const T after = liquid_total();
      WETDEM_ASSERT(std::abs(after - before) <=
                    T(1000) * std::numeric_limits<T>::epsilon() *
                        std::max(std::abs(before), std::numeric_limits<T>::min()));
#endif
    }
    primed_ = true;
    return true;
  }

  T liquid_total() const {
    if constexpr (std::is_same_v<Liquid, NoLiquid>) {
      return T(0);
    } else {
      return liquid_.template balance<Model>(neighbors_.pairs(), walls_).total();
    }
  }
  T ruptured_volume(std::size_t pair_seen, std::size_t wall_seen) const {
    T v = T(0);
    if constexpr (!std::is_same_v<Liquid, NoLiquid>) {
      for (std::size_t k = pair_seen; k < pair_events_.size(); ++k)
        if (pair_events_.events()[k].kind == EventKind::ruptured)
          v += pair_events_.events()[k].volume;
      for (std::size_t k = wall_seen; k < wall_events_.size(); ++k)
        if (wall_events_.events()[k].kind == EventKind::ruptured)
          v += wall_events_.events()[k].volume;
    }
    return v;
  }

  void migrate_new(std::size_t pair_seen, std::size_t wall_seen) {
    if constexpr (!std::is_same_v<Liquid, NoLiquid>) {
      auto rows = [this]() -> const PairIncidence& {
        return neighbors_.incidence(particles_.size());
      };
      if (pair_seen == 0 && wall_seen == 0) {
        liquid_.migrate(model_, particles_, neighbors_.pairs(), rows, walls_, pair_events_,
                        wall_events_);
      } else {
        ContactEvents<T> pe = pair_events_.since(pair_seen), we = wall_events_.since(wall_seen);
        liquid_.migrate(model_, particles_, neighbors_.pairs(), rows, walls_, pe, we);
      }
    } else {
      (void)pair_seen;
      (void)wall_seen;
    }
  }

  Model model_, wall_model_;
  Params params_;
  Domain domain_;
  Liquid liquid_;
  Particles<T> particles_;
  NeighborList<Model, Domain> neighbors_;
  walls_type walls_;
  sink_type pair_events_, wall_events_;
  std::vector<sink_type> wall_sinks_; ///< per thread, merged into wall_events_ in slot order
  PairForceBuffers<T, sink_type> pair_buffers_;
  T time_ = T(0);
  std::uint64_t steps_ = 0;
  bool primed_ = false;
};

} // namespace wetdem
