// Neighbour search against brute force (open and periodic domains), independence of the storage
// order, and contact history carried across rebuilds and user-supplied candidate lists.

#include <wetdem/wetdem.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../bench/random_order.hpp"
#include "catch_compat.hpp"

using namespace wetdem;

namespace {

using V3 = Vec3<double>;
using IdPair = std::pair<ParticleId, ParticleId>;
using Dry = ContactModel<LinearViscoelastic<>, SlidingFriction<>>;
using Full = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;

/// Adds n spheres with radii uniform in [rmin, 2 rmin] and centres uniform in [lo, hi].
void add_cloud(Particles<>& p, std::mt19937_64& rng, std::size_t n, const V3& lo, const V3& hi,
               double rmin) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t k = 0; k < n; ++k) {
    V3 x;
    for (int d = 0; d < 3; ++d)
      x[d] = lo[d] + (hi[d] - lo[d]) * u(rng);
    p.add(x, rmin * (1.0 + u(rng)), 2000.0);
  }
}

/// Separation vector from i to the nearest image of j (minimum image along periodic axes).
V3 min_image(const Particles<>& p, const Box<>& dom, Index i, Index j) {
  V3 d = p.x[j] - p.x[i];
  for (int a = 0; a < 2; ++a)
    if (dom.periodic(a))
      d[a] -= dom.length(a) * std::round(d[a] / dom.length(a));
  return d;
}

/// Every unordered pair closer than r_i + r_j + skin, found the slow way, as (id_lo, id_hi).
std::vector<IdPair> brute_force(const Particles<>& p, const Box<>& dom, double skin) {
  std::vector<IdPair> out;
  for (Index i = 0; i < p.size(); ++i)
    for (Index j = i + 1; j < p.size(); ++j) {
      const double reach = p.r[i] + p.r[j] + skin;
      if (min_image(p, dom, i, j).squaredNorm() < reach * reach)
        out.emplace_back(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
    }
  std::sort(out.begin(), out.end());
  return out;
}

/// Rebuilds a list over p and compares it with brute force; checks every stored image code.
/// Returns how many listed pairs interact through a periodic image.
template <class Model>
std::size_t check_against_brute_force(Particles<>& p, const Box<>& dom, double skin) {
  NeighborList<Model> nl(skin);
  nl.rebuild(p, dom);
  // Positions are wrapped into the box along periodic axes.
  for (int a = 0; a < 2; ++a)
    if (dom.periodic(a))
      for (const auto& x : p.x) {
        CHECK(x[a] >= dom.lo(a));
        CHECK(x[a] < dom.lo(a) + dom.length(a));
      }
  const auto& list = nl.pairs();
  std::vector<IdPair> found;
  std::size_t through_image = 0, bad_images = 0, bad_orientation = 0;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const Index a = list.i[k], b = list.j[k];
    if (!(p.id[a] < p.id[b]))
      ++bad_orientation;
    found.emplace_back(std::min(p.id[a], p.id[b]), std::max(p.id[a], p.id[b]));
    const double listed = (dom.image_position(list.image[k], p.x[b]) - p.x[a]).norm();
    const double nearest = min_image(p, dom, a, b).norm();
    if (std::abs(listed - nearest) > 1e-12)
      ++bad_images;
    if (list.image[k] != Box<>::identity)
      ++through_image;
  }
  std::sort(found.begin(), found.end());
  const std::size_t listed_count = found.size();
  found.erase(std::unique(found.begin(), found.end()), found.end());
  const auto expected = brute_force(p, dom, skin);
  std::vector<IdPair> missing, extra;
  std::set_difference(expected.begin(), expected.end(), found.begin(), found.end(),
                      std::back_inserter(missing));
  std::set_difference(found.begin(), found.end(), expected.begin(), expected.end(),
                      std::back_inserter(extra));
  INFO("particles " << p.size() << ", brute-force pairs " << expected.size());
  CHECK(listed_count == found.size()); // no duplicates
  CHECK(missing.empty());
  CHECK(extra.empty());
  CHECK(bad_images == 0);
  CHECK(bad_orientation == 0);
  CHECK(expected.size() > 0);
  // A threaded cell search gives the same list, in the same order, and so does the search
  // without its eight-slot form (where the processor has one).
  for (int threads : {2, 3, 1}) {
    Particles<> q = p;
    NeighborList<Model> other(skin);
    detail::wide_lanes_enabled() = threads != 1;
    other.rebuild(q, dom, threads);
    detail::wide_lanes_enabled() = true;
    INFO("threads " << threads << (threads == 1 ? ", two slots per test" : ""));
    CHECK(other.pairs().i == list.i);
    CHECK(other.pairs().j == list.j);
    CHECK(other.pairs().image == list.image);
  }
  return through_image;
}

