// Angular periodic boundaries: a wedge of the cell, with particles, their contact history and
// their liquid crossing the seam.

#include "catch_compat.hpp"

#include <cmath>
#include <random>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
using Cap = WillettCapillary<>;
constexpr double r = 1.1e-3;

/// A small cluster orbiting the axis at radius ~ 60 mm, spinning and tumbling, with bridges and
/// friction; seeded so it is the same in every run.
template <class Sim> void fill(Sim& sim, double phi0) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  auto& p = sim.particles();
  const double R0 = 0.06, speed = 0.5;
  for (int k = 0; k < 12; ++k) {
    const double a = phi0 + (k % 4) * 2.05 * r / R0, z = (k / 4) * 2.05 * r;
    const Vec3<double> x(R0 * std::cos(a), R0 * std::sin(a), z);
    const Vec3<double> t(-std::sin(a), std::cos(a), 0); // azimuthal direction
    p.add(x, r * (1 + 0.1 * u(rng)), 2000, Motion::free,
          speed * t + Vec3<double>(0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng)),
          Vec3<double>(20 * u(rng), 20 * u(rng), 20 * u(rng)));
  }
}

template <class Sim> typename Sim::Params params() {
  typename Sim::Params sp;
  sp.dt = 1e-5;
  sp.skin = 0.2e-3;
  sp.gravity.setZero();
  return sp;
}

Wet model() {
  return Wet(LinearViscoelastic<>{}, Cap{},
             SlidingFriction<>(SlidingFriction<>::for_normal(0.3, 120, 5e-3)));
}

double lz(const Particles<double>& p) {
  return angular_momentum(p)[2];
}

} // namespace

TEST_CASE("a wedge maps particles, history and liquid across its seam", "[wedge]") {
  const double angle = pi<double> / 6; // 30 degrees
  using Open = Simulation<Wet, Box<>, WallTypes<>, LiquidMigration<>>;
  using Cut = Simulation<Wet, Wedge<>, WallTypes<>, LiquidMigration<>>;
  Open open(model(), params<Open>());
  Cut cut(model(), params<Cut>(), Wedge<>(angle));
  // Start just before the far face (theta = 30 deg), orbiting towards it: the cluster crosses the
  // seam while its bridges and springs are loaded.
  fill(open, angle - 0.06);
  fill(cut, angle - 0.06);
  for (auto* liquid : {&open.liquid(), &cut.liquid()}) {
    liquid->resize(12);
    for (auto& v : liquid->film)
      v = 30e-12;
  }
  const double L0 = lz(cut.particles());
  double total0 = 0;
  std::size_t crossings = 0, events = 0;
  for (int step = 0; step < 4000; ++step) {
    open.step();
    cut.step();
    events += cut.pair_events().size();
    for (auto t : cut.neighbors().turned())
      crossings += t != 0;
    if (step == 0)
      total0 = cut.liquid().balance<Wet>(cut.neighbors().pairs(), cut.walls()).total();
  }
  REQUIRE(crossings >= 12); // every particle went through the seam
  REQUIRE(events > 0);      // bridges formed (and maybe ruptured) on the way

  // The wedge run is the open run seen through rotations by multiples of the angle: positions,
  // velocities, spins, films, all to round-off.
  const auto& a = open.particles();
  const auto& b = cut.particles();
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double turn = std::round((Wedge<>::azimuth(a.x[k]) - Wedge<>::azimuth(b.x[k])) / angle);
    const auto R = Wedge<>::rotation_z(turn * angle);
    const double theta = Wedge<>::azimuth(b.x[k]);
    CHECK(theta < angle + 1e-9);
    CHECK((R * b.x[k] - a.x[k]).norm() < 1e-9 * a.x[k].norm());
    CHECK((R * b.v[k] - a.v[k]).norm() < 1e-7 * a.v[k].norm());
    CHECK((R * b.w[k] - a.w[k]).norm() < 1e-7 * (1 + a.w[k].norm()));
    CHECK(cut.liquid().film[k] == Approx(open.liquid().film[k]).margin(1e-20));
  }
  // Angular momentum about the axis and total liquid are conserved across the seam.
  CHECK(lz(b) == Approx(L0).epsilon(1e-12));
  CHECK(lz(b) == Approx(lz(a)).epsilon(1e-12));
  const auto balance = cut.liquid().balance<Wet>(cut.neighbors().pairs(), cut.walls());
  CHECK(balance.total() == Approx(total0).epsilon(1e-13));
  CHECK(balance.pair_bridges ==
        Approx(open.liquid().balance<Wet>(open.neighbors().pairs(), open.walls()).pair_bridges)
            .epsilon(1e-12));
}

