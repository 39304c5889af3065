#pragma once
// The container moves as a rigid body: z_bottom(t) = A sin(2πft).

#include <cmath>
#include <numbers>

#include "Scene.h"

namespace segsweep {

struct WallMotion {
  double z = 0;         // height of the floor
  double velocity = 0;  // vertical velocity of every wall

  template <bool Vibrating>
  static WallMotion at(const Vibration& vibration, double time) {
    if constexpr (Vibrating) {
      const double omega = 2 * std::numbers::pi * vibration.frequency;
      return {vibration.amplitude * std::sin(omega * time),
              vibration.amplitude * omega * std::cos(omega * time)};
    } else {
      return {};
    }
  }
};

}  // namespace segsweep
