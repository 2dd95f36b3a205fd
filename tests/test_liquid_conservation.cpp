// Liquid migration in whole scenes: conservation and the V_max cap over a million bridge events,
// independence of the particle storage order, and the two initial conditions of the paper
// (Sec. II D) checked against brute-force pair searches.
//
// Set WETDEM_REPORT=1 in the environment to print the measured numbers.

#include "catch_compat.hpp"
#include "test_scale.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

#include "../bench/random_order.hpp"
#include "../bench/shaken_box.hpp"

using namespace wetdem_shaken;
using wetdem::Index;
using wetdem::ParticleId;

namespace {

constexpr T nl = nanolitre;

bool report() {
  return std::getenv("WETDEM_REPORT") != nullptr;
}

/// The 2000-sphere bed of the shaken box, poured once per process.
const Bed& shaken_bed() {
  static const Bed bed = pour(Config{});
  return bed;
}

/// A smaller settled bed (800 spheres, 21.8 mm square) for the initial conditions.
Config small_config() {
  Config c;
  c.particles = 800;
  c.cells_xy = 5;
  return c;
}
const Bed& small_bed() {
  static const Bed bed = pour(small_config());
  return bed;
}

/// Eq. 3 evaluated here: S_c = (1 + theta/2) V^(1/3), theta = 20 deg.
T rupture_distance(T volume) {
  const T theta = T(20) * wetdem::pi<T> / T(180);
  return (T(1) + theta / T(2)) * std::cbrt(volume);
}

std::uint64_t bits(T v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

/// Brute-force gaps of every pair of a bed (O(N^2), nearest periodic image in x and y).
struct PairGap {
  ParticleId a, b; // a < b
  T gap;
};
std::vector<PairGap> all_gaps(const wetdem::Particles<T>& p, T lx, T ly, T widest) {
  std::vector<PairGap> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      Vec3<T> d = p.x[j] - p.x[i];
      d[0] -= lx * std::round(d[0] / lx);
      d[1] -= ly * std::round(d[1] / ly);
      const T gap = d.norm() - p.r[i] - p.r[j];
      if (gap <= widest) {
        const ParticleId a = p.id[i], b = p.id[j];
        out.push_back({std::min(a, b), std::max(a, b), gap});
      }
    }
  return out;
}

/// Bridge volumes of the bonded pairs of a list, by (id_i, id_j).
std::map<std::pair<ParticleId, ParticleId>, T> bridges_by_id(const Sim& sim) {
  std::map<std::pair<ParticleId, ParticleId>, T> out;
  const auto& p = sim.particles();
  const auto& l = sim.neighbors().pairs();
  for (std::size_t k = 0; k < l.size(); ++k) {
    const auto& b = Model::state_of<Capillary>(l.state[k]);
    if (!Capillary::bonded(b))
      continue;
    const ParticleId a = p.id[l.i[k]], c = p.id[l.j[k]];
    out[{std::min(a, c), std::max(a, c)}] = b.volume;
  }
  return out;
}

/// The whole liquid and particle state of a scene, bit for bit, keyed by particle ids.
struct Snapshot {
  std::vector<std::uint64_t> x, v, film;                                   // by id
  std::vector<std::tuple<ParticleId, ParticleId, std::uint64_t>> pairs;    // bonded, by id pair
  std::vector<std::tuple<ParticleId, std::uint32_t, std::uint64_t>> walls; // bonded, by id, wall
};

Snapshot snapshot(const ShakenBox& box) {
  const Sim& sim = box.sim();
  const auto& p = sim.particles();
  const std::size_t n = p.size();
  Snapshot s;
  s.x.resize(3 * n);
  s.v.resize(3 * n);
  s.film.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const ParticleId id = p.id[k];
    for (int d = 0; d < 3; ++d) {
      s.x[3 * id + d] = bits(p.x[k][d]);
      s.v[3 * id + d] = bits(p.v[k][d]);
    }
    s.film[id] = bits(sim.liquid().film[k]);
  }
  for (const auto& [key, volume] : bridges_by_id(sim))
    s.pairs.emplace_back(key.first, key.second, bits(volume));
  sim.walls().each_contact_list([&](const auto& list, std::size_t) {
    for (std::size_t k = 0; k < list.size(); ++k) {
      const auto& b = Model::state_of<Capillary>(list.state[k]);
      if (Capillary::bonded(b))
        s.walls.emplace_back(p.id[list.particle[k]], list.wall[k], bits(b.volume));
    }
  });
  std::sort(s.walls.begin(), s.walls.end());
  return s;
}

