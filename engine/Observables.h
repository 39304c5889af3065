#pragma once
// What is sampled during a run (DESIGN §2). Heights are measured from the
// container bottom, z − z_bottom(t), in metres.

#include <cstddef>

#include "Particles.h"

namespace segsweep {

class Simulation;

struct Observation {
  double time = 0;
  double z_big = 0;          // centre of the first intruder (0 without intruders)
  double z_ave = 0;          // mean small-grain centre height
  double z_top = 0;          // 95 % of small-grain centres lie below
  double rank = 0;           // fraction of small grains whose centre is below the intruder's
  double kinetic_energy = 0; // translational plus rotational [J]
  double max_overlap = 0;    // largest overlap divided by the smaller radius of the contact
  int wall_contacts = 0;     // small grains touching the lateral wall
};

Observation observe(const Simulation& simulation);

// Summed in index order, serially: the value steers settling, so it must not
// depend on the thread count.
double kinetic_energy(const Particles& particles);

}  // namespace segsweep
