#pragma once
// A running simulation of one scene: owns the particles, the neighbour list and
// the clock. advance() picks the compile-time instantiation of the step loop for
// the scene's effects once, then runs the steps.

#include <cstdint>
#include <optional>

#include "Effects.h"
#include "ForceLoop.h"
#include "NeighborList.h"
#include "Particles.h"
#include "Scene.h"
#include "TeamBarrier.h"
#include "ThreadDomain.h"
#include "WallMotion.h"

namespace segsweep {

// Everything a checkpoint holds: restoring it continues the run bit for bit.
struct SimulationState {
  Particles particles;
  std::int64_t step = 0;
  Vec3Array neighbor_reference;  // positions at the last neighbour-list build
};

class Simulation {
 public:
  // Starts from particles whose integrator derivatives may be absent (then they
  // are created and the first accelerations computed) or carried over from an
  // earlier run of the same integrator, e.g. a settled bed.
  Simulation(const Scene& scene, Particles particles);
  // Continues exactly where `state` was taken.
  Simulation(const Scene& scene, SimulationState state);

  void advance(std::int64_t steps);

  const Scene& scene() const { return scene_; }
  const Particles& particles() const { return particles_; }
  const Effects& effects() const { return effects_; }
  std::int64_t step() const { return step_; }
  double time() const { return double(step_) * scene_.time_step; }
  WallMotion wall() const;
  const NeighborList& neighbors() const { return neighbors_; }
  SimulationState state() const { return {particles_, step_, neighbors_.reference()}; }

 private:
  template <class Integrator, class E>
  void run(const Integrator& integrator, std::int64_t steps);
  template <class E>
  void store_accelerations();
  void enter_domain(ThreadDomain& domain, TeamBarrier& barrier);
  bool lists_hold(int threads, int parity) const;
  void rebuild_neighbors();
  void set_force_parameters();

  Scene scene_;
  Effects effects_;
  Particles particles_;
  NeighborList neighbors_;
  ForceParameters force_parameters_;
  std::vector<ThreadDomain> domains_;  // one per thread of the last parallel region
  std::int64_t step_ = 0;
};

}  // namespace segsweep
