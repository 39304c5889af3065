#include "Stability.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "Collision.h"

namespace segsweep {

double expected_impact_speed(const Scene& scene, double drop_height) {
  const double shaking = scene.switches.vibration
                             ? 2 * std::numbers::pi * scene.vibration.frequency * scene.vibration.amplitude
                             : 0.0;
  const double fall = scene.switches.gravity ? std::sqrt(2 * scene.gravity * drop_height) : 0.0;
  return std::max(shaking, fall);
}

double largest_damping(const Scene& scene) {
  return std::max({scene.grain.gamma_n, scene.grain.gamma_s, scene.wall.gamma_n, scene.wall.gamma_s, 1e-300});
}

double shortest_contact_time(const Scene& scene, double speed) {
  auto mass = [](double radius, double density) {
    return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  };
  struct Body {
    double radius, mass;
  };
  std::vector<Body> bodies{{scene.bed.radius_min, mass(scene.bed.radius_min, scene.bed.density)}};
  for (const Intruder& big : scene.bed.intruders) bodies.push_back({big.radius, mass(big.radius, big.density)});
  double shortest = INFINITY;
  for (std::size_t a = 0; a < bodies.size(); ++a) {
    for (std::size_t b = a; b < bodies.size(); ++b)
      shortest = std::min(shortest, hertz_contact_time(scene.grain, bodies[a].radius, bodies[b].radius,
                                                       bodies[a].mass, bodies[b].mass, speed));
    shortest = std::min(shortest, hertz_contact_time(scene.wall, bodies[a].radius,
                                                     scene.container.wall_radius, bodies[a].mass,
                                                     INFINITY, speed));
  }
  return shortest;
}

}  // namespace segsweep
