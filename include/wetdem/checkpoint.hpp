#pragma once
/// \file checkpoint.hpp
/// Exact restarts: save_checkpoint(sim, path) writes everything that decides how a Simulation
/// goes on, load_checkpoint(sim, path) puts it back, and a run resumed from the file repeats the
/// uninterrupted run bit for bit.
///
/// Saved: every particle array (x, v, w, f, torque, r, m, inv_m, inv_I, id, motion) and the next
/// id; the neighbour list (pairs i, j, image, contact history), the positions of its last rebuild
/// and its rebuild count; every wall of every type, with its contact list (particle, wall,
/// history), its last load, and the wall travel since the last rebuild; the liquid films when the
/// liquid policy is LiquidMigration<> (nothing for NoLiquid); the clock (time, steps, and whether
/// the stored forces belong to the stored positions).
///
/// Not saved: the contact model, the driver's Params (dt, skin, gravity), the domain and the
/// liquid policy's parameters. The caller builds the Simulation with the same configuration
/// and the same number of walls of each type (their contents are overwritten), then loads. The
/// events of the last step (pair_events(), wall_events()) are not saved either: every step starts
/// by clearing them.
///
/// The file holds raw bytes of scalars, vectors, contact histories and walls, so a checkpoint is
/// valid only for the same build: the same scalar type, the same model composition (laws and
/// their order), the same wall types and the same platform (byte order, type sizes, compiler's
/// type names). Loading checks all of that and throws std::runtime_error, naming the file and
/// what does not match; it also throws, instead of crashing, on a truncated, damaged or foreign
/// file. A failed load leaves the Simulation as it was.
///
/// Format (version 1): "WETDEMCK", u32 version, u32 byte-order mark, u32 sizes of the scalar, of
/// Vec3, of Index, of ParticleId and of the contact history; the compiler's names of the model
/// and of the whole Simulation type (u64 length + bytes each); then the particles, the neighbour
/// list, the walls type by type, the films and the clock, each array preceded by its u64 length;
/// and "WETDEMEN" at the end. save_checkpoint writes `path + ".tmp"` first and renames it onto
/// `path`, so an interrupted save never destroys an earlier checkpoint.

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <typeinfo>
#include <utility>
#include <vector>

#include "config.hpp"
#include "liquid_migration.hpp"
#include "neighbor_list.hpp"
#include "particles.hpp"
#include "simulation.hpp"
#include "walls.hpp"

namespace wetdem {

/// Whether values of X may be saved as their bytes and restored by copying the bytes back.
/// True for trivially copyable types and for standard-layout types that own nothing (trivially
/// destructible): the second case admits Eigen's fixed-size vectors, whose copy constructor is
/// user-provided (so they are not trivially copyable in the C++ sense) but copies a plain array,
/// and so PlaneWall and the friction spring. Specialise it for a wall type that needs it.
template <class X>
struct checkpoint_as_bytes
    : std::bool_constant<std::is_trivially_copyable_v<X> ||
                         (std::is_trivially_destructible_v<X> && std::is_standard_layout_v<X>)> {};

/// Contact histories are tuples of the laws' states: each of them must qualify.
template <class... S>
struct checkpoint_as_bytes<std::tuple<S...>>
    : std::bool_constant<(checkpoint_as_bytes<S>::value && ...)> {};

inline constexpr std::uint32_t checkpoint_version = 1;

namespace detail {

inline constexpr char checkpoint_magic[8] = {'W', 'E', 'T', 'D', 'E', 'M', 'C', 'K'};
inline constexpr char checkpoint_end[8] = {'W', 'E', 'T', 'D', 'E', 'M', 'E', 'N'};
inline constexpr std::uint32_t checkpoint_byte_order = 0x01020304u;

template <class D, class = void> struct has_identity_image : std::false_type {};
template <class D>
struct has_identity_image<D, std::void_t<decltype(D::identity)>> : std::true_type {};

class CheckpointWriter {
public:
  explicit CheckpointWriter(const std::string& path, const std::string& file)
      : path_(path), out_(file, std::ios::binary | std::ios::trunc) {
    if (!out_)
      fail("cannot open '" + file + "' for writing");
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("wetdem: checkpoint '" + path_ + "': " + what);
  }

