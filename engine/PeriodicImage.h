#pragma once
// Periodic sides: the separation along a periodic axis is taken to the nearest
// image, in (−side/2, side/2].
//
// Positions are wrapped into [−side/2, side/2) at every neighbour build and move
// less than half the skin between builds, so every separation the engine takes
// lies within (−1.5, 1.5)·side and one shift at most brings it to the nearest
// image: two comparisons, no division and no floor (which cost more than the
// contact law itself and keep the force loop out of SIMD lanes).

#include <cmath>

namespace segsweep {

// A coordinate wrapped into [−side/2, side/2), at a neighbour build.
inline double wrapped(double coordinate, double side) { return coordinate - side * std::floor(coordinate / side + 0.5); }

inline double minimum_image(double separation, double side) {
  const double half = 0.5 * side;
  return separation - side * double(separation > half) + side * double(separation < -half);
}

}  // namespace segsweep
