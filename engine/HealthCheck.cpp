#include "HealthCheck.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "Observables.h"
#include "Simulation.h"
#include "Stability.h"

namespace segsweep {

namespace {

std::string where(const Simulation& sim, std::size_t particle) {
  std::ostringstream out;
  out << "at t = " << sim.time() << " s (step " << sim.step() << "), particle " << particle
      << (particle >= sim.particles().grain_count ? " (intruder)" : "");
  return out.str();
}

// Half the stable step, or half the current one if that is already smaller:
// a breach at a step within the bound still asks for a finer step.
std::string advice(const Simulation& sim) {
  const Scene& scene = sim.scene();
  const double bound = stable_time_step(scene, expected_impact_speed(scene, 0.1));
  std::ostringstream out;
  out << "; try a smaller time step, e.g. dt = " << 0.5 * std::min(bound, scene.time_step) << " s (now "
      << scene.time_step << " s)";
  return out.str();
}

// An overlap beyond Hertz's range at a step that resolves every contact is no
// time-step problem: the contacts are too soft for the load they carry.
std::string overlap_advice(const Simulation& sim) {
  const Scene& scene = sim.scene();
  const double speed = expected_impact_speed(scene, 0.1);
  if (scene.time_step > stable_time_step(scene, speed)) return advice(sim);
  std::ostringstream out;
  out << "; the time step resolves every contact (" << shortest_contact_time(scene, speed) / scene.time_step
      << " steps in the shortest), so the contacts are too soft for their load: Hertz's law holds only for "
         "overlaps small against the radius; raise the grain and wall moduli (now "
      << scene.grain.modulus << " and " << scene.wall.modulus << " Pa)";
  return out.str();
}

}  // namespace

std::optional<std::string> check_health(const Simulation& sim, const Observation& o,
                                        const HealthLimits& limits) {
  const Particles& p = sim.particles();
  const Scene& scene = sim.scene();
  const double floor = sim.wall().z;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double values[] = {p.position.x[i], p.position.y[i], p.position.z[i],
                             p.velocity.x[i], p.velocity.y[i], p.velocity.z[i]};
    for (double v : values)
      if (!std::isfinite(v)) return "position or velocity is not finite " + where(sim, i) + advice(sim);
    if (p.position.z[i] < floor)
      return "centre fell through the floor " + where(sim, i) + advice(sim);
    if (sim.effects().lateral_wall && std::hypot(p.position.x[i], p.position.y[i]) > scene.container.radius)
      return "centre left the cylinder " + where(sim, i) + advice(sim);
  }
  if (o.max_overlap > limits.max_overlap) {
    std::ostringstream out;
    out << "overlap reached " << o.max_overlap << " of a radius (limit " << limits.max_overlap << ") at t = "
        << sim.time() << " s (step " << sim.step() << ")" << overlap_advice(sim);
    return out.str();
  }
  const double grains = double(std::max<std::size_t>(1, p.grain_count));
  const double mean_radius = scene.bed.mean_small_radius();
  const double mass = scene.bed.density * 4.0 / 3.0 * std::numbers::pi * std::pow(mean_radius, 3);
  const double speed = std::max(expected_impact_speed(scene, 0.1), 0.1);
  const double limit = limits.kinetic_energy_factor * 0.5 * mass * speed * speed;
  if (o.kinetic_energy / grains > limit) {
    std::ostringstream out;
    out << "kinetic energy per grain jumped to " << o.kinetic_energy / grains << " J (limit " << limit
        << " J) at t = " << sim.time() << " s (step " << sim.step() << ")" << advice(sim);
    return out.str();
  }
  return std::nullopt;
}

}  // namespace segsweep
