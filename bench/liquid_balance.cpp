// wetdem_liquid_balance: liquid conservation under many bridge events.
//
// Runs the shaken box (bench/shaken_box.hpp: 2000 wet polydisperse spheres, films of 50 nl,
// V_max = 40 nl, a vibrating floor under a lid) until a target number of bridge formations plus
// ruptures, checking after every step that no bridge holds more than V_max (one ulp of slack) or
// less than zero. Prints a progress line every few seconds and, as its last line,
//   events=<n> relative_error=<|total_end - total_start| / total_start>
//
// Options:
//   --events N        target number of formation + rupture events (default 1000000)
//   --particles N     number of spheres (default 2000)
//   --sequential      apply events one after another in list order (RuleOrder::sequential)
//   --check-every K   scan all bridges every K steps (default 1)
// Exit status: 0 on success, 1 if a bridge volume left [0, V_max] or a bridge or film volume
// became NaN or infinite (the run stops there), 2 on a bad option.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "shaken_box.hpp"

using namespace wetdem_shaken;

namespace {

bool parse_count(const char* s, std::uint64_t& out) {
  char* end = nullptr;
  const double v = std::strtod(s, &end); // accepts 1e6 as well as 1000000
  if (end == s || *end != '\0' || !(v >= 1) || v > 1e18)
    return false;
  out = std::uint64_t(v);
  return true;
}

int usage(const char* prog) {
  std::fprintf(stderr, "usage: %s [--events N] [--particles N] [--sequential] [--check-every K]\n",
               prog);
  return 2;
}

} // namespace

int main(int argc, char** argv) {
  Config c;
  std::uint64_t target = 1000000, check_every = 1;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    std::uint64_t n = 0;
    if (arg == "--sequential") {
      c.order = wetdem::RuleOrder::sequential;
    } else if ((arg == "--events" || arg == "--particles" || arg == "--check-every") &&
               a + 1 < argc && parse_count(argv[a + 1], n)) {
      ++a;
      if (arg == "--events")
        target = n;
      else if (arg == "--particles")
        c.particles = std::size_t(n);
      else
        check_every = n;
    } else {
      return usage(argv[0]);
    }
  }

  const Bed bed = pour(c);
  std::printf("bed: %zu spheres in a %.1f x %.1f mm periodic box, %.1f mm deep; poured in %zu "
              "steps (%.1f s), E_kin/E_pot = %.1e\n",
              bed.size(), bed.lx * 1e3, bed.ly * 1e3, bed.top * 1e3, bed.steps, bed.seconds,
              bed.kinetic_over_potential);
  ShakenBox box(c, bed);
  const T vmax = c.max_volume;
  std::printf("drive: floor z = A sin(2 pi f t), A = %.2f mm, f = %.0f Hz (%.1f g), lid %.1f mm "
              "above the bed; dt = %.3g s; films %.0f nl, V_max %.0f nl, %s rule order\n",
              c.amplitude * 1e3, c.frequency,
              c.amplitude * std::pow(2 * wetdem::pi<T> * c.frequency, 2) / c.gravity,
              c.lid_headroom * 1e3, box.sim().params().dt, c.film_volume / nanolitre,
              vmax / nanolitre,
              c.order == wetdem::RuleOrder::simultaneous ? "simultaneous" : "sequential");
  std::fflush(stdout);

  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last = t0;
  Tally t = box.begin();
  std::printf("liquid at start: %.17g nl (films %.6g, bridges %.6g, wall bridges %.6g)\n",
              t.start.total() / nanolitre, t.start.films / nanolitre,
              t.start.pair_bridges / nanolitre, t.start.wall_bridges / nanolitre);
  bool violated = false;
  while (t.events() < target) {
    box.step(t);
    if (t.steps % check_every == 0) {
      box.check(t);
      if (t.violated()) {
        std::printf("VIOLATION at step %llu (t = %.6f s): %llu bridge(s) above V_max, %llu "
                    "negative, %llu bridge or film volume(s) not finite; largest bridge %.17g nl, "
                    "smallest %.17g nl\n",
                    (unsigned long long)t.steps, box.sim().time(), (unsigned long long)t.over_max,
                    (unsigned long long)t.negative, (unsigned long long)t.non_finite,
                    t.max_bridge / nanolitre, t.min_bridge / nanolitre);
        violated = true;
        break;
      }
    }
    const auto now = clock::now();
    if (std::chrono::duration<double>(now - last).count() >= 3.0) {
      last = now;
      const double wall = std::chrono::duration<double>(now - t0).count();
      box.check_balance(t);
      std::printf("t_sim = %.4f s  steps = %llu  events = %llu (wet ruptures %llu)  %.3g "
                  "events/s  drift so far %.2e\n",
                  box.sim().time(), (unsigned long long)t.steps, (unsigned long long)t.events(),
                  (unsigned long long)t.wet_ruptures, double(t.events()) / wall, t.max_drift);
      std::fflush(stdout);
    }
  }
  box.finish(t);
  const double wall = std::chrono::duration<double>(clock::now() - t0).count();

  std::printf("run: %llu steps, t_sim = %.4f s, %.2f s wall, %.3g events/s, %.1f events/step\n",
              (unsigned long long)t.steps, box.sim().time(), wall, double(t.events()) / wall,
              double(t.events()) / double(t.steps));
  std::printf("events: %llu formations, %llu ruptures (%llu of bridges holding liquid), %llu at "
              "walls\n",
              (unsigned long long)t.formed, (unsigned long long)t.ruptured,
              (unsigned long long)t.wet_ruptures, (unsigned long long)t.wall_events);
  std::printf("liquid at end:   %.17g nl (films %.6g, bridges %.6g, wall bridges %.6g); largest "
              "drift seen %.3e\n",
              t.end.total() / nanolitre, t.end.films / nanolitre, t.end.pair_bridges / nanolitre,
              t.end.wall_bridges / nanolitre, t.max_drift);
  std::printf("bridges (%llu scans): max V_b / V_max = %.17g, min V_b = %.3g nl, smallest wet "
              "V_b = %.3g nl; above V_max: %llu, negative: %llu; smallest film %.3g nl\n",
              (unsigned long long)t.checks, t.max_bridge / vmax, t.min_bridge / nanolitre,
              t.min_wet_bridge / nanolitre, (unsigned long long)t.over_max,
              (unsigned long long)t.negative, t.min_film / nanolitre);
  std::printf("events=%llu relative_error=%.3e\n", (unsigned long long)t.events(),
              t.relative_error());
  return violated ? 1 : 0;
}
