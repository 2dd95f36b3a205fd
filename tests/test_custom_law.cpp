// A user adds a force by writing one struct: here a lubrication force, which also acts across
// small gaps (it declares reach()), composed with the library's laws.

#include "catch_compat.hpp"

#include <cmath>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

/// Reynolds lubrication between spheres: F = 6 pi eta R*^2 v_n / h, R* = r_i r_j / (r_i + r_j),
/// acting for gaps h below `cutoff`, with h floored at `min_gap` (surface roughness).
struct Lubrication {
  using scalar = double;
  using state_type = NoState;
  double viscosity = 1e-3, cutoff = 0.2e-3, min_gap = 1e-6;

  double reach() const { return cutoff; }

  double force(const Contact<double>& c) const {
    const double rstar = c.r_i * c.r_j / (c.r_i + c.r_j);
    const double h = std::max(c.gap(), min_gap);
    return 6 * pi<double> * viscosity * rstar * rstar * c.vn / h;
  }
  template <class Rec>
  void touching(const Contact<double>& c, state_type&, ContactForce<double>& f, Rec&) const {
    f.normal += force(c);
  }
  template <class Rec>
  void apart(const Contact<double>& c, state_type&, ContactForce<double>& f, Rec&) const {
    if (c.gap() < cutoff)
      f.normal += force(c);
  }
};

using Model = ContactModel<LinearViscoelastic<>, Lubrication>;

} // namespace

TEST_CASE("a user-written lubrication law acts across a gap with the analytic force",
          "[custom_law]") {
  static_assert(Model::has_reach && Model::stateless);
  const Model model;
  REQUIRE(model.reach() == 0.2e-3);

  Particles<> p;
  const double r1 = 1e-3, r2 = 1.5e-3, gap = 0.1e-3, v = 0.02;
  p.add({0, 0, 0}, r1, 2000, Motion::free, {v, 0, 0});
  p.add({r1 + r2 + gap, 0, 0}, r2, 2000);
  // A skin much smaller than the gap: the pair is listed only because the law's reach covers it.
  NeighborList<Model> list(1e-6, model.reach());
  const Box<> box;
  list.rebuild(p, box);
  REQUIRE(list.pairs().size() == 1);

  p.reset_forces(Vec3<double>::Zero());
  NoEvents none;
  evaluate_pairs(model, p, list.pairs(), box, 1e-5, none);
  const double rstar = r1 * r2 / (r1 + r2);
  const double expected = 6 * pi<double> * 1e-3 * rstar * rstar * v / gap;
  CHECK(p.f[0][0] == Approx(-expected).epsilon(1e-12)); // resists the approach
  CHECK(p.f[1][0] == Approx(expected).epsilon(1e-12));
  CHECK(p.f[0][1] == 0.0);

  // Beyond the reach nothing acts.
  p.x[1][0] = r1 + r2 + 0.3e-3;
  list.rebuild(p, box);
  p.reset_forces(Vec3<double>::Zero());
  evaluate_pairs(model, p, list.pairs(), box, 1e-5, none);
  CHECK(p.f[0].norm() == 0.0);
}

TEST_CASE("lubrication slows an approaching sphere before it touches", "[custom_law]") {
  Simulation<Model>::Params sp;
  sp.dt = 1e-6;
  sp.gravity.setZero();
  Simulation<Model> sim(Model{}, sp);
  auto& p = sim.particles();
  const double r = 1e-3;
  p.add({0, 0, 0}, r, 2000, Motion::free, {0.01, 0, 0});
  p.add({2 * r + 0.15e-3, 0, 0}, r, 2000, Motion::fixed);
  double v_before_touch = 0.01;
  while ((p.x[1] - p.x[0]).norm() > 2 * r && sim.time() < 0.1) {
    v_before_touch = p.v[0][0];
    sim.step();
  }
  // m dv/dt = -c v / h with dh/dt = -v gives m dv = -c dh / h: closing from h0 to min_gap loses
  // c ln(h0 / min_gap) / m, and crossing the last min_gap at the floored gap another c / m.
  const double rstar = r / 2, m = p.m[0], c = 6 * pi<double> * 1e-3 * rstar * rstar;
  const double dv = c * (std::log(0.15e-3 / 1e-6) + 1) / m;
  CHECK(0.01 - v_before_touch == Approx(dv).epsilon(0.01));
}
