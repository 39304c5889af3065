#pragma once
// The initial state: intruders at rest on the centre of the floor, small grains
// at random non-overlapping positions above them, then a fall with the
// container at rest until the bed is quiet.

#include "Particles.h"
#include "Scene.h"

namespace segsweep {

// Reproducible on any compiler: positions and radii come from segsweep::Random.
Particles insert_bed(const Scene& scene);

struct SettledBed {
  Particles particles;        // with the integrator's derivatives, ready to shake
  double time = 0;            // simulated settling time [s]
  double kinetic_energy_per_grain = 0;
  bool quiet = false;         // false when settle_time ran out first
};

// Settles with vibration off; stops at the first whole millisecond after the
// free-fall time of the insertion column at which the kinetic energy per grain is
// below the threshold, or at settle_time.
SettledBed settle(const Scene& scene);

}  // namespace segsweep
