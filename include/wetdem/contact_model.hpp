#pragma once
/// \file contact_model.hpp
/// Composes contact laws at compile time: ContactModel<LinearViscoelastic<>, SlidingFriction<>>.
///
/// A law is any class with
///   - `using scalar = T;` and `using state_type = ...;` (NoState when it keeps no history),
///   - `void touching(const Contact<T>&, state_type&, ContactForce<T>&, Rec&) const`, called while
///     the surfaces overlap,
/// and optionally
///   - `void apart(const Contact<T>&, state_type&, ContactForce<T>&, Rec&) const`, called for a
///     listed pair whose surfaces do not touch but which some law of the model holds bonded,
///   - `static bool bonded(const state_type&)`: true while the law needs the pair evaluated
///   although
///     the surfaces do not touch (a capillary bridge). Bonded pairs are never dropped from lists.
///   - `static void release(state_type&)`: called instead of apart() for an unbonded pair that does
///     not touch (the friction spring is cleared here),
///   - `static constexpr bool reads_normal_force = true;` when it reads the normal force that the
///     laws before it produced (friction): such a law may not come first,
///   - `static constexpr bool tangential_force = true;` when it writes ContactForce::tangential;
///     contact torques are computed only for models with such a law (or a reads_normal_force one),
///   - `static void rotate(state_type&, const Eigen::Matrix<T,3,3>&)` when the state holds
///     vectors (friction spring): called when a particle crosses the seam of a rotating domain,
///   - `T reach() const`: the law also acts across gaps up to this width [m] without bonding (a
///     lubrication force, say); apart() is then called for such pairs too, and lists cover it.
/// Laws are evaluated in the order listed. A law absent from the model costs nothing: the model's
/// per-contact state is the tuple of its laws' states, and a model whose laws keep no state has an
/// empty state that contact lists do not store at all.

#include <algorithm>
#include <array>
#include <limits>
#include <tuple>
#include <type_traits>
#include <utility>

#include "contact.hpp"
#include "detail/simd.hpp"
#include "lanes.hpp"

WETDEM_NO_CONTRACTION_BEGIN

