// The split-bottom ring shear cell of "Liquid redistribution in sheared wet granular media"
// (Sec. II A, II D): spheres poured dry into a wedge (or the full ring) between a fixed inner and a
// rotating outer cylinder over a bottom split at R_s, relaxed, wetted by initial condition A or B,
// then sheared. Every option has the paper's value as default; `--help` lists them.
//
//   wetdem_split_bottom                       30 degree wedge, ~11,000 particles, gamma_g = 2
//   wetdem_split_bottom --quick               a shallow wedge, short shear, for a quick look
//   wetdem_split_bottom --config my.ini       options from a file (written back as config.ini)
//   wetdem_split_bottom --angle 360 ...       the full cell (N ~ 133,892)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

#include "split_bottom.hpp"
#include "split_bottom_analysis.hpp"

using namespace split_bottom;

namespace {

/// Checks of a real option that name the value and the valid range in plain words (CLI11's
/// PositiveNumber writes out the largest double in full as the range's end) and turn away NaN
/// and infinity (which CLI11's number and range checks let through, to fail later in the run).
CLI::Validator real_check(std::function<bool(double)> ok, const std::string& range,
                          const std::string& name) {
  return CLI::Validator(
      [ok, range](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || *end != '\0' || !std::isfinite(v) || !ok(v))
          return "must be a finite number " + range + ", got " + text;
        return std::string();
      },
      name);
}
const CLI::Validator positive = real_check([](double v) { return v > 0; }, "> 0", "POSITIVE");
const CLI::Validator non_negative =
    real_check([](double v) { return v >= 0; }, ">= 0", "NONNEGATIVE");
CLI::Validator within(double lo, double hi) {
  char range[64];
  std::snprintf(range, sizeof range, "in [%g, %g]", lo, hi);
  return real_check([lo, hi](double v) { return v >= lo && v <= hi; }, range,
                    std::string("FLOAT ") + range);
}

