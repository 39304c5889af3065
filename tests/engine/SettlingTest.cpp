// The initial state (DESIGN §1 "settle"): reproducible, physically sound (no deep
// overlaps, everything inside the container) and with the intruder still on
// the centre of the floor.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "Observables.h"
#include "Settling.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

using test::first_difference;

// 200 grains and the 2.5 mm intruder in a cylinder scaled to the grain count.
Scene small_bed() {
  Scene scene;
  scene.container.radius = 0.01 * std::sqrt(0.2);
  scene.bed.grain_count = 200;
  scene.bed.settle_time = 0.3;
  // Quiet at 1e-10 J per grain (≈ 0.12 s here) rather than the default 1e-11
  // (≈ 0.34 s: the last decade is a slow creep); the test settles three times.
  scene.bed.settle_kinetic_energy = 1e-10;
  return scene;
}

const SettledBed& settled() {
  static const SettledBed bed = settle(small_bed());
  return bed;
}

// 10a. Two calls give the same bed, bit for bit. (Thread-count independence of
// the stepping is DeterminismTest's; settling adds only a serial energy sum.)
TEST(Settling, IsReproducible) {
  const SettledBed& a = settled();
  const SettledBed b = settle(small_bed());
  EXPECT_TRUE(a.particles == b.particles);
  EXPECT_EQ(first_difference(a.particles, b.particles), "");
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.kinetic_energy_per_grain, b.kinetic_energy_per_grain);

  // The insertion itself is seeded: another seed gives another bed.
  Scene other = small_bed();
  other.bed.seed = 2;
  EXPECT_FALSE(insert_bed(other) == insert_bed(small_bed()));
  EXPECT_TRUE(insert_bed(small_bed()) == insert_bed(small_bed()));
}

// 10b. The settled bed is quiet, grains overlap by at most 2 % of the smaller
// radius (static overlaps under a 200-grain column are ≈ 0.1 %; 2 % is "a few
// per cent" with margin), nothing leaves the cylinder or sinks into the floor,
// and the intruder sits on the centre of the floor with no grain under it.
TEST(Settling, BedIsSound) {
  const SettledBed& s = settled();
  const Particles& p = s.particles;
  const Scene scene = small_bed();
  ASSERT_EQ(p.grain_count, std::size_t(scene.bed.grain_count));
  ASSERT_EQ(p.size(), p.grain_count + 1);
  EXPECT_TRUE(s.quiet) << "kinetic energy per grain " << s.kinetic_energy_per_grain << " J after " << s.time << " s";
  EXPECT_LT(s.kinetic_energy_per_grain, scene.bed.settle_kinetic_energy);

  double worst_pair = 0, worst_wall = 0;
  const double rc = scene.container.radius;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = std::sqrt(std::pow(p.position.x[i] - p.position.x[j], 2) +
                                 std::pow(p.position.y[i] - p.position.y[j], 2) +
                                 std::pow(p.position.z[i] - p.position.z[j], 2));
      worst_pair = std::max(worst_pair, (p.radius[i] + p.radius[j] - d) / std::min(p.radius[i], p.radius[j]));
    }
    const double lateral = p.radius[i] + std::hypot(p.position.x[i], p.position.y[i]) - rc;
    const double floor = p.radius[i] - p.position.z[i];
    worst_wall = std::max({worst_wall, lateral / p.radius[i], floor / p.radius[i]});
  }
  EXPECT_LT(worst_pair, 0.02);
  EXPECT_LT(worst_wall, 0.02);

  const std::size_t big = p.grain_count;
  const double r_big = p.radius[big];
  // On the floor: a grain under it would lift it by ~ a small-grain diameter.
  EXPECT_LT(p.position.z[big], r_big + 0.1 * scene.bed.radius_min);
  EXPECT_GT(p.position.z[big], r_big * 0.98);
  // Still at the centre, to within the smallest grain's diameter (grains landing
  // on it push it a little along the frictional floor).
  EXPECT_LT(std::hypot(p.position.x[big], p.position.y[big]), 2 * scene.bed.radius_min);
  // The grains fell onto and around it: some lie above its top.
  const auto above = std::count_if(p.position.z.begin(), p.position.z.begin() + long(p.grain_count),
                                   [&](double z) { return z > 2 * r_big; });
  EXPECT_GT(above, 10);
  std::printf("settled in %.3f s (quiet %d), E_kin/grain %.2e J, worst overlap/R: pairs %.4f, walls %.4f, "
              "intruder centre at z = R_big %+.2e m, %.2e m off the axis\n",
              s.time, int(s.quiet), s.kinetic_energy_per_grain, worst_pair, worst_wall, p.position.z[big] - r_big,
              std::hypot(p.position.x[big], p.position.y[big]));
}

// 10c. The settled grains are stored layer by layer (2 R_max thick), then row
// by row, then along x, so that grains in contact lie near each other in
// memory; every array of the state moved with them, so the kinetic energy,
// summed in the new order, is the one that stopped the settling (to the
// rounding of a sum of 200 positive terms, far below 1e-12 of it).
TEST(Settling, GrainsLieLayerByLayer) {
  const SettledBed& s = settled();
  const Particles& p = s.particles;
  const double cell = 2 * small_bed().bed.radius_max;
  auto key = [&](std::size_t i) {
    return std::tuple(std::floor(p.position.z[i] / cell), std::floor(p.position.y[i] / cell), p.position.x[i]);
  };
  for (std::size_t i = 1; i < p.grain_count; ++i) ASSERT_LE(key(i - 1), key(i)) << "grains " << i - 1 << ", " << i;
  EXPECT_NEAR(kinetic_energy(p) / double(p.grain_count), s.kinetic_energy_per_grain,
              1e-12 * s.kinetic_energy_per_grain);
}

}  // namespace
}  // namespace segsweep
