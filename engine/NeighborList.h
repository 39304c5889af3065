#pragma once
// Verlet neighbour lists from a cell grid sized by the small grains only.
// Intruders, however large, stay out of the grid: each one scans the cells its
// reach covers, so the cells (and the cost per step) do not grow with R_big.
//
// Pairs are listed once, under their owner, in the order the build found
// them (the half lists, for whatever visits each pair once). Each particle's
// neighbours are listed too, in ascending index, the order its force sums
// them: a thread computes the forces on its own particles alone, without
// atomics, and the sum does not depend on the thread count, on which particle
// of a pair owns it, on the skin or on when the lists were built.

#include <algorithm>
#include <array>
#include <limits>
#include <vector>

#include "HotLoop.h"
#include "Particles.h"

namespace segsweep {

// How far particles have moved since the lists were built, as far as the lists
// care. The lists hold while one common displacement c (the bed's motion as
// one body) is within half its skin of every particle's displacement d_i:
// `beyond` is the largest |d_i − c|² − (s_i/2)² for the c the caller gave,
// and `low`, `high` bound the c of the next step, the box where every
// particle's [d_i − s_i/2, d_i + s_i/2] meets, along each axis. All combine
// exactly (max and min), so any split into blocks gives the same result.
struct Displacement {
  static constexpr double inf = std::numeric_limits<double>::infinity();
  double beyond = -inf;  // about the centre the caller gave: for blocks to combine, the same
  double low[3] = {-inf, -inf, -inf}, high[3] = {inf, inf, inf};

  void include(const Displacement& other) {
    beyond = std::max(beyond, other.beyond);
    for (int a = 0; a < 3; ++a) low[a] = std::max(low[a], other.low[a]), high[a] = std::min(high[a], other.high[a]);
  }
  // The middle of the box where the particles' ranges meet: the next step's
  // centre, as near as one knows. The displacements' own bounding box
  // weighed every particle alike, though a fast grain's wide skin lets it
  // stray farther: with its middle, builds came every 85.1 steps on the
  // 1000-grain bench instead of 92.2, every 63.9 on 20 000 grains instead
  // of 70.2, and a bed flying as one body past a fast grain rebuilt three
  // times as often (NeighborLists.FastGrainTakesAWiderSkin). Where no c
  // fits every range, the middle still fits them best (the lists are
  // rebuilt at the next step).
  std::array<double, 3> middle() const {
    std::array<double, 3> c{};
    if (low[0] > -inf)
      for (int a = 0; a < 3; ++a) c[a] = 0.5 * (low[a] + high[a]);
    return c;
  }
};

// How far particles begin..end of `r` have moved from `reference`, about
// `centre`, combined with `before` (that of other particles, about the same
// centre); `half_skin` holds each particle's s/2.
Displacement displacement(const Vec3Array& r, const Vec3Array& reference, const AlignedArray<double>& half_skin,
                          int begin, int end, const std::array<double, 3>& centre, const Displacement& before = {});

class NeighborList {
 public:
  // periodic_side > 0 makes x and y periodic on [−side/2, side/2); `skin` is
  // the base skin, every particle's at least.
  NeighborList(double skin, double periodic_side) : skin_(skin), side_(periodic_side) {}

