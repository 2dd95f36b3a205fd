// Threads change nothing: the same scene stepped with 1, 2 and 3 threads gives bitwise the same
// positions, velocities, spins, contact history, liquid and events. The scene is the small
// split-bottom wedge of the example (angular periodic seam, rotating walls, glued rough bottom)
// with films of initial condition A, so bridges form, move liquid and rupture while it shears.
// Sorting storage into cell order during that run changes nothing either. The split of the pair
// list between threads is checked against its definition.

#include "catch_compat.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "small_wedge.hpp"

using namespace split_bottom;

namespace {

Config wedge_with(int threads, int sort_every) {
  Config c = small_wedge();
  c.threads = threads;
  c.sort_every = sort_every;
  return c;
}

struct Snapshot {
  std::vector<double> values;
  std::vector<std::uint32_t> ids;
  std::size_t events = 0;
};

void push(std::vector<double>& out, const Vec3<double>& v) {
  out.insert(out.end(), v.data(), v.data() + 3);
}

/// The state after pour, wetting and shear, particles in id order (storage order is the id order
/// unless the run sorts); pairs in list order, which depends on ids and positions only.
Snapshot run(int threads, int sort_every = 0) {
  Cell cell(wedge_with(threads, sort_every));
  Sim& sim = cell.sim;
  while (sim.time() < 0.08)
    cell.step();
  sim.detect();
  wet_films_then_bridges(sim.model(), sim.particles(), sim.neighbors().pairs(), sim.domain(),
                         sim.liquid(), cell.cfg.film_volume, 3u);
  sim.invalidate();
  cell.set_rotation(cell.omega);
  Snapshot s;
  auto push_loads = [&] { // summed when asked for (Walls::prepare_ranges): here now and then
    for (const auto& l : sim.walls().loads<CylinderWall<>>())
      push(s.values, l.torque);
    for (const auto& l : sim.walls().loads<AnnulusWall<>>())
      push(s.values, l.force);
  };
  for (int k = 0; sim.time() < 0.12; ++k) {
    cell.step();
    if (k % 7 == 0)
      push_loads();
    s.events += sim.pair_events().size() + sim.wall_events().size();
    for (const auto* events : {&sim.pair_events(), &sim.wall_events()})
      for (const auto& e : *events) { // each step's events, in their order
        s.values.push_back(double(e.contact));
        s.values.push_back(double(int(e.kind)));
        s.values.push_back(e.volume);
      }
  }
  push_loads();
  const auto& p = sim.particles();
  std::vector<std::size_t> by_id(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    by_id[p.id[k]] = k;
  for (std::size_t k : by_id) {
    push(s.values, p.x[k]);
    push(s.values, p.v[k]);
    push(s.values, p.w[k]);
    s.values.push_back(sim.liquid().film[k]);
    s.ids.push_back(p.id[k]);
  }
  const auto& pairs = sim.neighbors().pairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto& st = pairs.state[k];
    push(s.values, Wet::state_of<SlidingFriction<>>(st).spring);
    s.values.push_back(Wet::state_of<Cap>(st).volume);
    s.ids.push_back(p.id[pairs.i[k]]);
    s.ids.push_back(p.id[pairs.j[k]]);
  }
  return s;
}

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

} // namespace

TEST_CASE("results are bitwise the same for any thread count", "[threads]") {
  const Snapshot one = run(1);
  REQUIRE(one.events > 0); // bridges formed and ruptured while the wedge sheared
  for (int threads : {2, 3}) {
    const Snapshot many = run(threads);
    CHECK(many.ids == one.ids);
    CHECK(many.events == one.events);
    CHECK(bitwise_equal(many.values, one.values));
  }
}

TEST_CASE("sorting storage during the wedge run changes nothing", "[threads]") {
  // sort_every = 1 reorders storage at every list rebuild, through the wedge's seam turns, its
  // wall histories and the example's carried bottom spheres (held by id): the state, compared
  // particle by particle through the ids, must be bitwise that of the unsorted run.
  const Snapshot plain = run(1);
  for (int threads : {1, 2, 3}) {
    const Snapshot sorted = run(threads, 1);
    CHECK(sorted.ids == plain.ids);
    CHECK(sorted.events == plain.events);
    CHECK(bitwise_equal(sorted.values, plain.values));
  }
}

TEST_CASE("a thread count below one is rejected", "[threads]") {
  using Dry = ContactModel<LinearViscoelastic<>>;
  Simulation<Dry>::Params p;
  p.threads = 0;
  CHECK_THROWS_WITH(Simulation<Dry>(Dry(), p), Has("threads"));
}

namespace {
/// n spheres of radius 0.5-1 mm at random in a periodic (x, y) box of the given side, at rest
/// or (moving) with random velocities and spins.
struct RandomBox {
  Particles<> p;
  Box<> box;
};
RandomBox random_box(unsigned seed, int n, double side, bool moving = false) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto vec = [&] {
    const double x = u(rng), y = u(rng), z = u(rng);
    return Vec3<double>(x, y, z);
  };
  RandomBox s{{}, Box<>(Vec3<double>::Zero(), Vec3<double>(side, side, side), true, true)};
  for (int k = 0; k < n; ++k) {
    const Vec3<double> x = vec() * side;
    const double r = 0.5e-3 * (1.0 + u(rng));
    Vec3<double> v = Vec3<double>::Zero(), w = Vec3<double>::Zero();
    if (moving) {
      v = (vec() - Vec3<double>::Constant(0.5)) * 0.1;
      w = vec() - Vec3<double>::Constant(0.5);
    }
    s.p.add(x, r, 2000.0, Motion::free, v, w);
  }
  return s;
}

