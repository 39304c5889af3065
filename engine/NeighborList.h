#pragma once
// Verlet neighbour lists from a cell grid sized by the small grains only.
// Intruders, however large, stay out of the grid: each one scans the cells its
// reach covers, so the cells (and the cost per step) do not grow with R_big.
//
// Lists are full (each pair appears in both particles' lists) and sorted by
// neighbour index: each particle sums its own forces in index order, so the
// sums do not depend on the thread count and need no atomics.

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

  const std::vector<int>& offsets() const { return offsets_; }
  const std::vector<int>& neighbors() const { return neighbors_; }
  // Positions at the last build; part of the state, since they decide the next rebuild.
  const Vec3Array& reference() const { return reference_; }
  long builds() const { return builds_; }

 private:
  struct Grid;
  void scan_intruders(const Particles& particles, const Vec3Array& at, const Grid& grid);
  template <bool Fill>
  void scan_grains(const Particles& particles, const Vec3Array& at, const Grid& grid);

  double skin_, side_;
  std::vector<int> offsets_, neighbors_;
  std::vector<int> cell_start_, cell_items_, cell_of_;
  // Intruder partners of each small grain (CSR) and each intruder's partners.
  std::vector<int> grain_intruder_offsets_, grain_intruders_;
  std::vector<std::vector<int>> intruder_partners_;
  Vec3Array reference_;
  long builds_ = 0;
};

}  // namespace segsweep
