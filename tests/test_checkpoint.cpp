// Checkpoints: a run resumed from a checkpoint repeats the uninterrupted run bit for bit (wet
// scenes with friction, bridges, liquid migration and moving walls, in a periodic box and in a
// wedge), and loading a truncated, damaged or foreign file throws std::runtime_error, leaving
// the simulation untouched.
//
// Set WETDEM_REPORT=1 in the environment to print the measured numbers.

#include "catch_compat.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <wetdem/checkpoint.hpp>
#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

namespace fs = std::filesystem;
using V = Vec3<double>;
using Wet = ContactModel<LinearViscoelastic<>, WillettCapillary<>, SlidingFriction<>>;
using Cap = WillettCapillary<>;
using Fric = SlidingFriction<>;
using BoxScene = Simulation<Wet, Box<>, WallTypes<PlaneWall<>, CylinderWall<>>, LiquidMigration<>>;
using WedgeScene =
    Simulation<Wet, Wedge<>, WallTypes<CylinderWall<>, AnnulusWall<>>, LiquidMigration<>>;

// The state comparison below reads histories as bytes; this model's history has no padding.
static_assert(sizeof(Wet::state_type) == 7 * sizeof(double));

constexpr double nl = 1e-12; // nanolitre [m^3]

Wet wet_model() {
  return Wet(LinearViscoelastic<>{}, Cap{}, Fric(Fric::for_normal(0.3, 120, 5e-3)));
}

bool report() {
  return std::getenv("WETDEM_REPORT") != nullptr;
}

