#pragma once
// The effects a scene computes, as runtime flags and as the compile-time set
// that instantiates the force and integration loops.

#include "Particles.h"
#include "Scene.h"

namespace segsweep {

struct Effects {
  bool gravity, vibration, rotation, grain_friction, wall_friction, lateral_wall, periodic_sides,
      intruder;

  // Intruders are whatever follows the small grains in `particles`.
  static Effects of(const Scene& scene, const Particles& particles) {
    const Switches& s = scene.switches;
    const ContainerKind kind = scene.container.kind;
    const bool lateral = kind == ContainerKind::cylinder;
    return {s.gravity,
            s.vibration,
            s.rotation,
            s.grain_friction,
            s.wall_friction && lateral,
            lateral,
            kind == ContainerKind::periodic_box,
            particles.size() > particles.grain_count};
  }

  unsigned mask() const {
    return unsigned(gravity) | unsigned(vibration) << 1 | unsigned(rotation) << 2 |
           unsigned(grain_friction) << 3 | unsigned(wall_friction) << 4 |
           unsigned(lateral_wall) << 5 | unsigned(periodic_sides) << 6 | unsigned(intruder) << 7;
  }
};

template <unsigned Mask>
struct EffectSet {
  static constexpr bool gravity = Mask & 1u;
  static constexpr bool vibration = Mask & 2u;
  static constexpr bool rotation = Mask & 4u;
  static constexpr bool grain_friction = Mask & 8u;
  static constexpr bool wall_friction = Mask & 16u;
  static constexpr bool lateral_wall = Mask & 32u;
  static constexpr bool periodic_sides = Mask & 64u;
  static constexpr bool intruder = Mask & 128u;
  // Wall friction exists only on a lateral wall; a cylinder is never periodic.
  static constexpr bool possible = !(lateral_wall && periodic_sides) && (lateral_wall || !wall_friction);
};

}  // namespace segsweep
