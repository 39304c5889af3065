// "Simulate only the effects a scene calls for" (DESIGN §3): an effect that is
// off keeps no state, and switching a force off is the same as giving it a zero
// coefficient.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "Settling.h"
#include "Simulation.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

using test::first_difference;

// 200 grains and the intruder in a cylinder scaled to the grain count, landed
// (not necessarily quiet) and then shaken at the paper's A = 2 mm, f = 30 Hz.
Scene shaken_scene() {
  Scene scene;
  scene.container.radius = 0.01 * std::sqrt(0.2);
  scene.bed.grain_count = 200;
  scene.bed.settle_time = 0.08;
  return scene;
}

const Particles& landed_bed() {
  static const Particles bed = settle(shaken_scene()).particles;
  return bed;
}

void expect_no_rotation_state(const Particles& p) {
  EXPECT_FALSE(p.rotating());
  EXPECT_EQ(p.omega.x.size() + p.omega.y.size() + p.omega.z.size(), 0u);
  EXPECT_TRUE(p.omega_derivatives.empty());
  for (const auto& [name, array] : p.arrays()) EXPECT_EQ(name.find("omega"), std::string::npos) << name;
}

// 9a. Rotation off: the particles keep no Ω state, whether they arrive without
// it or carry it from a rotating run, before and after stepping.
TEST(Effects, RotationOffKeepsNoOmegaState) {
  Scene scene = shaken_scene();
  scene.switches.rotation = false;
  ASSERT_TRUE(landed_bed().rotating());  // settled with rotation on: Ω present
  Simulation carried(scene, landed_bed());
  expect_no_rotation_state(carried.particles());
  carried.advance(200);
  expect_no_rotation_state(carried.particles());

  Simulation fresh(scene, insert_bed(scene));
  expect_no_rotation_state(fresh.particles());
  fresh.advance(200);
  expect_no_rotation_state(fresh.particles());
  EXPECT_FALSE(fresh.effects().rotation);
}

// 9b. Friction on with μ = 0 everywhere gives bit for bit the trajectory of
// grain and wall friction switched off (and μ = 0 on the floor, which always has
// friction). Shear forces of magnitude min(γ_s m |V|, 0) are zero, and so are
// their torques, whichever instantiation computes them.
TEST(Effects, ZeroFrictionEqualsFrictionSwitchedOff) {
  Scene zero = shaken_scene();
  zero.grain.friction = 0;
  zero.wall.friction = 0;
  ASSERT_TRUE(zero.switches.grain_friction && zero.switches.wall_friction);

  Scene off = shaken_scene();
  off.switches.grain_friction = false;
  off.switches.wall_friction = false;
  off.wall.friction = 0;  // the floor keeps its friction switch-free

  Simulation a(zero, landed_bed()), b(off, landed_bed());
  ASSERT_NE(a.effects().mask(), b.effects().mask());
  a.advance(3000);
  b.advance(3000);
  EXPECT_TRUE(a.particles() == b.particles());
  EXPECT_EQ(first_difference(a.particles(), b.particles()), "");

  // The comparison has teeth: with the paper's μ = 0.2 the trajectory differs.
  Simulation c(shaken_scene(), landed_bed());
  c.advance(3000);
  EXPECT_FALSE(c.particles() == a.particles());
}

}  // namespace
}  // namespace segsweep