bool same_bits(const V3& a, const V3& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
}

/// Slot of the pair (id a, id b) in a list, or -1.
template <class List>
long slot_of(const List& list, const Particles<>& p, ParticleId a, ParticleId b) {
  for (std::size_t k = 0; k < list.size(); ++k) {
    const ParticleId u = p.id[list.i[k]], v = p.id[list.j[k]];
    if ((u == a && v == b) || (u == b && v == a))
      return long(k);
  }
  return -1;
}

} // namespace

TEST_CASE("neighbour search finds exactly the brute-force pairs", "[neighbor]") {
  const double rmin = 0.5e-3, skin = 0.2e-3; // radii in [0.5, 1] mm, cutoff 2.2 mm
  std::mt19937_64 rng(20240611);

  SECTION("open domain, sparse and dense") {
    Particles<> sparse;
    add_cloud(sparse, rng, 2000, V3(-20e-3, -20e-3, 0.0), V3(20e-3, 20e-3, 20e-3), rmin);
    CHECK(check_against_brute_force<Dry>(sparse, Box<>(), skin) == 0);
    Particles<> dense; // heavily overlapping: solid fraction of the spheres above 1
    add_cloud(dense, rng, 600, V3(0.0, 0.0, 0.0), V3(8e-3, 8e-3, 8e-3), rmin);
    CHECK(check_against_brute_force<Dry>(dense, Box<>(), skin) == 0);
  }

  SECTION("periodic in x") {
    const Box<> box(V3(0.0, 0.0, 0.0), V3(25e-3, 20e-3, 10e-3), true, false);
    Particles<> p; // some centres start outside the box along x and must be wrapped
    add_cloud(p, rng, 1000, V3(-5e-3, 0.0, 0.0), V3(30e-3, 20e-3, 10e-3), rmin);
    CHECK(check_against_brute_force<Dry>(p, box, skin) > 0);
  }

  SECTION("periodic in y") {
    const Box<> box(V3(-10e-3, -12e-3, 0.0), V3(10e-3, 12e-3, 10e-3), false, true);
    Particles<> p;
    add_cloud(p, rng, 1000, V3(-10e-3, -20e-3, 0.0), V3(10e-3, 15e-3, 10e-3), rmin);
    CHECK(check_against_brute_force<Dry>(p, box, skin) > 0);
  }

  SECTION("periodic in x and y") {
    const Box<> box(V3(0.0, 0.0, 0.0), V3(30e-3, 24e-3, 8e-3), true, true);
    Particles<> p;
    add_cloud(p, rng, 1500, V3(-3e-3, -3e-3, 0.0), V3(33e-3, 27e-3, 8e-3), rmin);
    CHECK(check_against_brute_force<Full>(p, box, skin) > 0);
  }

  SECTION("periodic in x and y, dense, only three cells per periodic axis") {
    // 3 x 2.2 mm = 6.6 mm <= 7 mm < 4 x 2.2 mm: the smallest allowed grid.
    const Box<> box(V3(0.0, 0.0, 0.0), V3(7e-3, 7e-3, 7e-3), true, true);
    Particles<> p;
    add_cloud(p, rng, 400, V3(0.0, 0.0, 0.0), V3(7e-3, 7e-3, 7e-3), rmin);
    p.add(V3(0.1e-3, 0.1e-3, 3e-3), 2 * rmin, 2000.0); // fixes the cutoff at 2.2 mm
    CHECK(check_against_brute_force<Dry>(p, box, skin) > 0);
  }

  SECTION("a few particles far from the rest (coarsened grid)") {
    Particles<> p;
    add_cloud(p, rng, 300, V3(0.0, 0.0, 0.0), V3(10e-3, 10e-3, 10e-3), rmin);
    // Without coarsening these would need ~1e17 cells of 2.2 mm.
    p.add(V3(1e3, 0.0, 0.0), 0.8e-3, 2000.0);
    p.add(V3(1e3 + 1.3e-3, 0.2e-3, 0.0), 0.6e-3, 2000.0); // a pair far away
    p.add(V3(0.0, -5e2, 7e2), 0.7e-3, 2000.0);
    p.add(V3(-3e3, 2e3, -1e3), 0.9e-3, 2000.0);
    CHECK(check_against_brute_force<Dry>(p, Box<>(), skin) == 0);
    NeighborList<Dry> nl(skin);
    nl.rebuild(p, Box<>());
    CHECK(slot_of(nl.pairs(), p, 300, 301) >= 0);
  }

  SECTION("a periodic box too small for the cutoff is rejected") {
    Particles<> p;
    add_cloud(p, rng, 50, V3(0.0, 0.0, 0.0), V3(6e-3, 30e-3, 6e-3), rmin);
    p.add(V3(1e-3, 1e-3, 1e-3), 2 * rmin, 2000.0); // cutoff 2.2 mm, 3 cutoffs = 6.6 mm
    for (int axis = 0; axis < 2; ++axis) {
      const V3 hi = axis == 0 ? V3(6e-3, 30e-3, 6e-3) : V3(30e-3, 6e-3, 6e-3);
      const Box<> box(V3::Zero(), hi, axis == 0, axis == 1);
      NeighborList<Dry> nl(skin);
      bool thrown = false;
      try {
        nl.rebuild(p, box);
      } catch (const std::invalid_argument& e) {
        thrown = true;
        const std::string msg = e.what();
        INFO(msg);
        CHECK(msg.find("periodic") != std::string::npos);
        CHECK(msg.find("axis " + std::to_string(axis)) != std::string::npos);
      }
      CHECK(thrown);
    }
  }
}

