#pragma once
/// \file detail/pair_lanes.hpp
/// The pair kernel four pairs at a time, for models whose laws give the normal force from the
/// overlap and its rate alone (ContactModel::lanes_normal: the dry frictionless composition) in a
/// Box of doubles. Positions with radii, velocities and forces are copied into packed records of
/// four doubles (one SIMD load each), four pairs' records are transposed into lanes, the geometry
/// and the laws run on the lanes, and the forces are transposed back and added to both particles in
/// list order. The arithmetic is that of the one-pair kernel operation for operation (AVX without
/// FMA, same order of every sum), so the results are bitwise the same as the scalar path's: the
/// choice of path never changes a simulation, on any machine or thread count.
///
/// Compiled for AVX through a function attribute (never through the user's flags) and taken only
/// when the processor reports AVX; elsewhere (other compilers, other processors, or with
/// WETDEM_NO_LANES defined) the scalar kernel runs.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "../box.hpp"
#include "../lanes.hpp"
#include "../neighbor_list.hpp"
#include "../particles.hpp"
#include "../wedge.hpp"
#include "simd.hpp"

WETDEM_NO_CONTRACTION_BEGIN

namespace wetdem::detail {

template <class Model, class = void> struct model_has_lanes : std::false_type {};
template <class Model>
struct model_has_lanes<Model, std::enable_if_t<Model::lanes_normal || Model::lanes_tangential>>
    : std::true_type {};

/// Whether the four-pair kernel serves this model, scalar and domain.
template <class Model, class T, class Domain> struct lane_kernel_fits : std::false_type {};
#if WETDEM_HAS_LANES
template <class Model>
struct lane_kernel_fits<Model, double, Box<double>> : model_has_lanes<Model> {};
/// In a wedge the four-pair kernel takes only pairs seen directly (not through the seam): a
/// block with a pair across the seam runs on the one-pair path (the eight-pair kernel turns
/// such blocks in lanes instead), so only models with that path in their four-pair kernel (the
/// tangential one) qualify.
template <class Model, class = void> struct model_has_tangential_lanes : std::false_type {};
template <class Model>
struct model_has_tangential_lanes<Model, std::enable_if_t<Model::lanes_tangential>>
    : std::true_type {};
template <class Model>
struct lane_kernel_fits<Model, double, Wedge<double>> : model_has_tangential_lanes<Model> {};

/// Four doubles on a 32-byte boundary: x, y, z and the radius, or a velocity or force and 0.
struct alignas(32) Record {
  double a[4];
};

/// Allocates as std::allocator but leaves new elements uninitialised: a store is indexed by
/// particle, and a threaded share's store is written (and read) only for its range of the
/// particles and its halo, so the pages of the rest are never touched and never take memory.
template <class A> struct UninitialisedAllocator : std::allocator<A> {
  template <class B> struct rebind { using other = UninitialisedAllocator<B>; };
  UninitialisedAllocator() = default;
  template <class B> UninitialisedAllocator(const UninitialisedAllocator<B>&) noexcept {}
  template <class B> void construct(B* at) noexcept { ::new (static_cast<void*>(at)) B; }
  template <class B, class... Args> void construct(B* at, Args&&... args) {
    ::new (static_cast<void*>(at)) B(std::forward<Args>(args)...);
  }
};

/// Packed copies of what the lane kernel reads and writes. Keep one per scene (it only grows).
/// Records are written before they are read (pack), never read otherwise.
struct LaneStore {
  using Records = std::vector<Record, UninitialisedAllocator<Record>>;
  Records xr, v, f, w, t; ///< w, t: spin and torque, for tangential models only
  Record shift[9];
  bool spin = false;

