// The four-pair kernel (detail/pair_lanes.hpp) against the one-pair kernel: the same forces bit
// for bit on a dense random packing in a periodic box (images, touching and separated pairs,
// coincident centres, a pair count that leaves a partial block), with and without the clamp
// that forbids attraction, on one and several threads. And the lane type against plain doubles.

#include "catch_compat.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <wetdem/wetdem.hpp>

using namespace wetdem;

namespace {

using Dry = ContactModel<LinearViscoelastic<>>;

struct Packing {
  Box<> box{Vec3<double>(0, 0, 0), Vec3<double>(0.02, 0.02, 0.02), true, true};
  Particles<> p;
};

/// Spheres of radius 0.6-1.2 mm on a jittered 1.9 mm lattice (many overlaps, many gaps), random
/// velocities; the last sphere sits exactly on the first (coincident centres).
Packing random_packing(unsigned seed) {
  Packing s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> r(0.6e-3, 1.2e-3), jitter(-0.3e-3, 0.3e-3), v(-0.1, 0.1);
  const double h = 1.9e-3;
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 10; ++b)
      for (int c = 0; c < 4; ++c) {
        const Vec3<double> x(a * h + jitter(rng), b * h + jitter(rng), 1e-3 + c * h + jitter(rng));
        s.p.add(s.box.image_position(Box<>::identity, x), r(rng), 2000.0, Motion::free,
                Vec3<double>(v(rng), v(rng), v(rng)), Vec3<double>(v(rng), v(rng), v(rng)));
      }
  s.p.add(s.p.x[0], 0.9e-3, 2000.0, Motion::free, Vec3<double>(0.05, 0, 0), Vec3<double>::Zero());
  return s;
}

bool same_bits(const std::vector<Vec3<double>>& a, const std::vector<Vec3<double>>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

/// Checks both kernels on one packing; returns the number of pairs in the partial last block.
std::size_t check_kernels(const Dry& model, unsigned seed) {
  Packing s = random_packing(seed);
  NeighborList<Dry, Box<>> nl(2e-4, model.reach());
  nl.rebuild(s.p, s.box);
  auto& list = nl.pairs();
  const Vec3<double> g(0, 0, -9.81);
  NoEvents none;

  s.p.reset_forces(g);
  detail::evaluate_pairs_scalar(model, s.p, list, s.box, 1e-5, none);
  const std::vector<Vec3<double>> one_pair = s.p.f;
  std::size_t touching = 0;
  for (std::size_t k = 0; k < list.size(); ++k)
    touching += (s.p.x[list.i[k]] - s.box.image_position(list.image[k], s.p.x[list.j[k]])).norm() <
                s.p.r[list.i[k]] + s.p.r[list.j[k]];
  REQUIRE(touching > 100);
  REQUIRE(touching < list.size());
  for (const auto& f : one_pair)
    REQUIRE(std::isfinite(f.norm()));

  s.p.reset_forces(g);
  evaluate_pairs(model, s.p, list, s.box, 1e-5, none);
  CHECK(same_bits(s.p.f, one_pair));

  PairForceBuffers<double, NoEvents> buffers;
  for (int threads : {2, 3}) {
    s.p.reset_forces(g);
    evaluate_pairs(model, s.p, nl, s.box, 1e-5, none, buffers, threads);
    CHECK(same_bits(s.p.f, one_pair));
  }
  return list.size() % 4;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

} // namespace

TEST_CASE("the dry frictionless model takes the four-pair kernel; others do not", "[lanes]") {
  STATIC_REQUIRE(Dry::lanes);
  STATIC_REQUIRE_FALSE(ContactModel<LinearViscoelastic<>, SlidingFriction<>>::lanes);
  STATIC_REQUIRE_FALSE(ContactModel<LinearViscoelastic<>, WillettCapillary<>>::lanes);
  STATIC_REQUIRE_FALSE(
      detail::lane_kernel_fits<ContactModel<LinearViscoelastic<float>>, float, Box<float>>::value);
  if (!detail::cpu_has_avx())
    WARN("this processor has no AVX: only the one-pair kernel runs here");
  CHECK(detail::uses_lane_kernel<Dry, double, Box<>>() == detail::cpu_has_avx());
}

TEST_CASE("the four-pair kernel gives bitwise the forces of the one-pair kernel", "[lanes]") {
  LinearViscoelastic<>::Params attract;
  LinearViscoelastic<>::Params clamped;
  clamped.allow_attraction = false;
  std::size_t partial = 0;
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    partial += check_kernels(Dry(LinearViscoelastic<>(attract)), seed);
    partial += check_kernels(Dry(LinearViscoelastic<>(clamped)), seed);
  }
  CHECK(partial > 0); // some packing ended in a partial block
}

TEST_CASE("lanes compute lane by lane what doubles compute", "[lanes]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double a[4] = {1.5, -2.0, -0.0, nan}, b[4] = {0.25, 3.0, 0.0, 1.0};
  Lanes<double, 4> la, lb;
  for (int l = 0; l < 4; ++l) {
    la.v[l] = a[l];
    lb.v[l] = b[l];
  }
  const Lanes<double, 4> sum = la + lb, diff = la - lb, prod = 2.0 * la * lb, quot = la / lb,
                         neg = -la, mx = lane_max(la, lb);
  for (int l = 0; l < 4; ++l) {
    CHECK(same_bits(mx.v[l], std::max(a[l], b[l]))); // NaN and -0 as std::max has them
    CHECK(same_bits(sum.v[l], a[l] + b[l]));
    CHECK(same_bits(diff.v[l], a[l] - b[l]));
    CHECK(same_bits(prod.v[l], 2.0 * a[l] * b[l]));
    CHECK(same_bits(quot.v[l], a[l] / b[l]));
    CHECK(same_bits(neg.v[l], -a[l]));
  }
  // The law on lanes: f_n = k delta + gamma_n d(delta)/dt lane by lane, clamped when asked.
  LinearViscoelastic<>::Params par;
  par.stiffness = 100.0;
  par.damping = 0.5;
  par.allow_attraction = false;
  const LinearViscoelastic<> law(par);
  const Lanes<double, 4> fn = law.normal_force(la, lb);
  CHECK(fn.v[0] == 100.0 * 1.5 + 0.5 * 0.25);
  CHECK(fn.v[1] == 0.0); // -200 + 1.5 < 0: clamped
  CHECK(fn.v[2] == 0.0);
}