TEST_CASE("a wedge's search lists the same pairs with and without its eight-slot form",
          "[neighbor]") {
  // A cloud in a 30 deg wedge, many of its pairs across the seam (real spheres and rotated
  // images binned together): both forms of the distance test give the same list in the same
  // order (on a processor without AVX-512 both runs take the two-slot form).
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double angle = pi<double> / 6, rmin = 0.5e-3;
  Particles<> p;
  for (int k = 0; k < 1500; ++k) {
    const double rad = 20e-3 + 20e-3 * u(rng), phi = angle * u(rng);
    p.add(V3(rad * std::cos(phi), rad * std::sin(phi), 10e-3 * u(rng)), rmin * (1.0 + u(rng)),
          2000.0);
  }
  std::vector<NeighborList<Dry, Wedge<>>> lists(2, NeighborList<Dry, Wedge<>>(0.2e-3));
  for (int wide = 0; wide < 2; ++wide) {
    Particles<> q = p;
    detail::wide_lanes_enabled() = wide == 1;
    lists[std::size_t(wide)].rebuild(q, Wedge<>(angle));
  }
  detail::wide_lanes_enabled() = true;
  const auto &a = lists[0].pairs(), &b = lists[1].pairs();
  std::size_t seam = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    seam += a.image[k] != Wedge<>::identity;
  CHECK(a.size() > 3000);
  CHECK(seam > 50);
  CHECK(a.i == b.i);
  CHECK(a.j == b.j);
  CHECK(a.image == b.image);
}