  /// Room for at least n particles. Records are packed again before every use, so none is
  /// kept: a vector too short is replaced, not grown (growing would copy records never written).
  void resize(std::size_t n, bool with_spin) {
    spin = with_spin;
    for (Records* r : {&xr, &v, &f, &w, &t})
      if ((spin || (r != &w && r != &t)) && r->size() < n)
        *r = Records(n);
  }
  static Record record(const Vec3<double>& a, double last) {
    return Record{{a[0], a[1], a[2], last}};
  }
  /// Copies particles [begin, end): position and radius, velocity, the force so far, and with
  /// spin the angular velocity and the torque so far. One four-double load per 3-vector (see
  /// copy_vectors), so one store per record instead of three (dry kernel 1.4-3.3 % faster).
  WETDEM_AVX void pack(const Particles<double>& p, std::size_t begin, std::size_t end) {
    pack_motion_only(p, begin, end);
    copy_vectors(f.data(), p.f, begin, end);
    if (spin)
      copy_vectors(t.data(), p.torque, begin, end);
  }
  /// pack() of particles [begin, end) without their sums: force and torque records set to zero
  /// (for particles whose sums another store holds: their force lines, which another thread
  /// writes, are then not read).
  WETDEM_AVX void pack_motion(const Particles<double>& p, std::size_t begin, std::size_t end) {
    pack_motion_only(p, begin, end);
    for (std::size_t a = begin; a < end; ++a) {
      f[a] = Record{};
      if (spin)
        t[a] = Record{};
    }
  }
  /// Copies particle a's force and torque so far.
  void pack_sums(const Particles<double>& p, std::size_t a) {
    f[a] = record(p.f[a], 0.0);
    if (spin)
      t[a] = record(p.torque[a], 0.0);
  }
  /// Positions with radii, velocities and spins of particles [begin, end).
  WETDEM_AVX void pack_motion_only(const Particles<double>& p, std::size_t begin, std::size_t end) {
    copy_vectors(xr.data(), p.x, begin, end, p.r.data());
    copy_vectors(v.data(), p.v, begin, end);
    if (spin)
      copy_vectors(w.data(), p.w, begin, end);
  }
  static const double* flat(const std::vector<Vec3<double>>& a) {
    return reinterpret_cast<const double*>(a.data());
  }
  /// Records [begin, end) of `out` from the 3-vectors `in`, fourth double fourth[a] (0 without
  /// `fourth`). Each vector but the last is read by one four-double load, whose fourth double
  /// (the next vector's first, inside the range) is replaced; the last by a masked load, so that
  /// nothing past the range is read (on several threads the next particle's force may be
  /// another thread's to write back).
  WETDEM_AVX static void copy_vectors(Record* out, const std::vector<Vec3<double>>& in,
                                      std::size_t begin, std::size_t end,
                                      const double* fourth = nullptr) {
    if (begin >= end)
      return;
    const double* const from = flat(in);
    auto last = [fourth](std::size_t a) { return fourth ? fourth[a] : 0.0; };
    for (std::size_t a = begin; a + 1 < end; ++a)
      _mm256_store_pd(out[a].a,
                      _mm256_blend_pd(_mm256_loadu_pd(from + 3 * a), _mm256_set1_pd(last(a)), 0x8));
    const std::size_t a = end - 1;
    const __m256i three = _mm256_setr_epi64x(-1, -1, -1, 0);
    _mm256_store_pd(out[a].a, _mm256_blend_pd(_mm256_maskload_pd(from + 3 * a, three),
                                              _mm256_set1_pd(last(a)), 0x8));
  }
  void unpack(Particles<double>& p, std::size_t a) const {
    p.f[a] = Vec3<double>(f[a].a[0], f[a].a[1], f[a].a[2]);
    if (spin)
      p.torque[a] = Vec3<double>(t[a].a[0], t[a].a[1], t[a].a[2]);
  }
  /// unpack() of particles [begin, end), in order: one four-double store per 3-vector (its
  /// fourth double lands on the next particle's first component, which the next store
  /// rewrites), the last one as three doubles so that nothing past `end` is touched.
  WETDEM_AVX void unpack(Particles<double>& p, std::size_t begin, std::size_t end) const {
    if (begin >= end)
      return;
    double* const force = p.f[0].data();
    double* const turn = spin ? p.torque[0].data() : nullptr;
    for (std::size_t a = begin; a + 1 < end; ++a) {
      _mm256_storeu_pd(force + 3 * a, _mm256_load_pd(f[a].a));
      if (spin)
        _mm256_storeu_pd(turn + 3 * a, _mm256_load_pd(t[a].a));
    }
    unpack(p, end - 1);
  }
  void set_shifts(const Box<double>& box) {
    for (int c = 0; c < 9; ++c)
      shift[c] = record(box.shift(ImageCode(c)), 0.0);
  }
  /// A wedge's lanes see only the partner itself (no shift).
  void set_shifts(const Wedge<double>&) {
    for (auto& r : shift)
      r = Record{{0.0, 0.0, 0.0, 0.0}};
  }
};

/// The store's arrays as raw pointers, for the kernels' loops. SIMD stores may alias anything:
/// through the vectors themselves the compiler would read every data pointer again after each
/// force store.
struct LaneData {
  const Record *xr, *v, *w, *shift;
  Record *f, *t;
};
inline LaneData lane_data(LaneStore& s) {
  return {s.xr.data(), s.v.data(), s.w.data(), s.shift, s.f.data(), s.t.data()};
}

/// The list's arrays as raw pointers, for the same reason: read once per kernel call, not after
/// every force store.
struct ListData {
  const Index *i, *j;
  const ImageCode* image;
};
template <class State> ListData list_data(const PairList<State>& list) {
  return {list.i.data(), list.j.data(), list.image.data()};
}

/// One block of up to four pairs, read once from the list into locals (for the same reason):
/// slots q, particles i and j, images. Lanes past the m real pairs repeat the last one, so that
/// every lane holds a real pair (its result is then not used).
struct LaneBlock {
  std::size_t q[4];
  Index i[4], j[4];
  ImageCode image[4];
};
WETDEM_INLINE LaneBlock lane_block(const ListData& list, std::size_t k, std::size_t m) {
  LaneBlock b;
  for (std::size_t l = 0; l < 4; ++l) {
    b.q[l] = k + (l < m ? l : m - 1);
    b.i[l] = list.i[b.q[l]];
    b.j[l] = list.j[b.q[l]];
    b.image[l] = list.image[b.q[l]];
  }
  return b;
}

/// One scratch store per calling thread, for kernels called without one.
inline LaneStore& lane_scratch() {
  static thread_local LaneStore store;
  return store;
}

WETDEM_AVX inline void transpose4(__m256d& a, __m256d& b, __m256d& c, __m256d& d) {
  const __m256d t0 = _mm256_unpacklo_pd(a, b), t1 = _mm256_unpackhi_pd(a, b);
  const __m256d t2 = _mm256_unpacklo_pd(c, d), t3 = _mm256_unpackhi_pd(c, d);
  a = _mm256_permute2f128_pd(t0, t2, 0x20);
  b = _mm256_permute2f128_pd(t1, t3, 0x20);
  c = _mm256_permute2f128_pd(t0, t2, 0x31);
  d = _mm256_permute2f128_pd(t1, t3, 0x31);
}

WETDEM_AVX inline Lanes<double, 4> to_lanes(__m256d x) {
  Lanes<double, 4> l;
  _mm256_storeu_pd(l.v, x);
  return l;
}

WETDEM_AVX inline LaneVec lane_cross(const LaneVec& a, const LaneVec& b) {
  return {_mm256_sub_pd(_mm256_mul_pd(a.y, b.z), _mm256_mul_pd(a.z, b.y)),
          _mm256_sub_pd(_mm256_mul_pd(a.z, b.x), _mm256_mul_pd(a.x, b.z)),
          _mm256_sub_pd(_mm256_mul_pd(a.x, b.y), _mm256_mul_pd(a.y, b.x))};
}
WETDEM_AVX inline __m256d lane_dot(const LaneVec& a, const LaneVec& b) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a.x, b.x), _mm256_mul_pd(a.y, b.y)),
                       _mm256_mul_pd(a.z, b.z));
}
WETDEM_AVX inline LaneVec lane_scaled(__m256d s, const LaneVec& a) {
  return {_mm256_mul_pd(s, a.x), _mm256_mul_pd(s, a.y), _mm256_mul_pd(s, a.z)};
}
/// Records r[0..3] as lanes: x, y, z (the fourth element dropped).
WETDEM_AVX inline LaneVec lane_vec(__m256d r[4]) {
  transpose4(r[0], r[1], r[2], r[3]);
  return {r[0], r[1], r[2]};
}
/// Lanes x, y, z as records (fourth element 0).
WETDEM_AVX inline void lane_records(const LaneVec& a, __m256d r[4]) {
  r[0] = a.x;
  r[1] = a.y;
  r[2] = a.z;
  r[3] = _mm256_setzero_pd();
  transpose4(r[0], r[1], r[2], r[3]);
}