using WetModel = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
/// A moving random packing twice over, for comparing the serial kernel (p, serial) with the
/// threaded one (q, threaded).
struct WetTwin {
  RandomBox scene;
  Particles<>& p = scene.p;
  const Box<>& box = scene.box;
  const WetModel model;
  NeighborList<WetModel> serial{0.2e-3, model.reach()}, threaded{0.2e-3, model.reach()};
  Particles<> q;
  ContactEvents<double> ev_serial, ev_threaded;
  PairForceBuffers<double, ContactEvents<double>> buffers;

  WetTwin(unsigned seed, int n, double side) : scene(random_box(seed, n, side, true)) {
    serial.rebuild(p, box);
    threaded.rebuild(p, box);
    q = p;
  }
};
} // namespace

TEST_CASE("the threaded kernel's split marks the particles threads share and who sums each",
          "[threads]") {
  // A random packing's list, split evenly for 2, 3 and 7 threads and unevenly (one split with an
  // empty share), checked pair by pair against the bounds (not through the incidence the split
  // itself reads). A particle left to one thread must have every pair in that thread's share
  // (else two threads would add to it at once); a marked one must have pairs in two shares. A
  // marked particle belongs to its last share: that thread's ghosts are exactly the slots of
  // earlier shares with a particle of its own, and each thread adds to no particle of another's.
  // The lane kernel's share stores (detail::derive_share, where the processor has the lanes)
  // gather exactly the particles outside the share's range that its slots and ghosts touch, and
  // write back each particle of the range (with pairs) from its last pair's share.
  using Dry = ContactModel<LinearViscoelastic<>>;
  auto [p, box] = random_box(77, 3000, 0.018);
  NeighborList<Dry> list(0.2e-3);
  list.rebuild(p, box);
  const auto& pairs = list.pairs();
  REQUIRE(pairs.size() > 5000);
  const std::size_t n = pairs.size();
  const std::vector<std::size_t> uneven{0, n / 5, n / 5, 3 * n / 4, n}, two{0, 2 * n / 3, n};
  for (const auto& split :
       {detail::ShareBalance().bounds(n, 2), detail::ShareBalance().bounds(n, 3),
        detail::ShareBalance().bounds(n, 7), uneven, two}) {
    const int threads = int(split.size()) - 1;
    const PairIncidence& inc = list.incidence(p.size());
    inc.split(split);
    REQUIRE(inc.split_for(threads));
    const auto& bounds = inc.bounds();
    std::vector<std::vector<int>> shares(p.size());
    for (int t = 0; t < threads; ++t)
      for (std::size_t k = bounds[std::size_t(t)]; k < bounds[std::size_t(t) + 1]; ++k) {
        for (Index a : {pairs.i[k], pairs.j[k]})
          if (shares[a].empty() || shares[a].back() != t)
            shares[a].push_back(t);
      }
    auto owned_by = [&](Index a, int t) { return shares[a].size() > 1 && shares[a].back() == t; };
    std::size_t marked = 0, wrong = 0, ghosts = 0, gathered = 0;
    for (std::size_t a = 0; a < p.size(); ++a) {
      marked += inc.straddling()[a];
      wrong += inc.straddling()[a] != (shares[a].size() > 1);
      for (int t = 0; t < threads; ++t) {
        wrong += inc.skip(t, false)[a] != (shares[a].size() > 1 && !owned_by(Index(a), t));
        wrong += inc.skip(t, true)[a] != !owned_by(Index(a), t);
      }
    }
    bool chained = true; // every share's ghosts in the share just before it
    for (int u = 0; u < threads; ++u) {
      std::vector<std::uint32_t> expected;
      for (std::size_t k = 0; k < bounds[std::size_t(u)]; ++k)
        if (owned_by(pairs.i[k], u) || owned_by(pairs.j[k], u)) {
          expected.push_back(std::uint32_t(k));
          chained = chained && k >= bounds[std::size_t(u) - 1];
        }
      wrong += inc.ghosts(u) != expected;
      ghosts += expected.size();
#if WETDEM_HAS_LANES
      const detail::Share mine = detail::share(p.size(), u, threads);
      std::vector<std::uint8_t> touched(p.size(), 0), scratch;
      for (std::size_t k = bounds[std::size_t(u)]; k < bounds[std::size_t(u) + 1]; ++k)
        touched[pairs.i[k]] = touched[pairs.j[k]] = 1;
      for (std::uint32_t k : expected)
        touched[pairs.i[k]] = touched[pairs.j[k]] = 1;
      std::vector<Index> halo, derived_halo;
      std::vector<std::pair<Index, int>> owners, derived_owners; // (particle, owner's share)
      for (std::size_t a = 0; a < p.size(); ++a) {
        if (touched[a] && (a < mine.begin || a >= mine.end))
          halo.push_back(Index(a));
        if (!shares[a].empty() && a >= mine.begin && a < mine.end)
          owners.emplace_back(Index(a), shares[a].back());
      }
      detail::LaneShare sh;
      detail::derive_share(sh, pairs, inc, u, mine, scratch);
      for (const detail::Share& run : sh.halo)
        for (std::size_t a = run.begin; a < run.end; ++a)
          derived_halo.push_back(Index(a));
      wrong += sh.runs.size() != sh.owner.size();
      for (std::size_t q = 0; q < sh.runs.size() && q < sh.owner.size(); ++q) {
        wrong += sh.runs[q].begin >= sh.runs[q].end;
        for (std::size_t a = sh.runs[q].begin; a < sh.runs[q].end; ++a)
          derived_owners.emplace_back(Index(a), sh.owner[q]);
      }
      wrong += derived_halo != halo;
      std::vector<Index> halo_owned;
      for (Index a : halo)
        if (shares[a].back() == u)
          halo_owned.push_back(a);
      wrong += sh.halo_owned != halo_owned;
      wrong += derived_owners != owners;
      wrong += sh.split != inc.split_id();
      gathered += halo.size();
#endif
    }
    CHECK(wrong == 0);
    CHECK(inc.ghosts_chained() == chained);
    // An empty share leaves its successor's ghosts two shares back: that split is not chained
    // (the kernel then waits at a barrier); two shares always are.
    if (split == uneven)
      CHECK(!chained);
    if (threads == 2)
      CHECK(chained);
    CHECK(marked > 0);
    CHECK(ghosts > 0);
#if WETDEM_HAS_LANES
    CHECK(gathered > 0);
#endif
    CHECK(marked < p.size() / 2); // a thin slice near the share boundaries
  }
  const PairIncidence& inc = list.incidence(p.size());
  // A ghost exactly on its share's lower neighbour's first slot is still chained: moving the
  // first bound of three shares onto share 2's first ghost changes neither share 2's owners nor
  // its ghosts (they depend on where share 2 starts).
  inc.split(detail::ShareBalance().bounds(n, 3));
  REQUIRE(!inc.ghosts(2).empty());
  const std::size_t first_ghost = inc.ghosts(2).front(), third = inc.bounds()[2];
  REQUIRE(first_ghost > 0);
  inc.split({0, first_ghost, third, n});
  REQUIRE(inc.ghosts(2).front() == first_ghost);
  CHECK(inc.ghosts_chained());
  CHECK_THROWS_AS(inc.split({0, n / 2, n - 1}), std::invalid_argument);    // misses the end
  CHECK_THROWS_AS(inc.split({0, n / 2, n / 3, n}), std::invalid_argument); // not rising
  CHECK_THROWS_AS(inc.split({n}), std::invalid_argument);                  // no share
}

