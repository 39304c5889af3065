#pragma once
// Independent re-statements of the model (DESIGN §1) for the engine tests.
// Nothing here calls engine physics: the tests compare the engine against these.

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>

#include "Particles.h"

namespace segsweep::test {

inline double sphere_mass(double radius, double density) {
  return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

// Y = 𝒴 / sqrt(1/R_i + 1/R_j)
inline double hertz_prefactor(double modulus, double radius_i, double radius_j) {
  return modulus / std::sqrt(1.0 / radius_i + 1.0 / radius_j);
}

// Runs a test program on one OpenMP thread. Thread-count independence has its
// own suite (DeterminismTest); elsewhere a second thread buys little on these
// small beds and, on a shared 2-core machine, its barriers can cost 10-50×.
// Register with: ::testing::AddGlobalTestEnvironment(new test::OneThread).
struct OneThread : ::testing::Environment {
  void SetUp() override { omp_set_num_threads(1); }
};

// First array (by name) where two particle sets differ bitwise, or "" if none.
inline std::string first_difference(const Particles& a, const Particles& b) {
  if (a.grain_count != b.grain_count) return "grain_count";
  const auto x = a.arrays();
  const auto y = b.arrays();
  if (x.size() != y.size()) return "array count";
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (x[k].first != y[k].first) return "array names";
    const auto& u = *x[k].second;
    const auto& v = *y[k].second;
    if (u.size() != v.size()) return x[k].first + " (length)";
    if (!u.empty() && std::memcmp(u.data(), v.data(), u.size() * sizeof(double)) != 0)
      return x[k].first;
  }
  return "";
}

}  // namespace segsweep::test
