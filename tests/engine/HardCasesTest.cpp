// Hard cases: scenes at the edges of the model. Each one either runs stably
// with physically bounded observables (finite state, bounded overlap, every
// centre inside the container, kinetic energy below an energy derived from the
// scene) or is refused up front by the validator (check_scene) with the JSON
// path and the largest stable step in the message.
//
// All run on one OpenMP thread; beds are reduced to what each case needs, so
// that each test takes a few seconds (the 20 000-grain column is the longest).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "Collision.h"
#include "HealthCheck.h"
#include "Observables.h"
#include "Settling.h"
#include "Simulation.h"
#include "Spec.h"
#include "SpecError.h"
#include "Stability.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

using test::hertz_prefactor;
using test::sphere_mass;

// ---------------------------------------------------------------- helpers

// A small paper bed: `grains` grains in a cylinder narrowed to keep the paper's
// bed height (1000 grains in 10 mm).
Scene small_bed(int grains) {
  Scene scene;
  scene.bed.grain_count = grains;
  scene.container.radius = 0.01 * std::sqrt(grains / 1000.0);
  scene.bed.settle_time = 0.3;
  return scene;
}

// Problems of the scene that concern the time step, from the validator.
// The contact-time refusals, which start with the time step's path (damping
// refusals start with the damping's).
std::vector<std::string> time_step_problems(const Scene& scene) {
  std::vector<std::string> out;
  for (const std::string& p : check_scene(scene))
    if (p.rfind("/scene/time_step", 0) == 0) out.push_back(p);
  return out;
}

// The validator's largest stable step, read back from its message: the number
// after "largest stable step".
std::optional<double> stated_bound(const std::string& message) {
  std::smatch m;
  if (std::regex_search(message, m, std::regex("largest stable step ([0-9.eE+-]+) s"))) return std::stod(m[1]);
  return std::nullopt;
}

// The largest time step the validator accepts for `scene`.
double validator_time_step(Scene scene) {
  double lo = 1e-10, hi = 1e-2;
  for (int it = 0; it < 60; ++it) {
    const double mid = std::sqrt(lo * hi);
    scene.time_step = mid;
    (time_step_problems(scene).empty() ? lo : hi) = mid;
  }
  return lo;
}

// What a run showed: the worst of each bound over every check.
struct Envelope {
  std::optional<std::string> failure;  // check_health's message, or ours
  double max_overlap = 0;              // largest overlap / smaller radius
  double max_kinetic = 0;              // [J]
  double max_wall_penetration = 0;     // largest overlap with the lateral wall / own radius
  double max_speed = 0;                // [m/s]
  double min_height = INFINITY;        // lowest centre above the floor [m]
  std::int64_t steps = 0;
};

// Advances `steps` in chunks of `every`, checking after each chunk: finite
// state, check_health, every centre above the floor and inside the cylinder.
// Accumulates into `e`.
void run_checked(Simulation& sim, std::int64_t steps, std::int64_t every, Envelope& e) {
  const Scene& scene = sim.scene();
  const bool cylinder = scene.container.kind == ContainerKind::cylinder;
  for (std::int64_t done = 0; done < steps && !e.failure;) {
    const std::int64_t n = std::min(every, steps - done);
    sim.advance(n);
    done += n;
    const Particles& p = sim.particles();
    const double floor = sim.wall().z;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double x = p.position.x[i], y = p.position.y[i], z = p.position.z[i];
      const double v = std::sqrt(p.velocity.x[i] * p.velocity.x[i] + p.velocity.y[i] * p.velocity.y[i] +
                                 p.velocity.z[i] * p.velocity.z[i]);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(v)) {
        e.failure = "non-finite state of particle " + std::to_string(i) + " at step " + std::to_string(sim.step());
        break;
      }
      e.max_speed = std::max(e.max_speed, v);
      e.min_height = std::min(e.min_height, z - floor);
      if (cylinder)
        e.max_wall_penetration =
            std::max(e.max_wall_penetration, (std::hypot(x, y) - (scene.container.radius - p.radius[i])) / p.radius[i]);
    }
    if (e.failure) break;
    const Observation o = observe(sim);
    e.max_overlap = std::max(e.max_overlap, o.max_overlap);
    e.max_kinetic = std::max(e.max_kinetic, o.kinetic_energy);
    if (auto problem = check_health(sim, o)) e.failure = *problem;
  }
  e.steps = sim.step();
}