TEST_CASE("threads meet across the smallest face of a shallow bed", "[threads]") {
  // Cell order runs slowest along the direction the particles reach furthest, so that two
  // threads' shares of the list are slabs across the bed's length and meet on its smallest face.
  // A loose random bed 60 x 6 x 12 mm (open box): cut across x, only particles within a pair's
  // reach (under 2.2 mm) of the cut can have pairs in both shares, at most 7 % of them (2 % do);
  // cut across z, the last direction of the cell numbering before, 13 % did.
  using Dry = ContactModel<LinearViscoelastic<>>;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles<> p;
  for (int k = 0; k < 4000; ++k)
    p.add({0.06 * u(rng), 0.006 * u(rng), 0.012 * u(rng)}, 0.5e-3 * (1.0 + u(rng)), 2000.0);
  const Box<> box(Vec3<double>::Zero(), Vec3<double>(0.06, 0.006, 0.012), false, false);
  NeighborList<Dry> list(0.2e-3);
  list.rebuild(p, box);
  const PairIncidence& inc = list.incidence(p.size());
  inc.split(detail::ShareBalance().bounds(list.pairs().size(), 2));
  const auto& mark = inc.straddling();
  const double shared = double(std::count(mark.begin(), mark.end(), 1)) / double(p.size());
  INFO("fraction of particles with pairs in both shares: " << shared);
  CHECK(shared > 0.005);
  CHECK(shared < 0.07);
}

