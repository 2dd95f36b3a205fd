#pragma once
/// \file detail/pair_lanes8.hpp
/// The pair kernels of detail/pair_lanes.hpp eight pairs at a time, in AVX-512 registers: the
/// same operations in the same order on each lane, so the results are bitwise those of the
/// four-pair and one-pair paths. Eight lanes per instruction halve the arithmetic per pair and
/// let each block's chain of square roots and divisions serve eight contacts instead of four.
///
/// Compiled for AVX-512F through a function attribute (GCC and Clang 11 on, detail/simd.hpp) and
/// taken only when the processor reports it and detail::wide_lanes_enabled() is set; a list's last
/// pairs (fewer than eight) take the four-pair kernel.

#include "pair_lanes.hpp"

WETDEM_NO_CONTRACTION_BEGIN

#if WETDEM_HAS_LANES512
namespace wetdem::detail {

/// Eight pairs' particles, read once from the list, and where their images are (read as one
/// eight-byte word).
struct LaneBlock8 {
  Index i[8], j[8];
  const ImageCode* image;
};
WETDEM_INLINE LaneBlock8 lane_block8(const ListData& list, std::size_t k) {
  LaneBlock8 b;
  for (std::size_t l = 0; l < 8; ++l) {
    b.i[l] = list.i[k + l];
    b.j[l] = list.j[k + l];
  }
  b.image = list.image + k;
  return b;
}

/// Lanes x, y, z (fourth element 0) as the records of the eight pairs, in pair order.
WETDEM_AVX512 WETDEM_INLINE void lane_records8(const LaneVec8& a, __m256d out[8]) {
  Lane8 r[4] = {a.x, a.y, a.z, lane8(0.0)};
  untranspose8(r);
  for (std::size_t t = 0; t < 4; ++t) {
    out[lo8[t]] = low_half(r[t]);
    out[hi8[t]] = high_half(r[t]);
  }
}
/// Eight records of `rec` (of particles `idx`) as lanes.
WETDEM_AVX512 WETDEM_INLINE LaneVec8 lane_vec8(const Record* rec, const Index idx[8]) {
  Lane8 r[4];
  for (std::size_t t = 0; t < 4; ++t)
    r[t] = join(_mm256_load_pd(rec[idx[lo8[t]]].a), _mm256_load_pd(rec[idx[hi8[t]]].a));
  transpose8(r);
  return {r[0], r[1], r[2]};
}

WETDEM_AVX512 WETDEM_INLINE Lane8 lane_dot8(const LaneVec8& a, const LaneVec8& b) {
  return (a.x * b.x + a.y * b.y) + a.z * b.z;
}
WETDEM_AVX512 WETDEM_INLINE LaneVec8 lane_cross8(const LaneVec8& a, const LaneVec8& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// The image shifts as lane tables: shift component e of image code c (0-8) is lane c of
/// table[e] (codes 0-7 in lo, 8 in hi), picked for eight pairs at once by one permute.
struct ShiftLanes8 {
  Lane8 lo[3], hi[3];
};
WETDEM_AVX512 WETDEM_INLINE ShiftLanes8 shift_lanes8(const LaneData& s) {
  ShiftLanes8 t;
  for (int e = 0; e < 3; ++e) {
    t.lo[e] = lanes_from([&](int c) { return s.shift[c].a[e]; });
    t.hi[e] = lanes_from([&](int c) { return c == 0 ? s.shift[8].a[e] : 0.0; });
  }
  return t;
}

/// What every eight-pair kernel reads first (LanePairs of eight pairs, without the velocities:
/// blocks where nothing touches need none). The partner's position plus its image shift is
/// added lane by lane (the same sums as the four-pair kernel's record by record), with the
/// shift picked by image code: no per-pair index work for the images.
struct LanePairs8 {
  LaneVec8 d;
  Lane8 act, r_i, r_j;
};
/// Both particles' position records of a block's pairs as lanes: x, y, z, r of i in XI, of j in
/// XJ.
WETDEM_AVX512 WETDEM_INLINE void lane_positions8(const LaneData& s, const LaneBlock8& b,
                                                 Lane8 XI[4], Lane8 XJ[4]) {
  for (std::size_t t = 0; t < 4; ++t) {
    const std::size_t lo = lo8[t], hi = hi8[t];
    XI[t] = join(_mm256_load_pd(s.xr[b.i[lo]].a), _mm256_load_pd(s.xr[b.i[hi]].a));
    XJ[t] = join(_mm256_load_pd(s.xr[b.j[lo]].a), _mm256_load_pd(s.xr[b.j[hi]].a));
  }
  transpose8(XI);
  transpose8(XJ);
}
/// The block's eight image codes, one per 64-bit lane.
WETDEM_AVX512 WETDEM_INLINE __m512i image_codes8(const LaneBlock8& b) {
  return _mm512_maskz_cvtepu8_epi64(Mask8(0xFF),
                                    _mm_loadl_epi64(reinterpret_cast<const __m128i*>(b.image)));
}
WETDEM_AVX512 WETDEM_INLINE LanePairs8 lane_pairs_load8(const LaneData& s, const ShiftLanes8& sh,
                                                        const LaneBlock8& b) {
  Lane8 XI[4], XJ[4];
  lane_positions8(s, b, XI, XJ);
  const __m512i code = image_codes8(b);
  Lane8 xj[3];
  for (int e = 0; e < 3; ++e)
    xj[e] = XJ[e] + Lane8(_mm512_permutex2var_pd(sh.lo[e], code, sh.hi[e]));
  // act = r_i + r_j: the four-pair kernel's r_j + 0 (the shift's fourth element) is r_j exactly.
  return {{xj[0] - XI[0], xj[1] - XI[1], xj[2] - XI[2]}, XI[3] + XJ[3], XI[3], XJ[3]};
}
/// A rotating domain's image rotations as lane tables: entry e (row e / 3, column e % 3) of the
/// rotation of image code c (0-2) is lane c of table[e].
struct TurnLanes8 {
  Lane8 table[9];
};
template <class Domain> WETDEM_AVX512 WETDEM_INLINE TurnLanes8 turn_lanes8(const Domain& dom) {
  TurnLanes8 t;
  for (int e = 0; e < 9; ++e)
    t.table[e] = lanes_from(
        [&](int c) { return c < 3 ? dom.image_rotation(ImageCode(c))(e / 3, e % 3) : 0.0; });
  return t;
}
/// The rotations of a block's eight pairs, lane by lane (by their image codes).
struct Turn8 {
  Lane8 m[9];
};
WETDEM_AVX512 WETDEM_INLINE Turn8 block_turns8(const TurnLanes8& t, const LaneBlock8& b) {
  const __m512i code = image_codes8(b);
  Turn8 r;
  for (int e = 0; e < 9; ++e)
    r.m[e] = _mm512_maskz_permutexvar_pd(Mask8(0xFF), code, t.table[e]);
  return r;
}
/// R a and R^T a lane by lane, each row summed as Eigen sums a 3 x 3 product's
/// ((r0 a0 + r1 a1) + r2 a2), so that seam pairs get the bits of the one-pair kernel's
/// image_vector and from_image_vector.
WETDEM_AVX512 WETDEM_INLINE LaneVec8 turned8(const Turn8& R, const LaneVec8& a) {
  const Lane8* m = R.m;
  return {(m[0] * a.x + m[1] * a.y) + m[2] * a.z, (m[3] * a.x + m[4] * a.y) + m[5] * a.z,
          (m[6] * a.x + m[7] * a.y) + m[8] * a.z};
}
WETDEM_AVX512 WETDEM_INLINE LaneVec8 turned_back8(const Turn8& R, const LaneVec8& a) {
  const Lane8* m = R.m;
  return {(m[0] * a.x + m[3] * a.y) + m[6] * a.z, (m[1] * a.x + m[4] * a.y) + m[7] * a.z,
          (m[2] * a.x + m[5] * a.y) + m[8] * a.z};
}
/// lane_pairs_load8 for a block with pairs across a rotating seam: d = R x_j - x_i with each
/// pair's image rotation R (the identity for the block's other pairs), as image_position does.
WETDEM_AVX512 WETDEM_INLINE LanePairs8 lane_pairs_turned8(const LaneData& s, const Turn8& R,
                                                          const LaneBlock8& b) {
  Lane8 XI[4], XJ[4];
  lane_positions8(s, b, XI, XJ);
  const LaneVec8 xj = turned8(R, {XJ[0], XJ[1], XJ[2]});
  return {{xj.x - XI[0], xj.y - XI[1], xj.z - XI[2]}, XI[3] + XJ[3], XI[3], XJ[3]};
}
/// v_i - v_j of the block's pairs, as lanes.
WETDEM_AVX512 WETDEM_INLINE LaneVec8 lane_relative_velocity8(const LaneData& s,
                                                             const LaneBlock8& b) {
  Lane8 W[4];
  for (std::size_t t = 0; t < 4; ++t) {
    const std::size_t lo = lo8[t], hi = hi8[t];
    W[t] = join(_mm256_load_pd(s.v[b.i[lo]].a), _mm256_load_pd(s.v[b.i[hi]].a)) -
           join(_mm256_load_pd(s.v[b.j[lo]].a), _mm256_load_pd(s.v[b.j[hi]].a));
  }
  transpose8(W);
  return {W[0], W[1], W[2]};
}
/// The unit normal d / |d|, or +z where the centres coincide (lane_normal).
WETDEM_AVX512 WETDEM_INLINE LaneVec8 lane_normal8(const LaneVec8& d, Lane8 dist) {
  const Lane8 one = lane8(1.0), inv = one / dist;
  const Mask8 apart = lanes_greater(dist, lane8(0.0));
  return {_mm512_maskz_mul_pd(apart, d.x, inv), _mm512_maskz_mul_pd(apart, d.y, inv),
          _mm512_mask_mul_pd(one, apart, d.z, inv)};
}

/// The first half of lane_forces on eight pairs: which touch, their normals and overlaps.
struct LaneGeometry8 {
  LaneVec8 n;
  Lane8 overlap;
  Mask8 touch;
};
WETDEM_AVX512 WETDEM_INLINE LaneGeometry8 lane_geometry8(const LaneData& s, const ShiftLanes8& sh,
                                                         const LaneBlock8& b) {
  const LanePairs8 g = lane_pairs_load8(s, sh, b);
  const Lane8 d2 = lane_dot8(g.d, g.d), act = g.act, dist = lane_sqrt(d2);
  return {lane_normal8(g.d, dist), act - dist, lanes_less(d2, act * act)};
}
/// The second half: the pairs' forces as records (zero where they do not touch).
template <class Model>
WETDEM_AVX512 WETDEM_INLINE void lane_forces8(const Model& model, const LaneData& s,
                                              const LaneBlock8& b, const LaneGeometry8& g,
                                              __m256d F[8]) {
  const Lane8 zero = lane8(0.0), on = _mm512_maskz_mov_pd(g.touch, lane8(1.0));
  const Lane8 vn = lane_dot8(lane_relative_velocity8(s, b), g.n);
  const Lane8 fn = normal_force8(model, g.overlap, vn);
  lane_records8({on * (zero - fn * g.n.x), on * (zero - fn * g.n.y), on * (zero - fn * g.n.z)}, F);
}

/// lane_pairs with eight pairs per block (Model::lanes8_normal). Each turn of the loop takes the
/// next block's geometry before this block's forces: the loop is bound by how far ahead the
/// processor looks, and so the next block's square root and division run while this block's
/// forces are formed and added (3-5 % faster than one block at a time in the benchmark, 2-7 % in
/// an A/B probe). A block where nothing touches pays its square root and division for it.
template <class Model, class State>
WETDEM_AVX512 void lane_pairs8(const Model model, LaneStore& s, const PairList<State>& list,
                               std::size_t begin, std::size_t end) {
  const LaneData data = lane_data(s);
  const LaneSink<false> out{data.f, data.t};
  const ShiftLanes8 shifts = shift_lanes8(data);
  const ListData pairs = list_data(list);
  std::size_t k = begin;
  if (k + 8 <= end) {
    LaneGeometry8 g = lane_geometry8(data, shifts, lane_block8(pairs, k));
    for (; k + 8 <= end; k += 8) {
      // The last block looks at itself again: the slots past `end` are another share's, whose
      // particles this store may not hold.
      const std::size_t ahead = k + 16 <= end ? k + 8 : k;
      const LaneGeometry8 next = lane_geometry8(data, shifts, lane_block8(pairs, ahead));
      const LaneBlock8 b = lane_block8(pairs, k); // read again: carried over, they would spill
      if (g.touch != 0) {
        __m256d F[8];
        lane_forces8(model, data, b, g, F);
        const __m256d zero = _mm256_setzero_pd();
        for (std::size_t l = 0; l < 8; ++l)
          out.put(b.i[l], b.j[l], F[l], zero, zero);
      }
      g = next;
    }
  }
  for (; k + 4 <= end; k += 4)
    lane_pairs_block(model, data, out, pairs, k, 4);
  if (k < end)
    lane_pairs_block(model, data, out, pairs, k, end - k);
}

/// One block of lane_pairs_tangential8 between its two passes: the contacts' geometry and
/// relative velocity, the laws' history as loaded, and the path the block takes.
template <class Model> struct TangentialBlock8 {
  enum Path : int { released, lanes, one_pair, seam };
  LaneContact8 c;
  typename Model::lane_state8 ls;
  Mask8 keep, touch;
  Path path;
};

/// The first pass over block k: everything up to the laws. It writes no force, history or event,
/// except that a block where nothing touches or holds is released (as scalar). Turned: some pair
/// of the block is seen across a rotating seam (turns: the domain's rotations), so every
/// partner's position, velocity and spin is turned into the frame of i by its pair's image
/// rotation, with the one-pair kernel's operations (pair_contribution).
template <bool Turned, class Model, class State>
WETDEM_AVX512 WETDEM_INLINE void
tangential_prepare8(const Model& model, const LaneData& data, const ShiftLanes8& shifts,
                    [[maybe_unused]] const TurnLanes8* turns, const ListData& pairs, State* history,
                    std::size_t k, double dt, TangentialBlock8<Model>& q) {
  using Block = TangentialBlock8<Model>;
  const Lane8 zero = lane8(0.0), half = lane8(0.5);
  const LaneBlock8 b = lane_block8(pairs, k);
  [[maybe_unused]] Turn8 R;
  LanePairs8 g;
  if constexpr (Turned) {
    R = block_turns8(*turns, b);
    g = lane_pairs_turned8(data, R, b);
  } else {
    g = lane_pairs_load8(data, shifts, b);
  }
  State* st[8];
  int bonded = 0;
  for (std::size_t l = 0; l < 8; ++l)
    st[l] = history + k + l;
  if constexpr (Model::lanes8_bonded) { // the history loaded once, the bonds read off it
    Model::load_lanes8(q.ls, st);
    bonded = Model::bonded_lanes8(q.ls);
  } else {
    for (std::size_t l = 0; l < 8; ++l)
      bonded |= int(Model::bonded(*st[l])) << l;
  }
  const Lane8 d2 = lane_dot8(g.d, g.d), act = g.act;
  q.keep = Mask8(_mm512_cmp_pd_mask(d2, act * act, _CMP_NGE_UQ) | bonded);
  if (q.keep == 0) { // nothing touches or holds: released, as scalar
    for (std::size_t l = 0; l < 8; ++l)
      Model::release(*st[l]);
    q.path = Block::released;
    return;
  }
  const LaneVec8 spin_i = lane_vec8(data.w, b.i);
  LaneVec8 spin_j = lane_vec8(data.w, b.j);
  if constexpr (Turned)
    spin_j = turned8(R, spin_j);
  LaneContact8& c = q.c;
  const Lane8 dist = lane_sqrt(d2);
  c.n = lane_normal8(g.d, dist);
  c.overlap = act - dist;
  c.r_i = g.r_i;
  c.r_j = g.r_j;
  const Lane8 h = half * c.overlap;
  const Lane8 ai = c.r_i - h, aj = c.r_j - h;
  const LaneVec8 arm{ai * spin_i.x + aj * spin_j.x, ai * spin_i.y + aj * spin_j.y,
                     ai * spin_i.z + aj * spin_j.z};
  const LaneVec8 turn = lane_cross8(arm, c.n);
  LaneVec8 dv;
  if constexpr (Turned) {
    const LaneVec8 vi = lane_vec8(data.v, b.i), vj = turned8(R, lane_vec8(data.v, b.j));
    dv = {vi.x - vj.x, vi.y - vj.y, vi.z - vj.z};
  } else {
    dv = lane_relative_velocity8(data, b);
  }
  c.vrel = {dv.x + turn.x, dv.y + turn.y, dv.z + turn.z};
  c.vn = lane_dot8(c.vrel, c.n);
  c.dt = lane8(dt);
  if constexpr (!Model::lanes8_bonded)
    Model::load_lanes8(q.ls, st);
  q.touch = lanes_greater(c.overlap, zero);
  q.path =
      (q.keep & model.lanes_need_scalar8(c, q.ls, q.touch)) != 0 ? Block::one_pair : Block::lanes;
}

/// The second pass over a block the first left on the lanes: the laws, the history, and force
/// and torques on both particles (turned back into j's frame where Turned).
template <bool Turned, class Model, class State>
WETDEM_AVX512 WETDEM_INLINE void
tangential_finish8(const Model& model, [[maybe_unused]] const TurnLanes8* turns,
                   const ListData& pairs, State* history, std::size_t k, TangentialBlock8<Model>& q,
                   const LaneSink<true>& out) {
  const Lane8 zero = lane8(0.0), half = lane8(0.5);
  const LaneContact8& c = q.c;
  const Mask8 keep = q.keep;
  State* st[8];
  for (std::size_t l = 0; l < 8; ++l)
    st[l] = history + k + l;
  LaneForce8 f{zero, zero, {zero, zero, zero}};
  model.lanes8(c, q.ls, f, q.touch);
  Model::store_lanes8(q.ls, st, keep);
  for (std::size_t l = 0; l < 8; ++l)
    if (!(keep & (1 << l)))
      Model::release(*st[l]);
  const LaneVec8 F{_mm512_maskz_mov_pd(keep, f.tangential.x - f.normal * c.n.x),
                   _mm512_maskz_mov_pd(keep, f.tangential.y - f.normal * c.n.y),
                   _mm512_maskz_mov_pd(keep, f.tangential.z - f.normal * c.n.z)};
  const LaneVec8 nt = lane_cross8(c.n, f.tangential);
  const Lane8 h = half * c.overlap;
  const Lane8 ki = _mm512_maskz_mov_pd(keep, c.r_i - h), kj = _mm512_maskz_mov_pd(keep, c.r_j - h);
  const LaneBlock8 b = lane_block8(pairs, k);
  __m256d Fr[8], Tir[8], Fjr[8], Tjr[8];
  lane_records8(F, Fr);
  lane_records8({ki * nt.x, ki * nt.y, ki * nt.z}, Tir);
  const LaneVec8 Tj{kj * nt.x, kj * nt.y, kj * nt.z};
  const __m256d* Fj = Fr; // j's share of the force, in j's own frame
  if constexpr (Turned) {
    const Turn8 R = block_turns8(*turns, b);
    lane_records8(turned_back8(R, Tj), Tjr);
    lane_records8(turned_back8(R, F), Fjr);
    Fj = Fjr;
  } else {
    lane_records8(Tj, Tjr);
  }
  for (std::size_t l = 0; l < 8; ++l)
    if (keep & (1 << l))
      out.put_turned(b.i[l], b.j[l], Fr[l], Tir[l], Fj[l], Tjr[l]);
}

/// A block with a pair across a rotating seam, both passes at once. Out of line: inlined beside
/// the plain blocks, it made the loop's other blocks slower (the quick demo's run 5-8 % longer
/// instead of shorter).
template <class Model, class State, class Domain, class Events>
WETDEM_AVX512 __attribute__((noinline)) void
seam_block8(const Model& model, const Particles<double>& p, PairList<State>& list,
            const Domain& box, const LaneData& data, const ShiftLanes8& shifts,
            const TurnLanes8& turns, const ListData& pairs, State* history, std::size_t k,
            double dt, Events& events, const LaneSink<true>& out) {
  using Block = TangentialBlock8<Model>;
  Block q;
  tangential_prepare8<true>(model, data, shifts, &turns, pairs, history, k, dt, q);
  if (q.path == Block::lanes)
    tangential_finish8<true>(model, &turns, pairs, history, k, q, out);
  else if (q.path == Block::one_pair)
    scalar_block(model, p, list, box, k, k + 8, dt, events, out);
}

/// lane_pairs_tangential with eight pairs per block (Model::lanes8_tangential), in two passes
/// over each chunk of 16 blocks: the first prepares every block (tangential_prepare8), the second
/// finishes them in list order, blocks with an event on the one-pair path (scalar_block) and
/// blocks across a rotating seam on their turned form (in the four-pair kernel they run on the
/// one-pair path). A block is some 700 instructions; in one pass the processor could not overlap
/// one block's chain through the normal's square root and division with the next block's work,
/// in two the first pass's blocks are short and independent (wet 4-5 % faster than one pass, and
/// 1-2 % faster than chunks of 8). The sums and events are in list order, as in one pass.
template <class Model, class State, class Domain, class Events>
WETDEM_AVX512 void lane_pairs_tangential8(const Model model, const Particles<double>& p,
                                          PairList<State>& list, const Domain& box, LaneStore& s,
                                          std::size_t begin, std::size_t end, double dt,
                                          Events& events) {
  using Block = TangentialBlock8<Model>;
  constexpr std::size_t chunk = 16;
  const LaneData data = lane_data(s);
  const LaneSink<true> out{data.f, data.t};
  const ShiftLanes8 shifts = shift_lanes8(data);
  const ListData pairs = list_data(list);
  State* const history = &list.state[0];
  [[maybe_unused]] TurnLanes8 turns;
  if constexpr (rotating_domain<Domain>::value)
    turns = turn_lanes8(box);
  Block q[chunk];
  std::size_t k = begin;
  // Not the range's last block: a law may read a double past each of its states (the next
  // slot's, lanes_from_records), which past `end` may be another share's or beyond the list.
  while (k + 8 < end) {
    const std::size_t blocks = std::min(chunk, (end - k - 1) / 8);
    for (std::size_t u = 0; u < blocks; ++u) {
      const std::size_t kb = k + 8 * u;
      if constexpr (rotating_domain<Domain>::value) {
        bool seam = false;
        for (std::size_t l = 0; l < 8; ++l)
          seam |= pairs.image[kb + l] != Domain::identity;
        if (seam) {
          q[u].path = Block::seam;
          continue;
        }
      }
      tangential_prepare8<false>(model, data, shifts, nullptr, pairs, history, kb, dt, q[u]);
    }
    for (std::size_t u = 0; u < blocks; ++u) {
      const std::size_t kb = k + 8 * u;
      if (q[u].path == Block::lanes)
        tangential_finish8<false>(model, nullptr, pairs, history, kb, q[u], out);
      else if (q[u].path == Block::one_pair)
        scalar_block(model, p, list, box, kb, kb + 8, dt, events, out);
      else if constexpr (rotating_domain<Domain>::value) {
        if (q[u].path == Block::seam)
          seam_block8(model, p, list, box, data, shifts, turns, pairs, history, kb, dt, events,
                      out);
      }
    }
    k += 8 * blocks;
  }
  if (k < end)
    lane_pairs_tangential(model, p, list, box, s, k, end, dt, events);
}

} // namespace wetdem::detail
#endif

#if WETDEM_HAS_LANES
namespace wetdem::detail {

/// Whether the eight-pair kernel serves this model here (and now).
template <class Model> bool uses_lanes8() {
#if WETDEM_HAS_LANES512
  constexpr bool fits = Model::lanes_normal ? Model::lanes8_normal : Model::lanes8_tangential;
  return fits && wide_lanes_usable();
#else
  return false;
#endif
}

/// List slots [begin, end) on the lanes: eight pairs at a time where uses_lanes8, four
/// otherwise (see lane_pairs and lane_pairs_tangential for the arguments).
template <class Model, class State, class Domain, class Events>
void lane_kernel(const Model& model, const Particles<double>& p, PairList<State>& list,
                 const Domain& box, LaneStore& s, std::size_t begin, std::size_t end, double dt,
                 Events& events) {
  const bool wide = uses_lanes8<Model>();
  if constexpr (Model::lanes_normal) {
#if WETDEM_HAS_LANES512
    if constexpr (Model::lanes8_normal)
      if (wide)
        return lane_pairs8(model, s, list, begin, end);
#endif
    (void)p, (void)box, (void)dt, (void)events, (void)wide;
    lane_pairs(model, s, list, begin, end);
  } else {
#if WETDEM_HAS_LANES512
    if constexpr (Model::lanes8_tangential)
      if (wide)
        return lane_pairs_tangential8(model, p, list, box, s, begin, end, dt, events);
#endif
    (void)wide;
    lane_pairs_tangential(model, p, list, box, s, begin, end, dt, events);
  }
}

} // namespace wetdem::detail
#endif

WETDEM_NO_CONTRACTION_END
