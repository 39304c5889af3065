#include "NeighborList.h"

#include "EntryRows.h"
#include "FlushDenormals.h"
#include "Lanes.h"
#include "PeriodicImage.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <string>

namespace segsweep {

struct NeighborList::Grid {
  std::array<double, 3> origin{};
  std::array<int, 3> count{};
  double cell = 0, inv_cell = 0;
  double side = 0;  // periodic side in x and y, or 0
  double reach_max = 0;  // of the grains, R + s/2

  bool periodic(int axis) const { return side > 0 && axis < 2; }
  // Clamping keeps far-flung particles in the border cells: the map stays
  // monotone and non-expanding, so neighbours stay within one cell index.
  // Clamped before conversion, truncation is the floor; min before max sends
  // a NaN to cell 0, so that a blown-up state reaches the health check
  // instead of an index out of range.
  int index(int axis, double coordinate) const {
    return int(std::max(0.0, std::min((coordinate - origin[axis]) * inv_cell, double(count[axis] - 1))));
  }
  int flat(int ix, int iy, int iz) const { return (iz * count[1] + iy) * count[0] + ix; }
  double minimum_image(int axis, double d) const {
    return periodic(axis) ? segsweep::minimum_image(d, side) : d;
  }
  // Cells within `reach` of `centre` along an axis, each once.
  std::vector<int> span(int axis, double centre, double reach) const {
    std::vector<int> cells;
    if (periodic(axis)) {
      const int half = int(std::ceil(reach / cell));
      if (2 * half + 1 >= count[axis]) {
        for (int c = 0; c < count[axis]; ++c) cells.push_back(c);
      } else {
        const int home = index(axis, centre);
        for (int d = -half; d <= half; ++d) cells.push_back(((home + d) % count[axis] + count[axis]) % count[axis]);
      }
    } else {
      for (int c = index(axis, centre - reach); c <= index(axis, centre + reach); ++c) cells.push_back(c);
    }
    return cells;
  }
  // The grains of the forward half shell of cell (hx, hy, hz), as runs
  // [from, to) of grains in cell order: cells next to each other along x are
  // stored next to each other, so its 13 cells make five runs (one more
  // where a periodic row wraps), and adjacent runs merge. Returns the count.
  int forward_runs(const std::vector<int>& cell_start, int hx, int hy, int hz, int (&from)[10], int (&to)[10]) const {
    const int nx = count[0], ny = count[1], nz = count[2];
    int runs = 0;
    auto add_run = [&](int x0, int x1, int cy, int cz) {
      const int first = cell_start[flat(x0, cy, cz)], last = cell_start[flat(x1, cy, cz) + 1];
      if (runs > 0 && to[runs - 1] == first) to[runs - 1] = last;
      else from[runs] = first, to[runs] = last, ++runs;
    };
    auto add_row = [&](int x0, int x1, int cy, int cz) {
      if (cz >= nz) return;
      if (periodic(1)) cy = (cy + ny) % ny;
      else if (cy < 0 || cy >= ny) return;
      if (periodic(0)) {
        if (x0 < 0) add_run(x0 + nx, nx - 1, cy, cz), x0 = 0;
        if (x1 >= nx) add_run(0, x1 - nx, cy, cz), x1 = nx - 1;
      } else {
        x0 = std::max(x0, 0), x1 = std::min(x1, nx - 1);
      }
      if (x0 <= x1) add_run(x0, x1, cy, cz);
    };
    add_row(hx + 1, hx + 1, hy, hz);
    add_row(hx - 1, hx + 1, hy + 1, hz);
    for (int dy = -1; dy <= 1; ++dy) add_row(hx - 1, hx + 1, hy + dy, hz + 1);
    return runs;
  }
};

namespace {

// Of the fixed point velocities are summed in, in 1/s: a mean far finer than
// the speeds ranked.
constexpr double velocity_unit = 1 << 20;

// The largest of x[0..n), 0 if n is 0 (radii and reaches are positive), in
// SIMD lanes: max_element's branch per element, which no predictor guesses on
// grains in random order, took 5.8 k cycle-counter ticks of each build on
// 1000 grains (median).
double largest(const double* __restrict x, int n) {
  if (n == 0) return 0;
  double most = x[0];
#pragma omp simd reduction(max : most)
  for (int i = 1; i < n; ++i) most = std::max(most, x[i]);
  return most;
}

#if SEGSWEEP_LANES
// minimum_image (PeriodicImage.h), in lanes.
SEGSWEEP_LANES_TARGET inline __m512d nearest_image(__m512d d, double side) {
  const __m512d one = _mm512_set1_pd(1.0), length = _mm512_set1_pd(side);
  const __m512d above = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(d, _mm512_set1_pd(0.5 * side), _CMP_GT_OQ), one);
  const __m512d below = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(d, _mm512_set1_pd(-(0.5 * side)), _CMP_LT_OQ), one);
  return _mm512_add_pd(_mm512_sub_pd(d, _mm512_mul_pd(length, above)), _mm512_mul_pd(length, below));
}