TEST_CASE("a team smaller than the threads asked for still evaluates every share", "[threads]") {
  // Inside another parallel region (nesting off) the kernel's and the rebuild's regions get one
  // thread for three shares: that thread must take them all (the kernel's each with its own copy
  // of its ghosts), giving the serial list and the serial forces, history and events.
  WetTwin w(8, 1500, 0.014);
  auto &p = w.p, &q = w.q;
  auto &ev_serial = w.ev_serial, &ev_threaded = w.ev_threaded;
#ifdef _OPENMP
  const int levels = omp_get_max_active_levels();
  const int dynamic = omp_get_dynamic();
  omp_set_max_active_levels(1);
  omp_set_dynamic(0); // else the outer region may get one thread and the inner one three
#endif
  q.x[0] += Vec3<double>(1e-5, 0, 0); // a rebuild with a change to find: one particle moved
  p.x[0] = q.x[0];
  w.serial.rebuild(p, w.box);
#ifdef _OPENMP
#pragma omp parallel num_threads(2)
#pragma omp master
#endif
  w.threaded.rebuild(q, w.box, 3);
  const auto &ls = w.serial.pairs(), &lt = w.threaded.pairs();
  CHECK(ls.i == lt.i);
  CHECK(ls.j == lt.j);
  CHECK(ls.image == lt.image);
  for (bool lanes : {true, false}) {
    detail::lanes_enabled() = lanes;
    p.reset_forces(Vec3<double>(0, 0, -9.81));
    q.reset_forces(Vec3<double>(0, 0, -9.81));
    evaluate_pairs(w.model, p, w.serial.pairs(), w.box, 1e-5, ev_serial);
    int team = 0;
#ifdef _OPENMP
#pragma omp parallel num_threads(2)
#endif
    {
#ifdef _OPENMP
#pragma omp master
#endif
      {
        evaluate_pairs(w.model, q, w.threaded, w.box, 1e-5, ev_threaded, w.buffers, 3);
#ifdef _OPENMP
#pragma omp parallel num_threads(3)
        team = omp_get_num_threads();
#endif
      }
    }
    if (detail::usable_threads(3) == 3) {
      CHECK(team == 1); // the case under test did occur
      CHECK(w.threaded.incidence(q.size()).split_for(3));
    }
    CHECK(std::memcmp(p.f.data(), q.f.data(), p.size() * sizeof(p.f[0])) == 0);
    CHECK(std::memcmp(p.torque.data(), q.torque.data(), p.size() * sizeof(p.torque[0])) == 0);
  }
  detail::lanes_enabled() = true;
#ifdef _OPENMP
  omp_set_max_active_levels(levels);
  omp_set_dynamic(dynamic);
#endif
  REQUIRE(ev_serial.size() == ev_threaded.size());
  CHECK(ev_serial.size() > 0);
  for (std::size_t e = 0; e < ev_serial.size(); ++e) {
    CHECK(ev_serial.events()[e].contact == ev_threaded.events()[e].contact);
    CHECK(ev_serial.events()[e].kind == ev_threaded.events()[e].kind);
  }
  std::size_t different = 0;
  for (std::size_t k = 0; k < ls.size(); ++k) {
    const auto &a = ls.state[k], &b = lt.state[k];
    different += std::memcmp(&std::get<1>(a), &std::get<1>(b), sizeof(std::get<1>(a))) != 0;
    different += std::memcmp(std::get<2>(a).spring.data(), std::get<2>(b).spring.data(),
                             3 * sizeof(double)) != 0;
  }
  CHECK(different == 0);
}

namespace {
/// Feeds `windows` windows of calls to a ShareBalance whose threads take cost[t] seconds per
/// item (n items), as evaluate_pairs does: new bounds when asked, one record per thread per call.
std::vector<std::size_t> run_balance(detail::ShareBalance& balance, std::vector<double> cost,
                                     std::size_t n, int windows) {
  const int nt = int(cost.size());
  balance.prepare(nt);
  std::vector<std::size_t> b = balance.bounds(n, nt);
  for (int call = 0; call < windows * detail::ShareBalance::window; ++call) {
    if (balance.pending())
      b = balance.bounds(n, nt);
    for (int t = 0; t < nt; ++t) {
      const std::size_t items = b[std::size_t(t) + 1] - b[std::size_t(t)];
      balance.record(t, double(items) * cost[std::size_t(t)], items);
    }
    balance.update();
  }
  return b;
}
/// Largest difference between the threads' times for their shares, relative to the mean.
double time_spread(const std::vector<std::size_t>& b, const std::vector<double>& cost) {
  std::vector<double> time;
  for (std::size_t t = 0; t < cost.size(); ++t)
    time.push_back(double(b[t + 1] - b[t]) * cost[t]);
  const double mean = std::accumulate(time.begin(), time.end(), 0.0) / double(time.size());
  return (*std::max_element(time.begin(), time.end()) -
          *std::min_element(time.begin(), time.end())) /
         mean;
}
} // namespace