TEST_CASE("a wedge finds pairs across its seam through the rotated image", "[wedge]") {
  using Dry = ContactModel<LinearViscoelastic<>>;
  const double angle = pi<double> / 6;
  const Wedge<> wedge(angle);
  Particles<> p;
  // Two spheres at radius 50 mm, one just inside each face, 0.5 mm apart across the seam.
  const double R = 0.05, gap_angle = (2 * r + 0.5e-3) / R;
  p.add({R * std::cos(0.5 * gap_angle), R * std::sin(0.5 * gap_angle), 0}, r, 2000);
  p.add({R * std::cos(angle - 0.5 * gap_angle), R * std::sin(angle - 0.5 * gap_angle), 0}, r, 2000);
  p.add({R * std::cos(angle / 2), R * std::sin(angle / 2), 0}, r, 2000); // far from both
  NeighborList<Dry, Wedge<>> list(1e-3);
  list.rebuild(p, wedge);
  REQUIRE(list.pairs().size() == 1);
  const auto& l = list.pairs();
  const Vec3<double> image = wedge.image_position(l.image[0], p.x[l.j[0]]);
  // The chord between them across the seam, worked out from the angles.
  CHECK((image - p.x[l.i[0]]).norm() == Approx(2 * R * std::sin(0.5 * gap_angle)).epsilon(1e-12));
  // Nothing leaves the wedge, and the full circle has no seam at all.
  CHECK_FALSE(Wedge<>(2 * pi<double>).has_seam());
  CHECK_THROWS_AS(Wedge<>(0.0), std::invalid_argument);
  CHECK_THROWS_AS(Wedge<>(7.0), std::invalid_argument);
}

TEST_CASE("a wedge's pairs across the seam close each run of 512 slots", "[wedge]") {
  // A block of pair slots holding a pair seen across the seam runs on the one-pair path; the list
  // puts those pairs at the end of each run of 512 slots, touching ones first (model.md, Sec.
  // 11), so that they fill few blocks. A cloud in a 30 deg wedge, with pairs of both kinds.
  using Dry = ContactModel<LinearViscoelastic<>>;
  const double angle = pi<double> / 6, R1 = 0.02, R2 = 0.05, H = 0.01;
  const Wedge<> wedge(angle);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  Particles<> p;
  for (int k = 0; k < 2000; ++k) {
    const double R = std::sqrt(R1 * R1 + u(rng) * (R2 * R2 - R1 * R1)), phi = u(rng) * angle;
    p.add({R * std::cos(phi), R * std::sin(phi), u(rng) * H}, r * (0.8 + 0.4 * u(rng)), 2000);
  }
  NeighborList<Dry, Wedge<>> list(0.5e-3);
  list.rebuild(p, wedge);
  const auto& l = list.pairs();
  constexpr std::size_t run = 512, block = 8;
  std::size_t across = 0, misplaced = 0, blocks_across = 0, touching_across = 0;
  for (std::size_t c = 0; c < l.size(); c += run) {
    bool seen_across = false, seen_across_apart = false;
    for (std::size_t k = c; k < std::min(l.size(), c + run); ++k) {
      const bool seam = l.image[k] != Wedge<>::identity;
      const double act = p.r[l.i[k]] + p.r[l.j[k]];
      const bool touching =
          (wedge.image_position(l.image[k], p.x[l.j[k]]) - p.x[l.i[k]]).squaredNorm() < act * act;
      misplaced += (!seam && seen_across) || (seam && touching && seen_across_apart);
      seen_across |= seam;
      seen_across_apart |= seam && !touching;
      across += seam;
      touching_across += seam && touching;
    }
  }
  for (std::size_t b = 0; b < l.size(); b += block) {
    bool any = false;
    for (std::size_t k = b; k < std::min(l.size(), b + block); ++k)
      any |= l.image[k] != Wedge<>::identity;
    blocks_across += any;
  }
  INFO("pairs " << l.size() << ", across the seam " << across << " in " << blocks_across
                << " blocks of eight");
  REQUIRE(touching_across > 20);
  REQUIRE(across - touching_across > 20);
  CHECK(misplaced == 0);
  // Each run's pairs across the seam are contiguous: at most one block more than they fill.
  const std::size_t runs = (l.size() + run - 1) / run;
  CHECK(blocks_across <= across / block + 2 * runs);
}

