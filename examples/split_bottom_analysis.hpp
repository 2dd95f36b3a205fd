#pragma once
// The analysis stage of the split-bottom example (paper Sec. III): while the cell shears it
// samples snapshots every `analysis_interval`, and every `analysis_window` snapshots it
// coarse-grains them (wetdem/coarse_graining.hpp), finds the shear band for several alpha
// (wetdem/shear_band.hpp), accumulates the local strain and writes, into OUTPUT/analysis/:
//   fields_NNNN.csv, fields_NNNN.vts (+ fields.pvd): the (r, z) fields of window N, with the band
//     at --alpha and the local strain;
//   band.csv: per window and alpha, the band's liquid statistics (row -1: the whole band; rows
//     0.. at --alpha: each height of the band on its own);
//   histogram.csv: per window and alpha, the V_b histogram of the band (counts per snapshot).
// Nothing else is kept, so no snapshot has to be stored for the analysis. Checkpoints save the
// analysis too (checkpoint.analysis), and a resumed run continues it bitwise.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "split_bottom.hpp"

namespace split_bottom {

class Analysis {
public:
  /// The alphas of the band statistics (the paper's sweep, Fig. 9) and the configured one.
  static std::vector<double> alphas(const Config& c) {
    std::vector<double> a = {0.0, 0.2, 0.4, 0.6, 0.8};
    if (std::find(a.begin(), a.end(), c.alpha) == a.end())
      a.push_back(c.alpha);
    return a;
  }

  /// The analysis of a run whose shear started at cell.shear_start. Call begin() (a new run) or
  /// resume() (a run continued from a checkpoint) before the first step.
  Analysis(const Cell& cell, const std::filesystem::path& folder)
      : cfg_(cell.cfg), vmax_(cell.sim.liquid().params().max_volume), folder_(folder),
        cg_(params(cell)), fields_index_(folder / "fields.pvd") {
    std::filesystem::create_directories(folder);
  }

  void begin(const Cell& cell) {
    restart_window(cell.shear_start);
    open(false);
  }

  /// Continues from the state saved with the checkpoint, window in progress included, so that the
  /// resumed run writes bitwise what the uninterrupted run writes (rows of windows after the
  /// checkpoint, written before the run stopped, are dropped first).
  void resume(const std::filesystem::path& state) {
    std::ifstream in(state);
    std::size_t n = 0, m = 0;
    double now = 0;
    in >> window_ >> now >> m;
    times_.resize(m);
    for (auto& t : times_)
      in >> t;
    in >> n;
    strain_.resize(n);
    for (auto& s : strain_)
      s = read_hexfloat<double>(in);
    window_start_ = read_hexfloat<double>(in);
    next_ = read_hexfloat<double>(in);
    seconds_ = read_hexfloat<double>(in);
    cg_.read_state(in);
    std::size_t shots = 0;
    in >> shots;
    snaps_.clear();
    for (std::size_t k = 0; k < shots && in; ++k)
      snaps_.push_back(read_snapshot<double>(in));
    if (!in || int(m) != window_)
      throw std::runtime_error("cannot read the analysis state " + state.string());
    for (int w = 0; w < window_; ++w)
      fields_index_.add(times_[std::size_t(w)], name("fields", w, "vts"));
    keep_windows(folder_ / "band.csv");
    keep_windows(folder_ / "histogram.csv");
    (void)now;
    open(true);
  }

  /// Call after every step of the shear phase.
  void after_step(const Cell& cell) {
    const Sim& sim = cell.sim;
    if (sim.time() < next_)
      return;
    const auto t0 = std::chrono::steady_clock::now();
    sample(cell);
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  /// Wall-clock time spent in the analysis so far [s].
  double seconds() const { return seconds_; }
  int windows() const { return window_; }

private:
  void sample(const Cell& cell) {
    const Sim& sim = cell.sim;
    next_ += cfg_.analysis_interval;
    cg_.add(sim.model(), sim.particles(), sim.neighbors().pairs(), sim.domain(), sim.liquid().film);
    snaps_.push_back(liquid_snapshot<Wet>(cg_.grid(), sim.particles(), sim.neighbors().pairs(),
                                          sim.domain(), sim.liquid().film));
    if (int(snaps_.size()) >= cfg_.analysis_window)
      finish_window(cell);
  }

public:
  /// Saves what resume() needs (written with each checkpoint, `now` = the checkpoint's time):
  /// the finished windows' times and local strain, and the window in progress exactly.
  void save(const std::filesystem::path& path, double now) const {
    std::ofstream out(path);
    out.precision(17);
    out << window_ << ' ' << now << ' ' << times_.size();
    for (double t : times_)
      out << ' ' << t;
    out << ' ' << strain_.size() << std::hexfloat;
    for (double s : strain_)
      out << ' ' << s;
    out << ' ' << window_start_ << ' ' << next_ << ' ' << seconds_ << std::defaultfloat << '\n';
    cg_.write_state(out);
    out << snaps_.size() << '\n';
    for (const auto& snap : snaps_)
      write_snapshot(out, snap);
    if (!out)
      throw std::runtime_error("cannot write " + path.string());
  }

private:
  static CoarseGraining<>::Params params(const Cell& cell) {
    const Config& c = cell.cfg;
    // A fixed height (not the bed's), so that a resumed run gets the same grid.
    const double top = 1.25 * c.fill_height;
    const double h = c.cg_spacing * c.mean_radius;
    CoarseGraining<>::Params cp;
    cp.grid.r_min = c.inner_radius;
    cp.grid.r_max = c.outer_radius;
    cp.grid.nr = std::max(1, int(std::lround((c.outer_radius - c.inner_radius) / h)));
    cp.grid.z_min = 0;
    cp.grid.nz = std::max(1, int(std::ceil(top / h)));
    cp.grid.z_max = cp.grid.nz * h;
    cp.grid.angle = c.angle_deg * pi<double> / 180;
    cp.width = c.cg_width * c.mean_radius;
    return cp;
  }

  static std::string name(const char* stem, int w, const char* ext) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s_%04d.%s", stem, w, ext);
    return buf;
  }