TEST_CASE("the pair shares follow the threads' measured speeds", "[threads]") {
  const std::size_t n = 90000;
  SECTION("equal speeds keep even shares") {
    detail::ShareBalance balance;
    const auto b = run_balance(balance, {1e-9, 1.04e-9}, n, 10); // within the 5 % tolerance
    CHECK(b == std::vector<std::size_t>{0, n / 2, n});
    CHECK_FALSE(balance.pending());
  }
  SECTION("a thread half as fast gets a third: both finish together") {
    detail::ShareBalance balance;
    const auto b = run_balance(balance, {2e-9, 1e-9}, n, 12);
    // Equal times: f0 * 2 = (1 - f0) * 1, so f0 = 1/3; the balance stops within its 5 %.
    CHECK(time_spread(b, {2e-9, 1e-9}) <= 0.05);
    CHECK(b[1] == Approx(n / 3.0).epsilon(0.05));
    CHECK(b.front() == 0);
    CHECK(b.back() == n);
  }
  SECTION("three threads share in proportion to their speeds") {
    detail::ShareBalance balance;
    const auto b = run_balance(balance, {3e-9, 1.5e-9, 1e-9}, n, 16); // speeds 1 : 2 : 3
    CHECK(time_spread(b, {3e-9, 1.5e-9, 1e-9}) <= 0.05);
    CHECK(double(b[1]) == Approx(n / 6.0).epsilon(0.05));
    CHECK(double(b[2] - b[1]) == Approx(n / 3.0).epsilon(0.05));
    CHECK(b[3] == n);
  }
  SECTION("a thread slow for many windows keeps a tenth of an even share") {
    detail::ShareBalance balance;
    run_balance(balance, {1e-9, 1e-3}, n, 30); // thread 1 a million times slower
    CHECK(balance.fractions()[1] > 0.04);      // 0.05, renormalised
    CHECK(balance.fractions()[1] < 0.06);
  }
  SECTION("one slow call in a window moves nothing") {
    detail::ShareBalance balance;
    balance.prepare(2);
    for (int call = 0; call < detail::ShareBalance::window; ++call) {
      balance.record(0, call == 3 ? 1e-2 : 1e-4, n / 2); // one call preempted for 10 ms
      balance.record(1, 1e-4, n / 2);
      balance.update();
    }
    CHECK(balance.windows() == 1);
    CHECK_FALSE(balance.pending());
  }
  SECTION("a split set by hand is measured as it ran") {
    // Equal speeds on shares of 1/7 and 6/7: the times differ, but the speeds (items per
    // second) do not, so the even fractions stay.
    detail::ShareBalance balance;
    balance.prepare(2);
    for (int call = 0; call < detail::ShareBalance::window; ++call) {
      balance.record(0, double(n / 7) * 1e-9, n / 7);
      balance.record(1, double(n - n / 7) * 1e-9, n - n / 7);
      balance.update();
    }
    CHECK(balance.windows() == 1);
    CHECK_FALSE(balance.pending());
    CHECK(balance.fractions()[0] == 0.5);
  }
}

TEST_CASE("shares moved by the balance leave the forces bitwise unchanged", "[threads]") {
  // The threaded kernel with the shares the balance chose for a thread three times as slow as
  // the other: the same bits as the serial kernel, history and events included.
  WetTwin w(5, 2000, 0.016);
  auto &p = w.p, &q = w.q;
  const Box<>& box = w.box;
  auto &serial = w.serial, &threaded = w.threaded;
  auto &ev_serial = w.ev_serial, &ev_threaded = w.ev_threaded;
  auto& buffers = w.buffers;
  const WetModel& model = w.model;
  const std::size_t n = threaded.pairs().size();
  run_balance(buffers.balance, {3e-9, 1e-9}, n, 12);
  for (int call = 0; call < 3; ++call) {
    detail::lanes_enabled() = call != 1; // the second call on the one-pair path
    p.reset_forces(Vec3<double>(0, 0, -9.81));
    q.reset_forces(Vec3<double>(0, 0, -9.81));
    evaluate_pairs(model, p, serial.pairs(), box, 1e-5, ev_serial);
    evaluate_pairs(model, q, threaded, box, 1e-5, ev_threaded, buffers, 2);
    if (detail::usable_threads(2) == 2) { // without OpenMP the serial kernel runs, unsplit
      const auto& bounds = threaded.incidence(q.size()).bounds();
      REQUIRE(bounds.size() == 3);
      CHECK(double(bounds[1]) == Approx(n / 4.0).epsilon(0.08)); // 1/4 for the slow thread
    }
    CHECK(std::memcmp(p.f.data(), q.f.data(), p.size() * sizeof(p.f[0])) == 0);
    CHECK(std::memcmp(p.torque.data(), q.torque.data(), p.size() * sizeof(p.torque[0])) == 0);
  }
  detail::lanes_enabled() = true;
  // History: the bridges formed on touching pairs and the springs' elongations.
  const auto& a = serial.pairs();
  const auto& b = threaded.pairs();
  REQUIRE(a.size() == b.size());
  std::size_t bridges = 0, different = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const auto &sa = a.state[k], &sb = b.state[k];
    bridges += std::get<1>(sa).rupture >= 0;
    different += std::memcmp(&std::get<1>(sa), &std::get<1>(sb), sizeof(std::get<1>(sa))) != 0;
    different += std::memcmp(std::get<2>(sa).spring.data(), std::get<2>(sb).spring.data(),
                             3 * sizeof(double)) != 0;
  }
  CHECK(bridges > 0);
  CHECK(different == 0);
  REQUIRE(ev_serial.size() == ev_threaded.size());
  for (std::size_t e = 0; e < ev_serial.size(); ++e) {
    CHECK(ev_serial.events()[e].contact == ev_threaded.events()[e].contact);
    CHECK(ev_serial.events()[e].kind == ev_threaded.events()[e].kind);
  }
}

