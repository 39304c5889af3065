#include "Collision.h"

#include <cmath>
#include <numbers>

#include "ContactLaw.h"
#include "Simulation.h"

namespace segsweep {

double hertz_contact_time(const Material& material, double radius_i, double radius_j, double mass_i,
                          double mass_j, double speed) {
  const double stiffness = contact::hertz_stiffness(material.modulus, 1 / radius_i, 1 / radius_j);
  return contact::hertz_contact_time(stiffness, contact::reduced_mass(1 / mass_i, 1 / mass_j), speed);
}

namespace {

// Normal overlap, normal approach speed and total normal force of the pair now.
struct NormalState {
  double overlap, speed, force;
};

NormalState normal_state(const Simulation& sim, const CollisionSetup& s) {
  const Particles& p = sim.particles();
  if (s.wall) {
    const Material& m = s.scene.wall;
    const double overlap = p.radius[0] - p.position.z[0];
    const double speed = -p.velocity.z[0];
    const double stiffness =
        contact::hertz_stiffness(m.modulus, 1 / p.radius[0], 1 / s.scene.container.wall_radius);
    const double force = overlap > 0 ? contact::normal_force(stiffness, overlap, m.gamma_n, p.mass(0),
                                                             -speed, -INFINITY)
                                     : 0.0;
    return {overlap, speed, force};
  }
  const Material& m = s.scene.grain;
  const double overlap = p.radius[0] + p.radius[1] - (p.position.x[1] - p.position.x[0]);
  const double speed = p.velocity.x[0] - p.velocity.x[1];
  const double stiffness = contact::hertz_stiffness(m.modulus, 1 / p.radius[0], 1 / p.radius[1]);
  const double reduced = contact::reduced_mass(p.inv_mass[0], p.inv_mass[1]);
  const double force =
      overlap > 0 ? contact::normal_force(stiffness, overlap, m.gamma_n, reduced, -speed, -INFINITY) : 0.0;
  return {overlap, speed, force};
}

}  // namespace

CollisionResult collide(const CollisionSetup& s) {
  Scene scene = s.scene;
  scene.container.kind = ContainerKind::open;
  scene.switches.gravity = false;
  scene.switches.vibration = false;
  scene.clamp_attractive_normal = false;
  scene.bed.intruders.clear();

  Particles p;
  const double dt = scene.time_step;
  // Contact begins one step after the start: the approach costs nothing.
  const double gap = 0.5 * s.speed * dt;
  if (s.wall) {
    p.add(s.radius_a, s.density, 0, 0, s.radius_a + gap);
    p.velocity.z[0] = -s.speed;
  } else {
    const double high = 1.0;  // far above the floor
    p.add(s.radius_a, s.density, -s.radius_a, 0, high);
    p.add(s.radius_b, s.density, s.radius_b + gap, 0, high);
    const double ma = p.mass(0), mb = p.mass(1);
    p.velocity.x[0] = s.speed * mb / (ma + mb);
    p.velocity.x[1] = -s.speed * ma / (ma + mb);
  }
  p.grain_count = p.size();
  Simulation sim(scene, std::move(p));

  CollisionResult result;
  result.time_step = dt;
  const double start = gap / s.speed;
  NormalState previous = normal_state(sim, s);
  bool ended = false;
  const double hertz = s.wall ? hertz_contact_time(scene.wall, s.radius_a, scene.container.wall_radius,
                                                   sim.particles().mass(0), INFINITY, s.speed)
                            : hertz_contact_time(scene.grain, s.radius_a, s.radius_b,
                                                 sim.particles().mass(0), sim.particles().mass(1), s.speed);
  // A soft, strongly damped contact may never reopen: give up after 20 Hertz times.
  const auto limit = std::int64_t(20 * hertz / dt) + 100;
  for (std::int64_t k = 0; k < limit; ++k) {
    sim.advance(1);
    const NormalState now = normal_state(sim, s);
    result.max_overlap = std::max(result.max_overlap, now.overlap);
    if (!ended && now.overlap > 0 && now.force <= 0 && previous.force > 0) {
      // Linear interpolation to the instant the force vanishes.
      const double f = previous.force / (previous.force - now.force);
      result.contact_time = sim.time() - dt * (1 - f) - start;
      result.restitution = -(previous.speed + f * (now.speed - previous.speed)) / s.speed;
      ended = true;
    }
    if (now.overlap <= 0 && previous.overlap > 0) {
      const double f = previous.overlap / (previous.overlap - now.overlap);
      result.separation_restitution = -(previous.speed + f * (now.speed - previous.speed)) / s.speed;
      result.separated = true;
      if (!ended) {  // no damping: the force vanishes exactly at separation
        result.contact_time = sim.time() - dt * (1 - f) - start;
        result.restitution = result.separation_restitution;
      }
      break;
    }
    previous = now;
  }
  return result;
}

}  // namespace segsweep