/// Runs the shaken box for `steps` steps with every bridge scanned after each step.
Tally run_checked(ShakenBox& box, std::uint64_t steps) {
  Tally t = box.begin();
  for (std::uint64_t s = 0; s < steps; ++s) {
    box.step(t);
    box.check(t);
  }
  box.finish(t);
  return t;
}

} // namespace

TEST_CASE("shaken box: a million bridge events conserve liquid to 1e-12, 0 <= V_b <= V_max",
          "[liquid][conservation]") {
  // 2000 spheres, films of 50 nl, V_max = 40 nl, initial condition A, vibrated floor under a lid.
  // Every step all bridges and films are scanned; the total is compared with the start every
  // 1000 steps and at the end. The run stops early at the first out-of-range or NaN volume.
  const Config c;
  const Bed& bed = shaken_bed();
  REQUIRE(bed.size() >= 2000);
  ShakenBox box(c, bed);
  const T vmax = c.max_volume;
  Tally t = box.begin();
  // Initial condition A puts exactly N V_f0 into films and bridges.
  CHECK(std::abs(t.start.total() - T(bed.size()) * c.film_volume) <=
        1e-12 * T(bed.size()) * c.film_volume);
  const std::uint64_t target = scaled(1000000); // WETDEM_TEST_SCALE shortens it
  while (t.events() < target && !t.violated()) {
    box.step(t);
    box.check(t);
    if (t.steps % 1000 == 0)
      box.check_balance(t);
  }
  box.finish(t);
  if (report())
    std::printf("[conservation] %zu spheres, %llu steps (t = %.3f s), %llu events (%llu formed, "
                "%llu ruptured, %llu wet ruptures, %llu at walls); relative error %.3e, largest "
                "drift %.3e; max V_b / V_max = %.17g, min V_b = %g, min film = %g m^3\n",
                bed.size(), (unsigned long long)t.steps, box.sim().time(),
                (unsigned long long)t.events(), (unsigned long long)t.formed,
                (unsigned long long)t.ruptured, (unsigned long long)t.wet_ruptures,
                (unsigned long long)t.wall_events, t.relative_error(), t.max_drift,
                t.max_bridge / vmax, t.min_bridge, t.min_film);
  INFO("steps " << t.steps << ", events " << t.events() << ", bridges above V_max " << t.over_max
                << ", negative " << t.negative << ", NaN or infinite volumes " << t.non_finite);
  // Rounding in eq. 4 must not leave a bridge above V_max: a later rupture next to it with
  // nothing to give would split the overflow as 0/0 and turn films into NaN.
  CHECK(t.non_finite == 0);
  CHECK(t.over_max == 0);
  CHECK(t.negative == 0);
  // A film that gives all it holds ends at 0, not at minus one ulp. Fails at present when a
  // particle forms several bridges in one step (see the eq. 4 test with several new bridges).
  CHECK(t.min_film >= 0);
  REQUIRE(t.events() >= target);
  CHECK(t.wet_ruptures > scaled(100000)); // liquid really moved, not only dry contacts
  CHECK(t.max_bridge <= vmax * (1 + std::numeric_limits<T>::epsilon()));
  CHECK(t.max_bridge >= vmax * (1 - 1e-12)); // the cap was reached
  CHECK(t.min_bridge >= 0);
  CHECK(t.relative_error() <= 1e-12);
  CHECK(t.max_drift <= 1e-12);
}

