#pragma once
/// \file config.hpp
/// Basic types shared by every wetdem header: the 3-vector, index types and the debug assertion.

#include <cassert>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

/// WETDEM_ASSERT checks an internal invariant in Debug builds and vanishes when NDEBUG is set
/// (Release). Invalid user input is never left to it: that throws std::invalid_argument.
#ifndef WETDEM_ASSERT
#define WETDEM_ASSERT(cond) assert(cond)
#endif

/// Forces inlining of small functions of the per-contact loop, where GCC's size heuristics would
/// otherwise keep a call and pass a large struct through memory.
#if defined(__GNUC__) || defined(__clang__)
#define WETDEM_INLINE inline __attribute__((always_inline))
#else
#define WETDEM_INLINE inline
#endif

namespace wetdem {

/// A 3-vector of the scene's scalar type. Fixed-size, unaligned storage, so it may live in
/// std::vector without special allocators.
template <class T> using Vec3 = Eigen::Matrix<T, 3, 1, Eigen::DontAlign>;

/// Index of a particle in a Particles store (storage position, changes on reordering).
using Index = std::uint32_t;

/// Persistent particle identity: survives reordering, fixes the order of contacts and events.
using ParticleId = std::uint32_t;

/// A state that holds nothing: laws without per-contact history use it, and containers of it
/// allocate nothing.
struct NoState {};

/// Whether a scene's particles turn. Only a tangential law makes torques, so in a scene without
/// one (ContactModel::rotation is off) spins never change and torques stay 0:
/// with Rotation::off, Particles::reset_forces leaves the torques alone and VelocityVerlet leaves
/// the spins alone, and such a scene pays for neither (about 7 us of a 10,000-sphere step).
enum class Rotation : bool { off, on };

/// pi in the scene's scalar type.
template <class T> inline constexpr T pi = T(3.141592653589793238462643383279502884L);

} // namespace wetdem