TEST_CASE("within each run of 64 slots the touching pairs come first", "[neighbor]") {
  // The pair kernels skip blocks of four pairs where none touches; the list puts the touching
  // pairs of every run of 64 slots ahead of the others (model.md, Sec. 11).
  const Box<> box(V3(0.0, 0.0, 0.0), V3(12e-3, 12e-3, 8e-3), true, true);
  std::mt19937_64 rng(77);
  Particles<> p;
  add_cloud(p, rng, 1500, V3(0.0, 0.0, 0.0), V3(12e-3, 12e-3, 8e-3), 0.5e-3);
  NeighborList<Dry> nl(0.2e-3);
  nl.rebuild(p, box);
  const auto& list = nl.pairs();
  std::size_t mixed_runs = 0, misplaced = 0;
  for (std::size_t c = 0; c < list.size(); c += 64) {
    bool seen_apart = false, seen_touching = false;
    for (std::size_t k = c; k < std::min(list.size(), c + 64); ++k) {
      const double act = p.r[list.i[k]] + p.r[list.j[k]];
      const bool touching = min_image(p, box, list.i[k], list.j[k]).squaredNorm() < act * act;
      misplaced += touching && seen_apart;
      seen_apart |= !touching;
      seen_touching |= touching;
    }
    mixed_runs += seen_apart && seen_touching;
  }
  CHECK(misplaced == 0);
  CHECK(mixed_runs > list.size() / 128); // the cloud has both kinds throughout
}

TEST_CASE("pair list and forces do not depend on the storage order", "[neighbor]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Box<> box(V3(0.0, 0.0, 0.0), V3(15e-3, 15e-3, 10e-3), true, true);
  Particles<> p;
  add_cloud(p, rng, 1200, V3(0.0, 0.0, 0.0), V3(15e-3, 15e-3, 10e-3), 0.5e-3);
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.v[k] = 0.05 * V3(u(rng), u(rng), u(rng));
    p.w[k] = 50.0 * V3(u(rng), u(rng), u(rng));
  }
  Particles<> q = p;
  q.permute(wetdem_bench::random_order(q.size(), rng()));
  REQUIRE(q.id != p.id);

  WillettCapillary<>::Params cp;
  cp.formation_volume = 20e-12;
  const Full model(LinearViscoelastic<>(), WillettCapillary<>(cp),
                   SlidingFriction<>(SlidingFriction<>::for_normal(0.3, 120.0, 5e-3)));
  const double skin = 0.3e-3, dt = 1e-5;
  NeighborList<Full> lp(skin), lq(skin);
  lp.rebuild(p, box);
  lq.rebuild(q, box);

  auto sequence = [](const NeighborList<Full>& nl, const Particles<>& s) {
    std::vector<std::pair<IdPair, int>> seq;
    for (std::size_t k = 0; k < nl.pairs().size(); ++k)
      seq.push_back({{s.id[nl.pairs().i[k]], s.id[nl.pairs().j[k]]}, nl.pairs().image[k]});
    return seq;
  };
  const auto seq_p = sequence(lp, p);
  REQUIRE(seq_p.size() > 1000);
  CHECK(seq_p == sequence(lq, q));

  // Same forces, torques and events, bit for bit, over several evaluations with evolving history.
  auto compare = [&](const Particles<>& a, const Particles<>& b) {
    std::vector<Index> where(b.size());
    for (Index k = 0; k < b.size(); ++k)
      where[b.id[k]] = k;
    std::size_t differ = 0, nonzero = 0;
    for (Index k = 0; k < a.size(); ++k) {
      const Index m = where[a.id[k]];
      if (!same_bits(a.f[k], b.f[m]) || !same_bits(a.torque[k], b.torque[m]))
        ++differ;
      if (a.torque[k] != V3::Zero())
        ++nonzero;
    }
    CHECK(differ == 0);
    CHECK(nonzero > 100);
  };
  for (int pass = 0; pass < 3; ++pass) {
    ContactEvents<double> ep, eq;
    p.reset_forces(V3(0.0, 0.0, -9.81));
    q.reset_forces(V3(0.0, 0.0, -9.81));
    evaluate_pairs(model, p, lp.pairs(), box, dt, ep);
    evaluate_pairs(model, q, lq.pairs(), box, dt, eq);
    compare(p, q);
    REQUIRE(ep.size() == eq.size());
    if (pass == 0)
      CHECK(ep.size() > 100); // bridges formed at every touching pair
    for (std::size_t e = 0; e < ep.size(); ++e) {
      CHECK(ep.events()[e].contact == eq.events()[e].contact);
      CHECK(ep.events()[e].kind == eq.events()[e].kind);
    }
  }

  // Permuting a store and its list together changes nothing either.
  Particles<> p2 = p;
  NeighborList<Full> lp2 = lp;
  const auto order = wetdem_bench::random_order(p2.size(), rng());
  p2.permute(order);
  lp2.permute(order);
  CHECK(sequence(lp2, p2) == seq_p);
  ContactEvents<double> e1, e2;
  p.reset_forces(V3::Zero());
  p2.reset_forces(V3::Zero());
  evaluate_pairs(model, p, lp.pairs(), box, dt, e1);
  evaluate_pairs(model, p2, lp2.pairs(), box, dt, e2);
  compare(p, p2);
  CHECK(!lp2.needs_rebuild(p2));
}