Envelope run_checked(Simulation& sim, std::int64_t steps, std::int64_t every) {
  Envelope e;
  run_checked(sim, steps, every, e);
  return e;
}

double total_mass(const Particles& p) {
  double m = 0;
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass(i);
  return m;
}

// Kinetic-energy envelope of a bed on a floor vibrating at peak speed V with
// grains that start at most `height` above the floor: the floor is the only
// source of energy; a bounce maps an impact speed v to at most 2V + e·v, whose
// fixed point is 2V/(1 − e), and the fall adds sqrt(2 g h). Grain–grain contacts
// only dissipate. e is the largest restitution of the model's wall contact
// (taken at 1.5× the bounded speed itself, e grows with speed), capped below 1.
double driven_kinetic_bound(const Scene& scene, const Particles& p, double height) {
  const double V = 2 * std::numbers::pi * scene.vibration.frequency * scene.vibration.amplitude;
  const double fall = std::sqrt(2 * scene.gravity * height);
  double e = 0.9;  // refined below from an independent estimate at the bound's speed
  CollisionSetup s;
  s.scene = scene;
  s.wall = true;
  s.radius_a = scene.bed.radius_max;
  s.density = scene.bed.density;
  s.speed = 1.5 * (2 * V / (1 - e) + fall);
  s.scene.time_step = hertz_contact_time(scene.wall, s.radius_a, scene.container.wall_radius,
                                         sphere_mass(s.radius_a, s.density), INFINITY, s.speed) / 200;
  e = std::clamp(collide(s).restitution, 0.5, 0.9);
  const double speed = 2 * V / (1 - e) + fall;
  return 0.5 * total_mass(p) * speed * speed;
}

// Largest elastic Hertz overlap (Landau–Lifshitz) of a sphere of radius r
// meeting the wall grain at `speed`, relative to r.
double wall_impact_overlap(const Scene& scene, double r, double speed) {
  const double m = sphere_mass(r, scene.bed.density);
  const double Y = hertz_prefactor(scene.wall.modulus, r, scene.container.wall_radius);
  return std::pow(5 * m * speed * speed / (4 * Y), 0.4) / r;
}

// Same for two grains of radius r.
double pair_impact_overlap(const Material& grain, double r, double density, double speed) {
  const double m = 0.5 * sphere_mass(r, density);
  const double Y = hertz_prefactor(grain.modulus, r, r);
  return std::pow(5 * m * speed * speed / (4 * Y), 0.4) / r;
}

void report(const char* name, const Envelope& e, double kinetic_bound) {
  std::printf("%-22s steps %7lld  max overlap/R %.4f  max KE %.3e J (bound %.3e)  max speed %.3f m/s  "
              "wall penetration/R %+.4f  lowest centre %.3e m%s%s\n",
              name, (long long)e.steps, e.max_overlap, e.max_kinetic, kinetic_bound, e.max_speed,
              e.max_wall_penetration, e.min_height, e.failure ? "  FAILURE: " : "", e.failure ? e.failure->c_str() : "");
}

// ---------------------------------------------------------------- the cases