TEST_CASE("shaken box: liquid state and positions do not depend on the particle storage order",
          "[liquid][determinism]") {
  // The same run twice: once as loaded, once with storage shuffled before the run and again in
  // its middle. Positions, velocities, films per id and bridge volumes per id pair must agree
  // bit for bit, for both rule orders.
  const auto order = GENERATE(wetdem::RuleOrder::simultaneous, wetdem::RuleOrder::sequential);
  Config c;
  c.order = order;
  const Bed& bed = shaken_bed();
  const std::uint64_t half = 1500;

  ShakenBox plain(c, bed);
  Tally t1 = run_checked(plain, 2 * half);

  ShakenBox shuffled(c, bed);
  shuffled.sim().reorder(wetdem_bench::random_order(bed.size(), 11));
  Tally t2 = shuffled.begin();
  for (std::uint64_t s = 0; s < 2 * half; ++s) {
    if (s == half)
      shuffled.sim().reorder(wetdem_bench::random_order(bed.size(), 12));
    shuffled.step(t2);
    shuffled.check(t2);
  }
  shuffled.finish(t2);

  // The same run with storage sorted into cell order at every list rebuild, and at every third
  // rebuild with two threads.
  Config cs = c;
  cs.sort_every = 1;
  ShakenBox sorted(cs, bed);
  Tally t3 = run_checked(sorted, 2 * half);
  Config ct = c;
  ct.sort_every = 3;
  ct.threads = 2;
  ShakenBox threaded(ct, bed);
  Tally t4 = run_checked(threaded, 2 * half);

  INFO((order == wetdem::RuleOrder::simultaneous ? "simultaneous" : "sequential")
       << ": " << t1.events() << " events, " << t1.wet_ruptures << " wet ruptures");
  if (report())
    std::printf("[determinism] %s: %llu steps, %llu events (%llu wet ruptures), relative error "
                "%.2e\n",
                order == wetdem::RuleOrder::simultaneous ? "simultaneous" : "sequential",
                (unsigned long long)t1.steps, (unsigned long long)t1.events(),
                (unsigned long long)t1.wet_ruptures, t1.relative_error());
  CHECK(t1.wet_ruptures > 3000);
  CHECK(!t1.violated());
  CHECK(!t2.violated());
  CHECK(t1.relative_error() <= 1e-12);
  CHECK(t1.formed == t2.formed);
  CHECK(t1.ruptured == t2.ruptured);
  CHECK(t1.wet_ruptures == t2.wet_ruptures);

  const Snapshot a = snapshot(plain), b = snapshot(shuffled);
  REQUIRE(a.pairs.size() > 1000);
  std::size_t x_diff = 0, v_diff = 0, film_diff = 0;
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    x_diff += a.x[k] != b.x[k];
    v_diff += a.v[k] != b.v[k];
  }
  for (std::size_t k = 0; k < a.film.size(); ++k)
    film_diff += a.film[k] != b.film[k];
  CHECK(x_diff == 0);
  CHECK(v_diff == 0);
  CHECK(film_diff == 0);
  CHECK(a.pairs == b.pairs);
  CHECK(a.walls == b.walls);

  // Sorting did move particles in storage (ids no longer in storage order).
  std::size_t moved = 0;
  for (std::size_t k = 0; k < bed.size(); ++k)
    moved += sorted.sim().particles().id[k] != k;
  CHECK(moved > bed.size() / 2);
  // The sorted and the threaded runs end as the plain run does, bit for bit.
  auto same_as_plain = [&](const Tally& t, ShakenBox& box) {
    const Snapshot s = snapshot(box);
    CHECK(!t.violated());
    CHECK(t.wet_ruptures == t1.wet_ruptures);
    CHECK(t.formed == t1.formed);
    CHECK(t.ruptured == t1.ruptured);
    CHECK(s.x == a.x);
    CHECK(s.v == a.v);
    CHECK(s.film == a.film);
    CHECK(s.pairs == a.pairs);
    CHECK(s.walls == a.walls);
  };
  same_as_plain(t3, sorted);
  same_as_plain(t4, threaded);
}

