#pragma once
/// \file pair_forces.hpp
/// Contact-law evaluation over a pair list: the per-contact loop of every step.

#include <cmath>

#include "contact.hpp"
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

/// Evaluates `model` on every listed pair and adds the forces and torques to the particles.
/// Events (bridge formation and rupture) go to `sink`, tagged with the pair's slot in the list.
template <class Model, class T, class Domain, class Sink>
void evaluate_pairs(const Model& model_in, Particles<T>& p,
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
    const Index i = list.i[k], j = list.j[k];
    const ImageCode code = list.image[k];
    auto& s = list.state[k];
    const Vec3<T> d = dom.image_position(code, p.x[j]) - p.x[i];
    const T dist2 = d.squaredNorm();
    T act = p.r[i] + p.r[j];
    if constexpr (Model::has_reach)
      act += reach;
    constexpr bool masked = Model::stateless && !Model::can_bond && !Model::has_reach;
    if constexpr (!masked) {
      if (dist2 >= act * act && !Model::bonded(s)) {
        Model::release(s);
        continue;
      }
    }
    const Contact<T> c = pair_contact<Model::has_tangential>(p, dom, i, j, code, d, dist2, dt);
    ContactForce<T> f;
    EventRecorder<Sink> rec{sink, Index(k)};
    Vec3<T> F;
    if constexpr (masked) {
      // Stateless contact-only models: evaluating a pair that does not touch changes nothing,
      // so its force is computed and zeroed instead of branched around (the branch on touching
      // is unpredictable in a packing and costs more than the arithmetic). With history
      // (friction) the branch is cheaper than the extra sqrt and division it saves.
      model.touching_only(c, s, f, rec);
      const T on = dist2 < act * act ? T(1) : T(0);
      F = on * (f.tangential - f.normal * c.n);
    } else {
      model.evaluate(c, s, f, rec);
      F = f.tangential - f.normal * c.n;
    }
    p.f[i] += F;
    p.f[j] -= dom.from_image_vector(code, F);
    if constexpr (Model::has_tangential) {
      const Vec3<T> nt = c.n.cross(f.tangential);
      const T half = T(0.5) * c.overlap;
      p.torque[i] += (c.r_i - half) * nt;
      p.torque[j] += dom.from_image_vector(code, Vec3<T>((c.r_j - half) * nt));
    }
  }
}

} // namespace wetdem