void parse(CLI::App& app, Config& c, int argc, char** argv) {
  // --quick changes defaults, so it is looked at first: the option table, --help and the
  // configuration written back then show the values the run uses.
  for (int k = 1; k < argc; ++k)
    if (std::string(argv[k]) == "--quick") {
      c.fill_height = 0.012;
      c.shear_strain = 0.5;
    }
  app.set_config("--config", "", "read options from an INI/TOML file");
  app.add_flag("--quick", c.quick, "shallow wedge (12 mm fill), short shear (gamma_g = 0.5)");
  auto geo = "Geometry";
  app.add_option("--outer-radius", c.outer_radius, "R_o, rotating outer cylinder [m]")
      ->group(geo)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--inner-radius", c.inner_radius, "R_i, fixed inner cylinder [m]")
      ->group(geo)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--split-radius", c.split_radius, "R_s, the bottom rotates outside it [m]")
      ->group(geo)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--rotation", c.rotation, "Omega, rotation rate [rev/s]")
      ->group(geo)
      ->check(non_negative)
      ->capture_default_str();
  app.add_option("--angle", c.angle_deg, "wedge opening angle [deg], 360 = full cell")
      ->group(geo)
      ->check(within(1.0, 360.0))
      ->capture_default_str();
  app.add_option("--fill-height", c.fill_height, "H, filling height [m] (sets the particle count)")
      ->group(geo)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--particles", c.particles, "particle count (0: from the filling height)")
      ->group(geo)
      ->check(non_negative)
      ->capture_default_str();
  app.add_option("--solid-fraction", c.solid_fraction, "solid fraction used to derive the count")
      ->group(geo)
      ->check(within(0.05, 0.74))
      ->capture_default_str();
  auto mat = "Particles and contacts (Table I)";
  app.add_option("--mean-radius", c.mean_radius,
                 "r_p, mean radius; radii uniform in [2/3, 4/3] r_p [m]")
      ->group(mat)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--density", c.density, "particle density [kg/m^3]")
      ->group(mat)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--stiffness", c.stiffness, "k, normal stiffness [N/m]")
      ->group(mat)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--damping", c.damping, "gamma_0, normal damping [kg/s]")
      ->group(mat)
      ->check(non_negative)
      ->capture_default_str();
  app.add_option("--friction", c.friction, "mu_p, sliding friction coefficient [-]")
      ->group(mat)
      ->check(non_negative)
      ->capture_default_str();
  app.add_option("--wall-friction", c.wall_friction,
                 "sliding friction of particle-wall contacts [-]")
      ->group(mat)
      ->check(non_negative)
      ->capture_default_str();
  app.add_option("--rough-bottom", c.rough_bottom,
                 "glue a layer of spheres (radius r_p) to the bottom")
      ->group(mat)
      ->capture_default_str();
  app.add_option("--surface-tension", c.surface_tension, "sigma [N/m]")
      ->group(mat)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--contact-angle", c.contact_angle_deg, "theta [deg]")
      ->group(mat)
      ->check(within(0.0, 89.999))
      ->capture_default_str();
  app.add_option("--separation-radius", c.separation_radius,
                 "r in S* = S sqrt(r / V_b): effective (r_eff) or mean (r_p)")
      ->group(mat)
      ->check(CLI::IsMember({"effective", "mean"}))
      ->capture_default_str();
  app.add_option("--taper", c.taper,
                 "fraction of S_c over which the bridge force falls to 0 (0: cut at S_c) [-]")
      ->group(mat)
      ->check(within(0.0, 1.0))
      ->capture_default_str();
  auto liq = "Liquid";
  app.add_option("--film-volume", c.film_volume, "V_f0, initial film per particle [m^3]")
      ->group(liq)
      ->check(non_negative)
      ->capture_default_str();
  app.add_option("--beta", c.beta, "V_max = beta r_p^3 [-]")
      ->group(liq)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--initial", c.initial, "initial condition: A (films) or B (bridges)")
      ->group(liq)
      ->check(CLI::IsMember({"A", "B"}))
      ->capture_default_str();
  app.add_option("--rupture-share", c.rupture_share,
                 "bridges that share a ruptured bridge's liquid: wet or all bonded contacts")
      ->group(liq)
      ->check(CLI::IsMember({"wet", "all"}))
      ->capture_default_str();
  app.add_option("--rule-order", c.rule_order,
                 "events of a step: simultaneous or sequential (the authors' order)")
      ->group(liq)
      ->check(CLI::IsMember({"simultaneous", "sequential"}))
      ->capture_default_str();
  auto run = "Run control";
  app.add_option("--steps-per-collision", c.steps_per_collision, "dt = t_c(mean pair) / this [-]")
      ->group(run)
      ->check(within(5.0, 1e4))
      ->capture_default_str();
  app.add_option("--skin", c.skin, "neighbour-list skin [m]")
      ->group(run)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--relax-ratio", c.relax_ratio, "pouring ends once E_kin/E_pot < this [-]")
      ->group(run)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--max-pour-time", c.max_pour_time, "longest pour and relaxation [s]")
      ->group(run)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--shear-strain", c.shear_strain, "global shear gamma_g to reach [-]")
      ->group(run)
      ->check(non_negative)
      ->capture_default_str();
  app.add_option("--snapshot-interval", c.snapshot_interval, "time between ParaView snapshots [s]")
      ->group(run)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--series-interval", c.series_interval, "time between time-series rows [s]")
      ->group(run)
      ->check(positive)
      ->capture_default_str();
  app.add_option("--checkpoint-interval", c.checkpoint_interval, "time between checkpoints [s]")
      ->group(run)
      ->check(positive)
      ->capture_default_str();
  app.add_flag("--resume", c.resume,
               "continue the run in --output from its last checkpoint (give the same options, e.g. "
               "--config OUTPUT/config.ini)")
      ->group(run);
  app.add_option("--output", c.output, "output folder")->group(run)->capture_default_str();
  app.add_option("--seed", c.seed, "seed of radii, placement and initial condition A")
      ->group(run)
      ->capture_default_str();
  const char* an = "Analysis";
  app.add_option("--analysis", c.analysis, "coarse-grain the shear phase (OUTPUT/analysis/)")
      ->group(an)
      ->capture_default_str();
  app.add_option("--analysis-interval", c.analysis_interval, "time between analysed snapshots [s]")
      ->check(positive)
      ->group(an)
      ->capture_default_str();
  app.add_option("--analysis-window", c.analysis_window, "snapshots averaged per window [-]")
      ->check(CLI::Range(1, 1000))
      ->group(an)
      ->capture_default_str();
  app.add_option("--cg-width", c.cg_width, "coarse-graining Gaussian width [mean radii]")
      ->check(positive)
      ->group(an)
      ->capture_default_str();
  app.add_option("--cg-spacing", c.cg_spacing, "coarse-graining grid spacing [mean radii]")
      ->check(positive)
      ->group(an)
      ->capture_default_str();
  app.add_option("--alpha", c.alpha, "shear band: gammadot >= alpha gammadot_max(z) [-]")
      ->check(within(0.0, 1.0))
      ->group(an)
      ->capture_default_str();
  app.add_option("--sort-every", c.sort_every,
                 "sort particle storage into cell order every N-th list rebuild (0: never); "
                 "keeps memory in the order threads and caches use it; results do not depend "
                 "on it")
      ->check(non_negative)
      ->group(run)
      ->capture_default_str();
  app.add_option("--threads", c.threads, "threads (OpenMP); results do not depend on it")
      ->check(CLI::Range(1, 256))
      ->group(run)
      ->capture_default_str();
  app.parse(argc, argv);
  if (!(c.inner_radius < c.split_radius && c.split_radius < c.outer_radius))
    throw CLI::ValidationError(
        "--split-radius",
        "need inner-radius < split-radius < outer-radius, got " + std::to_string(c.inner_radius) +
            " < " + std::to_string(c.split_radius) + " < " + std::to_string(c.outer_radius));
}