  void bytes(const void* p, std::size_t n) {
    if (n > 0)
      out_.write(static_cast<const char*>(p), std::streamsize(n));
    if (!out_)
      fail("write failed (disk full?)");
  }
  template <class X> void value(const X& x) {
    static_assert(std::is_trivially_copyable_v<X>);
    bytes(&x, sizeof x);
  }
  void u64(std::uint64_t n) { value(n); }
  void text(const std::string& s) {
    u64(s.size());
    bytes(s.data(), s.size());
  }
  /// Length, then the elements' bytes.
  template <class X> void array(const std::vector<X>& v) {
    static_assert(checkpoint_as_bytes<X>::value);
    u64(v.size());
    bytes(v.data(), v.size() * sizeof(X));
  }
  /// Length, then the bytes of each history (nothing at all for an empty history type).
  template <class Store> void states(const Store& s, std::size_t n) {
    u64(n);
    using S = std::decay_t<decltype(s[0])>;
    if constexpr (!std::is_empty_v<S>) {
      std::vector<char> buf(n * sizeof(S));
      for (std::size_t k = 0; k < n; ++k)
        std::memcpy(buf.data() + k * sizeof(S), static_cast<const void*>(&s[k]), sizeof(S));
      bytes(buf.data(), buf.size());
    }
  }
  void close() {
    out_.flush();
    out_.close();
    if (out_.fail())
      fail("write failed while closing the file");
  }

private:
  std::string path_;
  std::ofstream out_;
};

class CheckpointReader {
public:
  explicit CheckpointReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_)
      fail("cannot open for reading");
    in_.seekg(0, std::ios::end);
    const std::streamoff end = in_.tellg();
    in_.seekg(0, std::ios::beg);
    if (!in_ || end < 0)
      fail("cannot determine the file size");
    size_ = std::uint64_t(end);
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("wetdem: checkpoint '" + path_ + "': " + what);
  }

  std::uint64_t left() const { return size_ - pos_; }

  void bytes(void* p, std::size_t n, const char* what) {
    if (n > left())
      fail(std::string("truncated: the file ends inside ") + what);
    if (n > 0) {
      in_.read(static_cast<char*>(p), std::streamsize(n));
      if (!in_ || std::size_t(in_.gcount()) != n)
        fail(std::string("read error in ") + what);
    }
    pos_ += n;
  }
  template <class X> X value(const char* what) {
    static_assert(std::is_trivially_copyable_v<X>);
    X x{};
    bytes(&x, sizeof x, what);
    return x;
  }
  std::uint64_t u64(const char* what) { return value<std::uint64_t>(what); }
  /// A length of elements of `elem` bytes each, checked against the rest of the file before
  /// anything is allocated for it.
  std::uint64_t count(std::size_t elem, const char* what) {
    const std::uint64_t n = u64(what);
    if (elem > 0 && n > left() / elem)
      fail(std::string("truncated or damaged: ") + what + " claims " + std::to_string(n) +
           " entries, more than the rest of the file holds");
    return n;
  }
  std::string text(const char* what) {
    const std::uint64_t n = count(1, what);
    std::string s(n, '\0');
    bytes(s.data(), n, what);
    return s;
  }
  template <class X> void array(std::vector<X>& v, const char* what) {
    static_assert(checkpoint_as_bytes<X>::value);
    const std::uint64_t n = count(sizeof(X), what);
    v.resize(n);
    bytes(static_cast<void*>(v.data()), n * sizeof(X), what);
  }
  template <class X> void array(std::vector<X>& v, std::uint64_t expected, const char* what) {
    array(v, what);
    if (v.size() != expected)
      fail(std::string(what) + " has " + std::to_string(v.size()) + " entries, expected " +
           std::to_string(expected));
  }
  template <class S> void states(std::vector<S>& v, std::uint64_t expected, const char* what) {
    const std::uint64_t n = count(std::is_empty_v<S> ? 0 : sizeof(S), what);
    if (n != expected)
      fail(std::string(what) + " has " + std::to_string(n) + " entries, expected " +
           std::to_string(expected));
    v.assign(n, S{});
    if constexpr (!std::is_empty_v<S>)
      bytes(static_cast<void*>(v.data()), n * sizeof(S), what);
  }
  void expect(std::uint64_t found, std::uint64_t wanted, const char* what) const {
    if (found != wanted)
      fail(std::string(what) + " differs: " + std::to_string(found) + " in the file, " +
           std::to_string(wanted) + " in this build or simulation");
  }
  void expect_text(const std::string& found, const std::string& wanted, const char* what) const {
    if (found != wanted)
      fail(std::string(what) + " differs: the file has '" + found + "', this simulation '" +
           wanted + "'");
  }

private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t size_ = 0, pos_ = 0;
};

