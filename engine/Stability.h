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

// Mass-proportional damping relaxes a velocity at rate γ, and a grain pressed
// by several neighbours faster still. Measured on a strongly damped settling
// bed (150 grains, 8 seeds, a 0.6 m/s fall): Gear leaves physics from
// γ·dt ≈ 0.13 (grains at 1–90 m/s by 0.15), Verlet stays physical at 0.8.
// The bounds keep a margin below those edges.
inline double max_damping_per_step(IntegratorKind integrator) {
  return integrator == IntegratorKind::gear ? 0.1 : 0.5;
}

// The largest damping rate of the scene: γ_n or γ_s, grain or wall.
double largest_damping(const Scene& scene);

inline double contact_time_step(const Scene& scene, double speed) {
  return shortest_contact_time(scene, speed) / min_steps_per_contact;
}
inline double damping_time_step(const Scene& scene) {
  return max_damping_per_step(scene.integrator) / largest_damping(scene);
}
inline double stable_time_step(const Scene& scene, double speed) {
  return std::min(contact_time_step(scene, speed), damping_time_step(scene));
}

}  // namespace segsweep
