#include "NeighborList.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace segsweep {

struct NeighborList::Grid {
  std::array<double, 3> origin{};
  std::array<int, 3> count{};
  double cell = 0;
  double side = 0;         // periodic side in x and y, or 0
  double grain_radius_max = 0;

  bool periodic(int axis) const { return side > 0 && axis < 2; }
  // Clamping keeps far-flung particles in the border cells: the map stays
  // monotone and non-expanding, so neighbours stay within one cell index.
  int index(int axis, double coordinate) const {
    const int k = int(std::floor((coordinate - origin[axis]) / cell));
    return std::clamp(k, 0, count[axis] - 1);
  }
  int flat(int ix, int iy, int iz) const { return (iz * count[1] + iy) * count[0] + ix; }
  double minimum_image(int axis, double d) const {
    return periodic(axis) ? d - side * std::floor(d / side + 0.5) : d;
  }
};

void NeighborList::build(const Particles& p, const Vec3Array& r) {
  const int n = int(p.size());
  const int grains = int(p.grain_count);

  Grid grid;
  grid.side = side_;
  grid.grain_radius_max = grains ? *std::max_element(p.radius.begin(), p.radius.begin() + grains) : 0;
  grid.cell = 2 * grid.grain_radius_max + skin_;
  const std::array<const std::vector<double>*, 3> axes{&r.x, &r.y, &r.z};
  long cells_so_far = 1;
  for (int a = 0; a < 3; ++a) {
    if (grid.periodic(a)) {
      grid.count[a] = int(std::floor(side_ / grid.cell));
      // Fewer than three cells would visit one neighbour cell twice.
      if (grid.count[a] < 3)
        throw std::invalid_argument("periodic side " + std::to_string(side_) +
                                    " m must be at least three neighbour cells (" +
                                    std::to_string(3 * grid.cell) + " m)");
      grid.origin[a] = -0.5 * side_;
    } else {
      const auto [lo, hi] = grains ? std::minmax_element(axes[a]->begin(), axes[a]->begin() + grains)
                                   : std::minmax_element(axes[a]->begin(), axes[a]->end());
      grid.origin[a] = n ? *lo : 0;
      const double extent = n ? *hi - *lo : 0;
      // Bound the grid's memory when a few grains fly far from the bed.
      const long budget = std::max<long>(1, (16L * n + 1000) / cells_so_far);
      grid.count[a] = int(std::min<long>(std::min<long>(long(extent / grid.cell) + 1, 1024), budget));
    }
    cells_so_far *= grid.count[a];
  }
  if (grid.side > 0) grid.cell = std::max(grid.cell, side_ / grid.count[0]);

  // Small grains into cells by counting sort: within a cell, index order.
  const int cells = grid.count[0] * grid.count[1] * grid.count[2];
  cell_start_.assign(cells + 1, 0);
  cell_of_.resize(grains);
  for (int i = 0; i < grains; ++i) {
    cell_of_[i] = grid.flat(grid.index(0, r.x[i]), grid.index(1, r.y[i]), grid.index(2, r.z[i]));
    ++cell_start_[cell_of_[i] + 1];
  }
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  cell_items_.resize(grains);
  {
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int i = 0; i < grains; ++i) cell_items_[fill[cell_of_[i]]++] = i;
  }

  scan_intruders(p, r, grid);
  offsets_.assign(n + 1, 0);
  scan_grains<false>(p, r, grid);
  for (int k = grains; k < n; ++k) offsets_[k + 1] = int(intruder_partners_[k - grains].size());
  std::partial_sum(offsets_.begin(), offsets_.end(), offsets_.begin());
  neighbors_.resize(offsets_[n]);
  scan_grains<true>(p, r, grid);
  for (int k = grains; k < n; ++k)
    std::copy(intruder_partners_[k - grains].begin(), intruder_partners_[k - grains].end(),
              neighbors_.begin() + offsets_[k]);

  reference_ = r;
  ++builds_;
}