template <class Sim> std::string checkpoint_model_name() {
  return typeid(typename Sim::model_type).name();
}
template <class Sim> std::string checkpoint_scene_name() {
  return typeid(Sim).name();
}

} // namespace detail

/// Writes a checkpoint of `sim` to `path` (replacing it). Throws std::runtime_error when the file
/// cannot be written.
template <class Model, class Domain, class WallList, class Liquid>
void save_checkpoint(const Simulation<Model, Domain, WallList, Liquid>& sim,
                     const std::string& path) {
  using Sim = Simulation<Model, Domain, WallList, Liquid>;
  using T = typename Model::scalar;
  using S = typename Model::state_type;
  static_assert(checkpoint_as_bytes<S>::value,
                "checkpoints store contact histories as bytes: every law state must be a plain "
                "struct of scalars and fixed-size vectors");
  const std::string tmp = path + ".tmp";
  {
    detail::CheckpointWriter w(path, tmp);
    w.bytes(detail::checkpoint_magic, sizeof detail::checkpoint_magic);
    w.value(checkpoint_version);
    w.value(detail::checkpoint_byte_order);
    w.value(std::uint32_t(sizeof(T)));
    w.value(std::uint32_t(sizeof(Vec3<T>)));
    w.value(std::uint32_t(sizeof(Index)));
    w.value(std::uint32_t(sizeof(ParticleId)));
    w.value(std::uint32_t(Model::state_bytes));
    w.text(detail::checkpoint_model_name<Sim>());
    w.text(detail::checkpoint_scene_name<Sim>());

    // Particles.
    const Particles<T>& p = sim.particles();
    w.u64(p.size());
    w.value(p.next_id());
    w.array(p.x);
    w.array(p.v);
    w.array(p.w);
    w.array(p.f);
    w.array(p.torque);
    w.array(p.r);
    w.array(p.m);
    w.array(p.inv_m);
    w.array(p.inv_I);
    w.array(p.id);
    w.array(p.motion);

    // Neighbour list.
    const auto& nl = sim.neighbors();
    const auto& pairs = nl.pairs();
    w.array(pairs.i);
    w.array(pairs.j);
    w.array(pairs.image);
    w.states(pairs.state, pairs.size());
    w.array(nl.reference());
    w.u64(nl.rebuilds());

    // Walls, type by type.
    const auto& walls = sim.walls();
    w.u64(std::decay_t<decltype(walls)>::types);
    walls.each_type([&](const auto& of_type, const auto& list, const auto& loads) {
      using W = typename std::decay_t<decltype(of_type)>::value_type;
      static_assert(checkpoint_as_bytes<W>::value,
                    "checkpoints store walls as bytes: a wall type must be a small value type "
                    "(trivially copyable, or standard-layout and trivially destructible)");
      w.u64(sizeof(W));
      w.array(of_type);
      w.array(loads);
      w.array(list.particle);
      w.array(list.wall);
      w.states(list.state, list.size());
    });
    w.value(walls.travel());

    // Liquid.
    if constexpr (std::is_same_v<Liquid, NoLiquid>) {
      w.value(std::uint8_t(0));
    } else {
      w.value(std::uint8_t(1));
      w.array(sim.liquid().film);
    }

    // Clock.
    w.value(sim.time());
    w.value(std::uint64_t(sim.steps()));
    w.value(std::uint8_t(sim.primed() ? 1 : 0));
    w.bytes(detail::checkpoint_end, sizeof detail::checkpoint_end);
    w.close();
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    // Some platforms do not rename onto an existing file.
    std::remove(path.c_str());
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw std::runtime_error("wetdem: checkpoint '" + path + "': cannot rename '" + tmp +
                               "' onto it");
  }
}