class Progress {
public:
  void start(const char* phase, double t_end, double t_now) {
    phase_ = phase;
    t0_ = t_now;
    t_end_ = t_end;
    wall0_ = last_ = std::chrono::steady_clock::now();
  }
  void update(double t, std::uint64_t steps_done, std::size_t n, bool force = false) {
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_ < std::chrono::seconds(5))
      return;
    last_ = now;
    const double wall = std::chrono::duration<double>(now - wall0_).count();
    const double rate = steps_done / std::max(wall, 1e-9);
    const double eta = (t_end_ - t) / std::max(t - t0_, 1e-12) * wall;
    std::printf("[%s] t = %.4f s, %.0f steps/s (%.2e particle-steps/s), ETA %.0f s\n", phase_, t,
                rate, rate * double(n), std::max(eta, 0.0));
    std::fflush(stdout);
  }

private:
  const char* phase_ = "";
  double t0_ = 0, t_end_ = 0;
  std::chrono::steady_clock::time_point wall0_, last_;
};

} // namespace

namespace {

/// The CSV time series of the run.
class Series {
public:
  /// A new series, or (resume) the old one cut back to the rows up to time `until`.
  Series(const std::string& path, bool resume, double until) {
    if (resume) {
      std::ifstream in(path);
      std::string line, kept;
      for (bool header = true; std::getline(in, line); header = false)
        if (header || std::stod(line.substr(0, line.find(','))) <= until)
          kept += line + '\n';
      out_.open(path);
      out_ << kept;
    } else {
      out_.open(path);
    }
    if (!out_)
      throw std::runtime_error("cannot write " + path);
    out_.precision(17);
    if (resume)
      return;
    out_ << "t,gamma_g,phase,kinetic_energy,elastic_energy,liquid_films,liquid_pair_bridges,"
            "liquid_wall_bridges,liquid_total,contacts,wet_contacts,torque_rotating_z,"
            "torque_carried_z\n";
    out_.precision(17);
  }
  void row(Cell& cell, const char* phase) {
    const Sim& sim = cell.sim;
    const auto b = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls());
    const auto c = count_contacts(sim);
    const double carried = cell.carried_torque_z();
    const double torque = sim.walls().loads<CylinderWall<>>()[0].torque[2] +
                          sim.walls().loads<AnnulusWall<>>()[1].torque[2] + carried;
    out_ << sim.time() << ',' << (std::string(phase) == "shear" ? cell.global_shear() : 0.0) << ','
         << phase << ',' << kinetic_energy(sim.particles()) << ',' << cell.elastic_energy() << ','
         << b.films << ',' << b.pair_bridges << ',' << b.wall_bridges << ',' << b.total() << ','
         << c.contacts << ',' << c.wet << ',' << torque << ',' << carried << '\n';
    out_.flush();
  }

private:
  std::ofstream out_;
};