/// What every four-pair kernel reads first: d = (x_j + shift) - x_i, r_i + r_j and v_i - v_j of
/// the block's pairs, as lanes.
struct LanePairs {
  LaneVec d, dv;
  __m256d act, r_i, r_j; ///< r_i + r_j, r_i, r_j
};
/// The fourth elements of records r[0..3] as lanes.
WETDEM_AVX WETDEM_INLINE __m256d lane_fourth(const __m256d r[4]) {
  return _mm256_permute2f128_pd(_mm256_unpackhi_pd(r[0], r[1]), _mm256_unpackhi_pd(r[2], r[3]),
                                0x31);
}
WETDEM_AVX WETDEM_INLINE LanePairs lane_pairs_load(const LaneData& s, const LaneBlock& b) {
  __m256d D[4], S[4], W[4], XI[4], XJ[4];
  for (std::size_t l = 0; l < 4; ++l) {
    const Index i = b.i[l], j = b.j[l];
    XI[l] = _mm256_load_pd(s.xr[i].a);
    XJ[l] = _mm256_add_pd(_mm256_load_pd(s.xr[j].a), _mm256_load_pd(s.shift[b.image[l]].a));
    D[l] = _mm256_sub_pd(XJ[l], XI[l]);
    S[l] = _mm256_add_pd(XI[l], XJ[l]);
    W[l] = _mm256_sub_pd(_mm256_load_pd(s.v[i].a), _mm256_load_pd(s.v[j].a));
  }
  // The shifts' fourth elements are 0: XJ's are r_j exactly.
  return {lane_vec(D), lane_vec(W), lane_fourth(S), lane_fourth(XI), lane_fourth(XJ)};
}
/// The unit normal d / |d|, or +z where the centres coincide (pair_contact's rule).
WETDEM_AVX WETDEM_INLINE LaneVec lane_normal(const LaneVec& d, __m256d dist) {
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d inv = _mm256_div_pd(one, dist);
  const __m256d apart = _mm256_cmp_pd(dist, _mm256_setzero_pd(), _CMP_GT_OQ);
  return {_mm256_and_pd(apart, _mm256_mul_pd(d.x, inv)),
          _mm256_and_pd(apart, _mm256_mul_pd(d.y, inv)),
          lane_select(apart, _mm256_mul_pd(d.z, inv), one)};
}

