// The macroscopic row of the accuracy-cost map (docs/accuracy.md): how the time step and the
// open model choices change what the split-bottom wedge predicts, against a run at the finest
// time step.
//
// Scene: split_bottom::small_wedge() (about 400 free spheres), poured for 0.25 s, wetted by
// initial condition A (50 nl films), sheared at 1 rev/s for 0.5 s. Quantity: the mean bridge
// volume <V_b> over the wet particle-particle bridges, averaged over 26 snapshots of the second
// half of the shear (where the paper's Fig. 5 shows redistribution under way).
//
// Reference: t_c/400. Each run differs from it by the choice under test and by the chaos of a
// granular flow (any change decorrelates particle paths within a short time), so every setting
// runs three seeds (three packings), and the reference's spread over seeds is the noise floor
// below which a difference means nothing. CSV on stdout:
//   choice,value,seed,mean_vb_nl,wet_per_particle,error,cost_s_per_sim_s,liquid_change
// error = <V_b> / <V_b>_ref - 1 against the reference of the same seed, and for seed `mean` the
// mean over seeds against the references' mean; cost = wall seconds per simulated second of
// shear; liquid_change = |total liquid after the shear / before - 1| (the largest over seeds
// in the `mean` row).
// `--quick` runs a shorter shear (0.2 s) for a look; `--dt N SEED` one run at t_c/N.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "../examples/split_bottom.hpp"

namespace {

using namespace split_bottom;

struct Result {
  double mean_vb = 0, wet_per_particle = 0, cost = 0;
  double liquid_change = 0; ///< |total liquid at the end / at the start of the shear - 1|
};

double total_liquid(const Sim& sim) {
  return sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls()).total();
}

double shear_time = 0.5;

/// Mean V_b over wet pair bridges and wet bridges per free particle, now.
std::pair<double, double> bridge_state(const Sim& sim, std::size_t free) {
  const split_bottom::ContactCounts c = split_bottom::count_contacts(sim);
  return {c.wet ? c.wet_volume / double(c.wet) : 0.0, 2.0 * double(c.wet) / double(free)};
}

Result run(const Config& c) {
  Cell cell(c);
  Sim& sim = cell.sim;
  while (sim.time() < 0.25)
    cell.step();
  sim.detect();
  wet_films_then_bridges(sim.model(), sim.particles(), sim.neighbors().pairs(), sim.domain(),
                         sim.liquid(), c.film_volume, c.seed);
  sim.invalidate();
  cell.set_rotation(cell.omega);
  const std::size_t free = sim.particles().size() - cell.glued();
  const double start = sim.time(), end = start + shear_time;
  const double sample_from = start + 0.5 * shear_time, every = shear_time / 50;
  double next = sample_from;
  Result r;
  const double liquid_start = total_liquid(sim);
  int samples = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (sim.time() < end) {
    cell.step();
    if (sim.time() >= next) {
      const auto [vb, wet] = bridge_state(sim, free);
      r.mean_vb += vb;
      r.wet_per_particle += wet;
      ++samples;
      next += every;
    }
  }
  r.cost =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / shear_time;
  r.liquid_change = std::abs(total_liquid(sim) / liquid_start - 1);
  r.mean_vb /= samples;
  r.wet_per_particle /= samples;
  return r;
}

Config at(double steps_per_collision, unsigned seed) {
  Config c = small_wedge();
  c.steps_per_collision = steps_per_collision;
  c.seed = seed;
  c.analysis = false;
  return c;
}

void print(const char* choice, const std::string& value, const std::string& seed, const Result& r,
           double ref) {
  std::printf("%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%.3g\n", choice, value.c_str(), seed.c_str(),
              r.mean_vb * 1e12, r.wet_per_particle, ref > 0 ? r.mean_vb / ref - 1 : 0.0, r.cost,
              r.liquid_change);
  std::fflush(stdout);
}

} // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--quick")
    shear_time = 0.2;
  std::printf(
      "choice,value,seed,mean_vb_nl,wet_per_particle,error,cost_s_per_sim_s,liquid_change\n");
  // --dt N SEED: one run at t_c/N (a look at convergence).
  if (argc > 3 && std::string(argv[1]) == "--dt") {
    const int n = std::stoi(argv[2]);
    const unsigned seed = unsigned(std::stoul(argv[3]));
    print("dt", "t_c/" + std::to_string(n), std::to_string(seed), run(at(n, seed)), 0);
    return 0;
  }
  const std::vector<unsigned> seeds = {1, 2, 3};
  std::vector<double> ref(seeds.size());
  double ref_mean = 0;
  // Runs one setting for every seed: a row per seed (against the reference of that seed) and a
  // row `mean` (the seeds' mean against the references' mean).
  auto sweep = [&](const char* choice, const std::string& value, double steps,
                   const std::function<void(Config&)>& edit, bool is_reference) {
    Result mean;
    for (std::size_t s = 0; s < seeds.size(); ++s) {
      Config c = at(steps, seeds[s]);
      edit(c);
      const Result r = run(c);
      if (is_reference)
        ref[s] = r.mean_vb;
      print(choice, value, std::to_string(seeds[s]), r, ref[s]);
      mean.mean_vb += r.mean_vb / double(seeds.size());
      mean.wet_per_particle += r.wet_per_particle / double(seeds.size());
      mean.cost += r.cost / double(seeds.size());
      mean.liquid_change = std::max(mean.liquid_change, r.liquid_change);
    }
    if (is_reference)
      ref_mean = mean.mean_vb;
    print(choice, value, "mean", mean, ref_mean);
  };
  auto same = [](Config&) {};
  sweep("reference", "t_c/400", 400, same, true);
  // Time step.
  for (int n : {10, 20, 50, 100, 200})
    sweep("dt", "t_c/" + std::to_string(n), n, same, false);
  // The open model choices at the default dt (t_c/50).
  sweep(
      "separation_radius", "mean", 50, [](Config& c) { c.separation_radius = "mean"; }, false);
  sweep(
      "taper", "0.05", 50, [](Config& c) { c.taper = 0.05; }, false);
  sweep(
      "rupture_share", "all", 50, [](Config& c) { c.rupture_share = "all"; }, false);
  sweep(
      "rule_order", "sequential", 50, [](Config& c) { c.rule_order = "sequential"; }, false);
  return 0;
}