TEST_CASE("splits with and without chained ghosts give the serial kernel's bits", "[threads]") {
  // Four shares, one of them empty, so that ghosts reach two shares back (the kernel then waits
  // at a barrier before any history is written), and two shares (chained: each thread waits for
  // its own ghosts' copy alone); several calls, so history carries over; both kernels.
  WetTwin w(9, 2000, 0.016);
  const std::size_t n = w.threaded.pairs().size();
  const std::vector<std::size_t> four{0, n / 4, n / 4, 3 * n / 4, n}, two{0, 3 * n / 5, n};
  for (const auto& split : {four, two}) {
    const int threads = int(split.size()) - 1;
    WetTwin t(9, 2000, 0.016);
    for (int call = 0; call < 4; ++call) {
      detail::lanes_enabled() = call != 2;
      t.p.reset_forces(Vec3<double>(0, 0, -9.81));
      t.q.reset_forces(Vec3<double>(0, 0, -9.81));
      const PairIncidence& inc = t.threaded.incidence(t.q.size());
      inc.split(split);
      CHECK(inc.ghosts_chained() == (threads == 2));
      evaluate_pairs(t.model, t.p, t.serial.pairs(), t.box, 1e-5, t.ev_serial);
      evaluate_pairs(t.model, t.q, t.threaded, t.box, 1e-5, t.ev_threaded, t.buffers, threads);
      CHECK(std::memcmp(t.p.f.data(), t.q.f.data(), t.p.size() * sizeof(t.p.f[0])) == 0);
      CHECK(std::memcmp(t.p.torque.data(), t.q.torque.data(), t.p.size() * sizeof(t.p.f[0])) == 0);
    }
    detail::lanes_enabled() = true;
    const auto &a = t.serial.pairs(), &b = t.threaded.pairs();
    std::size_t different = 0;
    for (std::size_t k = 0; k < a.size(); ++k)
      different += std::memcmp(std::get<2>(a.state[k]).spring.data(),
                               std::get<2>(b.state[k]).spring.data(), 3 * sizeof(double)) != 0;
    CHECK(different == 0);
    CHECK(t.ev_serial.size() == t.ev_threaded.size());
  }
}

TEST_CASE("the threaded kernel measures its threads for the balance", "[threads]") {
  // Sixteen two-thread evaluations close one window of the balance, on the lane kernel's path
  // and on the one-pair path.
  if (detail::usable_threads(2) < 2)
    return; // without OpenMP nothing is split
  auto [p, box] = random_box(9, 1500, 0.014);
  using Dry = ContactModel<LinearViscoelastic<>>;
  NeighborList<Dry> list(0.2e-3);
  list.rebuild(p, box);
  NoEvents none;
  for (bool lanes : {true, false}) {
    detail::lanes_enabled() = lanes;
    PairForceBuffers<double, NoEvents> buffers;
    for (int call = 0; call < detail::ShareBalance::window; ++call) {
      p.reset_forces(Vec3<double>(0, 0, -9.81));
      evaluate_pairs(Dry(), p, list, box, 1e-5, none, buffers, 2);
    }
    CHECK(buffers.balance.windows() == 1);
  }
  detail::lanes_enabled() = true;
}

TEST_CASE("the integrator's then() sees every particle once, right after its drift", "[threads]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Particles<double> p;
  for (int k = 0; k < 5000; ++k) {
    p.add(Vec3<double>(u(rng), u(rng), u(rng)), 1e-3, 2500.0, Motion::free,
          Vec3<double>(u(rng), u(rng), u(rng)));
    p.f.back() = Vec3<double>(u(rng), u(rng), u(rng)) * 1e-4;
    p.torque.back() = Vec3<double>(u(rng), u(rng), u(rng)) * 1e-8;
  }
  const double dt = 1e-5;
  for (const auto& [threads, rotation] :
       {std::pair{1, Rotation::on}, std::pair{2, Rotation::on}, std::pair{3, Rotation::on},
        std::pair{2, Rotation::off}}) {
    Particles<double> plain = p;
    VelocityVerlet<double>::first_half(plain, dt, 1, rotation);
    Particles<double> q = p;
    std::vector<int> seen(q.size(), 0);
    std::vector<Vec3<double>> x_then(q.size());
    VelocityVerlet<double>::first_half(q, dt, threads, rotation,
                                       [&](std::size_t begin, std::size_t end) {
                                         for (std::size_t k = begin; k < end; ++k) {
                                           ++seen[k];
                                           x_then[k] = q.x[k];
                                         }
                                       });
    CHECK(std::count(seen.begin(), seen.end(), 1) == long(q.size()));
    CHECK(std::memcmp(q.x.data(), plain.x.data(), q.size() * sizeof(Vec3<double>)) == 0);
    CHECK(std::memcmp(q.v.data(), plain.v.data(), q.size() * sizeof(Vec3<double>)) == 0);
    CHECK(std::memcmp(q.w.data(), plain.w.data(), q.size() * sizeof(Vec3<double>)) == 0);
    CHECK(std::memcmp(x_then.data(), plain.x.data(), q.size() * sizeof(Vec3<double>)) == 0);
    CHECK((std::memcmp(q.w.data(), p.w.data(), q.size() * sizeof(Vec3<double>)) == 0) ==
          (rotation == Rotation::off)); // spins kicked only with rotation on
  }
}

