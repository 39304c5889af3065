#pragma once
// Periodic sides: the separation along a periodic axis is taken to the nearest
// image, in (−side/2, side/2].

#include <cmath>

namespace segsweep {

inline double minimum_image(double separation, double side) {
  return separation - side * std::floor(separation / side + 0.5);
}

}  // namespace segsweep