// Small grains scan the 27 cells around their own. The first pass counts, the
// second fills the lists in place: no shared buffers, any thread count.
template <bool Fill>
void NeighborList::scan_grains(const Particles& p, const Vec3Array& r, const Grid& grid) {
  const int grains = int(p.grain_count);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < grains; ++i) {
    const int ix = grid.index(0, r.x[i]), iy = grid.index(1, r.y[i]), iz = grid.index(2, r.z[i]);
    int count = 0;
    int* out = Fill ? neighbors_.data() + offsets_[i] : nullptr;
    for (int dz = -1; dz <= 1; ++dz) {
      const int cz = iz + dz;
      if (cz < 0 || cz >= grid.count[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        int cy = iy + dy;
        if (grid.periodic(1)) cy = (cy + grid.count[1]) % grid.count[1];
        else if (cy < 0 || cy >= grid.count[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          int cx = ix + dx;
          if (grid.periodic(0)) cx = (cx + grid.count[0]) % grid.count[0];
          else if (cx < 0 || cx >= grid.count[0]) continue;
          const int c = grid.flat(cx, cy, cz);
          for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
            const int j = cell_items_[k];
            if (j == i) continue;
            const double dxj = grid.minimum_image(0, r.x[i] - r.x[j]);
            const double dyj = grid.minimum_image(1, r.y[i] - r.y[j]);
            const double dzj = r.z[i] - r.z[j];
            const double reach = p.radius[i] + p.radius[j] + skin_;
            if (dxj * dxj + dyj * dyj + dzj * dzj < reach * reach) {
              if constexpr (Fill) out[count] = j;
              ++count;
            }
          }
        }
      }
    }
    for (int k = grain_intruder_offsets_[i]; k < grain_intruder_offsets_[i + 1]; ++k) {
      if constexpr (Fill) out[count] = grain_intruders_[k];
      ++count;
    }
    if constexpr (Fill) std::sort(out, out + count);
    else offsets_[i + 1] = count;
  }
}

// Each intruder scans the cells within its reach; pairs of intruders are few
// and checked directly.
void NeighborList::scan_intruders(const Particles& p, const Vec3Array& r, const Grid& grid) {
  const int n = int(p.size());
  const int grains = int(p.grain_count);
  intruder_partners_.assign(n - grains, {});
  std::vector<std::pair<int, int>> grain_intruder_pairs;
  for (int big = grains; big < n; ++big) {
    std::vector<int>& partners = intruder_partners_[big - grains];
    const double reach = p.radius[big] + grid.grain_radius_max + skin_;
    const std::array<double, 3> centre{r.x[big], r.y[big], r.z[big]};
    std::array<std::vector<int>, 3> ranges;
    for (int a = 0; a < 3; ++a) {
      const int cells = grid.count[a];
      if (grid.periodic(a)) {
        const int span = int(std::ceil(reach / grid.cell));
        const int home = grid.index(a, centre[a]);
        if (2 * span + 1 >= cells) {
          for (int c = 0; c < cells; ++c) ranges[a].push_back(c);
        } else {
          for (int d = -span; d <= span; ++d) ranges[a].push_back(((home + d) % cells + cells) % cells);
        }
      } else {
        for (int c = grid.index(a, centre[a] - reach); c <= grid.index(a, centre[a] + reach); ++c)
          ranges[a].push_back(c);
      }
    }
    for (int cz : ranges[2])
      for (int cy : ranges[1])
        for (int cx : ranges[0]) {
          const int c = grid.flat(cx, cy, cz);
          for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
            const int j = cell_items_[k];
            const double dx = grid.minimum_image(0, r.x[big] - r.x[j]);
            const double dy = grid.minimum_image(1, r.y[big] - r.y[j]);
            const double dz = r.z[big] - r.z[j];
            const double cut = p.radius[big] + p.radius[j] + skin_;
            if (dx * dx + dy * dy + dz * dz < cut * cut) {
              partners.push_back(j);
              grain_intruder_pairs.emplace_back(j, big);
            }
          }
        }
    for (int other = grains; other < n; ++other) {
      if (other == big) continue;
      const double dx = grid.minimum_image(0, r.x[big] - r.x[other]);
      const double dy = grid.minimum_image(1, r.y[big] - r.y[other]);
      const double dz = r.z[big] - r.z[other];
      const double cut = p.radius[big] + p.radius[other] + skin_;
      if (dx * dx + dy * dy + dz * dz < cut * cut) partners.push_back(other);
    }
    std::sort(partners.begin(), partners.end());
  }
  std::sort(grain_intruder_pairs.begin(), grain_intruder_pairs.end());
  grain_intruder_offsets_.assign(grains + 1, 0);
  grain_intruders_.clear();
  for (const auto& [grain, big] : grain_intruder_pairs) {
    ++grain_intruder_offsets_[grain + 1];
    grain_intruders_.push_back(big);
  }
  std::partial_sum(grain_intruder_offsets_.begin(), grain_intruder_offsets_.end(),
                   grain_intruder_offsets_.begin());
}

}  // namespace segsweep