TEST_CASE("initial condition B spreads the liquid evenly over the pairs within S_c(V_b0)",
          "[liquid][initial]") {
  const Config c = small_config();
  const Bed& bed = small_bed();
  Sim sim(make_model(c), {table_dt(c), c.skin, Vec3<T>(0, 0, -c.gravity)}, bed.box(),
          make_liquid(c));
  for (std::size_t k = 0; k < bed.size(); ++k)
    sim.particles().add(bed.x[k], bed.r[k], c.density);
  sim.walls().add(Wall(Vec3<T>::Zero(), Vec3<T>(0, 0, 1)));
  sim.detect();
  const std::size_t n = bed.size();
  const T total = T(n) * c.film_volume;
  const auto out = wetdem::spread_over_pairs(sim.model(), sim.particles(), sim.neighbors(),
                                             sim.domain(), sim.liquid(), total);

  // Brute force: every pair within S_c(V_max), ranked by gap (touching pairs count as gap 0).
  auto gaps = all_gaps(sim.particles(), bed.lx, bed.ly, rupture_distance(c.max_volume));
  for (auto& g : gaps)
    g.gap = std::max(g.gap, T(0));
  std::stable_sort(gaps.begin(), gaps.end(),
                   [](const PairGap& u, const PairGap& w) { return u.gap < w.gap; });
  // The fixed point: the largest P with gap_P <= S_c(total / P).
  std::size_t P = 0;
  for (std::size_t m = 1; m <= gaps.size(); ++m)
    if (gaps[m - 1].gap <= rupture_distance(total / T(m)))
      P = m;
  REQUIRE(P > 0);
  const T v0 = total / T(P);
  std::size_t touching = 0, window = 0;
  for (const auto& g : gaps) {
    touching += g.gap == 0;
    window += g.gap > gaps[P - 1].gap && g.gap <= rupture_distance(v0);
  }
  if (report())
    std::printf("[initial B] %zu spheres, films of %.0f nl -> V_b0 = %.3f nl on %zu pairs (%zu "
                "touching, %.2f per particle); widest gap %.4f mm, S_c(V_b0) = %.4f mm; %zu "
                "unchosen pairs between them\n",
                n, c.film_volume / nl, out.volume / nl, out.pairs, touching,
                2.0 * double(out.pairs) / double(n), out.widest_gap * 1e3, out.rupture * 1e3,
                window);
  CHECK(out.pairs == P);
  CHECK(out.volume == Approx(v0).epsilon(1e-15));
  CHECK(out.pairs > touching); // near pairs hold liquid too
  CHECK(std::abs(out.volume * T(out.pairs) - total) <= 1e-12 * total);
  // The fixed point holds: the widest chosen pair would not rupture, and adding the next one
  // would shrink S_c below its gap. Every pair not chosen is beyond S_c(total / rank).
  CHECK(gaps[P - 1].gap <= rupture_distance(v0));
  CHECK(out.widest_gap == Approx(gaps[P - 1].gap).margin(1e-15));
  if (P < gaps.size())
    CHECK(gaps[P].gap > rupture_distance(total / T(P + 1)));
  std::size_t beyond_bad = 0;
  for (std::size_t m = P + 1; m <= gaps.size(); ++m)
    beyond_bad += !(gaps[m - 1].gap > rupture_distance(total / T(m)));
  CHECK(beyond_bad == 0);

  // Every chosen pair holds exactly V_b0, every other pair nothing, films are empty.
  const auto volumes = bridges_by_id(sim);
  std::size_t chosen_wrong = 0, other_wet = 0;
  for (std::size_t m = 0; m < gaps.size(); ++m) {
    const auto it = volumes.find({gaps[m].a, gaps[m].b});
    const T v = it == volumes.end() ? T(0) : it->second;
    if (m < P)
      chosen_wrong += !(it != volumes.end() && v == out.volume);
    else
      other_wet += v != 0;
  }
  std::size_t wet_listed = 0;
  for (const auto& kv : volumes)
    wet_listed += kv.second > 0;
  CHECK(chosen_wrong == 0);
  CHECK(other_wet == 0);
  CHECK(wet_listed == P); // no pair beyond S_c(V_max) holds liquid either
  const auto& film = sim.liquid().film;
  CHECK(std::all_of(film.begin(), film.end(), [](T f) { return f == 0; }));
  const auto bal = sim.liquid().balance<Model>(sim.neighbors().pairs(), sim.walls());
  CHECK(std::abs(bal.total() - total) <= 1e-12 * total);
}