TEST_CASE("contact history survives rebuilds and user-supplied candidate lists", "[neighbor]") {
  const double dt = 1e-5, skin = 0.2e-3, r0 = 1.0e-3, r1 = 0.8e-3, delta = 1e-5;
  const double vt = 2e-3; // tangential sliding speed of particle 1 [m/s]
  const Dry model(LinearViscoelastic<>(),
                  SlidingFriction<>(SlidingFriction<>::for_normal(0.5, 120.0, 5e-3)));
  // Periodic in x, the touching pair straddles the face x = 0: it interacts through an image.
  const Box<> box(V3(0.0, 0.0, 0.0), V3(20e-3, 20e-3, 20e-3), true, false);
  std::mt19937_64 rng(99);
  Particles<> p;
  p.add(V3(0.3e-3, 10e-3, 10e-3), r0, 2000.0);
  p.add(V3(20e-3 + 0.3e-3 - (r0 + r1 - delta), 10e-3, 10e-3), r1, 2000.0, Motion::free,
        V3(0.0, vt, 0.0));
  add_cloud(p, rng, 300, V3(0.0, 0.0, 0.0), V3(20e-3, 7e-3, 20e-3), 0.5e-3); // bystanders

  using Friction = SlidingFriction<>;
  auto spring_of = [&](NeighborList<Dry>& nl, const Particles<>& s) {
    const long k = slot_of(nl.pairs(), s, 0, 1);
    REQUIRE(k >= 0);
    CHECK(nl.pairs().image[k] != Box<>::identity);
    return Dry::state_of<Friction>(nl.pairs().state[k]).spring;
  };

  // Reference: the same evaluations without any rebuild in between.
  Particles<> a = p, b = p;
  NeighborList<Dry> la(skin), lb(skin);
  la.rebuild(a, box);
  lb.rebuild(b, box);
  const int n_eval = 8;
  NoEvents none;
  for (int e = 0; e < n_eval; ++e) {
    a.reset_forces(V3::Zero());
    b.reset_forces(V3::Zero());
    evaluate_pairs(model, a, la.pairs(), box, dt, none);
    if (e == 3) {
      // Storage shuffled (list follows), then a forced rebuild, and a second one.
      const auto order = wetdem_bench::random_order(b.size(), rng());
      b.permute(order);
      lb.permute(order);
      lb.rebuild(b, box);
      lb.rebuild(b, box);
    }
    if (e == 5)
      lb.rebuild(b, box);
    evaluate_pairs(model, b, lb.pairs(), box, dt, none);
  }
  CHECK(lb.rebuilds() == 4);
  // Positions never changed, so the spring is n_eval v_t dt along y: a value no fresh
  // (history-free) pair could have.
  const V3 sa = spring_of(la, a), sb = spring_of(lb, b);
  CHECK_THAT(sa.y(), WithinRel(-n_eval * vt * dt, 1e-12));
  CHECK(same_bits(sa, sb));
  CHECK(same_bits(a.f[a.index_of(1)], b.f[b.index_of(1)]));

  // A user-supplied candidate list: every pair within reach, in reversed orientation and shuffled.
  std::vector<PairCandidate> cand;
  for (Index i = 0; i < b.size(); ++i)
    for (Index j = i + 1; j < b.size(); ++j) {
      const double reach = b.r[i] + b.r[j] + skin;
      if (min_image(b, box, i, j).squaredNorm() < reach * reach) {
        const bool reverse = b.id[i] < b.id[j]; // put the higher id first
        const Index hi = reverse ? j : i, lo = reverse ? i : j;
        cand.push_back({hi, lo, box.nearest_image(b.x[hi], b.x[lo])});
      }
    }
  std::shuffle(cand.begin(), cand.end(), rng);
  lb.assign(b, box, cand);
  REQUIRE(lb.pairs().size() == cand.size());
  for (std::size_t k = 0; k < lb.pairs().size(); ++k) {
    const Index i = lb.pairs().i[k], j = lb.pairs().j[k];
    CHECK(b.id[i] < b.id[j]);
    CHECK_THAT((box.image_position(lb.pairs().image[k], b.x[j]) - b.x[i]).norm(),
               WithinAbs(min_image(b, box, i, j).norm(), 1e-12));
  }
  CHECK(same_bits(spring_of(lb, b), sa));
  // Evaluation continues from the carried spring, exactly as without the swap of lists.
  a.reset_forces(V3::Zero());
  b.reset_forces(V3::Zero());
  evaluate_pairs(model, a, la.pairs(), box, dt, none);
  evaluate_pairs(model, b, lb.pairs(), box, dt, none);
  CHECK(same_bits(spring_of(la, a), spring_of(lb, b)));
  CHECK(same_bits(a.f[a.index_of(0)], b.f[b.index_of(0)]));

  // Candidates that miss an unbonded pair drop it (and its spring) ...
  lb.assign(b, box, {});
  CHECK(lb.pairs().size() == 0);

  // ... but a bonded pair (capillary bridge) stays with its volume, even well apart.
  WillettCapillary<>::Params cp;
  cp.formation_volume = 25e-12;
  const Full wet{LinearViscoelastic<>(), WillettCapillary<>(cp), Friction()};
  Particles<> c;
  c.add(V3(0.0, 0.0, 0.0), r0, 2000.0);
  c.add(V3(r0 + r1 - delta, 0.0, 0.0), r1, 2000.0);
  c.add(V3(0.0, 5e-3, 0.0), r0, 2000.0);
  c.add(V3(r0 + r0 - delta, 5e-3, 0.0), r0, 2000.0); // a second bridge, to be ruptured
  NeighborList<Full> lc(skin);
  lc.rebuild(c, Box<>());
  ContactEvents<double> ev;
  evaluate_pairs(wet, c, lc.pairs(), Box<>(), dt, ev);
  CHECK(ev.size() == 2);
  c.x[1].x() += 0.3e-3; // gap 0.29 mm < S_c(25 nl) = 0.34 mm, beyond the skin
  lc.assign(c, Box<>(), {});
  REQUIRE(lc.pairs().size() == 2); // both still bonded
  c.x[3].x() += 0.5e-3;            // beyond S_c: ruptures at the next evaluation
  ev.clear();
  evaluate_pairs(wet, c, lc.pairs(), Box<>(), dt, ev);
  REQUIRE(ev.size() == 1);
  CHECK(ev.events()[0].kind == EventKind::ruptured);
  lc.assign(c, Box<>(), {});
  REQUIRE(lc.pairs().size() == 1);
  CHECK(c.id[lc.pairs().i[0]] == 0);
  CHECK(c.id[lc.pairs().j[0]] == 1);
  CHECK(Full::state_of<WillettCapillary<>>(lc.pairs().state[0]).volume == 25e-12);
  lc.rebuild(c, Box<>()); // the cell search does not find it either; the bridge keeps it listed
  REQUIRE(lc.pairs().size() == 1);
  CHECK(Full::state_of<WillettCapillary<>>(lc.pairs().state[0]).volume == 25e-12);
}