TEST_CASE("evaluate_pairs' then() gets every range once, its forces final", "[threads]") {
  // beside() must come first for each range, on the same thread, with the range unmoved. then()
  // records its range's forces when called and, after settled(), overwrites the range's positions,
  // velocities and spins with NaN (as a kick changes velocities): a thread still reading them for
  // the kernel (the one-pair blocks of the lane kernels read them in place) would make forces
  // differ from the serial kernel's. Storage in the list's cell order, so that a thread's range is
  // mostly summed by itself and its write-back waits for no one (the case where only settled()
  // keeps another thread's reads safe); the spheres move between calls and the lists are rebuilt,
  // so bridges form and rupture (one-pair blocks). Two to four threads (four: an uneven split on
  // the barrier path), both kernels.
  for (int threads : {2, 3, 4})
    for (bool lanes : {true, false}) {
      detail::lanes_enabled() = lanes;
      WetTwin t(13, 2000, 0.016);
      NeighborList<WetModel> sorter{0.2e-3, t.model.reach()};
      sorter.rebuild(t.p, t.box);
      t.p.permute(sorter.order());
      t.serial.rebuild(t.p, t.box);
      t.threaded.rebuild(t.p, t.box);
      t.q = t.p;
      std::size_t events = 0;
      for (int call = 0; call < 12; ++call) {
        t.p.reset_forces(Vec3<double>(0, 0, -9.81));
        t.q.reset_forces(Vec3<double>(0, 0, -9.81));
        if (threads == 4) {
          const std::size_t n = t.threaded.pairs().size();
          t.threaded.incidence(t.q.size()).split({0, n / 4, n / 4, 3 * n / 4, n});
        }
        t.ev_serial.clear();
        t.ev_threaded.clear();
        evaluate_pairs(t.model, t.p, t.serial.pairs(), t.box, 1e-5, t.ev_serial);
        const std::vector<Vec3<double>> x = t.q.x, v = t.q.v, w = t.q.w;
        std::vector<Vec3<double>> f_then(t.q.size()), torque_then(t.q.size());
        std::vector<int> seen(t.q.size(), 0), beside_on(t.q.size(), -1);
        std::vector<char> unmoved(t.q.size(), 0);
        evaluate_pairs(
            t.model, t.q, t.threaded, t.box, 1e-5, t.ev_threaded, t.buffers, threads,
            [&](std::size_t begin, std::size_t end, int on) {
              for (std::size_t k = begin; k < end; ++k) {
                beside_on[k] = beside_on[k] == -1 ? on : -2; // -2: seen twice
                unmoved[k] = t.q.x[k] == x[k] && t.q.v[k] == v[k] && t.q.w[k] == w[k];
              }
            },
            [&](std::size_t begin, std::size_t end, int on, const auto& settled) {
              for (std::size_t k = begin; k < end; ++k) {
                seen[k] += beside_on[k] == on ? 1 : 100; // beside() first, same thread
                f_then[k] = t.q.f[k];
                torque_then[k] = t.q.torque[k];
              }
              settled();
              const Vec3<double> nan =
                  Vec3<double>::Constant(std::numeric_limits<double>::quiet_NaN());
              for (std::size_t k = begin; k < end; ++k)
                t.q.x[k] = t.q.v[k] = t.q.w[k] = nan;
            });
        t.q.x = x;
        t.q.v = v;
        t.q.w = w;
        CHECK(std::count(seen.begin(), seen.end(), 1) == long(t.q.size()));
        CHECK(std::count(unmoved.begin(), unmoved.end(), 1) == long(t.q.size()));
        CHECK(std::memcmp(f_then.data(), t.p.f.data(), t.p.size() * sizeof(t.p.f[0])) == 0);
        CHECK(std::memcmp(torque_then.data(), t.p.torque.data(), t.p.size() * sizeof(t.p.f[0])) ==
              0);
        REQUIRE(t.ev_serial.size() == t.ev_threaded.size());
        events += t.ev_serial.size();
        for (Particles<>* s : {&t.p, &t.q}) // both twins move alike
          for (std::size_t k = 0; k < s->size(); ++k) {
            s->v[k] += 1e-4 * s->inv_m[k] * s->f[k];
            s->x[k] += 1e-4 * s->v[k];
          }
        if (call % 4 == 3) {
          t.serial.rebuild(t.p, t.box);
          t.threaded.rebuild(t.q, t.box, threads);
        }
      }
      CHECK(events > 0);
    }
  detail::lanes_enabled() = true;
}