// Modulus × 1000: contacts 1000^{2/5} ≈ 16 times shorter. At the paper's 5 µs the
// validator refuses the scene and names the stable step; at the step the engine
// recommends (stable_time_step at the scene's impact speed) the bed falls onto the
// vibrating floor and shakes stably, with overlaps of a stiff material.
TEST(HardCases, StiffGrainsRefusedAtPaperStepStableAtRecommendedStep) {
  Scene scene = small_bed(150);
  scene.grain.modulus *= 1000;
  scene.wall.modulus *= 1000;
  const auto refused = time_step_problems(scene);
  ASSERT_EQ(refused.size(), 1u) << "5 µs should be refused for grains 1000× stiffer";
  const std::optional<double> bound = stated_bound(refused[0]);
  ASSERT_TRUE(bound) << refused[0];
  EXPECT_LT(*bound, 1e-6) << refused[0];

  Particles bed = insert_bed(scene);
  const double top = *std::max_element(bed.position.z.begin(), bed.position.z.end());
  const double speed = expected_impact_speed(scene, top);
  scene.time_step = stable_time_step(scene, speed);
  EXPECT_TRUE(time_step_problems(scene).empty()) << "the engine's own recommendation must pass the validator";
  const double fall_time = std::sqrt(2 * top / scene.gravity);
  Simulation sim(scene, bed);
  const double kinetic_bound = driven_kinetic_bound(scene, sim.particles(), top);
  const Envelope e = run_checked(sim, std::llround((fall_time + 0.02) / scene.time_step), 500);
  report("stiff grains", e, kinetic_bound);
  ASSERT_FALSE(e.failure) << *e.failure;
  // Stiff contacts overlap little: twice the elastic impact overlap of the
  // smallest grains at twice the impact speed, against the wall and each other.
  const double overlap_bound = 2 * std::max(wall_impact_overlap(scene, scene.bed.radius_min, 2 * speed),
                                            pair_impact_overlap(scene.grain, scene.bed.radius_min,
                                                                scene.bed.density, 2 * speed));
  EXPECT_LT(e.max_overlap, overlap_bound);
  EXPECT_LT(e.max_kinetic, kinetic_bound);
  EXPECT_LT(e.max_wall_penetration, overlap_bound);
}

// Γ = 4π²f²A/g = 50 at f = 50 Hz (A = 5.07 mm, floor speed 1.6 m/s): a short
// run from a settled bed, at the smaller of the paper's step and the validator's.
TEST(HardCases, Gamma50ShakingStaysBounded) {
  Scene scene = small_bed(150);
  scene.vibration.frequency = 50;
  scene.vibration.amplitude = 50 * scene.gravity / std::pow(2 * std::numbers::pi * 50, 2);
  scene.time_step = std::min(5e-6, validator_time_step(scene));
  const SettledBed bed = settle(scene);
  Simulation sim(scene, bed.particles);
  const double top = *std::max_element(bed.particles.position.z.begin(), bed.particles.position.z.end());
  const double kinetic_bound = driven_kinetic_bound(scene, sim.particles(), top);
  const Envelope e = run_checked(sim, std::llround(0.1 / scene.time_step), 200);
  report("Gamma = 50", e, kinetic_bound);
  ASSERT_FALSE(e.failure) << *e.failure;
  EXPECT_LT(e.max_overlap, HealthLimits{}.max_overlap);
  EXPECT_LT(e.max_kinetic, kinetic_bound);
  EXPECT_LT(e.max_wall_penetration, 2 * wall_impact_overlap(scene, scene.bed.radius_min, 2 * 2 * std::numbers::pi * 50 *
                                                                                          scene.vibration.amplitude));
  EXPECT_GT(e.min_height, 0);
}