TEST_CASE("a wedge too narrow for the interaction range is rejected clearly", "[wedge]") {
  // At 15 mm from the axis a 10 degree wedge is 2.6 mm wide, less than two interaction cutoffs:
  // a particle there could meet its own image.
  using Dry = ContactModel<LinearViscoelastic<>>;
  const Wedge<> wedge(10 * pi<double> / 180);
  Particles<> p;
  p.add({0.015 * std::cos(0.08), 0.015 * std::sin(0.08), 0}, r, 2000);
  NeighborList<Dry, Wedge<>> list(0.2e-3);
  try {
    list.rebuild(p, wedge);
    FAIL("no error for a too narrow wedge");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("wedge width") != std::string::npos);
  }
  // Far enough from the axis the same wedge is fine.
  p.x[0] = Vec3<double>(0.06 * std::cos(0.08), 0.06 * std::sin(0.08), 0);
  CHECK_NOTHROW(list.rebuild(p, wedge));
}

TEST_CASE("a wedge wraps exactly the particles whose azimuth lies outside it", "[wedge]") {
  // Points all around the axis, a third of them within 1e-15 to 1e-9 rad of a face on either
  // side: each turns as the azimuth rule says (inside [0, angle): none; beyond: back through the
  // nearer face), worked out here from atan2, whatever shortcut the wrap takes.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const double angle : {pi<double> / 6, 2.0, pi<double>, 4.0}) {
    const Wedge<> wedge(angle);
    Particles<> p;
    for (int k = 0; k < 3000; ++k) {
      double phi = 2 * pi<double> * u(rng);
      if (k % 3 == 0) // near a face: 0 or angle, just inside or just outside
        phi =
            (k % 2 == 0 ? 0.0 : angle) + (u(rng) < 0.5 ? -1 : 1) * std::pow(10.0, -15 + 6 * u(rng));
      const double rad = 1e-3 + 0.1 * u(rng);
      p.add(Vec3<double>(rad * std::cos(phi), rad * std::sin(phi), 0.0), r, 2000);
    }
    std::vector<int> expected(p.size());
    for (std::size_t k = 0; k < p.size(); ++k) {
      double a = std::atan2(p.x[k][1], p.x[k][0]);
      a = a < 0 ? a + 2 * pi<double> : a;
      expected[k] = a < angle ? 0 : (a < angle + (2 * pi<double> - angle) / 2 ? -1 : 1);
    }
    std::vector<std::int8_t> turned;
    wedge.wrap(p, turned);
    INFO("angle " << angle);
    std::size_t wrong = 0, turns = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      wrong += turned[k] != expected[k];
      turns += turned[k] != 0;
    }
    CHECK(wrong == 0);
    CHECK(turns > 300);
  }
}