// Of candidates from..to (coordinates, reaches and grains in cell order),
// those within reach of the home grain's (hx, hy, hz, hr), appended to `out`
// in order; `out` has room for 8 more than the candidates.
SEGSWEEP_LANES_TARGET inline int close_in_range(const double* x, const double* y, const double* z, const double* reach,
                                                const int* items, int from, int to, __m512d hx, __m512d hy,
                                                __m512d hz, __m512d hr, double side, int* out) {
  int count = 0;
  for (int m = from; m < to; m += 8) {
    const int left = to - m;
    const __mmask8 valid = left >= 8 ? __mmask8(0xFF) : __mmask8((1u << left) - 1);
    __m512d dx = _mm512_sub_pd(hx, _mm512_maskz_loadu_pd(valid, x + m));
    __m512d dy = _mm512_sub_pd(hy, _mm512_maskz_loadu_pd(valid, y + m));
    if (side > 0) dx = nearest_image(dx, side), dy = nearest_image(dy, side);
    const __m512d dz = _mm512_sub_pd(hz, _mm512_maskz_loadu_pd(valid, z + m));
    const __m512d cut = _mm512_add_pd(hr, _mm512_maskz_loadu_pd(valid, reach + m));
    const __m512d d2 =
        _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __mmask8 close = _mm512_mask_cmp_pd_mask(valid, d2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
    const __m256i ids = _mm256_maskz_loadu_epi32(valid, items + m);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + count), _mm256_maskz_compress_epi32(close, ids));
    count += __builtin_popcount(close);
  }
  return count;
}

// Home grain k's partners among its own cell's later grains (to tail_end)
// and in the runs from first_run on, as scan_block's scalar test finds them,
// eight candidates at a time (Lanes.h): a build's scan on the paper's bed
// took 108 k cycle-counter ticks against 162 k (medians). One call a grain:
// a call a run took 121 k, a call a home cell 112 k.
SEGSWEEP_LANES_TARGET int close_in_lanes(const double* x, const double* y, const double* z, const double* reach,
                                         const int* items, int k, int tail_end, const int* run_from,
                                         const int* run_to, int first_run, int runs, double side, int* out) {
  const __m512d hx = _mm512_set1_pd(x[k]), hy = _mm512_set1_pd(y[k]), hz = _mm512_set1_pd(z[k]);
  const __m512d hr = _mm512_set1_pd(reach[k]);
  int count = close_in_range(x, y, z, reach, items, k + 1, tail_end, hx, hy, hz, hr, side, out);
  for (int r = first_run; r < runs; ++r)
    count += close_in_range(x, y, z, reach, items, run_from[r], run_to[r], hx, hy, hz, hr, side, out + count);
  return count;
}
#endif

}  // namespace

void NeighborList::add_velocities(const Vec3Array& v, int begin, int end, VelocitySum& sum) {
  // Bounded, so that a million grains cannot overflow, and a NaN adds
  // nothing (the health check sees it).
  constexpr double bound = 1e4;
  auto fixed = [](double c) { return std::abs(c) <= bound ? std::llround(c * velocity_unit) : 0LL; };
  for (int i = begin; i < end; ++i) sum[0] += fixed(v.x[i]), sum[1] += fixed(v.y[i]), sum[2] += fixed(v.z[i]);
}

std::array<double, 3> NeighborList::mean_velocity(const VelocitySum& sum, int grains) {
  const double scale = 1 / velocity_unit / grains;
  return {double(sum[0]) * scale, double(sum[1]) * scale, double(sum[2]) * scale};
}