// An intruder ten times denser than the grains (20 000 kg/m³): it rests on the
// floor with the overlap of its weight and the floor's impacts, not more.
TEST(HardCases, TenTimesDenserIntruder) {
  Scene scene = small_bed(200);
  scene.bed.intruders[0].density = 10 * scene.bed.density;
  ASSERT_TRUE(check_scene(scene).empty());
  const SettledBed bed = settle(scene);
  Simulation sim(scene, bed.particles);
  const double top = *std::max_element(bed.particles.position.z.begin(), bed.particles.position.z.end());
  const double kinetic_bound = driven_kinetic_bound(scene, sim.particles(), top);
  const Envelope e = run_checked(sim, std::llround(0.15 / scene.time_step), 200);
  report("dense intruder", e, kinetic_bound);
  ASSERT_FALSE(e.failure) << *e.failure;
  // The intruder against the floor: its weight plus the bed's on it, and impacts at
  // twice the floor speed, each give an elastic overlap; twice the larger bounds it.
  const double R = scene.bed.intruders[0].radius;
  const double m = sphere_mass(R, scene.bed.intruders[0].density);
  const double Y = hertz_prefactor(scene.wall.modulus, R, scene.container.wall_radius);
  const double load = (m + total_mass(sim.particles())) * scene.gravity;
  const double V = 2 * std::numbers::pi * scene.vibration.frequency * scene.vibration.amplitude;
  const double floor_overlap =
      2 * std::max(std::pow(load / Y, 2.0 / 3.0), std::pow(5 * m * 4 * V * V / (4 * Y), 0.4));
  const std::size_t big = sim.particles().size() - 1;
  EXPECT_GT(sim.particles().position.z[big] - sim.wall().z, R - floor_overlap);
  EXPECT_LT(e.max_overlap, HealthLimits{}.max_overlap);
  EXPECT_LT(e.max_kinetic, kinetic_bound);
  EXPECT_GT(e.min_height, 0);
}

// Size ratio 10: an intruder of 7.5 mm among grains of mean radius 0.75 mm,
// in the paper's cylinder (10 mm), shaken at 30 Hz, 2 mm.
TEST(HardCases, SizeRatioTen) {
  Scene scene = small_bed(300);
  scene.container.radius = 0.01;
  scene.bed.intruders[0].radius = 10 * scene.bed.mean_small_radius();
  ASSERT_TRUE(check_scene(scene).empty()) << check_scene(scene).front();
  const SettledBed bed = settle(scene);
  Simulation sim(scene, bed.particles);
  const double top = *std::max_element(bed.particles.position.z.begin(), bed.particles.position.z.end());
  const double kinetic_bound = driven_kinetic_bound(scene, sim.particles(), top);
  const Envelope e = run_checked(sim, std::llround(0.1 / scene.time_step), 200);
  report("size ratio 10", e, kinetic_bound);
  ASSERT_FALSE(e.failure) << *e.failure;
  EXPECT_LT(e.max_overlap, HealthLimits{}.max_overlap);
  EXPECT_LT(e.max_kinetic, kinetic_bound);
  EXPECT_LT(e.max_wall_penetration, 0.25);
  // No grain sits inside the intruder: the neighbour search covers its whole reach.
  const Particles& p = sim.particles();
  const std::size_t big = p.size() - 1;
  double deepest = 0;
  for (std::size_t i = 0; i < p.grain_count; ++i) {
    const double d = std::sqrt(std::pow(p.position.x[i] - p.position.x[big], 2) +
                               std::pow(p.position.y[i] - p.position.y[big], 2) +
                               std::pow(p.position.z[i] - p.position.z[big], 2));
    deepest = std::max(deepest, (p.radius[i] + p.radius[big] - d) / p.radius[i]);
  }
  EXPECT_LT(deepest, HealthLimits{}.max_overlap);
}

// Total mechanical energy: kinetic, gravitational and Hertz elastic 2/5·Y·ξ^{5/2}
// (pairs by brute force, floor and lateral wall): independent of the engine's forces.
double mechanical_energy(const Simulation& sim) {
  const Particles& p = sim.particles();
  const Scene& s = sim.scene();
  double energy = kinetic_energy(p);
  for (std::size_t i = 0; i < p.size(); ++i) {
    energy += p.mass(i) * s.gravity * p.position.z[i];
    const double Yw = hertz_prefactor(s.wall.modulus, p.radius[i], s.container.wall_radius);
    const double floor = p.radius[i] - p.position.z[i];
    if (floor > 0) energy += 0.4 * Yw * std::pow(floor, 2.5);
    const double lateral = p.radius[i] - (s.container.radius - std::hypot(p.position.x[i], p.position.y[i]));
    if (lateral > 0) energy += 0.4 * Yw * std::pow(lateral, 2.5);
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = std::sqrt(std::pow(p.position.x[i] - p.position.x[j], 2) +
                                 std::pow(p.position.y[i] - p.position.y[j], 2) +
                                 std::pow(p.position.z[i] - p.position.z[j], 2));
      const double xi = p.radius[i] + p.radius[j] - d;
      if (xi > 0) energy += 0.4 * hertz_prefactor(s.grain.modulus, p.radius[i], p.radius[j]) * std::pow(xi, 2.5);
    }
  }
  return energy;
}

