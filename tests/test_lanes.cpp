// The four-pair kernel (detail/pair_lanes.hpp) against the one-pair kernel: the same forces bit
// for bit on a dense random packing in a periodic box (images, touching and separated pairs,
// coincident centres, a pair count that leaves a partial block), with and without the clamp
// that forbids attraction, on one and several threads. With friction and bridges also the same
// torques, the same contact history and the same events in the same order, while bridges form,
// hold across gaps and rupture, and springs slide or stick. And the lane type against doubles.

#include "catch_compat.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

using Dry = ContactModel<LinearViscoelastic<>>;

template <class Domain> struct PackingIn {
  Domain box;
  Particles<> p;
};
using Packing = PackingIn<Box<>>;

/// Spheres of radius 0.6-1.2 mm on a jittered 1.9 mm lattice (many overlaps, many gaps), random
/// velocities; the last sphere sits exactly on the first (coincident centres).
Packing random_packing(unsigned seed) {
  Packing s{Box<>(Vec3<double>(0, 0, 0), Vec3<double>(0.02, 0.02, 0.02), true, true), {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> r(0.6e-3, 1.2e-3), jitter(-0.3e-3, 0.3e-3), v(-0.1, 0.1);
  const double h = 1.9e-3;
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 10; ++b)
      for (int c = 0; c < 4; ++c) {
        const Vec3<double> x(a * h + jitter(rng), b * h + jitter(rng), 1e-3 + c * h + jitter(rng));
        s.p.add(s.box.image_position(Box<>::identity, x), r(rng), 2000.0, Motion::free,
                Vec3<double>(v(rng), v(rng), v(rng)), Vec3<double>(v(rng), v(rng), v(rng)));
      }
  s.p.add(s.p.x[0], 0.9e-3, 2000.0, Motion::free, Vec3<double>(0.05, 0, 0), Vec3<double>::Zero());
  return s;
}

/// The same kind of packing in a 30 degree wedge, 14-40 mm from the axis: a polar lattice whose
/// spheres crowd both faces, so that many pairs meet across the seam (their partners, velocities
/// and spins turned by the image rotation) and share blocks with pairs that do not.
PackingIn<Wedge<>> wedge_packing(unsigned seed) {
  PackingIn<Wedge<>> s{Wedge<>(pi<double> / 6), {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> r(0.6e-3, 1.2e-3), jitter(-0.3e-3, 0.3e-3), v(-0.1, 0.1);
  const double h = 1.9e-3;
  for (double rho = 14e-3; rho < 40e-3; rho += h)
    for (double phi = 0.5 * h / rho; phi < pi<double> / 6; phi += h / rho)
      for (int c = 0; c < 6; ++c) {
        const double a = phi + jitter(rng) / rho, q = rho + jitter(rng);
        const Vec3<double> x(q * std::cos(a), q * std::sin(a), 1e-3 + c * h + jitter(rng));
        s.p.add(x, r(rng), 2000.0, Motion::free, Vec3<double>(v(rng), v(rng), v(rng)),
                Vec3<double>(v(rng), v(rng), v(rng)));
      }
  return s;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// The same bits, or both NaN (a NaN's sign and payload differ between a constant the compiler
/// folded and one computed at run time, and mean nothing).
bool same_value(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || same_bits(a, b);
}

bool same_bits(const std::vector<Vec3<double>>& a, const std::vector<Vec3<double>>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

/// Checks both kernels on one packing; returns the number of pairs in the partial last block.
std::size_t check_kernels(const Dry& model, unsigned seed) {
  Packing s = random_packing(seed);
  NeighborList<Dry, Box<>> nl(2e-4, model.reach());
  nl.rebuild(s.p, s.box);
  auto& list = nl.pairs();
  const Vec3<double> g(0, 0, -9.81);
  NoEvents none;

  s.p.reset_forces(g);
  detail::evaluate_pairs_scalar(model, s.p, list, s.box, 1e-5, none);
  const std::vector<Vec3<double>> one_pair = s.p.f;
  std::size_t touching = 0;
  for (std::size_t k = 0; k < list.size(); ++k)
    touching += (s.p.x[list.i[k]] - s.box.image_position(list.image[k], s.p.x[list.j[k]])).norm() <
                s.p.r[list.i[k]] + s.p.r[list.j[k]];
  REQUIRE(touching > 100);
  REQUIRE(touching < list.size());
  for (const auto& f : one_pair)
    REQUIRE(std::isfinite(f.norm()));

  for (bool wide : {true, false}) { // eight pairs per block where AVX-512 runs, and four
    detail::wide_lanes_enabled() = wide;
    s.p.reset_forces(g);
    evaluate_pairs(model, s.p, list, s.box, 1e-5, none);
    CHECK(same_bits(s.p.f, one_pair));

    PairForceBuffers<double, NoEvents> buffers;
    for (int threads : {2, 3}) {
      s.p.reset_forces(g);
      evaluate_pairs(model, s.p, nl, s.box, 1e-5, none, buffers, threads);
      CHECK(same_bits(s.p.f, one_pair));
    }
    // Shares far from even: the sums per particle do not depend on where shares end.
    const std::size_t n = list.size();
    nl.incidence(s.p.size()).split({0, n / 7, n});
    s.p.reset_forces(g);
    evaluate_pairs(model, s.p, nl, s.box, 1e-5, none, buffers, 2);
    CHECK(nl.incidence(s.p.size()).bounds()[1] == n / 7);
    CHECK(same_bits(s.p.f, one_pair));
    // Four shares, one of them empty (each share's store packs and writes back its own).
    nl.incidence(s.p.size()).split({0, n / 5, n / 5, 3 * n / 4, n});
    s.p.reset_forces(g);
    evaluate_pairs(model, s.p, nl, s.box, 1e-5, none, buffers, 4);
    CHECK(nl.incidence(s.p.size()).bounds()[2] == n / 5);
    CHECK(same_bits(s.p.f, one_pair));
  }
  detail::wide_lanes_enabled() = true;
  return list.size() % 8;
}

using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
using Frictional = ContactModel<LinearViscoelastic<>, SlidingFriction<>>;

template <class Model> Model table_model(double mu, double taper) {
  const LinearViscoelastic<> normal;
  SlidingFriction<>::Params fp = SlidingFriction<>::for_normal(mu, 120.0, 5e-3);
  if constexpr (Model::can_bond) {
    WillettCapillary<>::Params cp;
    cp.formation_volume = 5e-12;
    cp.taper = taper;
    return Model(normal, WillettCapillary<>(cp), SlidingFriction<>(fp));
  } else {
    (void)taper;
    return Model(normal, SlidingFriction<>(fp));
  }
}

/// The contact history a running simulation would have: springs on touching pairs (some beyond
/// the Coulomb cap), and for a wet model bridges on half the listed pairs, with volumes from 0.1
/// to 20 nl so that some gaps lie beyond S_c (they rupture) and some touching pairs have none
/// (they form one).
template <class Model, class Domain>
void seed_history(const Model& model, const PackingIn<Domain>& s,
                  PairList<typename Model::state_type>& list, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), xi(-2e-5, 2e-5);
  for (std::size_t k = 0; k < list.size(); ++k) {
    auto& st = list.state[k];
    Model::template state_of<SlidingFriction<>>(st).spring =
        Vec3<double>(xi(rng), xi(rng), xi(rng));
    if constexpr (Model::can_bond)
      if (u(rng) < 0.5)
        model.template get<WillettCapillary<>>().set_volume(
            Model::template state_of<WillettCapillary<>>(st), 1e-13 + 2e-11 * u(rng) * u(rng),
            s.p.r[list.i[k]], s.p.r[list.j[k]], false);
  }
}

template <class Model>
using EventsOf = std::conditional_t<Model::can_bond, ContactEvents<double>, NoEvents>;

template <class Model> struct Outcome {
  std::vector<Vec3<double>> f, torque;
  std::vector<unsigned char> history;
  std::vector<ContactEvent<double>> events;
};

template <class Model, class Domain>
Outcome<Model> outcome(const PackingIn<Domain>& s, const PairList<typename Model::state_type>& list,
                       const EventsOf<Model>& ev) {
  Outcome<Model> o{s.p.f, s.p.torque, {}, {}};
  const auto* bytes = reinterpret_cast<const unsigned char*>(&list.state[0]);
  o.history.assign(bytes, bytes + list.size() * sizeof(list.state[0]));
  if constexpr (Model::can_bond)
    o.events = ev.events();
  return o;
}

template <class Model> bool same(const Outcome<Model>& a, const Outcome<Model>& b) {
  bool events = a.events.size() == b.events.size();
  for (std::size_t e = 0; events && e < a.events.size(); ++e)
    events = a.events[e].contact == b.events[e].contact && a.events[e].kind == b.events[e].kind &&
             same_bits(a.events[e].volume, b.events[e].volume);
  return same_bits(a.f, b.f) && same_bits(a.torque, b.torque) && a.history == b.history && events;
}

/// One step of forces from the same seeded history through the one-pair kernel, the dispatching
/// kernel and the threaded one, on packing `start`; returns the one-pair outcome for further
/// checks.
template <class Model, class Domain>
Outcome<Model> check_tangential(const Model& model, const PackingIn<Domain>& start, unsigned seed) {
  NeighborList<Model, Domain> nl(4e-4, model.reach());
  PackingIn<Domain> s = start;
  nl.rebuild(s.p, s.box);
  seed_history(model, s, nl.pairs(), seed);
  const NeighborList<Model, Domain> seeded = nl;
  const Vec3<double> g(0, 0, -9.81);

  EventsOf<Model> ev;
  s.p.reset_forces(g);
  detail::evaluate_pairs_scalar(model, s.p, nl.pairs(), s.box, 1e-5, ev);
  const Outcome<Model> one_pair = outcome<Model>(s, nl.pairs(), ev);
  for (std::size_t a = 0; a < s.p.size(); ++a)
    REQUIRE(std::isfinite(s.p.f[a].norm() + s.p.torque[a].norm()));

  for (bool wide : {true, false}) { // eight pairs per block where AVX-512 runs, and four
    detail::wide_lanes_enabled() = wide;
    nl = seeded;
    ev.clear();
    s.p.reset_forces(g);
    evaluate_pairs(model, s.p, nl.pairs(), s.box, 1e-5, ev);
    CHECK(same(outcome<Model>(s, nl.pairs(), ev), one_pair));

    PairForceBuffers<double, EventsOf<Model>> buffers;
    for (int threads : {2, 3}) {
      nl = seeded;
      ev.clear();
      s.p.reset_forces(g);
      evaluate_pairs(model, s.p, nl, s.box, 1e-5, ev, buffers, threads);
      CHECK(same(outcome<Model>(s, nl.pairs(), ev), one_pair));
    }
  }
  detail::wide_lanes_enabled() = true;
  return one_pair;
}
template <class Model> Outcome<Model> check_tangential(const Model& model, unsigned seed) {
  return check_tangential(model, random_packing(seed), seed);
}

} // namespace

TEST_CASE("the dry frictionless model takes the four-pair kernel; others do not", "[lanes]") {
  STATIC_REQUIRE(Dry::lanes_normal);
  STATIC_REQUIRE_FALSE(ContactModel<LinearViscoelastic<>, SlidingFriction<>>::lanes_normal);
  STATIC_REQUIRE_FALSE(ContactModel<LinearViscoelastic<>, WillettCapillary<>>::lanes_normal);
  STATIC_REQUIRE_FALSE(
      detail::lane_kernel_fits<ContactModel<LinearViscoelastic<float>>, float, Box<float>>::value);
  if (!detail::cpu_has_avx())
    WARN("this processor has no AVX: only the one-pair kernel runs here");
  CHECK(detail::uses_lane_kernel<Dry, double, Box<>>() == detail::cpu_has_avx());
#if WETDEM_HAS_LANES512
  STATIC_REQUIRE(Dry::lanes8_normal);
  STATIC_REQUIRE(ContactModel<LinearViscoelastic<>, SlidingFriction<>>::lanes8_tangential);
  STATIC_REQUIRE(
      ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>::lanes8_tangential);
  if (!detail::cpu_has_avx512())
    WARN("this processor has no AVX-512: the eight-pair kernel does not run here");
  CHECK(detail::uses_lanes8<Dry>() == detail::cpu_has_avx512());
#endif
}

TEST_CASE("the four-pair kernel gives bitwise the forces of the one-pair kernel", "[lanes]") {
  LinearViscoelastic<>::Params attract;
  LinearViscoelastic<>::Params clamped;
  clamped.allow_attraction = false;
  std::size_t partial = 0;
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    partial += check_kernels(Dry(LinearViscoelastic<>(attract)), seed);
    partial += check_kernels(Dry(LinearViscoelastic<>(clamped)), seed);
  }
  CHECK(partial > 0); // some packing ended in a partial block
}

TEST_CASE("with friction and bridges the four-pair kernel gives bitwise the one-pair results",
          "[lanes]") {
#if WETDEM_HAS_LANES
  STATIC_REQUIRE(Wet::lanes_tangential);
  STATIC_REQUIRE(Frictional::lanes_tangential);
#endif
  std::size_t formed = 0, ruptured = 0;
  for (unsigned seed : {5u, 6u}) {
    // mu 0.01 (nearly every contact slides) and 0.5 (most stick); with and without a taper
    for (double mu : {0.01, 0.5}) {
      check_tangential(table_model<Frictional>(mu, 0.0), seed);
      for (double taper : {0.0, 0.2}) {
        const auto o = check_tangential(table_model<Wet>(mu, taper), seed);
        for (const auto& e : o.events)
          (e.kind == EventKind::formed ? formed : ruptured)++;
      }
    }
  }
  CHECK(formed > 10);
  CHECK(ruptured > 10);
}

TEST_CASE("across a wedge's seam the eight-pair kernel gives bitwise the one-pair results",
          "[lanes]") {
  std::size_t seam = 0, mixed = 0, events = 0;
  for (unsigned seed : {7u, 8u}) {
    const PackingIn<Wedge<>> start = wedge_packing(seed);
    NeighborList<Wet, Wedge<>> nl(4e-4);
    PackingIn<Wedge<>> s = start;
    nl.rebuild(s.p, s.box);
    const auto& list = nl.pairs();
    for (std::size_t k = 0; k + 8 <= list.size(); k += 8) { // blocks with seam pairs, and mixed
      std::size_t across = 0;
      for (std::size_t l = k; l < k + 8; ++l)
        across += list.image[l] != Wedge<>::identity;
      seam += across;
      mixed += across > 0 && across < 8;
    }
    for (double mu : {0.01, 0.5}) {
      check_tangential(table_model<Frictional>(mu, 0.0), start, seed);
      events += check_tangential(table_model<Wet>(mu, 0.0), start, seed).events.size();
    }
  }
  INFO("seam pairs " << seam << ", blocks mixing seam and plain pairs " << mixed);
  CHECK(seam > 150);
  CHECK(mixed > 2);
  CHECK(events > 10);
}

namespace {

/// A wet cluster orbiting the axis, spinning, just before a wedge's seam (through which it then
/// passes) or in an open box, stepped with the four-pair kernel allowed or not.
template <class Domain>
Simulation<Wet, Domain, WallTypes<>, LiquidMigration<>> orbiting(const Domain& dom) {
  using Sim = Simulation<Wet, Domain, WallTypes<>, LiquidMigration<>>;
  typename Sim::Params sp;
  sp.dt = 1e-5;
  sp.gravity.setZero();
  Sim sim(Wet(LinearViscoelastic<>{}, WillettCapillary<>{},
              SlidingFriction<>(SlidingFriction<>::for_normal(0.3, 120, 5e-3))),
          sp, dom);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const double r = 1.1e-3, R0 = 0.06, phi0 = pi<double> / 6 - 0.03;
  for (int k = 0; k < 24; ++k) {
    const double a = phi0 + (k % 4) * 2.05 * r / R0, z = (k / 4) * 2.05 * r;
    const Vec3<double> t(-std::sin(a), std::cos(a), 0);
    sim.particles().add(Vec3<double>(R0 * std::cos(a), R0 * std::sin(a), z), r * (1 + 0.1 * u(rng)),
                        2000, Motion::free, 0.5 * t + 0.02 * Vec3<double>(u(rng), u(rng), u(rng)),
                        20 * Vec3<double>(u(rng), u(rng), u(rng)));
  }
  sim.liquid().resize(24);
  for (auto& v : sim.liquid().film)
    v = 30e-12;
  return sim;
}

/// Three runs: eight-pair blocks where AVX-512 runs, four-pair blocks, and the one-pair kernel.
template <class Domain> void same_run_both_ways(const Domain& dom) {
  auto wide = orbiting(dom), with = orbiting(dom), without = orbiting(dom);
  std::size_t events = 0;
  for (int step = 0; step < 1500; ++step) {
    detail::lanes_enabled() = true;
    wide.step();
    detail::wide_lanes_enabled() = false;
    with.step();
    detail::wide_lanes_enabled() = true;
    detail::lanes_enabled() = false;
    without.step();
    events += with.pair_events().size();
  }
  detail::lanes_enabled() = true;
  CHECK(events > 0);
  for (const auto* run : {&wide, &with}) {
    CHECK(same_bits(run->particles().x, without.particles().x));
    CHECK(same_bits(run->particles().v, without.particles().v));
    CHECK(same_bits(run->particles().w, without.particles().w));
    CHECK(run->liquid().film == without.liquid().film);
  }
}

} // namespace

TEST_CASE("whole wet runs are bitwise the same with and without the four-pair kernel", "[lanes]") {
  same_run_both_ways(Box<>());
  same_run_both_ways(Wedge<>(pi<double> / 6)); // the cluster crosses the seam
}

TEST_CASE("a gravity component of -0 leaves no -0 in the forces", "[lanes]") {
  Particles<> p;
  p.add(Vec3<double>::Zero(), 1e-3, 2000.0);
  p.reset_forces(Vec3<double>(-0.0, 0.0, -9.81));
  // A sum that starts from -0 would turn into +0 when a kernel adds a zero contribution and stay
  // -0 when another kernel skips it: forces would then depend on the kernel and thread count.
  CHECK_FALSE(std::signbit(p.f[0][0]));
}

#if WETDEM_HAS_LANES512
struct Ops8 {
  detail::LaneNumber8 sum, diff, prod, quot, neg, mx, xm;
};
/// The eight-lane number type's operators, compiled as the eight-pair kernel compiles them.
WETDEM_AVX512 Ops8 ops8(const detail::LaneNumber8& a, const detail::LaneNumber8& b) {
  return {a + b, a - b, 2.0 * a * b, a / b, -a, lane_max(a, b), lane_max(b, a)};
}
/// The same for the translation unit's own target (a law's template may run there too).
Ops8 ops8_baseline(const detail::LaneNumber8& a, const detail::LaneNumber8& b) {
  return {a + b, a - b, 2.0 * a * b, a / b, -a, lane_max(a, b), lane_max(b, a)};
}

TEST_CASE("the eight-lane number type computes lane by lane what doubles compute", "[lanes]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double a[8] = {1.5, -2.0, -0.0, nan, 0.0, -0.0, 3.0, -1e300};
  const double b[8] = {0.25, 3.0, 0.0, 1.0, -0.0, -0.0, nan, 1e-300};
  detail::LaneNumber8 la, lb;
  for (int l = 0; l < 8; ++l) {
    la.v[l] = a[l];
    lb.v[l] = b[l];
  }
  auto check = [&](const Ops8& o) {
    for (int l = 0; l < 8; ++l) {
      CHECK(same_value(o.mx.v[l], std::max(a[l], b[l])));
      CHECK(same_value(o.xm.v[l], std::max(b[l], a[l])));
      CHECK(same_value(o.sum.v[l], a[l] + b[l]));
      CHECK(same_value(o.diff.v[l], a[l] - b[l]));
      CHECK(same_value(o.prod.v[l], 2.0 * a[l] * b[l]));
      CHECK(same_value(o.quot.v[l], a[l] / b[l]));
      CHECK(same_value(o.neg.v[l], -a[l]));
    }
  };
  check(ops8_baseline(la, lb));
  if (detail::cpu_has_avx512())
    check(ops8(la, lb));
}
#endif

/// A normal law whose lane form is written for Lanes<double, N> alone: it takes the four-pair
/// kernel, not the eight-pair one (whose number type it does not accept), and still compiles.
struct LanesOnlyLaw {
  using scalar = double;
  using state_type = NoState;
  double k = 1e4;
  double normal_force(double overlap, double) const { return k * overlap; }
  template <int N>
  Lanes<double, N> normal_force(const Lanes<double, N>& overlap, const Lanes<double, N>&) const {
    return k * overlap;
  }
  template <class Rec>
  void touching(const Contact<double>& c, state_type&, ContactForce<double>& f, Rec&) const {
    const double fn = normal_force(c.overlap, c.vn);
    f.normal += fn;
    f.repulsive += fn;
  }
};

TEST_CASE("a law written for Lanes<double, N> alone takes the four-pair kernel", "[lanes]") {
  using M = ContactModel<LanesOnlyLaw>;
#if WETDEM_HAS_LANES
  STATIC_REQUIRE(M::lanes_normal);
#endif
#if WETDEM_HAS_LANES512
  STATIC_REQUIRE_FALSE(M::lanes8_normal);
#endif
  Particles<> p;
  p.add({0, 0, 0}, 1e-3, 2000);
  p.add({1.9e-3, 0, 0}, 1e-3, 2000); // overlap 0.1 mm along x
  NeighborList<M> list(1e-4);
  const Box<> box;
  list.rebuild(p, box);
  NoEvents events;
  evaluate_pairs(M{}, p, list.pairs(), box, 1e-5, events);
  CHECK(p.f[0][0] == Approx(-1e4 * 1e-4).epsilon(1e-12)); // pushed apart by k delta
  CHECK(p.f[1][0] == Approx(1e4 * 1e-4).epsilon(1e-12));
}

TEST_CASE("lanes compute lane by lane what doubles compute", "[lanes]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double a[4] = {1.5, -2.0, -0.0, nan}, b[4] = {0.25, 3.0, 0.0, 1.0};
  Lanes<double, 4> la, lb;
  for (int l = 0; l < 4; ++l) {
    la.v[l] = a[l];
    lb.v[l] = b[l];
  }
  const Lanes<double, 4> sum = la + lb, diff = la - lb, prod = 2.0 * la * lb, quot = la / lb,
                         neg = -la, mx = lane_max(la, lb), xm = lane_max(lb, la);
  for (int l = 0; l < 4; ++l) {
    CHECK(same_value(mx.v[l], std::max(a[l], b[l]))); // NaN and -0 as std::max has them
    CHECK(same_value(xm.v[l], std::max(b[l], a[l]))); // (the first argument wins ties)
    CHECK(same_value(sum.v[l], a[l] + b[l]));
    CHECK(same_value(diff.v[l], a[l] - b[l]));
    CHECK(same_value(prod.v[l], 2.0 * a[l] * b[l]));
    CHECK(same_value(quot.v[l], a[l] / b[l]));
    CHECK(same_value(neg.v[l], -a[l]));
  }
  // An odd lane count (the last lane outside the pairs of two).
  Lanes<double, 3> a3, b3;
  for (int l = 0; l < 3; ++l) {
    a3.v[l] = a[l + 1];
    b3.v[l] = b[l + 1];
  }
  const Lanes<double, 3> m3 = lane_max(a3, b3);
  for (int l = 0; l < 3; ++l)
    CHECK(same_value(m3.v[l], std::max(a[l + 1], b[l + 1])));
  // The law on lanes: f_n = k delta + gamma_n d(delta)/dt lane by lane, clamped when asked.
  LinearViscoelastic<>::Params par;
  par.stiffness = 100.0;
  par.damping = 0.5;
  par.allow_attraction = false;
  const LinearViscoelastic<> law(par);
  const Lanes<double, 4> fn = law.normal_force(la, lb);
  CHECK(fn.v[0] == 100.0 * 1.5 + 0.5 * 0.25);
  CHECK(fn.v[1] == 0.0); // -200 + 1.5 < 0: clamped
  CHECK(fn.v[2] == 0.0);
}
