#pragma once
// How large a time step the contact law tolerates: the shortest elastic Hertz
// contact among the scene's pairings, at the fastest impact the scene expects,
// must span a number of steps.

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

inline double stable_time_step(const Scene& scene, double speed) {
  return shortest_contact_time(scene, speed) / min_steps_per_contact;
}

}  // namespace segsweep