void NeighborList::relative_speeds2(const Vec3Array& v, int begin, int end, const std::array<double, 3>& mean,
                                    double* speed2) {
  for (int i = begin; i < end; ++i)
    speed2[i - begin] = (v.x[i] - mean[0]) * (v.x[i] - mean[0]) + (v.y[i] - mean[1]) * (v.y[i] - mean[1]) +
                        (v.z[i] - mean[2]) * (v.z[i] - mean[2]);
}

double NeighborList::next_after_fastest(std::vector<double>& speeds2, int grains) {
  if (ranked(grains) == 1) return std::numeric_limits<double>::infinity();
  const auto next = speeds2.begin() + (ranked(grains) - 1);
  std::nth_element(speeds2.begin(), next, speeds2.end(), std::greater<>());
  return *next;
}

double NeighborList::skin_of(double speed2, double next2, double radius, double radius_max) const {
  if (!(speed2 > next2)) return skin_;
  const double room = skin_ + 2 * (radius_max - radius);
  double s = next2 > 0 ? std::min(room, skin_ * std::sqrt(speed2 / next2)) : room;
  // Not one rounding beyond the largest grain's reach: the cells, and a
  // periodic box's count of them, stay exactly those of the base skin.
  while (reach(radius, s) > reach(radius_max, skin_)) s = std::nextafter(s, 0.0);
  return s;
}

double NeighborList::largest_grain_radius(const Particles& p) {
  return largest(p.radius.data(), int(p.grain_count));
}

AlignedArray<double> NeighborList::skins_for(const Particles& p) const {
  const int grains = int(p.grain_count);
  AlignedArray<double> skins = base_skins(p.size());
  if (grains == 0) return skins;
  VelocitySum sum{};
  add_velocities(p.velocity, 0, grains, sum);
  std::vector<double> speed2(grains);
  relative_speeds2(p.velocity, 0, grains, mean_velocity(sum, grains), speed2.data());
  std::vector<double> reordered = speed2;
  const double next2 = next_after_fastest(reordered, grains);
  const double radius_max = largest_grain_radius(p);
  for (int i = 0; i < grains; ++i) skins[i] = skin_of(speed2[i], next2, p.radius[i], radius_max);
  return skins;
}

void NeighborList::build(const Particles& p, const Vec3Array& r, AlignedArray<double> skins) {
  make_lists(p, r, std::move(skins));
  ++builds_;
}

void NeighborList::adopt(const Vec3Array& r, AlignedArray<double> skins, std::vector<int> neighbor_offsets,
                         std::vector<int> neighbors) {
  const int n = int(neighbor_offsets.size()) - 1;
  reference_ = r;
  skins_ = std::move(skins);
  neighbor_offsets_ = std::move(neighbor_offsets), neighbors_ = std::move(neighbors);
  offsets_.assign(n + 1, 0);
  partners_.clear();
  for (int i = 0; i < n; ++i) {
    for (int e = neighbor_offsets_[i]; e < neighbor_offsets_[i + 1]; ++e)
      if (neighbors_[e] > i) partners_.push_back(neighbors_[e]);
    offsets_[i + 1] = int(partners_.size());
  }
}

