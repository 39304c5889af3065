// Single spheres on the frictional floor of an open container under gravity:
// sliding turns into rolling at 5/7 of the initial speed, and a grain at rest
// sits at the static Hertz overlap Y_w ξ^{3/2} = m g.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "Simulation.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

using test::hertz_prefactor;
using test::sphere_mass;

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

constexpr double density = 2000;
constexpr double g = 10;
constexpr double wall_radius = 1e-3;
const Material paper_wall{4e7, 1e4, 4e3, 0.2};

Scene floor_scene(IntegratorKind integrator) {
  Scene scene;
  scene.container.kind = ContainerKind::open;
  scene.container.wall_radius = wall_radius;
  scene.wall = paper_wall;
  scene.switches.vibration = false;
  scene.gravity = g;
  scene.bed.intruders.clear();
  scene.integrator = integrator;
  scene.time_step = 5e-6;
  return scene;
}

// Static overlap from force balance with the floor's wall grain: Y_w ξ^{3/2} = m g.
double static_overlap(double radius) {
  const double stiffness = hertz_prefactor(paper_wall.modulus, radius, wall_radius);
  return std::pow(sphere_mass(radius, density) * g / stiffness, 2.0 / 3.0);
}

const char* name(IntegratorKind kind) { return kind == IntegratorKind::gear ? "gear" : "verlet"; }

struct Slider {
  double radius, v0;
};
const std::vector<Slider> sphere_set{{5e-4, 0.1}, {7.5e-4, 0.2}, {1e-3, 0.05}, {2.5e-3, 0.15}};

class FloorContact : public ::testing::TestWithParam<IntegratorKind> {};

// 3. Each sphere starts sliding (v0 along x, no spin) at its static overlap.
// Coulomb friction μ m g decelerates it at μ g and spins it up at
// dΩ/dt = μ m g R / I = (5/2) μ g / R until the contact point stops slipping,
// at t_s = 2 v0 / (7 μ g); from then on it rolls at 5/7 v0 with R Ω = v.
TEST_P(FloorContact, SlidingTurnsIntoRollingAtFiveSevenths) {
  const Scene scene = floor_scene(GetParam());
  const double mu = scene.wall.friction;
  Particles p;
  for (std::size_t k = 0; k < sphere_set.size(); ++k) {
    const double r = sphere_set[k].radius;
    p.add(r, density, 0, 0.02 * double(k), r - static_overlap(r));
    p.velocity.x[k] = sphere_set[k].v0;
  }
  p.grain_count = p.size();
  Simulation sim(scene, p);

  double longest = 0;
  for (const Slider& s : sphere_set) longest = std::max(longest, 2 * s.v0 / (7 * mu * g));
  const std::int64_t chunk = 20;  // 0.1 ms between samples
  const double end = 4 * longest;
  std::vector<double> last_spin(sphere_set.size(), 0.0), last_slip(sphere_set.size(), 0.0);
  std::vector<bool> halfway_checked(sphere_set.size(), false);
  for (std::size_t k = 0; k < sphere_set.size(); ++k) last_slip[k] = sphere_set[k].v0;
  while (sim.time() < end) {
    sim.advance(chunk);
    const Particles& q = sim.particles();
    const double t = sim.time();
    for (std::size_t k = 0; k < sphere_set.size(); ++k) {
      const double r = sphere_set[k].radius, v0 = sphere_set[k].v0;
      const double t_s = 2 * v0 / (7 * mu * g);
      const double spin = r * q.omega.y[k], slip = q.velocity.x[k] - spin;
      SCOPED_TRACE("R=" + std::to_string(r) + " t=" + std::to_string(t));
      if (t < 0.95 * t_s) {
        // Still sliding: the spin grows, the slip shrinks, both steadily.
        EXPECT_GT(slip, 0.0);
        EXPECT_GT(spin, last_spin[k]);
        EXPECT_LT(slip, last_slip[k]);
      }
      if (!halfway_checked[k] && t >= 0.5 * t_s) {
        halfway_checked[k] = true;
        EXPECT_NEAR(q.velocity.x[k], v0 - mu * g * t, 0.01 * v0);
        EXPECT_NEAR(spin, 2.5 * mu * g * t, 0.01 * v0);
        EXPECT_GT(slip, 0.4 * v0);  // 1 − 3.5 μ g t/v0 ≈ 1/2 here: clearly sliding
      }
      last_spin[k] = spin, last_slip[k] = slip;
    }
  }
  const Particles& q = sim.particles();
  for (std::size_t k = 0; k < sphere_set.size(); ++k) {
    const double r = sphere_set[k].radius, v0 = sphere_set[k].v0;
    SCOPED_TRACE("R=" + std::to_string(r));
    EXPECT_TRUE(halfway_checked[k]);
    EXPECT_NEAR(q.velocity.x[k] / (5.0 / 7.0 * v0), 1.0, 0.01);
    EXPECT_NEAR(r * q.omega.y[k] / q.velocity.x[k], 1.0, 0.01);  // rolling without slipping
    EXPECT_NEAR(q.velocity.y[k], 0.0, 1e-6 * v0);
    EXPECT_NEAR(q.omega.x[k] * r, 0.0, 1e-6 * v0);
    EXPECT_NEAR(q.omega.z[k] * r, 0.0, 1e-6 * v0);
    std::printf("%-6s R=%.2e v0=%.2f  v_end/(5/7 v0) - 1 = %+.2e   R Omega/v - 1 = %+.2e\n", name(GetParam()),
                r, v0, q.velocity.x[k] / (5.0 / 7.0 * v0) - 1, r * q.omega.y[k] / q.velocity.x[k] - 1);
  }
}

// 4. Dropped from touching, each grain comes to rest at the overlap where the
// floor carries its weight.
TEST_P(FloorContact, RestingGrainHasStaticHertzOverlap) {
  const Scene scene = floor_scene(GetParam());
  const std::vector<double> radii{5e-4, 7.5e-4, 1e-3, 2.5e-3};
  Particles p;
  for (std::size_t k = 0; k < radii.size(); ++k) p.add(radii[k], density, 0.02 * double(k), 0, radii[k]);
  p.grain_count = p.size();
  Simulation sim(scene, p);
  sim.advance(std::int64_t(0.05 / scene.time_step));  // damping times are ≲ 1 ms
  const Particles& q = sim.particles();
  for (std::size_t k = 0; k < radii.size(); ++k) {
    const double overlap = radii[k] - q.position.z[k];
    const double expected = static_overlap(radii[k]);
    SCOPED_TRACE("R=" + std::to_string(radii[k]));
    EXPECT_NEAR(overlap / expected, 1.0, 0.01);
    EXPECT_NEAR(q.velocity.z[k], 0.0, 1e-9);
    EXPECT_GT(q.position.z[k], 0.0);
    std::printf("%-6s R=%.2e static overlap %.4e m, force balance %.4e m, error %+.2e\n", name(GetParam()),
                radii[k], overlap, expected, overlap / expected - 1);
  }
}

INSTANTIATE_TEST_SUITE_P(Integrators, FloorContact,
                         ::testing::Values(IntegratorKind::gear, IntegratorKind::verlet),
                         [](const auto& info) { return std::string(name(info.param)); });

}  // namespace
}  // namespace segsweep