/// Forces on i of the block's pairs as records (F_x, F_y, F_z, 0). The same
/// operations as pair_contribution's masked path: the normal d / |d| (or +z for coincident
/// centres), overlap (r_i + r_j) - |d|, v_n = (v_i - v_j) . n, the model's normal force f, then
/// F = on (0 - f n) with on = 1 while |d|^2 < (r_i + r_j)^2. False (F left alone) when no pair
/// of the block touches: their contributions would all be zero.
template <class Model>
WETDEM_AVX WETDEM_INLINE bool lane_forces(const Model& model, const LaneData& s, const LaneBlock& b,
                                          __m256d F[4]) {
  const LanePairs g = lane_pairs_load(s, b);
  const __m256d d2 = lane_dot(g.d, g.d), act = g.act;
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d touch = _mm256_cmp_pd(d2, _mm256_mul_pd(act, act), _CMP_LT_OQ);
  if (_mm256_movemask_pd(touch) == 0)
    return false;
  const __m256d on = _mm256_and_pd(touch, one);
  const __m256d dist = _mm256_sqrt_pd(d2);
  const LaneVec n = lane_normal(g.d, dist);
  const __m256d nx = n.x, ny = n.y, nz = n.z;
  const __m256d vn = lane_dot(g.dv, n);
  const Lanes<double, 4> fl = model.normal_force(to_lanes(_mm256_sub_pd(act, dist)), to_lanes(vn));
  const __m256d fn = _mm256_loadu_pd(fl.v);
  F[0] = _mm256_mul_pd(on, _mm256_sub_pd(zero, _mm256_mul_pd(fn, nx)));
  F[1] = _mm256_mul_pd(on, _mm256_sub_pd(zero, _mm256_mul_pd(fn, ny)));
  F[2] = _mm256_mul_pd(on, _mm256_sub_pd(zero, _mm256_mul_pd(fn, nz)));
  F[3] = zero;
  transpose4(F[0], F[1], F[2], F[3]);
  return true;
}