void NeighborList::make_lists(const Particles& p, const Vec3Array& r, AlignedArray<double> skins) {
  const int n = int(p.size());
  const int grains = int(p.grain_count);
  if (skins.size() != p.size())
    throw std::invalid_argument("neighbour lists need a skin for each of the " + std::to_string(n) + " particles, got " +
                                std::to_string(skins.size()));
  skins_ = std::move(skins);
  reach_.resize(n);
  for (int i = 0; i < n; ++i) {
    const double s = skins_[i];
    // skins_for() gives none below the base skin: such a skin comes from no build.
    if (!(s >= skin_) || !std::isfinite(s))
      throw std::invalid_argument("particle " + std::to_string(i) + "'s neighbour skin " + std::to_string(s) +
                                  " m is not a finite skin of at least the base skin, " + std::to_string(skin_) + " m");
    reach_[i] = reach(p.radius[i], s);
  }

  Grid grid;
  grid.side = side_;
  grid.reach_max = largest(reach_.data(), grains);
  grid.cell = 2 * grid.reach_max;
  if (side_ > 0) {
    const int across = int(std::floor(side_ / grid.cell));
    // Fewer than three cells would visit one neighbour cell twice.
    if (across < 3)
      throw std::invalid_argument("periodic side " + std::to_string(side_) +
                                  " m must span at least three neighbour cells (" +
                                  std::to_string(3 * grid.cell) + " m)");
    grid.cell = side_ / across;
  }
  grid.inv_cell = 1 / grid.cell;
  const std::array<const AlignedArray<double>*, 3> axes{&r.x, &r.y, &r.z};
  long cells_so_far = 1;
  for (int a = 0; a < 3; ++a) {
    if (grid.periodic(a)) {
      grid.count[a] = int(std::lround(side_ / grid.cell));
      grid.origin[a] = -0.5 * side_;
    } else {
      // Without minmax_element's branch a grain, which no predictor guesses.
      const double* x = axes[a]->data();
      double lo = n ? x[0] : 0, hi = lo;
      for (int i = 0, end = grains ? grains : n; i < end; ++i) lo = std::min(lo, x[i]), hi = std::max(hi, x[i]);
      grid.origin[a] = lo;
      const double extent = hi - lo;
      // Bound the grid's memory when a few grains fly far from the bed.
      const long budget = std::max<long>(1, (16L * n + 1000) / cells_so_far);
      grid.count[a] = int(std::min<long>({long(extent / grid.cell) + 1, 1024L, budget}));
    }
    cells_so_far *= grid.count[a];
  }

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
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (int i = 0; i < grains; ++i) cell_items_[fill_[cell_of_[i]]++] = i;

  scan_intruders(p, r, grid);
  scan_grains(p, r, grid);
  std::copy(intruder_partners_.begin(), intruder_partners_.end(), partners_.begin() + offsets_[grains]);
  index_neighbors(n);

  reference_ = r;
}

// Small grains scan their own cell for partners of higher index and the 13
// cells of the forward half shell for all partners, so each pair is found once,
// by its owner. Cells are visited in order, reading the grains' coordinates
// copied in cell order, so that neighbouring cells are read contiguously;
// threads take contiguous runs of cells. A grain's partners stay in the order
// found, which the grid alone sets, and index_neighbors() orders each
// particle's neighbours by index: the lists do not depend on the thread
// count. Sorting each grain's partners too cost a domain's build on the
// paper's bed 3 k cycle-counter ticks (median; 10 k on average), for an
// order nothing reads.
void NeighborList::scan_grains(const Particles& p, const Vec3Array& r, const Grid& grid) {
  const int grains = int(p.grain_count);
  const int n = int(p.size());
  sorted_.resize(grains);
  sorted_reach_.resize(grains);
  for (int k = 0; k < grains; ++k) {
    const int i = cell_items_[k];
    sorted_.x[k] = r.x[i], sorted_.y[k] = r.y[i], sorted_.z[k] = r.z[i], sorted_reach_[k] = reach_[i];
  }
  offsets_.assign(n + 1, 0);
  found_count_.resize(grains);
  // A domain's own build (ThreadDomain) runs on its one thread.
  if (omp_in_parallel()) {
    block_partners_.resize(1);
    scan_block(grid, 0, 1);
  } else {
#pragma omp parallel
    {
      const FlushDenormals flush;
#pragma omp single
      block_partners_.resize(omp_get_num_threads());
      scan_block(grid, omp_get_thread_num(), omp_get_num_threads());
    }
  }
  // Placed by one thread: rows go in index order and cells hold grains of
  // any index, so threads placing their own blocks' rows would write the
  // same cache lines, each write a round trip between cores.
  for (int k = 0; k < grains; ++k) offsets_[cell_items_[k] + 1] = found_count_[k];
  for (int k = grains; k < n; ++k) offsets_[k + 1] = intruder_offsets_[k - grains + 1] - intruder_offsets_[k - grains];
  std::partial_sum(offsets_.begin(), offsets_.end(), offsets_.begin());
  partners_.resize(offsets_[n]);
  int k = 0;
  for (const Found& block : block_partners_) {
    const int* next = block.partners.data();
    for (; k < block.end; ++k)  // rows of one or two: a loop, not a call to memmove
      for (int e = offsets_[cell_items_[k]], end = e + found_count_[k]; e < end; ++e) partners_[e] = *next++;
  }
}

