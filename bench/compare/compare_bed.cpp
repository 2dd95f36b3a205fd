// The side-by-side scene (bench/compare/run, docs/performance.md): the settled dry bed of the
// benchmarks (bench_scene.hpp: 10,000 polydisperse spheres on a floor, periodic in x and y,
// Table I contacts with tangential history) written as a LAMMPS data file and input script, and
// the same steps run here with wetdem on one thread.
//
//   wetdem_compare_bed OUTDIR [STEPS] [REPEATS]
//
// writes OUTDIR/bed.data, OUTDIR/in.granular and OUTDIR/in.hooke_history, runs STEPS steps
// (default 1000) REPEATS times (default 3) from the bed and prints the median
//   wetdem steps=<n> atoms=<n> seconds=<s> particle_steps_per_s=<x> contacts=<n> ke=<J>
// (contacts: touching particle pairs after the run; ke: translational kinetic energy after the
// run). The LAMMPS scripts print the same two quantities in their last thermo line.
//
// Parameter mapping, in.granular (LAMMPS GRANULAR, pair_style granular: the same model):
//   normal     hooke k_n = 120 N/m, eta_n = 5e-3 kg/s with `damping velocity` (f = k delta -
//              eta v_n, as LinearViscoelastic); without `limit_damping`, since the benchmark
//              model, like LAMMPS, lets the dashpot pull a separating pair (allow_attraction);
//   tangential linear_history k_t = 2/7 k_n, x_gamma_t = 2/7 (eta_t = 2/7 eta_n), mu = 0.01
//              (SlidingFriction::for_normal);
//   floor      fix wall/gran with the same coefficients on the plane z = 0;
//   list       skin 2e-4 m, checked every step (neigh_modify delay 0 every 1 check yes);
//   dt         t_c/50 of a mean pair (1.36e-5 s), gravity 9.81 m/s^2, fix nve/sphere;
//   newton on  (the faster setting for this style here; newton off measured 30 % slower).
// in.hooke_history: pair_style gran/hooke/history, LAMMPS's classic and fastest granular style,
// whose dashpots scale with the pair's effective mass (gamma_n m_eff v_n): gamma_n = eta_n / m_eff
// of a mean pair, so mean pairs see the same force and others a damping off by their mass ratio
// (radii span a factor 2): close to the same scene, not the same model.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "../bench_scene.hpp"

namespace {

using namespace wetdem_bench;
using Sim =
    wetdem::Simulation<DryFriction, wetdem::Box<T>, wetdem::WallTypes<wetdem::PlaneWall<T>>>;

void write_data(const std::string& path, const Bed& bed) {
  double top = 0;
  for (std::size_t k = 0; k < bed.size(); ++k)
    top = std::max(top, bed.x[k][2] + bed.r[k]);
  std::ofstream out(path);
  out.precision(17);
  out << "LAMMPS data file: the settled bed of wetdem's benchmarks\n\n"
      << bed.size() << " atoms\n1 atom types\n\n"
      << 0.0 << ' ' << bed.lx << " xlo xhi\n"
      << 0.0 << ' ' << bed.ly << " ylo yhi\n"
      << -0.002 << ' ' << top + 0.02 << " zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t k = 0; k < bed.size(); ++k)
    out << k + 1 << " 1 " << 2 * bed.r[k] << ' ' << density << ' ' << bed.x[k][0] << ' '
        << bed.x[k][1] << ' ' << bed.x[k][2] << '\n';
  out << "\nVelocities\n\n";
  for (std::size_t k = 0; k < bed.size(); ++k)
    out << k + 1 << ' ' << bed.v[k][0] << ' ' << bed.v[k][1] << ' ' << bed.v[k][2] << ' '
        << bed.w[k][0] << ' ' << bed.w[k][1] << ' ' << bed.w[k][2] << '\n';
}

/// pair and wall commands of the two LAMMPS styles
struct Style {
  std::string pair, wall;
};

Style granular_style() {
  char coeff[256];
  std::snprintf(coeff, sizeof coeff,
                "hooke %.17g %.17g tangential linear_history %.17g %.17g %.17g damping velocity",
                double(stiffness), double(damping), 2.0 / 7.0 * stiffness, 2.0 / 7.0,
                double(friction));
  return {std::string("pair_style granular\npair_coeff * * ") + coeff,
          std::string("wall/gran granular ") + coeff};
}

Style hooke_history_style() {
  const double m_eff = 0.5 * sphere_mass(mean_radius), gn = damping / m_eff;
  char coeff[256];
  std::snprintf(coeff, sizeof coeff, "%.17g %.17g %.17g %.17g %.17g 1", double(stiffness),
                2.0 / 7.0 * stiffness, gn, 2.0 / 7.0 * gn, double(friction));
  return {std::string("pair_style gran/hooke/history ") + coeff + "\npair_coeff * *",
          std::string("wall/gran hooke/history ") + coeff};
}

void write_input(const std::string& path, const Style& style, long steps) {
  std::ofstream out(path);
  out.precision(17);
  out << "# The settled bed of wetdem's benchmarks (bench/compare/compare_bed.cpp)\n"
      << "units si\natom_style sphere\natom_modify map array\nboundary p p f\n"
      << "comm_modify vel yes\nnewton on\n"
      << "read_data bed.data\n"
      << style.pair << '\n'
      << "neighbor " << double(skin) << " bin\nneigh_modify delay 0 every 1 check yes\n"
      << "fix move all nve/sphere\nfix down all gravity 9.81 vector 0 0 -1\n"
      << "fix floor all " << style.wall << " zplane 0.0 NULL\n"
      << "timestep " << double(time_step()) << '\n'
      << "compute touch all contact/atom\ncompute contacts all reduce sum c_touch\n"
      << "compute kin all ke\n"
      << "variable pairs equal c_contacts/2\n"
      << "thermo_style custom step atoms v_pairs c_kin\nthermo " << steps << '\n'
      << "run " << steps << '\n';
}

} // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: wetdem_compare_bed OUTDIR [STEPS] [REPEATS]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const long steps = argc > 2 ? std::stol(argv[2]) : 1000;
  const int repeats = argc > 3 ? std::stoi(argv[3]) : 3;
  const Bed& bed = settled_bed();
  write_data(dir + "/bed.data", bed);
  write_input(dir + "/in.granular", granular_style(), steps);
  write_input(dir + "/in.hooke_history", hooke_history_style(), steps);

  std::vector<double> times;
  auto fresh = [&] {
    Sim s(make_model<DryFriction>(), {time_step(), skin, gravity}, bed.box());
    load_bed(s, bed);
    return s;
  };
  Sim sim = fresh();
  for (int r = 0; r < repeats; ++r) {
    if (r > 0)
      sim = fresh();
    const auto t0 = std::chrono::steady_clock::now();
    sim.run(std::uint64_t(steps));
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  const double s = times[times.size() / 2];
  const auto& p = sim.particles();
  const double ke = wetdem::translational_energy(p); // LAMMPS's `compute ke` has no spin part
  std::printf("wetdem steps=%ld atoms=%zu seconds=%.4f particle_steps_per_s=%.4g contacts=%zu "
              "ke=%.6g\n",
              steps, p.size(), s, double(steps) * double(p.size()) / s,
              touching_pairs(p, sim.neighbors().pairs(), sim.domain()), ke);
  return 0;
}