namespace wetdem {

namespace detail {

template <class L, class = void> struct has_apart : std::false_type {};
template <class L>
struct has_apart<L, std::void_t<decltype(std::declval<const L&>().apart(
                        std::declval<const Contact<typename L::scalar>&>(),
                        std::declval<typename L::state_type&>(),
                        std::declval<ContactForce<typename L::scalar>&>(),
                        std::declval<EventRecorder<NoEvents>&>()))>> : std::true_type {};

template <class L, class = void> struct has_bonded : std::false_type {};
template <class L>
struct has_bonded<L,
                  std::void_t<decltype(L::bonded(std::declval<const typename L::state_type&>()))>>
    : std::true_type {};

template <class L, class = void> struct has_release : std::false_type {};
template <class L>
struct has_release<L, std::void_t<decltype(L::release(std::declval<typename L::state_type&>()))>>
    : std::true_type {};

template <class L, class = void> struct has_reach : std::false_type {};
template <class L>
struct has_reach<L, std::void_t<decltype(std::declval<const L&>().reach())>> : std::true_type {};

template <class L, class = void> struct has_rotate : std::false_type {};
template <class L>
struct has_rotate<L, std::void_t<decltype(L::rotate(
                         std::declval<typename L::state_type&>(),
                         std::declval<const Eigen::Matrix<typename L::scalar, 3, 3>&>()))>>
    : std::true_type {};

template <class L, class = void> struct reads_normal : std::false_type {};
template <class L>
struct reads_normal<L, std::enable_if_t<L::reads_normal_force>> : std::true_type {};

template <class L, class = void> struct tangential : std::false_type {};
template <class L> struct tangential<L, std::enable_if_t<L::tangential_force>> : std::true_type {};

template <class L, class = void> struct has_critical_dt : std::false_type {};
template <class L>
struct has_critical_dt<L, std::void_t<decltype(std::declval<const L&>().critical_time_step(
                              std::declval<typename L::scalar>()))>> : std::true_type {};

template <class L, class = void> struct has_lane_normal : std::false_type {};
template <class L>
struct has_lane_normal<L, std::void_t<decltype(std::declval<const L&>().normal_force(
                              std::declval<const Lanes<typename L::scalar, 4>&>(),
                              std::declval<const Lanes<typename L::scalar, 4>&>()))>>
    : std::true_type {};

template <class L, class = void> struct lane_state_of {
  struct type {};
};
template <class L> struct lane_state_of<L, std::void_t<typename L::lane_state>> {
  using type = typename L::lane_state;
};

#if WETDEM_HAS_LANES
template <class L, class = void> struct has_lanes : std::false_type {};
template <class L>
struct has_lanes<L, std::void_t<decltype(std::declval<const L&>().lanes(
                        std::declval<const LaneContact&>(), std::declval<typename L::lane_state&>(),
                        std::declval<LaneForce&>(), std::declval<LaneForce&>().normal))>>
    : std::true_type {};
template <class L, class = void> struct has_lane_check : std::false_type {};
template <class L>
struct has_lane_check<
    L, std::void_t<decltype(void(std::declval<const L&>().lanes_need_scalar(
           std::declval<const LaneContact&>(), std::declval<const typename L::lane_state&>(),
           std::declval<LaneForce&>().normal)))>> : std::true_type {};
#else
template <class L> struct has_lanes : std::false_type {};
#endif

template <class L, class = void> struct lane_state8_of {
  struct type {};
};
template <class L> struct lane_state8_of<L, std::void_t<typename L::lane_state8>> {
  using type = typename L::lane_state8;
};
#if WETDEM_HAS_LANES512
template <class L, class = void> struct has_lanes8 : std::false_type {};
template <class L>
struct has_lanes8<L,
                  std::void_t<decltype(std::declval<const L&>().lanes8(
                      std::declval<const LaneContact8&>(), std::declval<typename L::lane_state8&>(),
                      std::declval<LaneForce8&>(), Mask8(0)))>> : std::true_type {};
template <class L, class = void> struct has_lane_check8 : std::false_type {};
template <class L>
struct has_lane_check8<L, std::void_t<decltype(void(std::declval<const L&>().lanes_need_scalar8(
                              std::declval<const LaneContact8&>(),
                              std::declval<const typename L::lane_state8&>(), Mask8(0))))>>
    : std::true_type {};
template <class L, class = void> struct has_lane_bonded8 : std::false_type {};
template <class L>
struct has_lane_bonded8<L, std::void_t<decltype(Mask8(
                               L::bonded_lanes8(std::declval<const typename L::lane_state8&>())))>>
    : std::true_type {};
template <class L, class = void> struct has_lane_normal8 : std::false_type {};
// Probed with the type normal_force8 passes (a law written for Lanes<double, N> only takes the
// four-pair kernel).
template <class L>
struct has_lane_normal8<
    L, std::void_t<decltype(LaneNumber8(std::declval<const L&>().normal_force(
           std::declval<const LaneNumber8&>(), std::declval<const LaneNumber8&>())))>>
    : std::is_same<typename L::scalar, double> {};
#else
template <class L> struct has_lanes8 : std::false_type {};
template <class L> struct has_lane_bonded8 : std::false_type {};
template <class L> struct has_lane_normal8 : std::false_type {};
#endif

template <class First, class...> struct first_of { using type = First; };

template <class L, class... Ls> struct index_of;
template <class L, class... Ls> struct index_of<L, L, Ls...> {
  static constexpr std::size_t value = 0;
};
template <class L, class M, class... Ls> struct index_of<L, M, Ls...> {
  static constexpr std::size_t value = 1 + index_of<L, Ls...>::value;
};

} // namespace detail

template <class... Laws> class ContactModel {
  static_assert(sizeof...(Laws) > 0, "ContactModel needs at least one law");

public:
  using scalar = typename detail::first_of<Laws...>::type::scalar;
  static_assert((std::is_same_v<scalar, typename Laws::scalar> && ...),
                "all laws of a ContactModel must use the same scalar type");
  static_assert(!detail::reads_normal<typename detail::first_of<Laws...>::type>::value,
                "a law that reads the normal force (friction) must follow a normal-force law");
  using T = scalar;
  using state_type = std::tuple<typename Laws::state_type...>;

  /// True when no law keeps per-contact history: contact lists then store no state at all.
  static constexpr bool stateless = std::is_empty_v<state_type>;
  /// Bytes of history per contact (0 for a stateless model).
  static constexpr std::size_t state_bytes = stateless ? 0 : sizeof(state_type);
  /// True when some law can hold a pair together beyond touching (bridges).
  static constexpr bool can_bond = (detail::has_bonded<Laws>::value || ...);
  /// True when some law acts across gaps without bonding (see reach()).
  static constexpr bool has_reach = (detail::has_reach<Laws>::value || ...);
  /// True when law L is one of the model's laws.
  template <class L> static constexpr bool has = (std::is_same_v<L, Laws> || ...);
  /// True when some law produces tangential force (torques are then applied).
  static constexpr bool has_tangential =
      ((detail::reads_normal<Laws>::value || detail::tangential<Laws>::value) || ...);
  /// Whether particles of this model's scenes turn: only tangential forces make torques.
  static constexpr Rotation rotation = has_tangential ? Rotation::on : Rotation::off;

  /// True when the pair kernel may evaluate four contacts at once: no law keeps history, bonds,
  /// reaches across gaps or pushes tangentially, and every law gives its normal force through
  /// `normal_force` on lanes (see lanes.hpp).
  static constexpr bool lanes_normal = stateless && !can_bond && !has_reach && !has_tangential &&
                                       (detail::has_lane_normal<Laws>::value && ...);

  /// True when the pair kernel may evaluate four contacts with tangential laws at once: every law
  /// has a four-contact form (`lane_state`, `load_lanes`, `store_lanes`, `lanes`, optionally
  /// `lanes_need_scalar` for contacts that must take the one-pair path, such as those with
  /// events) and none reaches across gaps.
  static constexpr bool lanes_tangential =
      has_tangential && !has_reach && (detail::has_lanes<Laws>::value && ...);
  /// The four-contact history of the laws (their lane_state, in law order).
  using lane_state = std::tuple<typename detail::lane_state_of<Laws>::type...>;
  /// The same eight contacts at a time in AVX-512 registers, where every law also has an
  /// eight-contact form (lane_state8, load_lanes8, store_lanes8, lanes8, lanes_need_scalar8).
  static constexpr bool lanes8_normal =
      lanes_normal && (detail::has_lane_normal8<Laws>::value && ...);
  static constexpr bool lanes8_tangential =
      lanes_tangential && (detail::has_lanes8<Laws>::value && ...);
  using lane_state8 = std::tuple<typename detail::lane_state8_of<Laws>::type...>;
  /// Whether bonded() can be read off eight contacts' loaded history (every law that bonds has
  /// `static detail::Mask8 bonded_lanes8(const lane_state8&)`), so the eight-pair kernel loads
  /// the history once instead of testing each pair's first.
  static constexpr bool lanes8_bonded =
      can_bond &&
      ((!detail::has_bonded<Laws>::value || detail::has_lane_bonded8<Laws>::value) && ...);

  ContactModel() = default;
  explicit ContactModel(Laws... laws) : laws_(std::move(laws)...) {}

  template <std::size_t I> const auto& law() const { return std::get<I>(laws_); }
  template <class L> const L& get() const { return std::get<L>(laws_); }
  /// The part of a contact's state that law L owns.
  template <class L> static auto& state_of(state_type& s) {
    return std::get<detail::index_of<L, Laws...>::value>(s);
  }
  template <class L> static const auto& state_of(const state_type& s) {
    return std::get<detail::index_of<L, Laws...>::value>(s);
  }

  /// Widest gap [m] across which some law acts without bonding (0 for contact-only laws).
  T reach() const {
    if constexpr (!has_reach) {
      return T(0);
    } else {
      T r = T(0);
      each_law([&](const auto& law) {
        using L = std::decay_t<decltype(law)>;
        if constexpr (detail::has_reach<L>::value)
          r = std::max(r, T(law.reach()));
      });
      return r;
    }
  }

  /// Largest stable time step of a contact of effective mass m_eff [kg]: the smallest of the
  /// limits of the laws that state one (`T critical_time_step(T m_eff) const`); infinite when
  /// none does. Capillary bridges state none: their force is constant while the surfaces touch.
  T critical_time_step(T m_eff) const {
    T dt = std::numeric_limits<T>::infinity();
    each_law([&](const auto& law) {
      using L = std::decay_t<decltype(law)>;
      if constexpr (detail::has_critical_dt<L>::value)
        dt = std::min(dt, T(law.critical_time_step(m_eff)));
    });
    return dt;
  }

  /// Evaluates every law on one contact, accumulating into f.
  template <class Rec>
  WETDEM_INLINE void evaluate(const Contact<T>& c, state_type& s, ContactForce<T>& f,
                              Rec& rec) const {
    if (c.touching())
      each([&](const auto& law, auto& st) { law.touching(c, st, f, rec); }, s);
    else
      each(
          [&](const auto& law, auto& st) {
            using L = std::decay_t<decltype(law)>;
            if constexpr (detail::has_apart<L>::value)
              law.apart(c, st, f, rec);
          },
          s);
  }

  /// Evaluates only the touching() part of every law, whatever the overlap (for kernels that mask
  /// the result instead of branching; meaningful for stateless contact-only models).
  template <class Rec>
  WETDEM_INLINE void touching_only(const Contact<T>& c, state_type& s, ContactForce<T>& f,
                                   Rec& rec) const {
    each([&](const auto& law, auto& st) { law.touching(c, st, f, rec); }, s);
  }

  /// The total normal force of the laws, each given the overlap and its rate, summed in law
  /// order from zero exactly as evaluate() accumulates ContactForce::normal (models with
  /// `lanes_normal`).
  template <class V> WETDEM_INLINE V normal_force(const V& overlap, const V& rate) const {
    return normal_sum(overlap, rate, std::index_sequence_for<Laws...>{});
  }

#if WETDEM_HAS_LANES
  /// The four-contact history from four contacts' histories (lane order), and back into those
  /// of the lanes set in `mask`.
  WETDEM_AVX static void load_lanes(lane_state& ls, const state_type* const s[4]) {
    load_impl(ls, s, std::index_sequence_for<Laws...>{});
  }
  WETDEM_AVX static void store_lanes(const lane_state& ls, state_type* const s[4], int mask) {
    store_impl(ls, s, mask, std::index_sequence_for<Laws...>{});
  }
  /// evaluate() on four contacts: each law's four-contact form in law order.
  WETDEM_AVX void lanes(const detail::LaneContact& c, lane_state& ls, detail::LaneForce& f,
                        __m256d touch) const {
    lanes_impl(c, ls, f, touch, std::index_sequence_for<Laws...>{});
  }
  /// Lanes that some law wants evaluated on the one-pair path (all ones there).
  WETDEM_AVX __m256d lanes_need_scalar(const detail::LaneContact& c, const lane_state& ls,
                                       __m256d touch) const {
    return check_impl(c, ls, touch, std::index_sequence_for<Laws...>{});
  }
#endif

#if WETDEM_HAS_LANES512
  /// load_lanes, store_lanes, lanes and lanes_need_scalar on eight contacts (no lambdas: they
  /// would not inherit the AVX-512 target, and the laws' forms would stay calls).
  WETDEM_AVX512 static void load_lanes8(lane_state8& ls, state_type* const s[8]) {
    load8_impl(ls, s, std::index_sequence_for<Laws...>{});
  }
  WETDEM_AVX512 static void store_lanes8(const lane_state8& ls, state_type* const s[8], int mask) {
    store8_impl(ls, s, mask, std::index_sequence_for<Laws...>{});
  }
  WETDEM_AVX512 void lanes8(const detail::LaneContact8& c, lane_state8& ls, detail::LaneForce8& f,
                            detail::Mask8 touch) const {
    lanes8_impl(c, ls, f, touch, std::index_sequence_for<Laws...>{});
  }
  WETDEM_AVX512 detail::Mask8 lanes_need_scalar8(const detail::LaneContact8& c,
                                                 const lane_state8& ls, detail::Mask8 touch) const {
    return check8_impl(c, ls, touch, std::index_sequence_for<Laws...>{});
  }
  /// bonded() of eight contacts from their loaded history (where lanes8_bonded), bit l for lane l.
  WETDEM_AVX512 static detail::Mask8 bonded_lanes8(const lane_state8& ls) {
    return bonded8_impl(ls, std::index_sequence_for<Laws...>{});
  }
#endif

  /// Whether some law holds this contact bonded (it must be evaluated, and kept listed).
  static bool bonded(const state_type& s) {
    if constexpr (!can_bond) {
      return false;
    } else {
      return bonded_impl(s, std::index_sequence_for<Laws...>{});
    }
  }

  /// Turns every vector of a contact's history by R (a particle crossed a rotating seam). Laws
  /// whose state holds vectors provide `static void rotate(state_type&, const Matrix3&)`.
  static void rotate(state_type& s, const Eigen::Matrix<T, 3, 3>& R) {
    rotate_impl(s, R, std::index_sequence_for<Laws...>{});
  }

  /// Clears the history of an unbonded contact whose surfaces do not touch.
  static void release(state_type& s) {
    release_impl(s, std::index_sequence_for<Laws...>{});
  }

private:
  /// The laws' normal forces summed in law order from zero (no lambda: GCC may keep one out of
  /// line in a large kernel, a call per block).
  template <class V, std::size_t... I>
  WETDEM_INLINE V normal_sum(const V& overlap, const V& rate, std::index_sequence<I...>) const {
    V normal(T(0));
    ((normal = normal + std::get<I>(laws_).normal_force(overlap, rate)), ...);
    return normal;
  }
  template <class F, std::size_t... I>
  void each_impl(F&& fn, state_type& s, std::index_sequence<I...>) const {
    (fn(std::get<I>(laws_), std::get<I>(s)), ...);
  }
  template <class F> void each(F&& fn, state_type& s) const {
    each_impl(fn, s, std::index_sequence_for<Laws...>{});
  }
  template <class F> void each_law(F&& fn) const {
    std::apply([&](const auto&... law) { (fn(law), ...); }, laws_);
  }
  template <std::size_t... I>
  static bool bonded_impl(const state_type& s, std::index_sequence<I...>) {
    return (bonded_one<Laws>(std::get<I>(s)) || ...);
  }
  template <class L> static bool bonded_one(const typename L::state_type& st) {
    if constexpr (detail::has_bonded<L>::value)
      return L::bonded(st);
    else
      return false;
  }
  template <std::size_t... I>
  static void rotate_impl(state_type& s, const Eigen::Matrix<T, 3, 3>& R,
                          std::index_sequence<I...>) {
    (rotate_one<Laws>(std::get<I>(s), R), ...);
  }
  template <class L>
  static void rotate_one(typename L::state_type& st, const Eigen::Matrix<T, 3, 3>& R) {
    if constexpr (detail::has_rotate<L>::value)
      L::rotate(st, R);
  }
  template <std::size_t... I> static void release_impl(state_type& s, std::index_sequence<I...>) {
    (release_one<Laws>(std::get<I>(s)), ...);
  }
  template <class L> static void release_one(typename L::state_type& st) {
    if constexpr (detail::has_release<L>::value)
      L::release(st);
  }

#if WETDEM_HAS_LANES
  template <std::size_t... I>
  WETDEM_AVX static void load_impl(lane_state& ls, const state_type* const s[4],
                                   std::index_sequence<I...>) {
    (Laws::load_lanes(std::get<I>(ls), std::get<I>(*s[0]), std::get<I>(*s[1]), std::get<I>(*s[2]),
                      std::get<I>(*s[3])),
     ...);
  }
  template <std::size_t... I>
  WETDEM_AVX static void store_impl(const lane_state& ls, state_type* const s[4], int mask,
                                    std::index_sequence<I...>) {
    (store_one<I>(ls, s, mask), ...);
  }
  template <std::size_t I>
  WETDEM_AVX static void store_one(const lane_state& ls, state_type* const s[4], int mask) {
    using L = std::tuple_element_t<I, std::tuple<Laws...>>;
    typename L::state_type* own[4] = {&std::get<I>(*s[0]), &std::get<I>(*s[1]), &std::get<I>(*s[2]),
                                      &std::get<I>(*s[3])};
    L::store_lanes(std::get<I>(ls), own, mask);
  }
  template <std::size_t... I>
  WETDEM_AVX void lanes_impl(const detail::LaneContact& c, lane_state& ls, detail::LaneForce& f,
                             __m256d touch, std::index_sequence<I...>) const {
    (std::get<I>(laws_).lanes(c, std::get<I>(ls), f, touch), ...);
  }
  template <std::size_t I>
  WETDEM_AVX __m256d check_one(const detail::LaneContact& c, const lane_state& ls,
                               __m256d touch) const {
    using L = std::tuple_element_t<I, std::tuple<Laws...>>;
    if constexpr (detail::has_lane_check<L>::value)
      return std::get<I>(laws_).lanes_need_scalar(c, std::get<I>(ls), touch);
    else
      return _mm256_setzero_pd();
  }
  template <std::size_t... I>
  WETDEM_AVX __m256d check_impl(const detail::LaneContact& c, const lane_state& ls, __m256d touch,
                                std::index_sequence<I...>) const {
    __m256d any = _mm256_setzero_pd();
    ((any = _mm256_or_pd(any, check_one<I>(c, ls, touch))), ...);
    return any;
  }
#endif

#if WETDEM_HAS_LANES512
  /// Law I's part of eight contacts' histories.
  template <std::size_t I, class S> WETDEM_INLINE static auto own8(S* const s[8]) {
    using St = std::conditional_t<std::is_const_v<S>, const std::tuple_element_t<I, state_type>,
                                  std::tuple_element_t<I, state_type>>;
    std::array<St*, 8> own;
    for (int l = 0; l < 8; ++l)
      own[l] = &std::get<I>(*s[l]);
    return own;
  }
  template <std::size_t... I>
  WETDEM_AVX512 static void load8_impl(lane_state8& ls, state_type* const s[8],
                                       std::index_sequence<I...>) {
    (Laws::load_lanes8(std::get<I>(ls), own8<I, const state_type>(s).data()), ...);
  }
  template <std::size_t... I>
  WETDEM_AVX512 static void store8_impl(const lane_state8& ls, state_type* const s[8], int mask,
                                        std::index_sequence<I...>) {
    (Laws::store_lanes8(std::get<I>(ls), own8<I, state_type>(s).data(), mask), ...);
  }
  template <std::size_t... I>
  WETDEM_AVX512 void lanes8_impl(const detail::LaneContact8& c, lane_state8& ls,
                                 detail::LaneForce8& f, detail::Mask8 touch,
                                 std::index_sequence<I...>) const {
    (std::get<I>(laws_).lanes8(c, std::get<I>(ls), f, touch), ...);
  }
  template <std::size_t I> WETDEM_AVX512 static int bonded8_one(const lane_state8& ls) {
    using L = std::tuple_element_t<I, std::tuple<Laws...>>;
    if constexpr (detail::has_lane_bonded8<L>::value)
      return L::bonded_lanes8(std::get<I>(ls));
    else
      return 0;
  }
  template <std::size_t... I>
  WETDEM_AVX512 static detail::Mask8 bonded8_impl(const lane_state8& ls,
                                                  std::index_sequence<I...>) {
    return detail::Mask8((bonded8_one<I>(ls) | ... | 0));
  }
  template <std::size_t I>
  WETDEM_AVX512 int check8_one(const detail::LaneContact8& c, const lane_state8& ls,
                               detail::Mask8 touch) const {
    using L = std::tuple_element_t<I, std::tuple<Laws...>>;
    if constexpr (detail::has_lane_check8<L>::value)
      return std::get<I>(laws_).lanes_need_scalar8(c, std::get<I>(ls), touch);
    else
      return 0;
  }
  template <std::size_t... I>
  WETDEM_AVX512 detail::Mask8 check8_impl(const detail::LaneContact8& c, const lane_state8& ls,
                                          detail::Mask8 touch, std::index_sequence<I...>) const {
    return detail::Mask8((check8_one<I>(c, ls, touch) | ... | 0));
  }
#endif

  std::tuple<Laws...> laws_;
};

} // namespace wetdem

WETDEM_NO_CONTRACTION_END
