#pragma once
/// \file simulation.hpp
/// The convenience driver: one scene composed from the building blocks, stepped in the fixed
/// order detect -> forces -> (liquid) -> integrate. A user who wants another order, or extra
/// physics between the stages, writes the same dozen lines in their own loop (docs/api.md).

#include <type_traits>

#include "box.hpp"
#include "contact_events.hpp"
#include "contact_model.hpp"
#include "neighbor_list.hpp"
#include "pair_forces.hpp"
#include "particles.hpp"
#include "velocity_verlet.hpp"
#include "walls.hpp"

namespace wetdem {

template <class Model, class Domain = Box<typename Model::scalar>, class... WallTypes>
class Simulation {
public:
  using T = typename Model::scalar;
  using model_type = Model;
  /// Scenes whose laws never bond report no events and pay nothing for them.
  using sink_type = std::conditional_t<Model::can_bond, ContactEvents<T>, NoEvents>;

  struct Params {
    T dt = T(1e-5);                                  ///< time step [s]
    T skin = T(2e-4);                                ///< neighbour-list skin [m]
    Vec3<T> gravity = Vec3<T>(T(0), T(0), T(-9.81)); ///< [m/s^2]
  };

  Simulation(const Model& model, const Params& params, const Domain& domain = Domain())
      : model_(model), params_(params), domain_(domain), neighbors_(params.skin, model.reach()) {
    detail::require_positive("dt", params.dt);
    for (int d = 0; d < 3; ++d)
      detail::require_finite("gravity", params.gravity[d]);
  }

  Particles<T>& particles() { return particles_; }
  const Particles<T>& particles() const { return particles_; }
  const Model& model() const { return model_; }
  const Domain& domain() const { return domain_; }
  NeighborList<Model, Domain>& neighbors() { return neighbors_; }
  const NeighborList<Model, Domain>& neighbors() const { return neighbors_; }
  Walls<Model, WallTypes...>& walls() { return walls_; }
  const Walls<Model, WallTypes...>& walls() const { return walls_; }
  const sink_type& pair_events() const { return pair_events_; }
  const sink_type& wall_events() const { return wall_events_; }
  const Params& params() const { return params_; }
  T time() const { return time_; }
  std::uint64_t steps() const { return steps_; }

  /// Advances one time step.
  void step() {
    if (!primed_)
      compute_forces(true);
    VelocityVerlet<T>::first_half(particles_, params_.dt);
    walls_.move(params_.dt);
    compute_forces(false);
    VelocityVerlet<T>::second_half(particles_, params_.dt);
    time_ += params_.dt;
    ++steps_;
  }

  void run(std::uint64_t n) {
    for (std::uint64_t k = 0; k < n; ++k)
      step();
  }

  /// Forces the next step to rebuild lists and recompute forces (after the user edits particles).
  void invalidate() { primed_ = false; }

private:
  void compute_forces(bool force_rebuild) {
    if (force_rebuild || neighbors_.needs_rebuild(particles_, walls_.travel())) {
      neighbors_.rebuild(particles_, domain_);
      walls_.rebuild(particles_, neighbors_.order(), params_.skin + model_.reach());
    }
    particles_.reset_forces(params_.gravity);
    pair_events_.clear();
    wall_events_.clear();
    evaluate_pairs(model_, particles_, neighbors_.pairs(), domain_, params_.dt, pair_events_);
    walls_.evaluate(model_, particles_, params_.dt, wall_events_);
    primed_ = true;
  }

  Model model_;
  Params params_;
  Domain domain_;
  Particles<T> particles_;
  NeighborList<Model, Domain> neighbors_;
  Walls<Model, WallTypes...> walls_;
  sink_type pair_events_, wall_events_;
  T time_ = T(0);
  std::uint64_t steps_ = 0;
  bool primed_ = false;
};

} // namespace wetdem
