#pragma once
// Particle state in structure-of-arrays double precision. Small grains come
// first, intruders last. Which derivative arrays exist depends on the
// integrator and on rotation: an absent effect keeps no state at all.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "CacheLineAllocator.h"

namespace segsweep {

struct Vec3Array {
  AlignedArray<double> x, y, z;

  // As std::vector's: kept values stay, new ones are zero.
  void resize(std::size_t n) { x.resize(n), y.resize(n), z.resize(n); }
  std::size_t size() const { return x.size(); }
  bool operator==(const Vec3Array&) const = default;
};

struct Particles {
  std::size_t grain_count = 0;  // the first grain_count particles are small grains
  AlignedArray<double> radius, inv_mass, inv_inertia;
  Vec3Array position, velocity;
  // Time derivatives beyond velocity: Gear keeps acceleration, jerk and snap;
  // Verlet keeps acceleration.
  std::vector<Vec3Array> position_derivatives;
  // Angular velocity and its derivatives; all empty when rotation is off.
  Vec3Array omega;
  std::vector<Vec3Array> omega_derivatives;

  std::size_t size() const { return radius.size(); }
  bool rotating() const { return omega.size() != 0; }
  double mass(std::size_t i) const { return 1.0 / inv_mass[i]; }

  // Appends a sphere at rest; intruders must follow every small grain.
  void add(double radius_value, double density, double x, double y, double z);

  // Every array that makes up the state, named, for checkpoints and comparison.
  std::vector<std::pair<std::string, AlignedArray<double>*>> arrays();
  std::vector<std::pair<std::string, const AlignedArray<double>*>> arrays() const;
  bool operator==(const Particles&) const = default;
};

}  // namespace segsweep