TEST_CASE("initial condition A: bridges from films at every contact, spikes at 0 and V_max",
          "[liquid][initial]") {
  const Config c = small_config();
  const Bed& bed = small_bed();
  Sim sim(make_model(c), {table_dt(c), c.skin, Vec3<T>(0, 0, -c.gravity)}, bed.box(),
          make_liquid(c));
  for (std::size_t k = 0; k < bed.size(); ++k)
    sim.particles().add(bed.x[k], bed.r[k], c.density);
  sim.detect();
  const std::size_t n = bed.size();
  const std::size_t formed =
      wetdem::wet_films_then_bridges(sim.model(), sim.particles(), sim.neighbors().pairs(),
                                     sim.domain(), sim.liquid(), c.film_volume, std::uint64_t(7));

  const auto bal = sim.liquid().balance<Model>(sim.neighbors().pairs(), sim.walls());
  const T total = T(n) * c.film_volume;
  CHECK(std::abs(bal.total() - total) <= 1e-12 * total);

  // Brute force: the touching pairs; each must hold a bridge with 0 <= V_b <= V_max, and no
  // other pair a bridge.
  const auto gaps = all_gaps(sim.particles(), bed.lx, bed.ly, T(0));
  std::vector<std::pair<ParticleId, ParticleId>> touching;
  for (const auto& g : gaps)
    if (g.gap < 0)
      touching.push_back({g.a, g.b});
  const auto volumes = bridges_by_id(sim);
  CHECK(formed == touching.size());
  CHECK(volumes.size() == touching.size());
  const T vmax = c.max_volume;
  std::size_t missing = 0, out_of_range = 0, at_zero = 0, at_max = 0;
  std::map<int, std::size_t> histogram; // bins of 10 nl, V_b = V_max in its own bin
  std::map<int, std::size_t> spikes;    // V_b at a multiple of 10 nl (to 1e-10 relative)
  std::size_t at_multiple = 0;
  for (const auto& key : touching) {
    const auto it = volumes.find(key);
    if (it == volumes.end()) {
      ++missing;
      continue;
    }
    const T v = it->second;
    out_of_range += !(v >= 0 && v <= vmax);
    at_zero += v == 0;
    at_max += v == vmax;
    ++histogram[v == vmax ? 4 : int(std::floor(v / (10 * nl)))];
    const T tens = v / (10 * nl);
    if (std::abs(tens - std::round(tens)) < 1e-10) {
      ++at_multiple;
      ++spikes[int(std::round(tens))];
    }
  }
  const double share_zero = double(at_zero) / double(touching.size()),
               share_max = double(at_max) / double(touching.size());
  if (report()) {
    std::printf("[initial A] %zu spheres, %zu touching pairs (%.2f per particle): V_b = 0 for "
                "%.1f %%, = V_max for %.1f %%, at a multiple of 10 nl for %.1f %%\n",
                n, touching.size(), 2.0 * double(touching.size()) / double(n), 100 * share_zero,
                100 * share_max, 100.0 * double(at_multiple) / double(touching.size()));
    for (const auto& [bin, count] : histogram) {
      if (bin == 4)
        std::printf("  V_b = 40 nl:       %zu\n", count);
      else
        std::printf("  %2d <= V_b < %2d nl: %zu (%zu within 1e-9 nl of %d nl)\n", 10 * bin,
                    10 * bin + 10, count, spikes[bin], 10 * bin);
    }
  }
  CHECK(!touching.empty());
  CHECK(missing == 0);
  CHECK(out_of_range == 0);
  // A film that gives all it holds ends at 0, not at minus one ulp.
  const auto& film = sim.liquid().film;
  CHECK(*std::min_element(film.begin(), film.end()) >= 0);
  CHECK(share_zero > 0.05);
  CHECK(share_max > 0.05);
  // The spikes: most bridges sit exactly at a multiple of V_f0 - V_max = 10 nl.
  CHECK(double(at_multiple) / double(touching.size()) > 0.5);
}