  // Builds the lists for the particles placed at `at` (their positions, or the
  // reference positions of a checkpoint, which reproduces the list exactly),
  // each with its own skin: a pair is listed within R_i + R_j + (s_i + s_j)/2.
  void build(const Particles& particles, const Vec3Array& at, AlignedArray<double> skins);
  // The lists threads built in their domains at `at` with `skins`, for the
  // whole bed (the same lists as build() at `at`), each particle's
  // neighbours in ascending index as neighbors() holds them; the half lists
  // then list each pair under its lower index. Counted already, by
  // note_build() as the domains built them.
  void adopt(const Vec3Array& at, AlignedArray<double> skins, std::vector<int> neighbor_offsets,
             std::vector<int> neighbors);
  void note_build() { ++builds_; }
  // Skins for a build at the particles' present state. A build is due when
  // the fastest particles have crossed half their skin, and in a shaken bed
  // a few grains thrown from the surface are far faster than the rest (the
  // more grains, the faster the fastest). So the tenth of the grains fastest
  // relative to the bed's mean velocity take skins in proportion to their
  // speed, each lasting as long as the base skin of the next fastest grain,
  // but reaching no farther than the largest grain with the base skin
  // (s + 2 (R_max − R) at most), so that the cells stay the same. On a shaken
  // bed of a thousand grains this takes 37 % to 50 % of the builds away and
  // adds 1 % to 2 % to the pairs. The others, and the intruders, keep the
  // base skin.
  AlignedArray<double> skins_for(const Particles& particles) const;
  // skins_for() in pieces, for grains split between threads. Velocities are
  // summed in fixed point, exactly, so that any split gives the same mean.
  using VelocitySum = std::array<long long, 3>;
  static void add_velocities(const Vec3Array& v, int begin, int end, VelocitySum& sum);
  static std::array<double, 3> mean_velocity(const VelocitySum& sum, int grains);
  // Squared speeds relative to `mean` of particles begin..end.
  static void relative_speeds2(const Vec3Array& v, int begin, int end, const std::array<double, 3>& mean,
                               double* speed2);
  // How many of `grains` grains rank among the fastest, and next after them:
  // the fastest tenth and one more.
  static int ranked(int grains) { return grains / 10 + 1; }
  // The squared speed of the grain next after the fastest tenth of `grains`
  // grains, from `speeds2` (reordered), which hold at least the ranked()
  // fastest of theirs; +∞ if they are too few to have a fastest tenth.
  static double next_after_fastest(std::vector<double>& speeds2, int grains);
  // The skin of a grain of radius `radius` with squared relative speed
  // `speed2`, the largest grain's radius being `radius_max`.
  double skin_of(double speed2, double next2, double radius, double radius_max) const;
  // How far a particle of radius `radius` and skin `skin` reaches: a pair is
  // listed within the sum of its two reaches. Whatever decides which
  // particles may be listed together (a domain's halo) tests this one.
  static double reach(double radius, double skin) { return radius + 0.5 * skin; }
  // The largest grain's radius; 0 without grains.
  static double largest_grain_radius(const Particles& particles);
  // Every particle's skin s: the base skin.
  AlignedArray<double> base_skins(std::size_t count) const { return AlignedArray<double>(count, skin_); }
  double base_skin() const { return skin_; }
  double periodic_side() const { return side_; }
  // The lists hold while no two particles i, j can have closed in by
  // (s_i + s_j)/2 since reference(): each |d_i − c| ≤ s_i/2 for one c (c = 0
  // just after a build, then near the bed's common motion, so that a bed
  // shaken or flying as one body keeps its lists).
  static bool holds(const Displacement& d) { return d.beyond <= 0; }

  std::size_t pair_count() const { return partners_.size(); }
  // Half lists: each pair once, under the particle a build found it from
  // (adopt(): its lower index); visit pairs in an order that matters
  // through neighbors() instead.
  const std::vector<int>& offsets() const { return offsets_; }
  const std::vector<int>& partners() const { return partners_; }
  const std::vector<int>& neighbor_offsets() const { return neighbor_offsets_; }
  const std::vector<int>& neighbors() const { return neighbors_; }
  // Positions and skins at the last build; part of the state, since they
  // decide the next rebuild.
  const Vec3Array& reference() const { return reference_; }
  const AlignedArray<double>& skins() const { return skins_; }
  long builds() const { return builds_; }

 private:
  struct Grid;
  void scan_intruders(const Particles& particles, const Vec3Array& at, const Grid& grid);
  void scan_grains(const Particles& particles, const Vec3Array& at, const Grid& grid);
  void scan_block(const Grid& grid, int thread, int threads);

  void index_neighbors(int particle_count);
  void make_lists(const Particles& particles, const Vec3Array& at, AlignedArray<double> skins);

  double skin_, side_;
  std::vector<int> offsets_, partners_, neighbor_offsets_, neighbors_;
  std::vector<int> entry_owner_, by_column_row_, by_column_col_, fill_;  // scratch of the build
  std::vector<int> cell_start_, cell_items_, cell_of_;
  Vec3Array sorted_;  // grain coordinates and reaches R + s/2 in cell order
  std::vector<double> sorted_reach_;
  // Per thread, reused across builds; a cache line each, or every push of
  // one thread would move the other's vector header between cores.
  struct alignas(64) Found {
    std::vector<int> partners;
    int end = 0;  // the block's grains end here in cell order
  };
  std::vector<Found> block_partners_;
  std::vector<int> found_count_;  // per grain in cell order, its partners
  // Intruder partners of each small grain, and of each intruder the intruders
  // of higher index (both CSR).
  std::vector<int> grain_intruder_offsets_, grain_intruders_;
  std::vector<int> intruder_offsets_, intruder_partners_;
  Vec3Array reference_;
  AlignedArray<double> skins_;
  std::vector<double> reach_;  // R + s/2 per particle: a pair is listed within the sum of its two
  long builds_ = 0;
};

}  // namespace segsweep
