// Handing particles from one Simulation to the next. Simulation.h promises that
// integrator derivatives "carried over from an earlier run of the same
// integrator, e.g. a settled bed" are used, and Settling.h that a settled bed
// comes "with the integrator's derivatives, ready to shake".

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>

#include "Simulation.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

const char* name(IntegratorKind kind) { return kind == IntegratorKind::gear ? "gear" : "verlet"; }

class Handover : public ::testing::TestWithParam<IntegratorKind> {
 protected:
  // One grain in free fall far above the floor of an open container.
  Scene scene() const {
    Scene s;
    s.container.kind = ContainerKind::open;
    s.switches.vibration = false;
    s.bed.intruders.clear();
    s.integrator = GetParam();
    return s;
  }
  Particles falling_grain() const {
    Particles p;
    p.add(7.5e-4, 2000, 0, 0, 1.0);
    p.grain_count = 1;
    return p;
  }
};

// Free fall under constant g is integrated exactly by both schemes (Verlet and
// Gear are exact for polynomial trajectories of degree 2), so v_z = −g t to
// rounding, also across a hand-over of the particles to a new Simulation.
TEST_P(Handover, FreeFallStaysExactAcrossHandover) {
  const Scene s = scene();
  Simulation first(s, falling_grain());
  first.advance(100);
  const double t1 = first.time();
  EXPECT_NEAR(first.particles().velocity.z[0], -s.gravity * t1, 1e-12);

  Simulation second(s, first.particles());
  second.advance(100);
  const double t = t1 + second.time();
  EXPECT_NEAR(second.particles().velocity.z[0], -s.gravity * t, 1e-12)
      << "the hand-over lost the stored acceleration";
  EXPECT_NEAR(second.particles().position.z[0], 1.0 - 0.5 * s.gravity * t * t, 1e-12);
}

// The derivative arrays themselves survive the constructor.
TEST_P(Handover, CarriedDerivativesAreKept) {
  const Scene s = scene();
  Simulation first(s, falling_grain());
  first.advance(10);
  const Particles& carried = first.particles();
  ASSERT_NEAR(carried.position_derivatives[0].z[0], -s.gravity, 1e-12);
  Simulation second(s, carried);
  EXPECT_EQ(second.particles().position_derivatives[0].z[0], carried.position_derivatives[0].z[0])
      << "stored acceleration reset by the constructor";
  EXPECT_EQ(test::first_difference(second.particles(), carried), "");
}

// The step loops read whole cache lines per SIMD lane only if every state
// array starts on one (CacheLineAllocator.h), also in a Simulation's copies
// and after the arrays grew.
TEST_P(Handover, StateArraysStartOnACacheLine) {
  Particles grains;
  for (int i = 0; i < 37; ++i) grains.add(7.5e-4, 2000, 2e-3 * (i % 6), 2e-3 * (i / 6), 1e-3);
  grains.grain_count = grains.size();
  Simulation sim(scene(), grains);
  sim.advance(2);
  const Particles* const sets[] = {&grains, &sim.particles()};
  for (const Particles* p : sets)
    for (const auto& [array, values] : p->arrays())
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(values->data()) % 64, 0u) << array;
}

INSTANTIATE_TEST_SUITE_P(Integrators, Handover, ::testing::Values(IntegratorKind::gear, IntegratorKind::verlet),
                         [](const auto& info) { return std::string(name(info.param)); });

}  // namespace
}  // namespace segsweep