// The two rule-level checks below pin down, with a few particles, the failures that the scene
// tests above can only run into by chance.

namespace {

/// A contact list made by hand: particles in a row, bridges on chosen pairs.
struct Row {
  Model model = make_model(Config{});
  wetdem::Particles<T> p;
  wetdem::PairList<Model::state_type> pairs;
  wetdem::Walls<Model, Wall> walls;
  Liquid liquid = make_liquid(Config{});
  wetdem::ContactEvents<T> pair_events, wall_events;

  explicit Row(int n) {
    for (int k = 0; k < n; ++k)
      p.add({3.0e-3 * k, 0, 0}, 1.1e-3, 2000);
    liquid.resize(p.size());
  }
  /// Bridge of `volume` between particles with ids a < b (a dry contact for volume 0).
  void bond(ParticleId a, ParticleId b, T volume) {
    Model::state_type s{};
    model.get<Capillary>().set_volume(Model::state_of<Capillary>(s), volume, 1.1e-3, 1.1e-3, false);
    pairs.push(p.index_of(a), p.index_of(b), wetdem::Box<T>::identity, s);
  }
  T& volume(std::size_t k) { return Model::state_of<Capillary>(pairs.state[k]).volume; }
  T& film(ParticleId id) { return liquid.film[p.index_of(id)]; }
  void rupture(std::size_t k) {
    pair_events.ruptured(Index(k), volume(k));
    Model::state_of<Capillary>(pairs.state[k]) = Capillary::state_type{};
  }
  void migrate() {
    liquid.migrate(model, p, pairs, walls, pair_events, wall_events);
    pair_events.clear();
  }
};

} // namespace

TEST_CASE("eq. 4 at the cap: bridges formed from two films stay within V_max, films stay finite "
          "and non-negative",
          "[liquid][conservation]") {
  // Films V_f^0, V_f^1 uniform in [0, 60 nl] meet in a new bridge 0-1 (eq. 4); particle 0 also
  // has a dry contact with particle 2, which ruptures in the next step (eq. 6 with V_b = 0).
  // Rounding must neither leave the bridge above V_max (the dry rupture would then split the
  // overflow as 0/0 and make films 0 and 1 NaN) nor a film below zero when it gives all it holds,
  // and the liquid must balance.
  std::mt19937_64 rng(5);
  const T vmax = Config{}.max_volume;
  std::size_t above = 0, far_above = 0, negative = 0, not_finite = 0, unbalanced = 0;
  const int trials = 20000;
  for (int trial = 0; trial < trials; ++trial) {
    Row row(3);
    const T f0 = 60 * nl * uniform01(rng), f1 = 60 * nl * uniform01(rng);
    row.film(0) = f0;
    row.film(1) = f1;
    row.bond(0, 1, 0); // formed this step, dry, as the force loop leaves it
    row.bond(0, 2, 0);
    row.pair_events.formed(0, 0.0);
    row.migrate();
    const T v = row.volume(0);
    above += v > vmax;
    far_above += v > vmax * (1 + std::numeric_limits<T>::epsilon());
    negative += row.film(0) < 0 || row.film(1) < 0;
    unbalanced += std::abs(row.film(0) + row.film(1) + v - (f0 + f1)) > 1e-15 * (f0 + f1);
    row.rupture(1);
    row.migrate();
    not_finite +=
        !std::isfinite(row.film(0)) || !std::isfinite(row.film(1)) || !std::isfinite(row.volume(0));
  }
  INFO(trials << " trials: bridge above V_max " << above << " times, films negative " << negative
              << " times, NaN after the dry rupture " << not_finite << " times");
  CHECK(unbalanced == 0);
  CHECK(far_above == 0);
  CHECK(not_finite == 0);
  CHECK(negative == 0);
}