/// Where a four-pair kernel puts a pair's contribution: added to i's packed force (and with
/// Torques, torque) and subtracted from j's. The threaded kernel gives each share a store of
/// its own, so nothing is skipped: what lands on a particle another share owns is not read.
template <bool Torques> struct LaneSink {
  Record* f;
  Record* t;

  WETDEM_AVX static __m256d record(const Vec3<double>& a) {
    return _mm256_setr_pd(a[0], a[1], a[2], 0.0);
  }
  WETDEM_AVX void put(Index i, Index j, __m256d F, __m256d ti, __m256d tj) const {
    put_turned(i, j, F, ti, F, tj);
  }
  /// The same where j's share must be turned back from the image frame first (pairs across a
  /// wedge's seam): Fj and tj are that share in j's own frame.
  WETDEM_AVX void put_turned(Index i, Index j, __m256d F, __m256d ti, __m256d Fj,
                             __m256d tj) const {
    _mm256_store_pd(f[i].a, _mm256_add_pd(_mm256_load_pd(f[i].a), F));
    if constexpr (Torques)
      _mm256_store_pd(t[i].a, _mm256_add_pd(_mm256_load_pd(t[i].a), ti));
    _mm256_store_pd(f[j].a, _mm256_sub_pd(_mm256_load_pd(f[j].a), Fj));
    if constexpr (Torques)
      _mm256_store_pd(t[j].a, _mm256_add_pd(_mm256_load_pd(t[j].a), tj));
  }
};

/// Block k (m pairs) of lane_pairs.
template <class Model>
WETDEM_AVX WETDEM_INLINE void lane_pairs_block(const Model& model, const LaneData& data,
                                               const LaneSink<false>& out, const ListData& list,
                                               std::size_t k, std::size_t m) {
  const LaneBlock b = lane_block(list, k, m);
  __m256d F[4];
  if (lane_forces(model, data, b, F)) {
    const __m256d zero = _mm256_setzero_pd();
    for (std::size_t l = 0; l < m; ++l)
      out.put(b.i[l], b.j[l], F[l], zero, zero);
  }
}

/// Pairs [begin, end) of the list: their forces added to i and subtracted from j in list order
/// (LaneSink). The model is taken by value so that its parameters stay in registers (the force
/// stores cannot alias a local).
template <class Model, class State>
WETDEM_AVX void lane_pairs(const Model model, LaneStore& s, const PairList<State>& list,
                           std::size_t begin, std::size_t end) {
  const LaneData data = lane_data(s);
  const LaneSink<false> out{data.f, data.t};
  const ListData pairs = list_data(list);
  // Full blocks with m = 4 a constant, so that the compiler unrolls the per-pair loops and keeps
  // the force records in registers (the dry pair loop 14 % faster than with m read every block).
  std::size_t k = begin;
  for (; k + 4 <= end; k += 4)
    lane_pairs_block(model, data, out, pairs, k, 4);
  if (k < end)
    lane_pairs_block(model, data, out, pairs, k, end - k);
}