/// Restores a checkpoint written by save_checkpoint into `sim`, which must have been built with
/// the same model, configuration and number of walls of each type. Throws std::runtime_error,
/// leaving `sim` unchanged, when the file is unreadable, truncated, damaged, from another build or
/// from a different scene.
template <class Model, class Domain, class WallList, class Liquid>
void load_checkpoint(Simulation<Model, Domain, WallList, Liquid>& sim, const std::string& path) {
  using Sim = Simulation<Model, Domain, WallList, Liquid>;
  using T = typename Model::scalar;
  using S = typename Model::state_type;
  using WallsT = typename Sim::walls_type;
  static_assert(checkpoint_as_bytes<S>::value,
                "checkpoints store contact histories as bytes: every law state must be a plain "
                "struct of scalars and fixed-size vectors");
  detail::CheckpointReader in(path);

  // Header.
  char magic[sizeof detail::checkpoint_magic] = {};
  if (in.left() < sizeof magic)
    in.fail("not a wetdem checkpoint (too short for the header)");
  in.bytes(magic, sizeof magic, "the header");
  if (std::memcmp(magic, detail::checkpoint_magic, sizeof magic) != 0)
    in.fail("not a wetdem checkpoint (the file does not start with WETDEMCK)");
  const auto version = in.value<std::uint32_t>("the header");
  if (version != checkpoint_version)
    in.fail("format version " + std::to_string(version) + ", this build reads version " +
            std::to_string(checkpoint_version));
  if (in.value<std::uint32_t>("the header") != detail::checkpoint_byte_order)
    in.fail("byte order differs: written on another platform");
  in.expect(in.value<std::uint32_t>("the header"), sizeof(T), "scalar size (sizeof(T))");
  in.expect(in.value<std::uint32_t>("the header"), sizeof(Vec3<T>), "vector size (sizeof(Vec3))");
  in.expect(in.value<std::uint32_t>("the header"), sizeof(Index), "index size (sizeof(Index))");
  in.expect(in.value<std::uint32_t>("the header"), sizeof(ParticleId),
            "particle id size (sizeof(ParticleId))");
  const auto state_bytes = in.value<std::uint32_t>("the header");
  const std::string model_name = in.text("the model type name");
  in.expect_text(model_name, detail::checkpoint_model_name<Sim>(), "contact model type");
  in.expect(state_bytes, Model::state_bytes, "contact history size (sizeof(state_type))");
  in.expect_text(in.text("the scene type name"), detail::checkpoint_scene_name<Sim>(),
                 "scene type (domain, wall types or liquid policy)");

  // Particles.
  Particles<T> p;
  const std::uint64_t n = in.u64("the particle count");
  p.set_next_id(in.value<ParticleId>("the next particle id"));
  in.array(p.x, n, "particle positions");
  in.array(p.v, n, "particle velocities");
  in.array(p.w, n, "particle angular velocities");
  in.array(p.f, n, "particle forces");
  in.array(p.torque, n, "particle torques");
  in.array(p.r, n, "particle radii");
  in.array(p.m, n, "particle masses");
  in.array(p.inv_m, n, "particle inverse masses");
  in.array(p.inv_I, n, "particle inverse inertias");
  in.array(p.id, n, "particle ids");
  in.array(p.motion, n, "particle motions");
  for (Motion m : p.motion)
    if (std::uint8_t(m) > std::uint8_t(Motion::kinematic))
      in.fail("damaged: a particle motion is not free, fixed or kinematic");

  // Neighbour list.
  typename NeighborList<Model, Domain>::list_type pairs;
  in.array(pairs.i, "pair indices i");
  const std::uint64_t np = pairs.i.size();
  in.array(pairs.j, np, "pair indices j");
  in.array(pairs.image, np, "pair image codes");
  std::vector<S> pair_states;
  in.states(pair_states, np, "pair histories");
  for (std::uint64_t k = 0; k < np; ++k) {
    if (pairs.i[k] >= n || pairs.j[k] >= n || pairs.i[k] == pairs.j[k])
      in.fail("damaged: pair " + std::to_string(k) + " refers to no valid pair of particles");
    if constexpr (detail::has_identity_image<Domain>::value)
      if (pairs.image[k] > 2 * Domain::identity)
        in.fail("damaged: pair " + std::to_string(k) + " has an invalid image code");
  }
  pairs.state.reserve(np);
  for (const S& s : pair_states)
    pairs.state.push_back(s);
  std::vector<Vec3<T>> reference;
  in.array(reference, "the neighbour-list reference positions");
  const std::uint64_t rebuilds = in.u64("the rebuild count");

  // Walls: staged type by type, checked against the walls this simulation was built with.
  in.expect(in.u64("the wall type count"), WallsT::types, "number of wall types");
  std::vector<std::vector<char>> wall_bytes(WallsT::types);
  std::vector<std::vector<WallLoad<T>>> loads(WallsT::types);
  std::vector<typename WallsT::list_type> lists(WallsT::types);
  std::size_t type = 0;
  sim.walls().each_type([&](const auto& of_type, const auto&, const auto&) {
    using W = typename std::decay_t<decltype(of_type)>::value_type;
    static_assert(checkpoint_as_bytes<W>::value,
                  "checkpoints store walls as bytes: a wall type must be a small value type "
                  "(trivially copyable, or standard-layout and trivially destructible)");
    const std::string label = "wall type " + std::to_string(type) + " (" + typeid(W).name() + ")";
    in.expect(in.u64("a wall size"), sizeof(W), (label + " size").c_str());
    const std::uint64_t count = in.count(sizeof(W), "a wall count");
    if (count != of_type.size())
      in.fail(label + ": " + std::to_string(count) + " walls in the file, " +
              std::to_string(of_type.size()) + " in this simulation");
    wall_bytes[type].resize(count * sizeof(W));
    in.bytes(wall_bytes[type].data(), wall_bytes[type].size(), "the walls");
    in.array(loads[type], count, "wall loads");
    auto& list = lists[type];
    in.array(list.particle, "wall contact particles");
    const std::uint64_t nc = list.particle.size();
    in.array(list.wall, nc, "wall contact walls");
    std::vector<S> states;
    in.states(states, nc, "wall contact histories");
    for (std::uint64_t k = 0; k < nc; ++k)
      if (list.particle[k] >= n || list.wall[k] >= count)
        in.fail("damaged: " + label + " contact " + std::to_string(k) +
                " refers to no valid particle or wall");
    list.state.reserve(nc);
    for (const S& s : states)
      list.state.push_back(s);
    ++type;
  });
  const T travel = in.value<T>("the wall travel");

  // Liquid.
  constexpr bool wet = !std::is_same_v<Liquid, NoLiquid>;
  const auto has_liquid = in.value<std::uint8_t>("the liquid flag");
  in.expect(has_liquid, wet ? 1 : 0, "liquid policy (films present)");
  std::vector<T> film;
  if constexpr (wet)
    in.array(film, "liquid films");

  // Clock and end mark.
  const T time = in.value<T>("the clock");
  const std::uint64_t steps = in.u64("the step count");
  const auto primed = in.value<std::uint8_t>("the primed flag");
  if (primed > 1)
    in.fail("damaged: invalid primed flag");
  char end[sizeof detail::checkpoint_end] = {};
  in.bytes(end, sizeof end, "the end mark");
  if (std::memcmp(end, detail::checkpoint_end, sizeof end) != 0)
    in.fail("damaged: the end mark WETDEMEN is missing");
  if (in.left() != 0)
    in.fail("damaged: " + std::to_string(in.left()) + " unexpected bytes after the end mark");

  // Everything is read and checked: commit.
  sim.particles() = std::move(p);
  sim.neighbors().restore(std::move(pairs), std::move(reference), std::size_t(rebuilds));
  type = 0;
  sim.walls().each_type([&](auto& of_type, auto& list, auto& wall_loads) {
    using W = typename std::decay_t<decltype(of_type)>::value_type;
    for (std::size_t k = 0; k < of_type.size(); ++k)
      std::memcpy(static_cast<void*>(&of_type[k]), wall_bytes[type].data() + k * sizeof(W),
                  sizeof(W));
    wall_loads = std::move(loads[type]);
    list.swap(lists[type]);
    ++type;
  });
  sim.walls().set_travel(travel);
  if constexpr (wet)
    sim.liquid().film = std::move(film);
  sim.restore_clock(time, steps, primed != 0);
}

} // namespace wetdem