/// A scratch directory for this test process, removed at exit.
struct Scratch {
  fs::path dir;
  Scratch() {
    std::random_device rd;
    dir = fs::temp_directory_path() / ("wetdem_ck_" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string file(const std::string& name) const { return (dir / name).string(); }
};
const Scratch& scratch() {
  static const Scratch s;
  return s;
}

/// 240 spheres (r 0.9-1.2 mm, films 15-35 nl) poured in a 15 mm box periodic in x and y onto a
/// floor sliding along x, around a spinning post, under a slowly descending lid.
template <class Sim> void build_box(Sim& sim) {
  const double L = 15e-3;
  sim.walls().add(PlaneWall<>(V(0, 0, 0), V(0, 0, 1), V(0.05, 0, 0)));
  sim.walls().add(PlaneWall<>(V(0, 0, 45e-3), V(0, 0, -1), V(0, 0, -0.02)));
  sim.walls().add(CylinderWall<>(2e-3, Side::outside, 30.0, L / 2, L / 2));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  auto& p = sim.particles();
  for (int layer = 0; p.size() < 240; ++layer)
    for (int iy = 0; iy < 5; ++iy)
      for (int ix = 0; ix < 5; ++ix) {
        const double x = (ix + 0.5) * 3e-3, y = (iy + 0.5) * 3e-3;
        if (std::hypot(x - L / 2, y - L / 2) < 3.3e-3 || p.size() >= 240)
          continue;
        const V pos(x + 1e-4 * u(rng), y + 1e-4 * u(rng), 1.5e-3 + 2.7e-3 * layer);
        p.add(pos, 1.05e-3 + 0.15e-3 * u(rng), 2000, Motion::free,
              V(0.05 * u(rng), 0.05 * u(rng), -0.3 + 0.05 * u(rng)),
              V(30 * u(rng), 30 * u(rng), 30 * u(rng)));
      }
  if constexpr (!std::is_same_v<std::decay_t<decltype(sim.liquid())>, NoLiquid>) {
    sim.liquid().resize(p.size());
    for (auto& v : sim.liquid().film)
      v = (25 + 10 * u(rng)) * nl;
  }
}

template <class Sim = BoxScene> typename Sim::Params box_params() {
  typename Sim::Params sp;
  sp.dt = 1e-5;
  sp.skin = 2e-4;
  return sp;
}
Box<> box_domain() {
  return Box<>(V(0, 0, -1), V(15e-3, 15e-3, 1), true, true);
}
BoxScene make_box() {
  BoxScene sim(wet_model(), box_params(), box_domain());
  build_box(sim);
  return sim;
}

/// 144 spheres in a 30-degree wedge of a ring cell (cylinders at 40 and 60 mm, split bottom at
/// 50 mm with the outer cylinder and outer floor turning at 10 rad/s), launched in rigid rotation
/// at 12 rad/s so they keep crossing the seam.
WedgeScene make_wedge() {
  const double angle = pi<double> / 6;
  WedgeScene::Params sp;
  sp.dt = 1e-5;
  sp.skin = 2e-4;
  WedgeScene sim(wet_model(), sp, Wedge<>(angle));
  sim.walls().add(CylinderWall<>(40e-3, Side::outside));
  sim.walls().add(CylinderWall<>(60e-3, Side::inside, 10.0));
  sim.walls().add(AnnulusWall<>(0, 0, 50e-3));
  sim.walls().add(AnnulusWall<>(0, 50e-3, std::numeric_limits<double>::infinity(), 10.0));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  auto& p = sim.particles();
  for (int layer = 0; layer < 3; ++layer)
    for (int ir = 0; ir < 6; ++ir) {
      const double R = 42.5e-3 + 3e-3 * ir;
      const int na = int((angle * R - 1e-3) / 2.7e-3);
      for (int ia = 0; ia < na && p.size() < 144; ++ia) {
        const double a = (ia + 0.5) * (angle - 1e-3 / R) / na + 0.5e-3 / R;
        const V pos(R * std::cos(a), R * std::sin(a), 1.5e-3 + 2.7e-3 * layer);
        const V vel = 12.0 * V(-pos[1], pos[0], 0) + V(0.03 * u(rng), 0.03 * u(rng), -0.2);
        p.add(pos, 1.05e-3 + 0.15e-3 * u(rng), 2000, Motion::free, vel,
              V(30 * u(rng), 30 * u(rng), 30 * u(rng)));
      }
    }
  sim.liquid().resize(p.size());
  for (auto& v : sim.liquid().film)
    v = (25 + 10 * u(rng)) * nl;
  return sim;
}

/// Appends the length and the bytes of a vector of plain values.
template <class X> void put(std::vector<unsigned char>& out, const std::vector<X>& v) {
  const std::size_t n = v.size();
  const auto* len = reinterpret_cast<const unsigned char*>(&n);
  out.insert(out.end(), len, len + sizeof n);
  const auto* b = reinterpret_cast<const unsigned char*>(v.data());
  out.insert(out.end(), b, b + v.size() * sizeof(X));
}
template <class X> void put_value(std::vector<unsigned char>& out, const X& x) {
  const auto* b = reinterpret_cast<const unsigned char*>(&x);
  out.insert(out.end(), b, b + sizeof x);
}
template <class List> void put_states(std::vector<unsigned char>& out, const List& l) {
  for (std::size_t k = 0; k < l.size(); ++k)
    put_value(out, l.state[k]);
}

// Walls through their accessors (a raw copy would also compare padding bytes).
void put_wall(std::vector<unsigned char>& out, const PlaneWall<>& w) {
  put_value(out, w.point());
  put_value(out, w.normal());
  put_value(out, w.velocity());
}
void put_wall(std::vector<unsigned char>& out, const CylinderWall<>& w) {
  put_value(out, w.radius());
  put_value(out, w.omega());
  put_value(out, w.side());
  put_value(out, w.angle());
}
void put_wall(std::vector<unsigned char>& out, const AnnulusWall<>& w) {
  put_value(out, w.height());
  put_value(out, w.inner_radius());
  put_value(out, w.outer_radius());
  put_value(out, w.omega());
  put_value(out, w.angle());
}

/// Everything a scene's future depends on, as bytes, part by part (read through the public API,
/// independently of checkpoint.hpp).
template <class Sim> std::map<std::string, std::vector<unsigned char>> fingerprint(const Sim& sim) {
  std::map<std::string, std::vector<unsigned char>> f;
  const auto& p = sim.particles();
  put(f["x"], p.x);
  put(f["v"], p.v);
  put(f["w"], p.w);
  put(f["f"], p.f);
  put(f["torque"], p.torque);
  put(f["r"], p.r);
  put(f["m"], p.m);
  put(f["inv_m"], p.inv_m);
  put(f["inv_I"], p.inv_I);
  put(f["id"], p.id);
  put(f["motion"], p.motion);
  put_value(f["next_id"], p.next_id());
  const auto& pairs = sim.neighbors().pairs();
  put(f["pair i"], pairs.i);
  put(f["pair j"], pairs.j);
  put(f["pair image"], pairs.image);
  put_states(f["pair state"], pairs);
  put(f["reference"], sim.neighbors().reference());
  put_value(f["rebuilds"], sim.neighbors().rebuilds());
  sim.walls().each_type([&](const auto& walls, const auto& list, const auto& loads) {
    auto& out = f["walls"];
    put_value(out, walls.size());
    for (const auto& w : walls)
      put_wall(out, w);
    put(f["wall loads"], loads);
    put(f["wall contact particle"], list.particle);
    put(f["wall contact wall"], list.wall);
    put_states(f["wall contact state"], list);
  });
  put_value(f["travel"], sim.walls().travel());
  put(f["film"], sim.liquid().film);
  put_value(f["time"], sim.time());
  put_value(f["steps"], sim.steps());
  put_value(f["primed"], sim.primed());
  return f;
}

template <class FA, class FB> void require_identical(const FA& a, const FB& b) {
  REQUIRE(a.size() == b.size());
  for (const auto& [part, bytes] : a) {
    INFO("part: " << part);
    CHECK(bytes == b.at(part));
  }
}

/// What makes the saved state worth testing: bridges, loaded springs, wall contacts.
struct Activity {
  std::size_t bonded_pairs = 0, bonded_walls = 0, springs = 0, wall_contacts = 0;
};
template <class Sim> Activity activity(const Sim& sim) {
  Activity a;
  const auto& pairs = sim.neighbors().pairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    a.bonded_pairs += Cap::bonded(Wet::state_of<Cap>(pairs.state[k]));
    a.springs += Wet::state_of<Fric>(pairs.state[k]).spring.squaredNorm() > 0;
  }
  sim.walls().each_contact_list([&](const auto& list, std::size_t) {
    a.wall_contacts += list.size();
    for (std::size_t k = 0; k < list.size(); ++k) {
      a.bonded_walls += Cap::bonded(Wet::state_of<Cap>(list.state[k]));
      a.springs += Wet::state_of<Fric>(list.state[k]).spring.squaredNorm() > 0;
    }
  });
  return a;
}

/// Bridge events and seam crossings over n steps.
struct Tally {
  std::size_t formed = 0, ruptured = 0, wall_events = 0, turned = 0;
};
template <class Sim> Tally run_counting(Sim& sim, int n) {
  Tally t;
  std::size_t rebuilds = sim.neighbors().rebuilds();
  for (int s = 0; s < n; ++s) {
    sim.step();
    for (const auto& e : sim.pair_events()) {
      t.formed += e.kind == EventKind::formed;
      t.ruptured += e.kind == EventKind::ruptured;
    }
    t.wall_events += sim.wall_events().size();
    // turned() describes the last rebuild: count it once, at the step that rebuilt.
    if (sim.neighbors().rebuilds() != rebuilds)
      for (auto c : sim.neighbors().turned())
        t.turned += c != 0;
    rebuilds = sim.neighbors().rebuilds();
  }
  return t;
}

std::vector<char> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
void write_bytes(const std::string& path, const char* data, std::size_t n) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, std::streamsize(n));
}