// Defined in pair_forces.hpp, which includes this header.
template <class Model, class T, class Domain, class Sink>
bool pair_contribution(const Model& model, const Particles<T>& p,
                       PairList<typename Model::state_type>& list, const Domain& dom, std::size_t k,
                       T dt, T reach, Sink& sink, Vec3<T>& F, Vec3<T>& torque_i, Vec3<T>& torque_j);

/// Pairs k .. min(k + 4, end) of a tangential model on the one-pair path, in list order (blocks
/// where some contact has an event): exactly what the scalar kernel does for each.
template <class Model, class State, class Domain, class Events>
WETDEM_AVX void scalar_block(const Model& model, const Particles<double>& p, PairList<State>& list,
                             const Domain& box, std::size_t k, std::size_t end, double dt,
                             Events& events, const LaneSink<true>& out) {
  for (; k < end; ++k) {
    Vec3<double> F = Vec3<double>::Zero(), ti = Vec3<double>::Zero(), tj = Vec3<double>::Zero();
    const bool adds = pair_contribution(model, p, list, box, k, dt, 0.0, events, F, ti, tj);
    if (adds)
      out.put_turned(list.i[k], list.j[k], out.record(F), out.record(ti),
                     out.record(box.from_image_vector(list.image[k], F)),
                     out.record(box.from_image_vector(list.image[k], tj)));
  }
}