  void open(bool resume) {
    const auto mode = resume ? std::ios::app : std::ios::trunc;
    band_.open(folder_ / "band.csv", std::ios::out | mode);
    hist_.open(folder_ / "histogram.csv", std::ios::out | mode);
    if (!band_ || !hist_)
      throw std::runtime_error("cannot write the analysis files in " + folder_.string());
    band_.precision(9);
    hist_.precision(9);
    if (resume)
      return;
    band_ << "window,t,gamma_g,alpha,row,z,local_strain,particles,bridges,wet,zero,full,"
             "mean_vb,cw,mean_vf\n";
    hist_ << "window,t,gamma_g,alpha,local_strain,zero,full";
    for (int k = 0; k < bins; ++k)
      hist_ << ",b" << k;
    hist_ << '\n';
  }

  void restart_window(double t) {
    cg_.clear();
    snaps_.clear();
    window_start_ = t;
    next_ = t + cfg_.analysis_interval;
  }

  /// Cuts a CSV back to its header and the rows of windows before window_.
  void keep_windows(const std::filesystem::path& path) const {
    std::ifstream in(path);
    std::string line, kept;
    for (bool header = true; std::getline(in, line); header = false)
      if (header || std::stoi(line.substr(0, line.find(','))) < window_)
        kept += line + '\n';
    in.close();
    std::ofstream(path) << kept;
  }

  double global_shear(const Cell& cell, double t) const {
    return cell.omega * cfg_.outer_radius * (t - cell.shear_start) /
           (cfg_.outer_radius - cfg_.inner_radius);
  }

  /// Mean of `values` over the nodes of `region`.
  static double mean_over(const std::vector<double>& values, const std::vector<char>& region) {
    double s = 0;
    int n = 0;
    for (std::size_t q = 0; q < values.size(); ++q)
      if (region[q])
        s += values[q], ++n;
    return n > 0 ? s / n : 0.0;
  }

  BandStatistics<> statistics(const std::vector<char>& region) const {
    BandStatistics<> st;
    st.histogram = BridgeHistogram<>(vmax(), bins);
    for (const auto& s : snaps_)
      add_statistics(st, s, region);
    return st;
  }

  double vmax() const { return vmax_; }

  void write_band_row(int w, double t, double gg, double alpha, int row, double z, double strain,
                      const BandStatistics<>& st) {
    const double n = double(snaps_.size());
    band_ << w << ',' << t << ',' << gg << ',' << alpha << ',' << row << ',' << z << ',' << strain
          << ',' << st.particles / n << ',' << st.bridges / n << ',' << st.wet / n << ','
          << st.histogram.zero / n << ',' << st.histogram.full / n << ',' << st.mean_bridge_volume()
          << ',' << st.wet_contacts_per_particle() << ',' << st.mean_film() << '\n';
  }

  void finish_window(const Cell& cell) {
    const auto f = cg_.fields();
    const auto& g = f.grid;
    const double duration = cell.sim.time() - window_start_;
    // Strain at the middle of the window (its snapshots are spread over it).
    std::vector<double> mid = strain_;
    mid.resize(g.size(), 0.0);
    for (std::size_t q = 0; q < g.size(); ++q)
      mid[q] += 0.5 * duration * f.shear_rate[q];
    accumulate_strain(strain_, f, duration);
    const double t = window_start_ + 0.5 * duration, gg = global_shear(cell, t);
    std::vector<double> band_mask;
    for (double alpha : alphas(cfg_)) {
      const auto band = shear_band(f, alpha);
      const auto st = statistics(band);
      const double strain = mean_over(mid, band);
      write_band_row(window_, t, gg, alpha, -1, 0.0, strain, st);
      hist_ << window_ << ',' << t << ',' << gg << ',' << alpha << ',' << strain << ','
            << st.histogram.zero / snaps_.size() << ',' << st.histogram.full / snaps_.size();
      for (double b : st.histogram.bins)
        hist_ << ',' << b / snaps_.size();
      hist_ << '\n';
      if (alpha != cfg_.alpha)
        continue;
      band_mask.assign(band.begin(), band.end());
      for (int b = 0; b < g.nz; ++b) {
        const auto row = wetdem::band_row(g, band, b);
        const auto rs = statistics(row);
        if (rs.particles > 0)
          write_band_row(window_, t, gg, alpha, b, g.z(b), mean_over(mid, row), rs);
      }
    }
    band_.flush();
    hist_.flush();
    {
      std::ofstream out(folder_ / name("fields", window_, "csv"));
      write_fields_csv(out, f, {{"band", &band_mask}, {"local_strain", &strain_}});
    }
    write_fields_vts(folder_ / name("fields", window_, "vts"), f,
                     {{"band", &band_mask}, {"local_strain", &strain_}});
    fields_index_.add(t, name("fields", window_, "vts"));
    times_.push_back(t);
    ++window_;
    restart_window(cell.sim.time());
  }

  static constexpr int bins = 100;
  Config cfg_;
  double vmax_; // V_max of the run's liquid policy
  std::filesystem::path folder_;
  CoarseGraining<> cg_;
  std::vector<LiquidSnapshot<>> snaps_;
  std::vector<double> strain_, times_;
  int window_ = 0;
  double next_ = 0, window_start_ = 0, seconds_ = 0;
  std::ofstream band_, hist_;
  PvdIndex fields_index_;
};

} // namespace split_bottom
