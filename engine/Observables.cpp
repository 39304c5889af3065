#include "PeriodicImage.h"
#include "Observables.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "Simulation.h"

namespace segsweep {

double kinetic_energy(const Particles& p) {
  double sum = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3Array& v = p.velocity;
    sum += 0.5 * p.mass(i) * (v.x[i] * v.x[i] + v.y[i] * v.y[i] + v.z[i] * v.z[i]);
    if (p.rotating()) {
      const Vec3Array& w = p.omega;
      sum += 0.5 / p.inv_inertia[i] * (w.x[i] * w.x[i] + w.y[i] * w.y[i] + w.z[i] * w.z[i]);
    }
  }
  return sum;
}

namespace {

// A maximum: the pairs' order does not change it.
double largest_overlap(const Simulation& sim) {
  const Particles& p = sim.particles();
  const Scene& scene = sim.scene();
  const bool periodic = sim.effects().periodic_sides;
  const double side = scene.container.side;
  const double floor = sim.wall().z;
  double worst = 0;
  sim.for_each_listed_pair([&](int i, int j) {
    double dx = p.position.x[i] - p.position.x[j], dy = p.position.y[i] - p.position.y[j];
    if (periodic) dx = minimum_image(dx, side), dy = minimum_image(dy, side);
    const double dz = p.position.z[i] - p.position.z[j];
    const double overlap = p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
    worst = std::max(worst, overlap / std::min(p.radius[i], p.radius[j]));
  });
  for (std::size_t i = 0; i < p.size(); ++i) {
    worst = std::max(worst, (p.radius[i] - (p.position.z[i] - floor)) / p.radius[i]);
    if (sim.effects().lateral_wall) {
      const double axial = std::hypot(p.position.x[i], p.position.y[i]);
      worst = std::max(worst, (p.radius[i] - (scene.container.radius - axial)) / p.radius[i]);
    }
  }
  return worst;
}

}  // namespace

Observation observe(const Simulation& sim) {
  const Particles& p = sim.particles();
  const double floor = sim.wall().z;
  const std::size_t grains = p.grain_count;
  Observation o;
  o.time = sim.time();
  std::vector<double> heights(grains);
  double sum = 0;
  for (std::size_t i = 0; i < grains; ++i) {
    heights[i] = p.position.z[i] - floor;
    sum += heights[i];
  }
  if (grains > 0) {
    o.z_ave = sum / double(grains);
    const std::size_t k = std::min(grains - 1, std::size_t(std::ceil(0.95 * double(grains))) - 1);
    std::vector<double> sorted = heights;
    std::nth_element(sorted.begin(), sorted.begin() + long(k), sorted.end());
    o.z_top = sorted[k];
  }
  if (p.size() > grains) {
    o.z_big = p.position.z[grains] - floor;
    const auto below = std::count_if(heights.begin(), heights.end(), [&](double h) { return h < o.z_big; });
    o.rank = grains ? double(below) / double(grains) : 0.0;
  }
  o.kinetic_energy = kinetic_energy(p);
  o.max_overlap = largest_overlap(sim);
  if (sim.effects().lateral_wall) {
    const double radius = sim.scene().container.radius;
    for (std::size_t i = 0; i < grains; ++i)
      o.wall_contacts += std::hypot(p.position.x[i], p.position.y[i]) > radius - p.radius[i];
  }
  return o;
}

}  // namespace segsweep