// No damping anywhere (γ_n = γ_s = 0, grains and walls), floor at rest, over a
// long run (1 s, 200 000 steps): the bed never settles, the energy stays put.
// Bounds: kinetic energy ≤ E(0) − Σ m g R/2 (no centre sinks below half its
// radius), and |E(t) − E(0)| ≤ 2 % of the energy above that floor.
TEST(HardCases, NoDampingLongRunEnergyBounded) {
  Scene scene = small_bed(100);
  scene.switches.vibration = false;
  scene.grain.gamma_n = scene.grain.gamma_s = 0;
  scene.wall.gamma_n = scene.wall.gamma_s = 0;
  Simulation sim(scene, insert_bed(scene));
  const double energy0 = mechanical_energy(sim);
  double floor_energy = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    floor_energy += sim.particles().mass(i) * scene.gravity * 0.5 * sim.particles().radius[i];
  const double free_energy = energy0 - floor_energy;
  double worst = 0;
  Envelope e;
  for (int k = 0; k < 100 && !e.failure; ++k) {
    run_checked(sim, 2000, 500, e);
    worst = std::max(worst, std::abs(mechanical_energy(sim) - energy0));
    if (e.max_kinetic > free_energy) break;
  }
  report("no damping, 1 s", e, free_energy);
  std::printf("no damping: largest |E - E0| = %.3e of the free energy %.3e J after %.2f s\n", worst / free_energy,
              free_energy, sim.time());
  ASSERT_FALSE(e.failure) << *e.failure;
  EXPECT_NEAR(sim.time(), 1.0, 1e-9);
  EXPECT_LT(e.max_kinetic, free_energy);
  EXPECT_LT(worst, 0.02 * free_energy);
}

// Strong damping: γ·dt (γ_n = γ_s, grains and walls) against the explicit
// schemes. Measured (150 grains poured onto a floor at rest, dt = 5 µs; the paper
// has γ_n,wall·dt = 0.05): Verlet stays stable up to γ·dt ≈ 0.8; Gear (velocity
// corrector) up to γ·dt ≈ 0.2 and blows up from γ·dt ≈ 0.4 (overlap past the
// guard at 0.3). The validator bounds the time step by the elastic contact
// time only and does not look at damping, so it accepts γ·dt = 1. What holds:
//  - at γ·dt = 0.2 both integrators run stably with bounded observables;
//  - at γ·dt = 1 a run is never silent garbage nor a crash: it either stays
//    bounded or the run-time guard (check_health, at the runner's 1 ms samples)
//    stops it with a message that names a time step.
// The up-front refusal the validator should give is the DISABLED_ test below.
Scene strongly_damped(IntegratorKind integrator, double gamma_dt) {
  Scene scene = small_bed(150);
  scene.integrator = integrator;
  scene.switches.vibration = false;
  scene.grain.gamma_n = scene.grain.gamma_s = gamma_dt / scene.time_step;
  scene.wall.gamma_n = scene.wall.gamma_s = gamma_dt / scene.time_step;
  return scene;
}

