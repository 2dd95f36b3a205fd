// Threads change nothing: the same scene stepped with 1, 2 and 3 threads gives bitwise the same
// positions, velocities, spins, contact history, liquid and events. The scene is the small
// split-bottom wedge of the example (angular periodic seam, rotating walls, glued rough bottom)
// with films of initial condition A, so bridges form, move liquid and rupture while it shears.
// Sorting storage into cell order during that run changes nothing either. The split of the pair
// list between threads is checked against its definition.

#include "catch_compat.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>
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
  while (sim.time() < 0.12) {
    cell.step();
    s.events += sim.pair_events().size() + sim.wall_events().size();
  }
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
  for (int threads : {1, 2}) {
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

TEST_CASE("the threaded kernel's split marks exactly the particles two threads share",
          "[threads]") {
  // A random packing's list, split for 2, 3 and 7 threads: a particle left to one thread must
  // have every pair in that thread's share (else two threads would add to it at once), and a
  // marked one must have pairs in two shares (else it pays for storing without need). Checked
  // pair by pair against the bounds, not through the incidence the split itself reads.
  using Dry = ContactModel<LinearViscoelastic<>>;
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles<> p;
  for (int k = 0; k < 3000; ++k)
    p.add(Vec3<double>(u(rng), u(rng), u(rng)) * 0.018, 0.5e-3 * (1.0 + u(rng)), 2000.0);
  const Box<> box(Vec3<double>::Zero(), Vec3<double>(0.018, 0.018, 0.018), true, true);
  NeighborList<Dry> list(0.2e-3);
  list.rebuild(p, box);
  const auto& pairs = list.pairs();
  REQUIRE(pairs.size() > 5000);
  for (int threads : {2, 3, 7}) {
    const PairIncidence& inc = list.incidence(p.size());
    inc.split(detail::even_shares(pairs.size(), threads));
    REQUIRE(inc.split_for(threads));
    const auto& bounds = inc.bounds();
    std::vector<std::vector<int>> shares(p.size());
    for (int t = 0; t < threads; ++t)
      for (std::size_t k = bounds[std::size_t(t)]; k < bounds[std::size_t(t) + 1]; ++k)
        for (Index a : {pairs.i[k], pairs.j[k]})
          if (shares[a].empty() || shares[a].back() != t)
            shares[a].push_back(t);
    std::size_t marked = 0, wrong = 0;
    for (std::size_t a = 0; a < p.size(); ++a) {
      marked += inc.straddling()[a];
      wrong += inc.straddling()[a] != (shares[a].size() > 1);
    }
    CHECK(wrong == 0);
    CHECK(marked > 0);
    CHECK(marked < p.size() / 2); // a thin slice near the share boundaries
  }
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
    for (int t = 0; t < nt; ++t)
      balance.record(t, double(b[std::size_t(t) + 1] - b[std::size_t(t)]) * cost[std::size_t(t)]);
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
  SECTION("a stalled window cannot starve a thread") {
    detail::ShareBalance balance;
    run_balance(balance, {1e-9, 1e-3}, n, 30); // thread 1 a million times slower
    CHECK(balance.fractions()[1] > 0.04);      // a tenth of an even share, renormalised
  }
}

TEST_CASE("shares moved by the balance leave the forces bitwise unchanged", "[threads]") {
  // The threaded kernel with the shares the balance chose for a thread three times as slow as
  // the other: the same bits as the serial kernel, history and all.
  using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles<> p;
  for (int k = 0; k < 2000; ++k)
    p.add(Vec3<double>(u(rng), u(rng), u(rng)) * 0.016, 0.5e-3 * (1.0 + u(rng)), 2000.0,
          Motion::free, Vec3<double>(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 0.1,
          Vec3<double>(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
  const Box<> box(Vec3<double>::Zero(), Vec3<double>(0.016, 0.016, 0.016), true, true);
  const Wet model;
  NeighborList<Wet> serial(0.2e-3, model.reach()), threaded(0.2e-3, model.reach());
  serial.rebuild(p, box);
  threaded.rebuild(p, box);
  Particles<> q = p;
  ContactEvents<double> ev_serial, ev_threaded;
  PairForceBuffers<double, ContactEvents<double>> buffers;
  const std::size_t n = threaded.pairs().size();
  run_balance(buffers.balance, {3e-9, 1e-9}, n, 12);
  for (int call = 0; call < 3; ++call) {
    p.reset_forces(Vec3<double>(0, 0, -9.81));
    q.reset_forces(Vec3<double>(0, 0, -9.81));
    evaluate_pairs(model, p, serial.pairs(), box, 1e-5, ev_serial);
    evaluate_pairs(model, q, threaded, box, 1e-5, ev_threaded, buffers, 2);
    const auto& bounds = threaded.incidence(q.size()).bounds();
    CHECK(double(bounds[1]) == Approx(n / 4.0).epsilon(0.08)); // 1/4 for the slow thread
    CHECK(std::memcmp(p.f.data(), q.f.data(), p.size() * sizeof(p.f[0])) == 0);
    CHECK(std::memcmp(p.torque.data(), q.torque.data(), p.size() * sizeof(p.torque[0])) == 0);
  }
  CHECK(ev_serial.size() == ev_threaded.size());
}