TEST_CASE("evaluate_pairs' first() runs ahead of the kernel, and a stale verdict stops it",
          "[threads]") {
  // first() is the driver's first half of the step (kick, drift, force reset) on each thread's
  // range, inside the kernel's region: forces, motion and events must be bitwise those of the
  // separate calls (the serial first half, then the serial kernel), each particle passed once.
  // Every fourth call one share's first() (a different share each time) reports stale lists:
  // every first() still runs, nothing is evaluated (the forces stay the reset ones, no event,
  // no beside() or then()) and the call returns false; after a rebuild the kernel without a
  // first() must again give the serial bits. One to four threads, both kernels, and a team of
  // one thread for three or four shares (nested inside another region).
  const double dt = 1e-5;
  const Vec3<double> g(0, 0, -9.81);
#ifdef _OPENMP
  const int levels = omp_get_max_active_levels();
  const int dynamic = omp_get_dynamic();
  omp_set_max_active_levels(1);
  omp_set_dynamic(0);
#endif
  for (int threads : {1, 2, 3, 4})
    for (bool nested : {false, true})
      for (bool lanes : {true, false}) {
        if (nested && threads < 3)
          continue;
        detail::lanes_enabled() = lanes;
        WetTwin t(17, 2000, 0.016);
        const int nt = detail::usable_threads(threads);
        auto in_team = [&](const auto& call) { // on a team of one when nested
          if (!nested) {
            call();
            return;
          }
#ifdef _OPENMP
#pragma omp parallel num_threads(2)
#pragma omp master
#endif
          call();
        };
        std::size_t events = 0;
        for (int call = 0; call < 12; ++call) {
          const bool stale = call % 4 == 3;
          const int stale_share = (call / 4) % nt;
          VelocityVerlet<>::first_half(t.p, dt, 1, Rotation::on, [&](std::size_t b, std::size_t e) {
            t.p.reset_forces(g, b, e);
          });
          const std::vector<Vec3<double>> reset = t.p.f;
          if (stale)
            t.serial.rebuild(t.p, t.box);
          t.ev_serial.clear();
          t.ev_threaded.clear();
          evaluate_pairs(t.model, t.p, t.serial.pairs(), t.box, dt, t.ev_serial);
          std::vector<int> passed(t.q.size(), 0);
          int later = 0;
          auto count = [&] {
#ifdef _OPENMP
#pragma omp atomic
#endif
            ++later;
          };
          bool evaluated = false;
          in_team([&] {
            evaluated = evaluate_pairs(
                t.model, t.q, t.threaded, t.box, dt, t.ev_threaded, t.buffers, threads,
                [&](std::size_t begin, std::size_t end, int share) {
                  VelocityVerlet<>::first_half(t.q, dt, begin, end, Rotation::on,
                                               [&](std::size_t b, std::size_t e) {
                                                 t.q.reset_forces(g, b, e);
                                                 for (std::size_t k = b; k < e; ++k)
                                                   ++passed[k];
                                               });
                  return !(stale && share == stale_share);
                },
                [&](std::size_t, std::size_t, int) { count(); },
                [&](std::size_t, std::size_t, int, const auto&) { count(); });
          });
          CHECK(std::count(passed.begin(), passed.end(), 1) == long(t.q.size()));
          CHECK(evaluated == !stale);
          if (stale) {
            CHECK(later == 0);
            CHECK(t.ev_threaded.size() == 0);
            CHECK(std::memcmp(t.q.f.data(), reset.data(), t.p.size() * sizeof(t.p.f[0])) == 0);
            t.threaded.rebuild(t.q, t.box, threads);
            in_team([&] {
              evaluate_pairs(t.model, t.q, t.threaded, t.box, dt, t.ev_threaded, t.buffers,
                             threads);
            });
          } else {
            CHECK(later == 2 * nt);
          }
          // (after the rebuilds, which wrap positions into the box)
          CHECK(std::memcmp(t.q.x.data(), t.p.x.data(), t.p.size() * sizeof(t.p.x[0])) == 0);
          CHECK(std::memcmp(t.q.v.data(), t.p.v.data(), t.p.size() * sizeof(t.p.v[0])) == 0);
          CHECK(std::memcmp(t.q.f.data(), t.p.f.data(), t.p.size() * sizeof(t.p.f[0])) == 0);
          CHECK(std::memcmp(t.q.torque.data(), t.p.torque.data(), t.p.size() * sizeof(t.p.f[0])) ==
                0);
          REQUIRE(t.ev_serial.size() == t.ev_threaded.size());
          for (std::size_t e = 0; e < t.ev_serial.size(); ++e) {
            CHECK(t.ev_serial.events()[e].contact == t.ev_threaded.events()[e].contact);
            CHECK(t.ev_serial.events()[e].kind == t.ev_threaded.events()[e].kind);
          }
          events += t.ev_serial.size();
          for (Particles<>* s : {&t.p, &t.q}) // the second half, for the next call's first
            VelocityVerlet<>::second_half(*s, dt);
        }
        CHECK(events > 0);
      }
  detail::lanes_enabled() = true;
#ifdef _OPENMP
  omp_set_max_active_levels(levels);
  omp_set_dynamic(dynamic);
#endif
}

TEST_CASE("the driver rebuilds its lists at the step a sphere passes half the skin", "[threads]") {
  // One sphere in free flight at 0.1 m/s (dt 1e-5 s: 1 um per step, skin 0.2 mm) and one at
  // rest 5 mm away: after priming, the list must be rebuilt exactly at the steps where the
  // flyer's travel since the last rebuild exceeds half the skin (checked here on its own
  // record of where the last rebuild left it), whether the skin check runs inside the pair
  // kernel's region or before it. A step that found the lists stale and went on with them
  // would never rebuild again.
  using Dry = ContactModel<LinearViscoelastic<>>;
  for (int threads : {1, 2}) {
    Simulation<Dry>::Params params;
    params.gravity = Vec3<double>::Zero();
    params.threads = threads;
    Simulation<Dry> sim(Dry(), params, Box<>());
    auto& p = sim.particles();
    p.add(Vec3<double>(0, 0, 0), 0.5e-3, 2000.0, Motion::free, Vec3<double>(0.1, 0, 0));
    p.add(Vec3<double>(0, 5e-3, 0), 0.5e-3, 2000.0);
    const double half_skin = 0.5 * params.skin;
    std::size_t expected = 1; // the priming rebuild
    Vec3<double> at_rebuild = p.x[0];
    for (int step = 0; step < 450; ++step) {
      sim.step();
      if ((p.x[0] - at_rebuild).squaredNorm() > half_skin * half_skin) {
        ++expected;
        at_rebuild = p.x[0];
      }
      REQUIRE(sim.neighbors().rebuilds() == expected);
    }
    CHECK(expected == 5); // every 100 or 101 steps
  }
}
