#pragma once
/// \file initial_liquid.hpp
/// How liquid is put into a dry, relaxed packing (paper Sec. II D).
///   Initial condition A: every particle gets a film V_f0; bridges then form at the contacts that
///     exist, one after another in a random (seeded) order, each by eq. 4. With equal films and
///     the V_max cap this leaves the spikes in the initial histogram that the paper reports.
///   Initial condition B: the same total liquid spread evenly over all pairs whose gap is within
///     the rupture distance S_c(V_b0), V_b0 = total / pairs(S_c(V_b0)), solved as a fixed point.

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "contact_model.hpp"
#include "liquid_migration.hpp"
#include "neighbor_list.hpp"
#include "willett_capillary.hpp"

namespace wetdem {

namespace detail {

/// Fisher-Yates with a fixed generator, so the order is the same with every standard library.
inline void shuffle(std::vector<std::size_t>& v, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (std::size_t k = v.size(); k > 1; --k) {
    const std::size_t j = std::size_t(rng() % k);
    std::swap(v[k - 1], v[j]);
  }
}

template <class T, class Domain>
T pair_gap(const Particles<T>& p, const Domain& dom, Index i, Index j, ImageCode c) {
  return (dom.image_position(c, p.x[j]) - p.x[i]).norm() - p.r[i] - p.r[j];
}

} // namespace detail

/// Initial condition A: sets every film to `film_volume` [m^3] and forms bridges at every
/// touching listed pair in a random order drawn from `seed` (eq. 4 for each in turn).
/// Returns the number of bridges formed.
template <class Model, class T, class Domain>
std::size_t wet_films_then_bridges(const Model& model, const Particles<T>& p,
                                   PairList<typename Model::state_type>& pairs, const Domain& dom,
                                   LiquidMigration<T>& liquid, T film_volume, std::uint64_t seed) {
  detail::require_non_negative("film_volume", film_volume);
  using Cap = WillettCapillary<T>;
  const Cap& cap = model.template get<Cap>();
  liquid.film.assign(p.size(), film_volume);
  std::vector<std::size_t> touching;
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (detail::pair_gap(p, dom, pairs.i[k], pairs.j[k], pairs.image[k]) < T(0))
      touching.push_back(k);
  detail::shuffle(touching, seed);
  for (std::size_t k : touching)
    liquid.form(cap, p, Model::template state_of<Cap>(pairs.state[k]), pairs.i[k], pairs.j[k]);
  return touching.size();
}

/// Result of initial condition B.
template <class T> struct EvenBridges {
  T volume = T(0);       ///< V_b0 [m^3] in every chosen pair
  std::size_t pairs = 0; ///< number of pairs holding it
  T widest_gap = T(0);   ///< largest gap among them [m], <= S_c(V_b0)
  T rupture = T(0);      ///< S_c(V_b0) [m]
};

/// Initial condition B: spreads `total` [m^3] evenly over the pairs with gap <= S_c(V_b0), where
/// V_b0 = total / (number of such pairs). Pairs are taken by increasing gap; the count P is the
/// largest with gap_P <= S_c(total / P), so every chosen pair holds a bridge that would not
/// rupture. Films are emptied. Chosen pairs are added to `list` (bonded, so never dropped).
template <class Model, class Domain, class T>
EvenBridges<T> spread_over_pairs(const Model& model, Particles<T>& p,
                                 NeighborList<Model, Domain>& list, const Domain& dom,
                                 LiquidMigration<T>& liquid, T total) {
  detail::require_positive("total_liquid", total);
  using Cap = WillettCapillary<T>;
  const Cap& cap = model.template get<Cap>();
  const T vmax = liquid.params().max_volume;
  // Every candidate lies within S_c(V_max) since no bridge may exceed V_max.
  NeighborList<Model, Domain> wide(cap.rupture_distance(vmax), list.reach());
  wide.rebuild(p, dom);
  const auto& w = wide.pairs();
  std::vector<std::size_t> order(w.size());
  std::vector<T> gap(w.size());
  for (std::size_t k = 0; k < w.size(); ++k) {
    order[k] = k;
    gap[k] = std::max(detail::pair_gap(p, dom, w.i[k], w.j[k], w.image[k]), T(0));
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return gap[a] < gap[b]; });
  std::size_t count = 0;
  for (std::size_t n = 1; n <= order.size(); ++n)
    if (gap[order[n - 1]] <= cap.rupture_distance(total / T(n)))
      count = n;
  if (count == 0 || total / T(count) > vmax)
    detail::invalid("total_liquid", total, "at most V_max times the number of pairs within S_c");
  EvenBridges<T> out;
  out.pairs = count;
  out.volume = total / T(count);
  out.rupture = cap.rupture_distance(out.volume);
  out.widest_gap = gap[order[count - 1]];

  std::vector<PairCandidate> cand;
  std::vector<std::pair<Index, Index>> listed;
  const auto& cur = list.pairs();
  for (std::size_t k = 0; k < cur.size(); ++k) {
    cand.push_back({cur.i[k], cur.j[k], cur.image[k]});
    listed.push_back({cur.i[k], cur.j[k]});
  }
  std::sort(listed.begin(), listed.end());
  std::vector<char> chosen(w.size(), 0);
  for (std::size_t n = 0; n < count; ++n)
    chosen[order[n]] = 1;
  // Chosen pairs the list does not hold yet join it.
  for (std::size_t k = 0; k < w.size(); ++k)
    if (chosen[k] &&
        !std::binary_search(listed.begin(), listed.end(), std::make_pair(w.i[k], w.j[k])))
      cand.push_back({w.i[k], w.j[k], w.image[k]});
  list.assign(p, dom, cand);
  liquid.film.assign(p.size(), T(0));
  auto& l = list.pairs();
  std::vector<char> wet(l.size(), 0);
  // Match list slots to chosen pairs through (i, j); both lists orient pairs by id.
  std::vector<std::pair<std::pair<Index, Index>, std::size_t>> keys;
  for (std::size_t k = 0; k < w.size(); ++k)
    if (chosen[k])
      keys.push_back({{w.i[k], w.j[k]}, k});
  std::sort(keys.begin(), keys.end());
  for (std::size_t k = 0; k < l.size(); ++k) {
    auto it = std::lower_bound(keys.begin(), keys.end(),
                               std::make_pair(std::make_pair(l.i[k], l.j[k]), std::size_t(0)));
    auto& s = Model::template state_of<Cap>(l.state[k]);
    if (it != keys.end() && it->first == std::make_pair(l.i[k], l.j[k]))
      cap.set_volume(s, out.volume, p.r[l.i[k]], p.r[l.j[k]], false);
    else if (Cap::bonded(s))
      cap.set_volume(s, T(0), p.r[l.i[k]], p.r[l.j[k]], false);
  }
  return out;
}

} // namespace wetdem
