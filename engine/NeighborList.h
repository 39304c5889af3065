#pragma once
// Verlet neighbour lists from a cell grid sized by the small grains only.
// Intruders, however large, stay out of the grid: each one scans the cells its
// reach covers, so the cells (and the cost per step) do not grow with R_big.
//
// Pairs are listed once, under their owner, in ascending partner order (the
// half lists, for whatever visits each pair once). Each particle's neighbours
// are listed too, in the order its force sums them: the partners it owns, then
// the owners it is partner of, each ascending. A thread then computes the
// forces on its own particles alone, in one fixed order whatever the thread
// count, without atomics.

#include <vector>

#include "Particles.h"

namespace segsweep {

class NeighborList {
 public:
  // periodic_side > 0 makes x and y periodic on [−side/2, side/2).
  NeighborList(double skin, double periodic_side) : skin_(skin), side_(periodic_side) {}

  // Builds the lists for the particles placed at `at` (their positions, or the
  // reference positions of a checkpoint, which reproduces the list exactly).
  void build(const Particles& particles, const Vec3Array& at);
  // The lists hold until some particle has moved half the skin from reference().
  double rebuild_displacement2() const { return 0.25 * skin_ * skin_; }

  std::size_t pair_count() const { return partners_.size(); }
  const std::vector<int>& offsets() const { return offsets_; }
  const std::vector<int>& partners() const { return partners_; }
  const std::vector<int>& neighbor_offsets() const { return neighbor_offsets_; }
  const std::vector<int>& neighbors() const { return neighbors_; }
  // Positions at the last build; part of the state, since they decide the next rebuild.
  const Vec3Array& reference() const { return reference_; }
  long builds() const { return builds_; }

 private:
  struct Grid;
  void scan_intruders(const Particles& particles, const Vec3Array& at, const Grid& grid);
  void scan_grains(const Particles& particles, const Vec3Array& at, const Grid& grid);

  void index_neighbors(int particle_count);

  double skin_, side_;
  std::vector<int> offsets_, partners_, neighbor_offsets_, neighbors_;
  std::vector<int> cell_start_, cell_items_, cell_of_;
  Vec3Array sorted_;  // grain coordinates and radii in cell order
  std::vector<double> sorted_radius_;
  std::vector<std::vector<int>> block_partners_;  // per thread, reused across builds
  // Intruder partners of each small grain, and of each intruder the intruders
  // of higher index (both CSR).
  std::vector<int> grain_intruder_offsets_, grain_intruders_;
  std::vector<int> intruder_offsets_, intruder_partners_;
  Vec3Array reference_;
  long builds_ = 0;
};

}  // namespace segsweep