// At the validator's damping bound each integrator stays physical on every
// bed tried: no grain outruns the fall. Gear is not at γ·dt = 0.15 (grains
// reach tens of m/s on most beds), which the validator once accepted.
TEST(HardCases, StrongDampingStableAtTheValidatorsBound) {
  for (IntegratorKind integrator : {IntegratorKind::gear, IntegratorKind::verlet}) {
    const char* name = integrator == IntegratorKind::gear ? "gear" : "verlet";
    for (std::uint64_t seed : {1, 2, 3}) {
      Scene scene = strongly_damped(integrator, 0.99 * max_damping_per_step(integrator));
      scene.bed.seed = seed;
      SCOPED_TRACE(std::string(name) + " seed " + std::to_string(seed));
      ASSERT_TRUE(check_scene(scene).empty()) << check_scene(scene).front();
      Particles bed = insert_bed(scene);
      const double top = *std::max_element(bed.position.z.begin(), bed.position.z.end());
      Simulation sim(scene, bed);
      // Without vibration the fall is the only energy: Σ m g z(0).
      double fall_energy = 0;
      for (std::size_t i = 0; i < sim.particles().size(); ++i)
        fall_energy += sim.particles().mass(i) * scene.gravity * sim.particles().position.z[i];
      const Envelope e =
          run_checked(sim, std::llround((std::sqrt(2 * top / scene.gravity) + 0.05) / scene.time_step), 200);
      report((std::string("damping at the bound (") + name + ")").c_str(), e, fall_energy);
      ASSERT_FALSE(e.failure) << *e.failure;
      EXPECT_LT(e.max_overlap, HealthLimits{}.max_overlap);
      EXPECT_LT(e.max_kinetic, fall_energy);
      EXPECT_GT(e.min_height, 0);
    }
  }
  EXPECT_FALSE(check_scene(strongly_damped(IntegratorKind::gear, 0.15)).empty());
}

TEST(HardCases, StrongDampingAtGammaDtOneStableOrStoppedWithAReason) {
  for (IntegratorKind integrator : {IntegratorKind::gear, IntegratorKind::verlet}) {
    const Scene scene = strongly_damped(integrator, 1.0);
    const char* name = integrator == IntegratorKind::gear ? "gear" : "verlet";
    SCOPED_TRACE(name);
    const bool refused = !check_scene(scene).empty();
    std::printf("gamma dt = 1 (%s): validator %s\n", name, refused ? "refuses" : "accepts");
    if (refused) continue;
    Particles bed = insert_bed(scene);
    const double top = *std::max_element(bed.position.z.begin(), bed.position.z.end());
    Simulation sim(scene, bed);
    std::optional<std::string> stopped;
    const std::int64_t every = std::llround(1e-3 / scene.time_step);  // the runner's sample interval
    const auto steps = std::llround((std::sqrt(2 * top / scene.gravity) + 0.05) / scene.time_step);
    for (std::int64_t done = 0; done < steps && !stopped; done += every) {
      sim.advance(every);
      stopped = check_health(sim, observe(sim));
    }
    if (stopped) {
      std::printf("gamma dt = 1 (%s): stopped at step %lld: %s\n", name, (long long)sim.step(), stopped->c_str());
      EXPECT_NE(stopped->find("try a smaller time step, e.g. dt = "), std::string::npos) << *stopped;
    } else {
      const Observation o = observe(sim);
      std::printf("gamma dt = 1 (%s): stable, max overlap %.3f\n", name, o.max_overlap);
      EXPECT_LT(o.max_overlap, HealthLimits{}.max_overlap);
    }
  }
}

