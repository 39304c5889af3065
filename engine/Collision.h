#pragma once
// One isolated head-on collision run by the engine itself: the measurement
// behind `segsweep contact`, the stable time-step estimate and the accuracy study.

#include "Scene.h"

namespace segsweep {

struct CollisionSetup {
  Scene scene;              // materials, integrator and time step; the rest is set here
  double radius_a = 7.5e-4;
  double radius_b = 7.5e-4; // ignored against the wall
  double density = 2000;
  double speed = 0.1;       // approach speed along the normal [m/s]
  bool wall = false;        // grain a meets the floor instead of grain b
};

struct CollisionResult {
  double restitution = 0;          // −v_n(end)/v_n(start), at the end of contact
  double contact_time = 0;         // until the total normal force first vanishes [s]
  double max_overlap = 0;          // [m]
  double separation_restitution = 0;  // at geometric separation (0 if it never comes)
  bool separated = false;
  double time_step = 0;            // the step the run used
};

CollisionResult collide(const CollisionSetup& setup);

// Elastic Hertz estimate of the contact time of a pair meeting at `speed`.
double hertz_contact_time(const Material& material, double radius_i, double radius_j,
                          double mass_i, double mass_j, double speed);

// Steps per contact that the engine recommends (the accuracy study's choice).
inline constexpr double steps_per_contact = 30;

}  // namespace segsweep