/// ParaView snapshots of the particles, indexed by particles.pvd.
class Snapshots {
public:
  explicit Snapshots(const std::filesystem::path& folder)
      : folder_(folder), index_(folder / "particles.pvd") {}
  /// Snapshots already written before a resume (their times, in order).
  void restore(const std::vector<double>& times) {
    for (double t : times) {
      char name[64];
      std::snprintf(name, sizeof name, "particles_%05d.vtp", count_++);
      index_.add(t, name);
    }
  }
  const std::vector<PvdIndex::Entry>& entries() const { return index_.entries(); }

  void write(const Sim& sim) {
    const auto share = sim.liquid().bridge_share<Wet>(sim.particles().size(),
                                                      sim.neighbors().pairs(), sim.walls());
    const auto counts = count_contacts(sim);
    char name[64];
    std::snprintf(name, sizeof name, "particles_%05d.vtp", count_++);
    glued_.resize(sim.particles().size());
    for (std::size_t k = 0; k < glued_.size(); ++k)
      glued_[k] = sim.particles().motion[k] != Motion::free;
    write_particles_vtp(folder_ / name, sim.particles(),
                        {{"film_volume", sim.liquid().film},
                         {"bridge_liquid", share},
                         {"wet_contacts", counts.wet_per_particle},
                         {"glued", glued_}});
    index_.add(sim.time(), name);
  }

private:
  std::filesystem::path folder_;
  PvdIndex index_;
  std::vector<int> glued_;
  int count_ = 0;
};

/// The walls of the cell for ParaView (the wedge's sector of each).
void write_walls(const Config& c, const std::filesystem::path& folder, double height) {
  const double a = c.angle_deg * pi<double> / 180;
  const int seg = std::max(8, int(c.angle_deg / 2));
  write_cylinder_vtp(folder / "wall_outer_cylinder.vtp", c.outer_radius, 0, height, 0, a, seg);
  write_cylinder_vtp(folder / "wall_inner_cylinder.vtp", c.inner_radius, 0, height, 0, a, seg);
  write_annulus_vtp(folder / "wall_bottom_fixed.vtp", 0, c.inner_radius, c.split_radius, 0, a, seg);
  write_annulus_vtp(folder / "wall_bottom_rotating.vtp", 0, c.split_radius, c.outer_radius, 0, a,
                    seg);
}

/// Where the driver is: enough, with a library checkpoint, to continue a run exactly.
struct DriverState {
  int phase = 0; // 0 pour and relax, 1 shear
  double fall = 0, shear_start = 0, rotation = 0;
  double next_row = 0, next_shot = 0, next_checkpoint = 0;

  void save(const std::filesystem::path& path, const Snapshots& shots) const {
    std::ofstream out(path);
    out.precision(17);
    out << phase << ' ' << fall << ' ' << shear_start << ' ' << rotation << ' ' << next_row << ' '
        << next_shot << ' ' << next_checkpoint << ' ' << shots.entries().size();
    for (const auto& e : shots.entries())
      out << ' ' << e.time;
    out << '\n';
    if (!out)
      throw std::runtime_error("cannot write " + path.string());
  }
  std::vector<double> load(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::size_t n = 0;
    in >> phase >> fall >> shear_start >> rotation >> next_row >> next_shot >> next_checkpoint >> n;
    std::vector<double> times(n);
    for (auto& t : times)
      in >> t;
    if (!in)
      throw std::runtime_error("cannot read the driver state " + path.string());
    return times;
  }
};