// The paper's modulus read literally (1e4 Pa, walls 4e4): at the paper's 5 µs
// every contact spans hundreds of steps, yet shaking at Γ = 28 drives the bottom
// grains into the floor beyond Hertz's range within milliseconds. The guard stops
// the run, and its remedy is the material, not a time step (a smaller step
// would change nothing; a larger one is no remedy).
TEST(HardCases, LiteralModulusStoppedAsTooSoftNotAsATimeStepProblem) {
  Scene scene = small_bed(300);
  scene.grain.modulus = 1e4;
  scene.wall.modulus = 4e4;
  scene.vibration.frequency = 60;
  ASSERT_TRUE(check_scene(scene).empty()) << check_scene(scene).front();
  Simulation sim(scene, settle(scene).particles);
  std::optional<std::string> stopped;
  const std::int64_t every = std::llround(1e-3 / scene.time_step);  // the runner's sample interval
  for (int sample = 0; sample < 50 && !stopped; ++sample) {
    sim.advance(every);
    stopped = check_health(sim, observe(sim));
  }
  ASSERT_TRUE(stopped) << "overlap stayed below " << HealthLimits{}.max_overlap << " R for 50 ms at 1e4 Pa, 60 Hz";
  std::printf("literal modulus: %s\n", stopped->c_str());
  EXPECT_NE(stopped->find("overlap reached"), std::string::npos) << *stopped;
  EXPECT_NE(stopped->find("raise the grain and wall moduli"), std::string::npos) << *stopped;
  EXPECT_EQ(stopped->find("time step, e.g."), std::string::npos) << *stopped;
}

// What the validator should do and does not yet: refuse γ·dt beyond what the
// integrator tolerates (Gear ≈ 0.2-0.3, measured above) with the path
// /scene/grain/gamma_n (or the time step) and the largest stable value.
TEST(HardCases, StrongDampingBeyondGearLimitRefusedUpFront) {
  const Scene scene = strongly_damped(IntegratorKind::gear, 1.0);
  const auto problems = check_scene(scene);
  ASSERT_FALSE(problems.empty()) << "gear with γ_n·dt = 1 blows up within ~3000 steps yet passes check_scene";
  EXPECT_NE(problems.front().find("gamma_n"), std::string::npos) << problems.front();
}

// Grains fired radially at 5 m/s into the lateral wall (and 30° off the radius),
// with the paper's materials: no tunnelling, at the paper's step and at the
// validator's step for that impact speed. Every centre stays inside the cylinder,
// the deepest wall overlap stays within twice the elastic Hertz estimate, and no
// grain comes back faster than it was fired.
TEST(HardCases, FiredAtTheLateralWallAtFiveMetresPerSecond) {
  const double speed = 5;
  Scene scene = small_bed(1000);
  scene.switches.vibration = false;
  scene.bed.intruders.clear();
  for (double dt : {5e-6, 0.0}) {
    if (dt == 0) dt = stable_time_step(scene, speed);
    scene.time_step = dt;
    Particles p;
    const double r = 7.5e-4;
    int k = 0;
    for (int level = 0; level < 4; ++level)
      for (int around = 0; around < 8; ++around, ++k) {
        const double phi = 2 * std::numbers::pi * around / 8 + 0.3 * level;
        const double z = 0.002 + 0.003 * level;
        p.add(r, scene.bed.density, 0.004 * std::cos(phi), 0.004 * std::sin(phi), z);
        const double tilt = (k % 2) ? std::numbers::pi / 6 : 0.0;  // every other one 30° off the radius
        p.velocity.x[k] = speed * std::cos(phi + tilt);
        p.velocity.y[k] = speed * std::sin(phi + tilt);
      }
    p.grain_count = p.size();
    Simulation sim(scene, p);
    // Fired energy plus the fall: collisions between the grains only dissipate.
    double energy = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      energy += p.mass(i) * (0.5 * speed * speed + scene.gravity * p.position.z[i]);
    const Envelope e = run_checked(sim, std::llround(0.004 / dt), 1);
    SCOPED_TRACE("dt = " + std::to_string(dt));
    report("fired at 5 m/s", e, energy);
    ASSERT_FALSE(e.failure) << *e.failure;
    const double bound = 2 * wall_impact_overlap(scene, r, speed);
    EXPECT_LT(e.max_wall_penetration, bound);
    EXPECT_LT(e.max_wall_penetration, 1.0) << "a centre left the cylinder";
    EXPECT_LT(e.max_kinetic, energy);
    EXPECT_GT(e.max_wall_penetration, 0) << "the grains should have reached the wall";
  }
}