// Thread t's contiguous run of cells, its partners into block_partners_[t].
void NeighborList::scan_block(const Grid& grid, int t, int threads) {
  const int grains = int(cell_items_.size());
  const int cells = int(cell_start_.size()) - 1;
  // found[0..used) holds the block's partners so far; found only grows, so
  // that no build fills it with zeros first.
  std::vector<int>& found = block_partners_[t].partners;
  std::size_t used = 0;
  auto first_cell = [&](int thread) {
    const int grain = int(std::int64_t(grains) * thread / threads);
    return int(std::lower_bound(cell_start_.begin(), cell_start_.end() - 1, grain) - cell_start_.begin());
  };
  const int cell_begin = first_cell(t), cell_end = t + 1 == threads ? cells : first_cell(t + 1);
  block_partners_[t].end = cell_start_[cell_end];
  const double *x = sorted_.x.data(), *y = sorted_.y.data(), *z = sorted_.z.data();
  const double* reach = sorted_reach_.data();
  const int nx = grid.count[0], ny = grid.count[1];
  int hx = cell_begin % nx, hy = cell_begin / nx % ny, hz = cell_begin / (nx * ny);
  auto next_cell = [&] {
    if (++hx < nx) return;
    hx = 0;
    if (++hy < ny) return;
    hy = 0, ++hz;
  };
  for (int cell = cell_begin; cell < cell_end; ++cell, next_cell()) {
    if (cell_start_[cell] == cell_start_[cell + 1]) continue;
    int run_from[10], run_to[10];
    const int runs = grid.forward_runs(cell_start_, hx, hy, hz, run_from, run_to);
    const int own_end = cell_start_[cell + 1];
    const bool merged = runs > 0 && run_from[0] == own_end;  // own cell and its +x neighbour
    const int tail_end = merged ? run_to[0] : own_end;
    int candidates = tail_end - cell_start_[cell];
    for (int r = merged; r < runs; ++r) candidates += run_to[r] - run_from[r];
    for (int k = cell_start_[cell]; k < own_end; ++k) {
      const int i = cell_items_[k];
      const int* intruders = grain_intruders_.data() + grain_intruder_offsets_[i];
      const int intruder_count = grain_intruder_offsets_[i + 1] - grain_intruder_offsets_[i];
      // Room for every candidate, so that the distance test stores without
      // a branch (whose outcome no predictor could guess), and for a store
      // of eight lanes past the last.
      const std::size_t room = used + candidates + intruder_count + 8;
      if (found.size() < room) found.resize(2 * room);
      int* out = found.data() + used;
      int count = 0;
      auto scan = [&](int from, int to) {
        for (int m = from; m < to; ++m) {
          const double dx = grid.minimum_image(0, x[k] - x[m]);
          const double dy = grid.minimum_image(1, y[k] - y[m]);
          const double dz = z[k] - z[m];
          const double cut = reach[k] + reach[m];
          out[count] = cell_items_[m];
          count += dx * dx + dy * dy + dz * dz < cut * cut;
        }
      };
#if SEGSWEEP_LANES
      if (lanes::on) {
        count = close_in_lanes(x, y, z, reach, cell_items_.data(), k, tail_end, run_from, run_to, merged, runs,
                               grid.side, out);
      } else
#endif
      {
        scan(k + 1, tail_end);  // own cell: higher indices only
        for (int r = merged; r < runs; ++r) scan(run_from[r], run_to[r]);
      }
      count = int(std::copy(intruders, intruders + intruder_count, out + count) - out);
      used += count;
      found_count_[k] = count;
    }
  }
}

