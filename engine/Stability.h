#pragma once
// How large a time step the contact law tolerates: the shortest elastic Hertz
// contact among the scene's pairings, at the fastest impact the scene expects,
// must span a number of steps.

#include <algorithm>

#include "Scene.h"

namespace segsweep {

// Fastest expected impact: the floor's peak speed 2πfA, or a fall from
// `drop_height` [m], sqrt(2 g h).
double expected_impact_speed(const Scene& scene, double drop_height);

// Shortest elastic contact time among grain–grain (smallest grains), grain–intruder,
// intruder–intruder and grain/intruder–wall contacts at `speed`.
double shortest_contact_time(const Scene& scene, double speed);

// Below this many steps per contact the explicit schemes lose stability or
// energy badly; validation refuses a time step above contact time / this.
inline constexpr double min_steps_per_contact = 10;

// Mass-proportional damping relaxes a velocity at rate γ. Measured on a
// settling bed (tests/engine/HardCasesTest.cpp): Gear leaves physics from
// γ·dt ≈ 0.3, Verlet from about 1; this bound keeps a margin below Gear's edge.
inline constexpr double max_damping_per_step = 0.15;

// The largest damping rate of the scene: γ_n or γ_s, grain or wall.
double largest_damping(const Scene& scene);

inline double contact_time_step(const Scene& scene, double speed) {
  return shortest_contact_time(scene, speed) / min_steps_per_contact;
}
inline double damping_time_step(const Scene& scene) {
  return max_damping_per_step / largest_damping(scene);
}
inline double stable_time_step(const Scene& scene, double speed) {
  return std::min(contact_time_step(scene, speed), damping_time_step(scene));
}

}  // namespace segsweep