TEST_CASE("a rebuild is due once a particle travelled half the skin, less the walls' travel",
          "[neighbor]") {
  const double skin = 0.2e-3;
  const Box<> box(V3(0.0, 0.0, 0.0), V3(10e-3, 10e-3, 10e-3), false, false);
  std::mt19937_64 rng(7);
  Particles<> p;
  add_cloud(p, rng, 200, V3(0.0, 0.0, 0.0), V3(10e-3, 10e-3, 10e-3), 0.3e-3);
  NeighborList<Dry> list(skin);
  list.rebuild(p, box);
  const std::size_t mover = 137;
  const V3 start = p.x[mover], dir = V3(1.0, 2.0, -2.0) / 3.0;
  // The criterion three ways: at once on one and two threads, and range by range (ranges of
  // 7 particles, visited from last to first) with travel_check.
  auto due = [&](double extra_travel) {
    const bool one = list.needs_rebuild(p, extra_travel, 1);
    CHECK(list.needs_rebuild(p, extra_travel, 2) == one);
    TravelCheck<double> check = list.travel_check(p, extra_travel);
    for (std::size_t b = p.size(); b > 0; b -= std::min<std::size_t>(b, 7))
      check(b - std::min<std::size_t>(b, 7), b);
    CHECK(check.rebuild() == one);
    return one;
  };
  CHECK(!due(0.0));
  p.x[mover] = start + 0.49 * skin * dir;
  CHECK(!due(0.0));
  CHECK(due(0.02 * skin)); // walls moved 0.02 skin: 0.49 + 0.02 > 0.5
  CHECK(!due(0.005 * skin));
  p.x[mover] = start + 0.51 * skin * dir;
  CHECK(due(0.0));
  p.x[mover] = start;
  CHECK(due(0.5 * skin)); // walls alone moved half the skin
  p.add(V3(5e-3, 5e-3, 5e-3), 0.3e-3, 2000.0);
  CHECK(due(0.0));  // a new particle is in no list
  Particles<> none; // an empty scene never needs a rebuild once listed
  NeighborList<Dry> empty(skin);
  empty.rebuild(none, box);
  CHECK(!empty.needs_rebuild(none));
  CHECK(!empty.travel_check(none).rebuild());
}

TEST_CASE("travel of exactly half the skin is not yet more than half", "[neighbor]") {
  // Powers of two, so that travel and limit are exact: skin 2^-12 m (0.24 mm), the particle
  // moves from 5 to 6 times 2^-13 along x.
  const double skin = std::ldexp(1.0, -12), half = std::ldexp(1.0, -13);
  const Box<> box(V3(0.0, 0.0, 0.0), V3(10e-3, 10e-3, 10e-3), false, false);
  Particles<> p;
  p.add(V3(5 * half, 2e-3, 2e-3), 0.3e-3, 2000.0);
  p.add(V3(5e-3, 5e-3, 5e-3), 0.3e-3, 2000.0);
  NeighborList<Dry> list(skin);
  list.rebuild(p, box);
  p.x[0].x() = 6 * half;
  CHECK(!list.needs_rebuild(p));
  CHECK(!list.needs_rebuild(p, 0.0, 2));
  p.x[0].x() = std::nextafter(6 * half, 1.0);
  CHECK(list.needs_rebuild(p));
}