/// Pairs [begin, end) of a model with ContactModel::lanes_tangential, four at a time: geometry
/// with spin (v_rel = v_i - v_j + (a_i w_i + a_j w_j) x n), the laws' four-contact forms, force
/// and torques on both particles. A block where some law asks for the one-pair path (a bridge
/// forms or ruptures) runs on it instead, so events are recorded there, in list order.
template <class Model, class State, class Domain, class Events>
WETDEM_AVX void lane_pairs_tangential(const Model model, const Particles<double>& p,
                                      PairList<State>& list, const Domain& box, LaneStore& s,
                                      std::size_t begin, std::size_t end, double dt,
                                      Events& events) {
  static_assert(!std::is_empty_v<State>, "tangential models keep per-pair history");
  if (begin >= end)
    return;
  const LaneData data = lane_data(s);
  const LaneSink<true> out{data.f, data.t};
  State* const history = &list.state[0];
  const ListData pairs = list_data(list);
  const __m256d zero = _mm256_setzero_pd(), half = _mm256_set1_pd(0.5);
  for (std::size_t k = begin; k < end; k += 4) {
    const std::size_t m = end - k < 4 ? end - k : 4;
    if constexpr (rotating_domain<Domain>::value) {
      bool seam = false;
      for (std::size_t l = 0; l < m; ++l)
        seam |= pairs.image[k + l] != Domain::identity;
      if (seam) {
        scalar_block(model, p, list, box, k, k + m, dt, events, out);
        continue;
      }
    }
    const LaneBlock b = lane_block(pairs, k, m);
    const LanePairs g = lane_pairs_load(data, b);
    __m256d wi[4], wj[4];
    bool bonded[4];
    State* st[4];
    for (std::size_t l = 0; l < 4; ++l) {
      const Index i = b.i[l], j = b.j[l];
      wi[l] = _mm256_load_pd(data.w[i].a);
      wj[l] = _mm256_load_pd(data.w[j].a);
      st[l] = history + b.q[l];
      bonded[l] = Model::bonded(*st[l]);
    }
    const LaneVec &d = g.d, &dv = g.dv, spin_i = lane_vec(wi), spin_j = lane_vec(wj);
    const __m256d act = g.act;
    const __m256d d2 = lane_dot(d, d);
    const __m256d keep = _mm256_or_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(act, act), _CMP_NGE_UQ),
                                      _mm256_castsi256_pd(_mm256_setr_epi64x(
                                          -std::int64_t(bonded[0]), -std::int64_t(bonded[1]),
                                          -std::int64_t(bonded[2]), -std::int64_t(bonded[3]))));
    const int keep_bits = _mm256_movemask_pd(keep);
    if ((keep_bits & ((1 << m) - 1)) == 0) { // nothing touches or holds: released, as scalar
      for (std::size_t l = 0; l < m; ++l)
        Model::release(*st[l]);
      continue;
    }
    LaneContact c;
    const __m256d dist = _mm256_sqrt_pd(d2);
    c.n = lane_normal(d, dist);
    c.overlap = _mm256_sub_pd(act, dist);
    c.r_i = g.r_i;
    c.r_j = g.r_j;
    const __m256d h = _mm256_mul_pd(half, c.overlap);
    const __m256d ai = _mm256_sub_pd(c.r_i, h), aj = _mm256_sub_pd(c.r_j, h);
    const LaneVec arm{_mm256_add_pd(_mm256_mul_pd(ai, spin_i.x), _mm256_mul_pd(aj, spin_j.x)),
                      _mm256_add_pd(_mm256_mul_pd(ai, spin_i.y), _mm256_mul_pd(aj, spin_j.y)),
                      _mm256_add_pd(_mm256_mul_pd(ai, spin_i.z), _mm256_mul_pd(aj, spin_j.z))};
    const LaneVec turn = lane_cross(arm, c.n);
    c.vrel = {_mm256_add_pd(dv.x, turn.x), _mm256_add_pd(dv.y, turn.y),
              _mm256_add_pd(dv.z, turn.z)};
    c.vn = lane_dot(c.vrel, c.n);
    c.dt = _mm256_set1_pd(dt);
    typename Model::lane_state ls;
    Model::load_lanes(ls, st);
    const __m256d touch = _mm256_cmp_pd(c.overlap, zero, _CMP_GT_OQ);
    const int scalar_bits =
        _mm256_movemask_pd(_mm256_and_pd(keep, model.lanes_need_scalar(c, ls, touch)));
    if ((scalar_bits & ((1 << m) - 1)) != 0) {
      scalar_block(model, p, list, box, k, k + m, dt, events, out);
      continue;
    }
    LaneForce f{zero, zero, {zero, zero, zero}};
    model.lanes(c, ls, f, touch);
    const int real = (1 << m) - 1;
    Model::store_lanes(ls, st, keep_bits & real);
    for (std::size_t l = 0; l < m; ++l)
      if (!(keep_bits & (1 << l)))
        Model::release(*st[l]);
    const LaneVec F{
        _mm256_and_pd(keep, _mm256_sub_pd(f.tangential.x, _mm256_mul_pd(f.normal, c.n.x))),
        _mm256_and_pd(keep, _mm256_sub_pd(f.tangential.y, _mm256_mul_pd(f.normal, c.n.y))),
        _mm256_and_pd(keep, _mm256_sub_pd(f.tangential.z, _mm256_mul_pd(f.normal, c.n.z)))};
    const LaneVec nt = lane_cross(c.n, f.tangential);
    const LaneVec Ti = lane_scaled(_mm256_and_pd(keep, ai), nt),
                  Tj = lane_scaled(_mm256_and_pd(keep, aj), nt);
    __m256d Fr[4], Tir[4], Tjr[4];
    lane_records(F, Fr);
    lane_records(Ti, Tir);
    lane_records(Tj, Tjr);
    for (std::size_t l = 0; l < m; ++l)
      if (keep_bits & (1 << l))
        out.put(b.i[l], b.j[l], Fr[l], Tir[l], Tjr[l]);
  }
}
#endif

} // namespace wetdem::detail

WETDEM_NO_CONTRACTION_END