// Each intruder scans the cells within its reach; pairs of intruders are few
// and checked directly.
void NeighborList::scan_intruders(const Particles& p, const Vec3Array& r, const Grid& grid) {
  const int n = int(p.size());
  const int grains = int(p.grain_count);
  auto close = [&](int i, int j) {
    const double dx = grid.minimum_image(0, r.x[i] - r.x[j]);
    const double dy = grid.minimum_image(1, r.y[i] - r.y[j]);
    const double dz = r.z[i] - r.z[j];
    const double cut = reach_[i] + reach_[j];
    return dx * dx + dy * dy + dz * dz < cut * cut;
  };
  std::vector<std::pair<int, int>> grain_intruder_pairs;
  intruder_offsets_.assign(n - grains + 1, 0);
  intruder_partners_.clear();
  for (int big = grains; big < n; ++big) {
    const double far = reach_[big] + grid.reach_max;
    const std::vector<int> xs = grid.span(0, r.x[big], far), ys = grid.span(1, r.y[big], far),
                           zs = grid.span(2, r.z[big], far);
    for (int cz : zs)
      for (int cy : ys)
        for (int cx : xs) {
          const int c = grid.flat(cx, cy, cz);
          for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k)
            if (close(big, cell_items_[k])) grain_intruder_pairs.emplace_back(cell_items_[k], big);
        }
    for (int other = big + 1; other < n; ++other)
      if (close(big, other)) intruder_partners_.push_back(other);
    intruder_offsets_[big - grains + 1] = int(intruder_partners_.size());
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

// In SIMD lanes: min and max are exact, so any grouping gives the same result
// (up to the sign of a zero, which no comparison sees).
SEGSWEEP_HOT_LOOP Displacement displacement(const Vec3Array& r, const Vec3Array& reference,
                                            const AlignedArray<double>& half_skin, int begin, int end,
                                            const std::array<double, 3>& centre, const Displacement& before) {
  const double *__restrict x = r.x.data(), *__restrict y = r.y.data(), *__restrict z = r.z.data();
  const double *__restrict x0 = reference.x.data(), *__restrict y0 = reference.y.data(),
                           *__restrict z0 = reference.z.data();
  const double* __restrict h = half_skin.data();
  const double cx = centre[0], cy = centre[1], cz = centre[2];
  double beyond = before.beyond, low_x = before.low[0], low_y = before.low[1], low_z = before.low[2];
  double high_x = before.high[0], high_y = before.high[1], high_z = before.high[2];
#pragma omp simd reduction(max : beyond, low_x, low_y, low_z) reduction(min : high_x, high_y, high_z)
  for (int i = begin; i < end; ++i) {
    const double dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i], s = h[i];
    const double ex = dx - cx, ey = dy - cy, ez = dz - cz;
    beyond = std::max(beyond, ex * ex + ey * ey + ez * ez - s * s);
    low_x = std::max(low_x, dx - s), low_y = std::max(low_y, dy - s), low_z = std::max(low_z, dz - s);
    high_x = std::min(high_x, dx + s), high_y = std::min(high_y, dy + s), high_z = std::min(high_z, dz + s);
  }
  Displacement d;
  d.beyond = beyond;
  d.low[0] = low_x, d.low[1] = low_y, d.low[2] = low_z;
  d.high[0] = high_x, d.high[1] = high_y, d.high[2] = high_z;
  return d;
}

// Each particle's neighbours in ascending index, by two counting sorts over
// every pair seen from both sides: by column, then by row (columns come in
// order, so each row receives its neighbours ascending). Flat loops over
// pairs, none per particle: a particle has one or two neighbours in a shaken
// bed, and a loop of one or two turns costs a mispredicted exit.
void NeighborList::index_neighbors(int n) {
  const int pairs = int(partners_.size());
  entry_rows(offsets_.data(), n, entry_owner_);  // the owner of each half-list entry

  neighbor_offsets_.assign(n + 1, 0);
  for (int e = 0; e < pairs; ++e) ++neighbor_offsets_[entry_owner_[e] + 1], ++neighbor_offsets_[partners_[e] + 1];
  std::partial_sum(neighbor_offsets_.begin(), neighbor_offsets_.end(), neighbor_offsets_.begin());
  // Rows and columns are symmetric: column c holds as many entries as row c.
  // Each entry keeps its column, which its position would give only by a loop
  // per column.
  by_column_row_.resize(2 * pairs), by_column_col_.resize(2 * pairs);
  fill_.assign(neighbor_offsets_.begin(), neighbor_offsets_.end() - 1);
  for (int e = 0; e < pairs; ++e) {
    const int i = entry_owner_[e], j = partners_[e];
    int k = fill_[j]++;
    by_column_row_[k] = i, by_column_col_[k] = j;
    k = fill_[i]++;
    by_column_row_[k] = j, by_column_col_[k] = i;
  }
  neighbors_.resize(2 * pairs);
  fill_.assign(neighbor_offsets_.begin(), neighbor_offsets_.end() - 1);
  for (int k = 0; k < 2 * pairs; ++k) neighbors_[fill_[by_column_row_[k]]++] = by_column_col_[k];
}

}  // namespace segsweep
