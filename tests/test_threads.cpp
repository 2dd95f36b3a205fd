// Threads change nothing: the same scene stepped with 1, 2 and 3 threads gives bitwise the same
// positions, velocities, spins, contact history, liquid and events. The scene is the small
// split-bottom wedge of the example (angular periodic seam, rotating walls, glued rough bottom)
// with films of initial condition A, so bridges form, move liquid and rupture while it shears.
// Sorting storage into cell order during that run changes nothing either. The split of the pair
// list between threads is checked against its definition.

#include "catch_compat.hpp"

#include <cstring>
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