/// The message of the std::runtime_error that loading throws ("" if it does not throw).
template <class Sim> std::string load_error(Sim& sim, const std::string& path) {
  try {
    load_checkpoint(sim, path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

/// Runs `make()` for n steps, checkpoints, runs m more; a second scene built by `make()` and run
/// for a few other steps (so none of its state is that of the checkpoint) loads the checkpoint
/// and runs m steps: both must agree bit for bit. Returns the tallies of the resumed half.
template <class Make> Tally check_resume(Make make, const std::string& name, int n, int m) {
  const std::string path = scratch().file(name);
  auto run = make();
  run.run(n);
  const Activity a = activity(run);
  if (report())
    std::printf("[checkpoint] %s after %d steps: %zu particles, %zu pairs (%zu bonded), %zu wall "
                "contacts (%zu bonded), %zu loaded springs\n",
                name.c_str(), n, run.particles().size(), run.neighbors().pairs().size(),
                a.bonded_pairs, a.wall_contacts, a.bonded_walls, a.springs);
  REQUIRE(a.bonded_pairs > 0);
  REQUIRE(a.bonded_walls > 0);
  REQUIRE(a.springs > 0);
  save_checkpoint(run, path);
  const auto at_save = fingerprint(run);
  const std::size_t rebuilds_at_save = run.neighbors().rebuilds();
  const Tally original = run_counting(run, m);

  auto resumed = make();
  resumed.run(37);
  load_checkpoint(resumed, path);
  require_identical(fingerprint(resumed), at_save);
  // Saving the restored scene gives the same file again.
  save_checkpoint(resumed, path + ".again");
  CHECK(read_bytes(path + ".again") == read_bytes(path));

  const Tally t = run_counting(resumed, m);
  require_identical(fingerprint(resumed), fingerprint(run));
  if (report())
    std::printf("[checkpoint] %s resumed %d steps: %zu formed, %zu ruptured, %zu wall events, %zu "
                "seam crossings, %zu rebuilds; checkpoint %zu bytes\n",
                name.c_str(), m, t.formed, t.ruptured, t.wall_events, t.turned,
                resumed.neighbors().rebuilds() - rebuilds_at_save, read_bytes(path).size());
  CHECK(t.formed == original.formed);
  CHECK(t.ruptured == original.ruptured);
  CHECK(t.wall_events == original.wall_events);
  CHECK(t.turned == original.turned);
  // The resumed half had something to get wrong: bridges forming and breaking, lists rebuilt.
  CHECK(t.formed > 0);
  CHECK(t.ruptured > 0);
  CHECK(resumed.neighbors().rebuilds() > rebuilds_at_save);

  // Control: the comparison is sensitive. One ulp in one position at the checkpoint, and the
  // continued run no longer matches.
  auto nudged = make();
  load_checkpoint(nudged, path);
  auto& x0 = nudged.particles().x[0][0];
  x0 = std::nextafter(x0, 1.0);
  nudged.run(m);
  CHECK(fingerprint(nudged)["x"] != fingerprint(run)["x"]);
  return t;
}

} // namespace

TEST_CASE("a wet periodic box resumed from a checkpoint repeats the uninterrupted run bitwise",
          "[checkpoint]") {
  const Tally t = check_resume(make_box, "box.ck", 2000, 1500);
  CHECK(t.wall_events > 0);
}

TEST_CASE("a wet wedge with rotating walls resumed from a checkpoint repeats the run bitwise",
          "[checkpoint]") {
  const Tally t = check_resume(make_wedge, "wedge.ck", 1500, 1500);
  // Particles crossed the seam after the restart, turning their history with them.
  CHECK(t.turned > 0);
}

TEST_CASE("loading a truncated, damaged or foreign checkpoint throws and changes nothing",
          "[checkpoint]") {
  const std::string good = scratch().file("good.ck"), bad = scratch().file("bad.ck");
  BoxScene src = make_box();
  src.run(300);
  save_checkpoint(src, good);
  const std::vector<char> bytes = read_bytes(good);
  REQUIRE(bytes.size() > 1000);

  BoxScene dst = make_box();
  dst.run(5);
  const auto before = fingerprint(dst);

  SECTION("every truncation is detected") {
    // Every cut in the fixed header words, some in the type names, ~50 spread over the data and
    // every cut in the last 16 bytes (clock and end mark).
    std::vector<std::size_t> cuts;
    for (std::size_t c = 0; c < 48; ++c)
      cuts.push_back(c);
    for (std::size_t c = 48; c < 400; c += 17)
      cuts.push_back(c);
    for (std::size_t c = 400; c < bytes.size() - 16; c += bytes.size() / 50)
      cuts.push_back(c);
    for (std::size_t c = bytes.size() - 16; c < bytes.size(); ++c)
      cuts.push_back(c);
    std::size_t thrown = 0;
    for (std::size_t c : cuts) {
      write_bytes(bad, bytes.data(), c);
      const std::string msg = load_error(dst, bad);
      INFO("cut at " << c << " of " << bytes.size());
      CHECK(!msg.empty());
      CHECK(msg.find(bad) != std::string::npos); // the message names the file
      thrown += !msg.empty();
    }
    CHECK(thrown == cuts.size());
  }

  SECTION("trailing bytes, a wrong version, a wrong magic and a foreign file are rejected") {
    std::vector<char> longer = bytes;
    longer.push_back('x');
    write_bytes(bad, longer.data(), longer.size());
    CHECK(load_error(dst, bad).find("after the end mark") != std::string::npos);

    std::vector<char> version = bytes;
    version[8] = char(version[8] + 1);
    write_bytes(bad, version.data(), version.size());
    CHECK(load_error(dst, bad).find("format version") != std::string::npos);

    std::vector<char> magic = bytes;
    magic[0] = 'X';
    write_bytes(bad, magic.data(), magic.size());
    CHECK(load_error(dst, bad).find("not a wetdem checkpoint") != std::string::npos);

    const std::string text = "# some other program's output\n1 2 3\n";
    write_bytes(bad, text.data(), text.size());
    CHECK(load_error(dst, bad).find("not a wetdem checkpoint") != std::string::npos);

    write_bytes(bad, "", 0);
    CHECK(load_error(dst, bad).find("not a wetdem checkpoint") != std::string::npos);

    CHECK(load_error(dst, scratch().file("missing.ck")).find("cannot open") != std::string::npos);
  }

  SECTION("a damaged pair index is rejected") {
    // Find the first pair index: 8 magic bytes and 7 header words, the two type names, then the
    // particle block (count, next id, 5 vector arrays, 4 scalar arrays, ids, motions), each array
    // preceded by its u64 length; then the pair count.
    const std::size_t n = src.particles().size();
    std::size_t off = 8 + 7 * 4;
    for (int s = 0; s < 2; ++s) {
      std::uint64_t len;
      std::memcpy(&len, bytes.data() + off, sizeof len);
      off += 8 + len;
    }
    off += 8 + sizeof(ParticleId);
    off += 5 * (8 + n * sizeof(V)) + 4 * (8 + n * sizeof(double));
    off += (8 + n * sizeof(ParticleId)) + (8 + n * sizeof(Motion));
    std::uint64_t pair_count;
    std::memcpy(&pair_count, bytes.data() + off, sizeof pair_count);
    REQUIRE(pair_count == src.neighbors().pairs().size());
    std::vector<char> damaged = bytes;
    const Index huge = Index(n + 5);
    std::memcpy(damaged.data() + off + 8, &huge, sizeof huge);
    write_bytes(bad, damaged.data(), damaged.size());
    CHECK(load_error(dst, bad).find("damaged: pair 0") != std::string::npos);
  }

  SECTION("a checkpoint of another scene is rejected, naming what differs") {
    // Another contact model: dry, and the same laws in another order (same history size).
    using Dry = ContactModel<LinearViscoelastic<>>;
    Simulation<Dry, Box<>, WallTypes<PlaneWall<>, CylinderWall<>>> dry(Dry(), {}, box_domain());
    build_box(dry);
    dry.run(3);
    save_checkpoint(dry, bad);
    CHECK(load_error(dst, bad).find("contact model type differs") != std::string::npos);

    using Swapped = ContactModel<LinearViscoelastic<>, SlidingFriction<>, WillettCapillary<>>;
    static_assert(sizeof(Swapped::state_type) == sizeof(Wet::state_type));
    using SwappedScene =
        Simulation<Swapped, Box<>, WallTypes<PlaneWall<>, CylinderWall<>>, LiquidMigration<>>;
    SwappedScene swapped(Swapped(), box_params<SwappedScene>(), box_domain());
    build_box(swapped);
    save_checkpoint(swapped, bad);
    CHECK(load_error(dst, bad).find("contact model type differs") != std::string::npos);

    // The same model without liquid.
    Simulation<Wet, Box<>, WallTypes<PlaneWall<>, CylinderWall<>>> no_liquid(wet_model(), {},
                                                                             box_domain());
    save_checkpoint(no_liquid, bad);
    CHECK(load_error(dst, bad).find("scene type") != std::string::npos);

    // The same scene type with one plane wall fewer.
    BoxScene fewer(wet_model(), box_params(), box_domain());
    fewer.walls().add(PlaneWall<>(V(0, 0, 0), V(0, 0, 1)));
    fewer.walls().add(CylinderWall<>(2e-3, Side::outside));
    save_checkpoint(fewer, bad);
    CHECK(load_error(dst, bad).find("1 walls in the file, 2 in this simulation") !=
          std::string::npos);
  }

  // No failed load touched the scene.
  require_identical(fingerprint(dst), before);
  // And the good file still loads.
  load_checkpoint(dst, good);
  require_identical(fingerprint(dst), fingerprint(src));
}
