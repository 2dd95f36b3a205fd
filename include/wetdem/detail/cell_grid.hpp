#pragma once
/// \file detail/cell_grid.hpp
/// A uniform grid of cells at least one cutoff wide. Particles are binned by counting sort and
/// ordered by id inside each cell, so the traversal order depends on positions and ids only, never
/// on storage order.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "../config.hpp"
#include "validate.hpp"

namespace wetdem::detail {

template <class T> class CellGrid {
public:
  /// Bins positions x (sort keys `id`, unique) into cells of width >= cutoff. Periodic directions
  /// span the domain; open ones span the particles. Periodic directions need >= 3 cells.
  /// Cells are numbered with the grid's axes (axis(g): the direction of grid axis g): the
  /// slowest is the direction along which the particles reach furthest (half the length for a
  /// periodic one, which a cut crosses twice), the others keep their order. Contiguous runs of
  /// cells (the threads' shares of the search and of the pair list) are then slabs across that
  /// direction, whose faces, where threads meet, are the smallest: a shallow bed is cut across
  /// its width, not through its few layers.
  template <class Key, class Domain>
  void build(const std::vector<Vec3<T>>& x, const std::vector<Key>& id, T cutoff,
             const Domain& dom) {
    const std::size_t n = x.size();
    std::array<T, 3> lo, extent;
    std::array<long, 3> cells;
    std::array<bool, 3> per;
    for (int d = 0; d < 3; ++d) {
      per[d] = d < 2 && dom.periodic(d);
      if (per[d]) {
        lo[d] = dom.lo(d);
        extent[d] = dom.length(d);
      } else {
        T mn = std::numeric_limits<T>::max(), mx = std::numeric_limits<T>::lowest();
        for (const auto& p : x) {
          mn = std::min(mn, p[d]);
          mx = std::max(mx, p[d]);
        }
        if (n == 0)
          mn = mx = T(0);
        lo[d] = mn;
        extent[d] = std::max(mx - mn, cutoff);
      }
      cells[d] = std::max(1L, long(std::floor(extent[d] / cutoff)));
      if (per[d] && cells[d] < 3) {
        const std::string range = ">= " + std::to_string(3 * cutoff) +
                                  " (3 interaction cutoffs 2 r_max + reach + skin) for a periodic "
                                  "direction";
        invalid(d == 0 ? "periodic box length along axis 0 (x)"
                       : "periodic box length along axis 1 (y)",
                extent[d], range.c_str());
      }
    }
    int slow = 2;
    for (int d = 1; d >= 0; --d)
      if (reach(extent[d], per[d]) > reach(extent[slow], per[slow]))
        slow = d;
    for (int g = 0, d = 0; d < 3; ++d)
      if (d != slow)
        axis_[g++] = d;
    axis_[2] = slow;
    for (int g = 0; g < 3; ++g) {
      const int d = axis_[g];
      periodic_[g] = per[d];
      lo_[g] = lo[d];
      dims_[g] = int(cells[d]);
      inv_h_[g] = T(cells[d]) / extent[d];
    }
    limit_cells(n);
    const std::size_t nc = std::size_t(dims_[0]) * dims_[1] * dims_[2];
    cell_of_.resize(n);
    start_.assign(nc + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of_[i] = cell_index(x[i]);
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 0; c < nc; ++c)
      start_[c + 1] += start_[c];
    items_.resize(n);
    std::vector<Index> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      items_[fill[cell_of_[i]]++] = Index(i);
    for (std::size_t c = 0; c < nc; ++c)
      std::sort(items_.begin() + start_[c], items_.begin() + start_[c + 1],
                [&](Index a, Index b) { return id[a] < id[b]; });
  }

  /// Cells along each grid axis (axis 0 fastest in the numbering).
  const std::array<int, 3>& dims() const { return dims_; }
  /// Whether grid axis g is periodic.
  bool periodic(int g) const { return periodic_[g]; }
  /// The direction (0 x, 1 y, 2 z) of grid axis g.
  int axis(int g) const { return axis_[g]; }
  std::size_t cells() const { return start_.size() - 1; }
  /// Particles in traversal order (cell by cell, by id within a cell).
  const std::vector<Index>& order() const { return items_; }
  std::size_t begin(std::size_t c) const { return start_[c]; }
  std::size_t end(std::size_t c) const { return start_[c + 1]; }

private:
  std::uint32_t cell_index(const Vec3<T>& p) const {
    std::uint32_t c[3];
    for (int g = 0; g < 3; ++g) {
      long k = long(std::floor((p[axis_[g]] - lo_[g]) * inv_h_[g]));
      c[g] = std::uint32_t(std::clamp(k, 0L, long(dims_[g] - 1)));
    }
    return c[0] + std::uint32_t(dims_[0]) * (c[1] + std::uint32_t(dims_[1]) * c[2]);
  }

  /// A few particles flying far apart must not blow the grid up: open directions are coarsened
  /// until the grid has at most a few cells per particle.
  void limit_cells(std::size_t n) {
    const double budget = std::max<double>(64.0, 4.0 * double(n));
    while (double(dims_[0]) * dims_[1] * dims_[2] > budget) {
      int d = -1;
      for (int k = 0; k < 3; ++k)
        if (!periodic_[k] && dims_[k] > 1 && (d < 0 || dims_[k] > dims_[d]))
          d = k;
      if (d < 0)
        break;
      const T extent = T(dims_[d]) / inv_h_[d];
      dims_[d] = (dims_[d] + 1) / 2;
      inv_h_[d] = T(dims_[d]) / extent;
    }
  }

  /// How far a cut across a direction must reach: its length, half that when periodic.
  static T reach(T extent, bool periodic) { return periodic ? T(0.5) * extent : extent; }

  std::array<T, 3> lo_{}, inv_h_{};
  std::array<int, 3> axis_{0, 1, 2};
  std::array<int, 3> dims_{1, 1, 1};
  std::array<bool, 3> periodic_{false, false, false};
  std::vector<std::uint32_t> cell_of_;
  std::vector<std::size_t> start_{0};
  std::vector<Index> items_;
};

} // namespace wetdem::detail