/// Runs until `done()` is true, writing series rows, snapshots, checkpoints and progress.
template <class Done>
void run_phase(Cell& cell, DriverState& st, Series& series, Snapshots& shots, const char* phase,
               double t_end, Done&& done, Analysis* analysis = nullptr) {
  namespace fs = std::filesystem;
  Progress progress;
  Sim& sim = cell.sim;
  progress.start(phase, t_end, sim.time());
  const std::uint64_t first = sim.steps();
  const Config& c = cell.cfg;
  while (!done()) {
    cell.step();
    if (analysis)
      analysis->after_step(cell);
    if (sim.time() >= st.next_row) {
      series.row(cell, phase);
      st.next_row += c.series_interval;
    }
    if (sim.time() >= st.next_shot) {
      shots.write(sim);
      st.next_shot += c.snapshot_interval;
    }
    if (sim.time() >= st.next_checkpoint) {
      st.next_checkpoint += c.checkpoint_interval;
      save_checkpoint(sim, (fs::path(c.output) / "checkpoint.ckpt").string());
      st.save(fs::path(c.output) / "checkpoint.state", shots);
      if (analysis)
        analysis->save(fs::path(c.output) / "checkpoint.analysis", sim.time());
    }
    progress.update(sim.time(), sim.steps() - first, sim.particles().size());
  }
  progress.update(sim.time(), sim.steps() - first, sim.particles().size(), true);
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"wetdem split-bottom ring shear cell: pour, relax, wet (A or B), shear"};
  Config cfg;
  try {
    parse(app, cfg, argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const unsigned cores = std::thread::hardware_concurrency();
  if (cores > 0 && unsigned(cfg.threads) > cores)
    std::fprintf(stderr,
                 "warning: --threads %d is more than this machine's %u hardware threads: the run "
                 "will be slower, not faster\n",
                 cfg.threads, cores);
  try {
    namespace fs = std::filesystem;
    fs::create_directories(cfg.output);
    std::ofstream(fs::path(cfg.output) / "config.ini") << app.config_to_str(true, true);

    const auto started = std::chrono::steady_clock::now();
    Cell cell(cfg);
    Sim& sim = cell.sim;
    // The files written before a resume stay; the configuration is written back either way.
    const auto& law = sim.model().get<LinearViscoelastic<>>();
    const double vmax = sim.liquid().params().max_volume;
    std::printf("split-bottom cell: %.0f deg wedge, %zu particles (%zu glued to the bottom), dt = "
                "%.3g s (t_c = %.3g s, e = "
                "%.3f), V_max = %.1f nl, S_c(V_max) = %.3f mm\n",
                cfg.angle_deg, sim.particles().size(), cell.glued(), sim.params().dt,
                law.collision_time(mean_pair_mass(cfg)), law.restitution(mean_pair_mass(cfg)),
                vmax * 1e12, sim.model().get<Cap>().rupture_distance(vmax) * 1e3);
    DriverState st;
    Snapshots shots(cfg.output);
    if (cfg.resume) {
      load_checkpoint(sim, (fs::path(cfg.output) / "checkpoint.ckpt").string());
      shots.restore(st.load(fs::path(cfg.output) / "checkpoint.state"));
      cell.set_rotation(st.rotation);
      cell.shear_start = st.shear_start;
      std::printf("resumed at t = %.4f s (%s)\n", sim.time(), st.phase == 0 ? "pour" : "shear");
    }
    Series series((fs::path(cfg.output) / "series.csv").string(), cfg.resume, sim.time());
    write_walls(cfg, cfg.output, 1.5 * cfg.fill_height);
    const double total = cfg.film_volume * double(sim.particles().size());

    if (st.phase == 0) {
      // Pour and relax: at least the time to fall from the top of the lattice.
      if (!cfg.resume) {
        double top = 0;
        for (const auto& x : sim.particles().x)
          top = std::max(top, x[2]);
        st.fall = std::sqrt(2 * top / 9.81) + 0.05;
      }
      run_phase(cell, st, series, shots, "pour", cfg.max_pour_time, [&] {
        if (sim.time() >= cfg.max_pour_time)
          return true;
        if (sim.time() < st.fall || sim.steps() % 200 != 0)
          return false;
        return kinetic_energy(sim.particles()) < cfg.relax_ratio * cell.potential_energy();
      });
      std::printf("relaxed at t = %.3f s: E_kin/E_pot = %.2e\n", sim.time(),
                  kinetic_energy(sim.particles()) / cell.potential_energy());
      save_checkpoint(sim, (fs::path(cfg.output) / "relaxed.ckpt").string());

      // Wet.
      sim.detect();
      if (cfg.initial == "A") {
        const auto n =
            wet_films_then_bridges(sim.model(), sim.particles(), sim.neighbors().pairs(),
                                   sim.domain(), sim.liquid(), cfg.film_volume, cfg.seed);
        std::printf("initial condition A: films of %.1f nl, %zu bridges formed at contacts\n",
                    cfg.film_volume * 1e12, n);
      } else {
        const auto b = spread_over_pairs(sim.model(), sim.particles(), sim.neighbors(),
                                         sim.domain(), sim.liquid(), total);
        std::printf("initial condition B: V_b0 = %.2f nl on %zu pairs (widest gap %.3f mm <= S_c "
                    "%.3f mm)\n",
                    b.volume * 1e12, b.pairs, b.widest_gap * 1e3, b.rupture * 1e3);
      }
      sim.invalidate();
      series.row(cell, "wet");
      cell.set_rotation(cell.omega);
      cell.shear_start = sim.time();
      st.phase = 1;
      st.rotation = cell.omega;
      st.shear_start = cell.shear_start;
    }

    // Shear.
    const double t_end = cell.shear_start + cfg.shear_strain *
                                                (cfg.outer_radius - cfg.inner_radius) /
                                                (cell.omega * cfg.outer_radius);
    std::unique_ptr<Analysis> analysis;
    if (cfg.analysis) {
      analysis = std::make_unique<Analysis>(cell, fs::path(cfg.output) / "analysis");
      if (cfg.resume && fs::exists(fs::path(cfg.output) / "checkpoint.analysis"))
        analysis->resume(fs::path(cfg.output) / "checkpoint.analysis");
      else
        analysis->begin(cell);
    }
    run_phase(
        cell, st, series, shots, "shear", t_end, [&] { return sim.time() >= t_end; },
        analysis.get());
    series.row(cell, "shear");
    shots.write(sim);
    save_checkpoint(sim, (fs::path(cfg.output) / "final.ckpt").string());
    const auto b = sim.liquid().balance<Wet>(sim.neighbors().pairs(), sim.walls());
    std::printf("sheared to gamma_g = %.2f at t = %.3f s; liquid: %.4f ul (relative change "
                "%.1e)\n",
                cell.global_shear(), sim.time(), b.total() * 1e9,
                std::abs(b.total() - total) / total);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (analysis)
      std::printf(
          "analysis: %d windows in %s/analysis/, %.1f s of the %.1f s of this run (%.1f %%)\n",
          analysis->windows(), cfg.output.c_str(), analysis->seconds(), wall,
          100 * analysis->seconds() / wall);
    std::printf(
        "outputs in %s/: particles.pvd (open it in ParaView, with the wall_*.vtp files), "
        "series.csv (time series), config.ini (every setting used), relaxed.ckpt and final.ckpt "
        "(checkpoints), analysis/ (coarse-grained fields and band statistics; figures: "
        "scripts/plot_analysis.py --A %s --out FIGURES)\n",
        cfg.output.c_str(), cfg.output.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wetdem_split_bottom: %s\n", e.what());
    return 1;
  }
  return 0;
}
