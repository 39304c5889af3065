// With every dissipation off the contact law is conservative: the total energy
// (kinetic + gravitational + elastic Hertz) of a dense, agitated bed must not
// drift. Gear is held to 1e-6 relative over 10^5 steps; Verlet's drift is
// reported and bounded.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "Observables.h"
#include "Random.h"
#include "Settling.h"
#include "Simulation.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

using test::hertz_prefactor;

constexpr double g = 10;

Scene box_scene() {
  Scene scene;
  scene.container.kind = ContainerKind::periodic_box;
  scene.container.side = 0.0177;
  scene.bed.grain_count = 300;
  scene.bed.settle_time = 0.1;
  scene.gravity = g;
  scene.switches.vibration = false;
  return scene;
}

// A dense bed: settled with the paper's damping, then every grain kicked with a
// random velocity of up to 5 cm/s per component (seeded).
const Particles& agitated_bed() {
  static const Particles bed = [] {
    Particles p = settle(box_scene()).particles;
    Random random(2024);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.velocity.x[i] = random.uniform(-0.05, 0.05);
      p.velocity.y[i] = random.uniform(-0.05, 0.05);
      p.velocity.z[i] = random.uniform(-0.05, 0.05);
    }
    // Derivatives of the settling run do not belong to the new velocities.
    p.position_derivatives.clear();
    p.omega_derivatives.clear();
    p.omega = {};
    return p;
  }();
  return bed;
}

struct Energy {
  double kinetic, gravitational, elastic;
  double total() const { return kinetic + gravitational + elastic; }
};

// Elastic Hertz energy (2/5) Y ξ^{5/2} of every grain pair (minimum image in x, y)
// and of every floor contact (floor at z = 0: no vibration), computed here from
// positions alone.
Energy energy(const Particles& p, const Scene& scene) {
  Energy e{kinetic_energy(p), 0, 0};
  const double side = scene.container.side;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.gravitational += p.mass(i) * scene.gravity * p.position.z[i];
    const double floor_overlap = p.radius[i] - p.position.z[i];
    if (floor_overlap > 0)
      e.elastic += 0.4 * hertz_prefactor(scene.wall.modulus, p.radius[i], scene.container.wall_radius) *
                   std::pow(floor_overlap, 2.5);
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      double dx = p.position.x[i] - p.position.x[j], dy = p.position.y[i] - p.position.y[j];
      dx -= side * std::round(dx / side), dy -= side * std::round(dy / side);
      const double dz = p.position.z[i] - p.position.z[j];
      const double overlap = p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (overlap > 0)
        e.elastic += 0.4 * hertz_prefactor(scene.grain.modulus, p.radius[i], p.radius[j]) * std::pow(overlap, 2.5);
    }
  }
  return e;
}

struct Drift {
  double final_relative, worst_relative, final_of_agitation;
};

Drift energy_drift(IntegratorKind integrator, GearPositionCorrector corrector, double dt, std::int64_t steps) {
  Scene scene = box_scene();
  scene.grain.gamma_n = scene.grain.gamma_s = 0;
  scene.wall.gamma_n = scene.wall.gamma_s = 0;
  scene.integrator = integrator;
  scene.gear_corrector = corrector;
  scene.time_step = dt;
  Simulation sim(scene, agitated_bed());
  const Energy start = energy(sim.particles(), scene);
  double worst = 0;
  const std::int64_t chunk = steps / 100;
  for (std::int64_t done = 0; done < steps; done += chunk) {
    sim.advance(chunk);
    worst = std::max(worst, std::abs(energy(sim.particles(), scene).total() / start.total() - 1));
  }
  const Energy end = energy(sim.particles(), scene);
  const double change = end.total() - start.total();
  return {change / start.total(), worst, change / (start.kinetic + start.elastic)};
}

void report(const char* what, double dt, std::int64_t steps, const Drift& d) {
  std::printf("%-22s dt=%.1e s, %lld steps: drift (E_end-E_0)/E_0 = %+.3e, max |E/E_0-1| = %.3e, "
              "drift / (kinetic+elastic)_0 = %+.3e\n",
              what, dt, (long long)steps, d.final_relative, d.worst_relative, d.final_of_agitation);
  ::testing::Test::RecordProperty(std::string(what) + "_drift", std::to_string(d.final_relative));
  ::testing::Test::RecordProperty(std::string(what) + "_max_deviation", std::to_string(d.worst_relative));
}

TEST(EnergyConservation, BedIsDenseAndAgitated) {
  const Particles& p = agitated_bed();
  const Scene scene = box_scene();
  const Energy e = energy(p, scene);
  // Contacts are everywhere (a dense bed), and the agitation is not negligible.
  int contacts = 0;
  for (std::size_t i = 0; i < p.size(); ++i) contacts += p.position.z[i] < p.radius[i];
  EXPECT_GT(e.elastic, 0);
  EXPECT_GT(e.kinetic, 1e-3 * e.total());
  EXPECT_GT(contacts, 20);
  std::printf("bed: %zu particles, E_kin %.3e J, E_grav %.3e J, E_elastic %.3e J, %d floor contacts\n", p.size(),
              e.kinetic, e.gravitational, e.elastic, contacts);
}

// Gear (default corrector): |ΔE|/E below 1e-6 over 10^5 steps. At the paper's
// 5 µs (≈ 35 steps per contact at these speeds) Gear does not meet this: its
// energy grows by ≈ 1.7e-4 of E (0.3 % of the agitation energy) over 10^5 steps
// (1.1e-4 with c0 = 19/120); halving the step divides the drift rate by ≈ 6–7,
// and 1 µs is needed for the bound (1.25 µs gives ≈ 1.1e-6). The 5 µs figure is
// printed by the next test.
TEST(EnergyConservation, GearDriftBelowOnePpmAtOneMicrosecond) {
  const std::int64_t steps = 100000;
  const Drift d = energy_drift(IntegratorKind::gear, GearPositionCorrector::velocity_forces, 1e-6, steps);
  report("gear c0=19/90", 1e-6, steps, d);
  EXPECT_LT(std::abs(d.final_relative), 1e-6);
  EXPECT_LT(d.worst_relative, 1e-6);
}

// The paper's step, reported: no bound is asserted beyond energy gain staying
// below 1e-3 of E (a run-away would mean an unstable scheme, not inaccuracy).
TEST(EnergyConservation, GearDriftAtPaperStepReported) {
  const std::int64_t steps = 100000;
  const Drift d = energy_drift(IntegratorKind::gear, GearPositionCorrector::velocity_forces, 5e-6, steps);
  report("gear c0=19/90", 5e-6, steps, d);
  EXPECT_LT(d.worst_relative, 1e-3);
}

// Velocity Verlet is symplectic for these (velocity-independent) forces: its
// energy error oscillates with amplitude O((ω dt)²) of the contact energy and does
// not grow. Bound: 1e-4 of E, i.e. a few per cent of the agitation energy.
TEST(EnergyConservation, VerletDriftBounded) {
  const double dt = 5e-6;
  const std::int64_t steps = 100000;
  const Drift d = energy_drift(IntegratorKind::verlet, GearPositionCorrector::velocity_forces, dt, steps);
  report("verlet", dt, steps, d);
  EXPECT_LT(std::abs(d.final_relative), 1e-4);
  EXPECT_LT(d.worst_relative, 1e-4);
}

}  // namespace
}  // namespace segsweep