// 20 000 grains poured as a column into the paper's 10 mm cylinder (about half a
// metre of loose insertion). Settling it fully takes ~0.4 s simulated (10⁹
// particle-steps, minutes): this checks the first 4000 steps (20 ms), when the lowest
// grains have landed and the column starts to load them. Bound on the overlap: the
// larger of the static Hertz overlap of the smallest pair carrying a whole vertical
// stack of the heaviest grains (insertion height / smallest diameter of them), and
// twice the elastic impact overlap of that pair at the window's free-fall speed.
TEST(HardCases, TwentyThousandGrainColumnSettles) {
  Scene scene;
  scene.bed.grain_count = 20000;
  scene.bed.intruders.clear();
  scene.switches.vibration = false;
  ASSERT_TRUE(check_scene(scene).empty()) << check_scene(scene).front();
  Particles bed = insert_bed(scene);
  const double top = *std::max_element(bed.position.z.begin(), bed.position.z.end());
  Simulation sim(scene, std::move(bed));
  const std::int64_t steps = 4000;
  const double r = scene.bed.radius_min;
  const double stack = top / (2 * r) * sphere_mass(scene.bed.radius_max, scene.bed.density) * scene.gravity;
  const double static_overlap = std::pow(stack / hertz_prefactor(scene.grain.modulus, r, r), 2.0 / 3.0) / r;
  const double impact = 2 * pair_impact_overlap(scene.grain, r, scene.bed.density,
                                                2 * scene.gravity * double(steps) * scene.time_step);
  const double bound = std::max(static_overlap, impact);
  const Envelope e = run_checked(sim, steps, 500);
  report("20 000-grain column", e, 0);
  std::printf("20 000-grain column: overlap bound %.4f (static stack %.4f, impact %.4f), column top %.3f m\n", bound,
              static_overlap, impact, top);
  ASSERT_FALSE(e.failure) << *e.failure;
  EXPECT_LT(e.max_overlap, bound);
  EXPECT_LT(e.max_wall_penetration, 0.25);
  EXPECT_GT(e.min_height, 0);
  // Nothing moves faster than free fall over the window allows (plus the floor's rebound).
  EXPECT_LT(e.max_speed, 2 * scene.gravity * sim.time() + 0.1);
}

// A time step above the stable bound is refused by check_scene, naming the
// JSON path and the largest stable step; that step is accepted, and 11 % above it
// is not (the printed bound is rounded down to two digits).
TEST(HardCases, TimeStepAboveStableBoundRefusedWithTheNumber) {
  Scene scene;
  scene.time_step = 2e-5;
  const auto problems = time_step_problems(scene);
  ASSERT_EQ(problems.size(), 1u);
  std::printf("refusal: %s\n", problems[0].c_str());
  EXPECT_NE(problems[0].find("/scene/time_step = 2e-05 s"), std::string::npos) << problems[0];
  const std::optional<double> bound = stated_bound(problems[0]);
  ASSERT_TRUE(bound) << problems[0];
  scene.time_step = *bound;
  EXPECT_TRUE(time_step_problems(scene).empty()) << "the stated bound must itself be accepted";
  scene.time_step = 1.11 * *bound;
  EXPECT_FALSE(time_step_problems(scene).empty());
  // The same through a spec file's parser: a SpecError that carries the message.
  const nlohmann::json spec = {{"name", "too_coarse"},
                               {"scene", {{"time_step", 2e-5}}},
                               {"run", {{"shake_time", 0.1}}},
                               {"grid", nlohmann::json::array()}};
  try {
    parse_spec(spec, "too_coarse.json");
    ADD_FAILURE() << "a spec with time_step 2e-5 was accepted";
  } catch (const SpecError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("/scene/time_step"), std::string::npos) << what;
    EXPECT_NE(what.find("largest stable step"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace segsweep
