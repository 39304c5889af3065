// Containers: periodic sides connect the two faces of the box (grains collide
// across them), and a cylinder keeps a violently shaken bed inside its wall and
// above its floor.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "Settling.h"
#include "Simulation.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

using test::hertz_prefactor;
using test::sphere_mass;

struct Crossing {
  const char* name;
  double cx, cy;  // which faces are crossed
};

class PeriodicWrap : public ::testing::TestWithParam<Crossing> {};

// 7. Two equal grains sit on either side of the periodic boundary, 0.4 R apart
// through it, and approach each other across it. They must collide: velocities
// reverse along the line of centres, momentum is conserved, energy is lost to
// damping, and they never interpenetrate by more than a contact's overlap.
TEST_P(PeriodicWrap, GrainsCollideAcrossTheBoundary) {
  const Crossing c = GetParam();
  Scene scene;
  scene.container.kind = ContainerKind::periodic_box;
  scene.switches.gravity = false;
  scene.switches.vibration = false;
  scene.bed.intruders.clear();
  const double side = scene.container.side, radius = 7.5e-4, v0 = 0.1, z = 0.005;
  const double norm = std::hypot(c.cx, c.cy);
  const double dx = c.cx / norm, dy = c.cy / norm;  // approach direction of grain a
  const double a = 1.2 * radius;
  Particles p;
  p.add(radius, 2000, c.cx * side / 2 - a * dx, c.cy * side / 2 - a * dy, z);
  p.add(radius, 2000, -c.cx * side / 2 + a * dx, -c.cy * side / 2 + a * dy, z);
  p.velocity.x[0] = v0 * dx, p.velocity.y[0] = v0 * dy;
  p.velocity.x[1] = -v0 * dx, p.velocity.y[1] = -v0 * dy;
  p.grain_count = 2;
  Simulation sim(scene, p);

  // The elastic Hertz overlap at the approach speed 2 v0 bounds the damped one from above.
  const double m = sphere_mass(radius, 2000);
  const double max_overlap = std::pow(5 * (m / 2) * 4 * v0 * v0 / (4 * hertz_prefactor(1e7, radius, radius)), 0.4);
  double closest = INFINITY;
  for (int k = 0; k < 800; ++k) {  // 4 ms: 1.5 ms to meet, 0.2 ms in contact
    sim.advance(1);
    const Particles& q = sim.particles();
    double ddx = q.position.x[0] - q.position.x[1], ddy = q.position.y[0] - q.position.y[1];
    ddx -= side * std::round(ddx / side), ddy -= side * std::round(ddy / side);
    closest = std::min(closest, std::hypot(ddx, ddy));
  }
  const Particles& q = sim.particles();
  const double va = q.velocity.x[0] * dx + q.velocity.y[0] * dy;
  const double vb = q.velocity.x[1] * dx + q.velocity.y[1] * dy;
  EXPECT_LT(va, -0.3 * v0);  // grain a bounced back ...
  EXPECT_GT(vb, 0.3 * v0);   // ... and so did b
  EXPECT_GT(va, -v0);        // with some energy lost (γ_n > 0)
  EXPECT_NEAR(va + vb, 0.0, 1e-12);
  EXPECT_NEAR(q.velocity.x[0] + q.velocity.x[1], 0.0, 1e-12);
  EXPECT_NEAR(q.velocity.y[0] + q.velocity.y[1], 0.0, 1e-12);
  EXPECT_LT(closest, 2 * radius);                // they touched
  EXPECT_GT(closest, 2 * radius - max_overlap);  // and did not pass through each other
  // Motion stays along the line of centres and in the horizontal plane.
  EXPECT_NEAR(-q.velocity.x[0] * dy + q.velocity.y[0] * dx, 0.0, 1e-12);
  EXPECT_EQ(q.velocity.z[0], 0.0);
  std::printf("%s: velocities after %+.4f %+.4f m/s, closest approach 2R - %.3e m\n", c.name, va, vb,
              2 * radius - closest);
}

INSTANTIATE_TEST_SUITE_P(Faces, PeriodicWrap,
                         ::testing::Values(Crossing{"x", 1, 0}, Crossing{"y", 0, 1}, Crossing{"corner", 1, 1}),
                         [](const auto& info) { return std::string(info.param.name); });

// 8. A bed of 300 grains and the intruder in a cylinder scaled to the grain
// count, shaken at Γ = 4π²f²A/g = 20 (A = 2 mm) for 0.15 s: no particle leaves
// the cylinder or falls through the floor. A particle may press into a wall by
// a contact overlap. Scale of that overlap: the elastic Hertz overlap ξ_h of the
// particle hitting the wall head-on at twice the floor's peak speed 2πfA (one
// bounce on top of another), computed here for each particle (≈ 5 % of R for the
// small grains). Pile-ups (several grains driven into the wall or the floor at
// once) can exceed a single impact's overlap a little, so the test allows 3 ξ_h:
// still a small fraction of R, whereas a grain escaping would have to push its
// centre through the wall (overlap R).
TEST(Containment, CylinderHoldsBedShakenAtGammaTwenty) {
  Scene scene;
  scene.container.kind = ContainerKind::cylinder;
  scene.container.radius = 0.01 * std::sqrt(0.3);
  scene.bed.grain_count = 300;
  scene.bed.settle_time = 0.1;
  const double gamma = 20, amplitude = 2e-3;
  scene.vibration.amplitude = amplitude;
  scene.vibration.frequency = std::sqrt(gamma * scene.gravity / amplitude) / (2 * std::numbers::pi);
  ASSERT_NEAR(4 * std::numbers::pi * std::numbers::pi * std::pow(scene.vibration.frequency, 2) * amplitude /
                  scene.gravity, 20.0, 1e-9);
  const Particles bed = settle(scene).particles;
  Simulation sim(scene, bed);
  const Particles& p = sim.particles();
  const double rc = scene.container.radius;
  const double fast = 2 * 2 * std::numbers::pi * scene.vibration.frequency * amplitude;
  std::vector<double> allowance(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double y = hertz_prefactor(scene.wall.modulus, p.radius[i], scene.container.wall_radius);
    allowance[i] = 3 * std::pow(5 * p.mass(i) * fast * fast / (4 * y), 0.4);
  }
  double worst_lateral = 0, worst_floor = 0, highest = 0;  // overlaps in units of R
  const std::int64_t steps = std::llround(0.15 / scene.time_step);
  for (std::int64_t done = 0; done < steps; done += 20) {
    sim.advance(20);
    const double floor = sim.wall().z;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double r = std::hypot(p.position.x[i], p.position.y[i]);
      const double height = p.position.z[i] - floor;
      ASSERT_LE(r + p.radius[i], rc + allowance[i]) << "particle " << i << " at t = " << sim.time();
      ASSERT_GT(height, 0.0) << "particle " << i << " at t = " << sim.time();
      ASSERT_GE(height, p.radius[i] - allowance[i]) << "particle " << i << " at t = " << sim.time();
      worst_lateral = std::max(worst_lateral, (r + p.radius[i] - rc) / p.radius[i]);
      worst_floor = std::max(worst_floor, (p.radius[i] - height) / p.radius[i]);
      highest = std::max(highest, height);
    }
  }
  // The shaking was violent enough to matter: the bed was thrown well up.
  EXPECT_GT(highest, 0.02);
  std::printf("Gamma=20, f=%.2f Hz: largest wall overlap / R: lateral %.4f, floor %.4f; highest centre "
              "%.1f mm above the floor\n",
              scene.vibration.frequency, worst_lateral, worst_floor, 1e3 * highest);
}

}  // namespace
}  // namespace segsweep