TEST_CASE("eq. 4 with several new bridges in one step: each gets V_f / n, the film ends at 0",
          "[liquid][conservation]") {
  // Particle 0 (film V_f uniform in [0, 50 nl]) touches n = 2..4 dry particles in the same step:
  // each new bridge takes V_f / n and the film must end exactly empty, never below zero.
  // Fails at present (liquid_migration.hpp, formations_together -> fill_pair): the n
  // subtractions film[a] -= take_a of V_f / n can leave the film at minus one ulp.
  std::mt19937_64 rng(6);
  std::size_t negative = 0, unbalanced = 0, unequal = 0;
  const int trials = 6000;
  for (int trial = 0; trial < trials; ++trial) {
    const int n = 2 + trial % 3;
    Row row(n + 1);
    const T f = 50 * nl * uniform01(rng);
    row.film(0) = f;
    for (int k = 1; k <= n; ++k) {
      row.bond(0, ParticleId(k), 0);
      row.pair_events.formed(Index(k - 1), 0.0);
    }
    row.migrate();
    T sum = row.film(0);
    for (int k = 0; k < n; ++k) {
      sum += row.volume(std::size_t(k));
      unequal += std::abs(row.volume(std::size_t(k)) - f / n) > 1e-15 * f;
    }
    negative += row.film(0) < 0;
    unbalanced += std::abs(sum - f) > 1e-15 * f;
  }
  INFO(trials << " trials: film below zero " << negative << " times");
  CHECK(unequal == 0);
  CHECK(unbalanced == 0);
  CHECK(negative == 0);
}

TEST_CASE("simultaneous rule: liquid returned to films does not depend on the storage order",
          "[liquid][determinism]") {
  // Ids 0..4, bridges 0-1, 1-2, 2-3, 2-4. Bridges 0-1 and 2-4 rupture in the same step: particle
  // 1 sends its half to 1-2, particle 2 splits its half over 1-2 and 2-3, both near V_max, so
  // both overflow and film 2 takes back excess from each. The result must be bitwise the same
  // with ids 1 and 2 stored the other way round.
  // Summing the excesses into film 2 in the storage order of the particles that settle the two
  // pairs would make its last bit depend on the storage order.
  auto run = [](bool swapped, const T(&v)[4], T film2) {
    Row row(5);
    if (swapped) {
      const std::vector<Index> order = {0, 2, 1, 3, 4};
      row.p.permute(order);
      row.liquid.permute(order);
    }
    row.film(2) = film2;
    const ParticleId ends[4][2] = {{0, 1}, {1, 2}, {2, 3}, {2, 4}};
    for (int k = 0; k < 4; ++k)
      row.bond(ends[k][0], ends[k][1], v[k]);
    row.rupture(0);
    row.rupture(3);
    row.migrate();
    std::vector<std::uint64_t> out;
    for (ParticleId id = 0; id < 5; ++id)
      out.push_back(bits(row.film(id)));
    for (std::size_t k = 0; k < 4; ++k)
      out.push_back(bits(row.volume(k)));
    return out;
  };
  std::mt19937_64 rng(9);
  std::size_t differ = 0;
  const int trials = 20000;
  for (int trial = 0; trial < trials; ++trial) {
    const T v[4] = {(20 + 20 * uniform01(rng)) * nl, (35 + 5 * uniform01(rng)) * nl,
                    (35 + 5 * uniform01(rng)) * nl, (20 + 20 * uniform01(rng)) * nl};
    const T film2 = 10 * nl * uniform01(rng);
    differ += run(false, v, film2) != run(true, v, film2);
  }
  INFO(differ << " of " << trials << " trials depend on the storage order");
  CHECK(differ == 0);
}
