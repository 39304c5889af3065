#pragma once
// The run-time stability guard: a run that has left physics is stopped with a
// reason instead of producing silent garbage. Checked at every sample.

#include <optional>
#include <string>

namespace segsweep {

class Simulation;
struct Observation;

struct HealthLimits {
  double max_overlap = 0.4;  // largest overlap as a fraction of the smaller radius
  // Kinetic energy per grain above this many times ½ m v² at the scene's speed
  // scale (floor speed or a 10 cm fall, whichever is larger) is a blow-up.
  double kinetic_energy_factor = 100;
};

// Empty when healthy; otherwise what went wrong: time, step, particle, and the
// remedy: a smaller time step, or stiffer contacts when the step already
// resolves them and the overlap is still beyond Hertz's range.
// `observation` is observe(simulation), taken anyway at each sample.
std::optional<std::string> check_health(const Simulation& simulation, const Observation& observation,
                                        const HealthLimits& limits = {});

}  // namespace segsweep
