#pragma once
// Contact forces and torques on every particle, as accelerations. One
// instantiation per set of active effects: an effect that is off has no branch
// and reads no memory here (rotation off never touches an Ω array).
//
// Walls are smeared wall grains (DESIGN §1): a grain touching the floor or the
// cylinder's inner surface meets a sphere of radius R_w, infinitely massive, not
// rotating, moving with the container. Contact begins at the inner surface, so
// ξ = R_i − d for a surface at distance d from the centre; R_eff pairs R_i with
// R_w, the reduced mass is m_i, and the wall velocity (0, 0, ż) replaces v_j.

#include <Eigen/Core>

#include "ContactLaw.h"
#include "NeighborList.h"
#include "Particles.h"
#include "Scene.h"
#include "WallMotion.h"

namespace segsweep {

struct ForceParameters {
  Material grain, wall;
  double inv_wall_radius;
  double cylinder_radius;
  double periodic_side;
  double gravity;
  double normal_floor;  // lower bound of the normal force: −∞ (paper) or 0 (clamped)
  const double* inv_radius;
};

namespace detail {

using contact::Vec3;

// Adds one contact's force and torque on particle i; `spin` is R_i Ω_i + R_j Ω_j.
template <bool Friction, bool Rotation>
inline void add_contact(double overlap, const Vec3& n, const Vec3& relative_velocity,
                        const Vec3& spin, double stiffness, double reduced_mass,
                        const Material& material, double normal_floor, double radius_i, Vec3& force,
                        Vec3& torque) {
  const double normal_speed = relative_velocity.dot(n);
  const double normal = contact::normal_force(stiffness, overlap, material.gamma_n, reduced_mass,
                                              normal_speed, normal_floor);
  force += normal * n;
  if constexpr (Friction) {
    Vec3 sliding = contact::sliding_velocity(relative_velocity, n, normal_speed);
    if constexpr (Rotation) sliding += n.cross(spin);
    const Vec3 shear =
        contact::shear_force(sliding, material.gamma_s, reduced_mass, material.friction, normal);
    force += shear;
    if constexpr (Rotation) torque += contact::shear_torque(radius_i, n, shear);
  }
}

}  // namespace detail

template <bool Gravity, bool Rotation, bool GrainFriction, bool WallFriction, bool LateralWall,
          bool Periodic>
void compute_accelerations(const Particles& p, const NeighborList& list, const ForceParameters& k,
                           WallMotion wall, Vec3Array& acceleration,
                           Vec3Array& angular_acceleration) {
  using detail::Vec3;
  const int n = int(p.size());
  const Vec3Array& r = p.position;
  const Vec3Array& v = p.velocity;
  const Vec3Array& w = p.omega;
  const int* offsets = list.offsets().data();
  const int* neighbors = list.neighbors().data();
  const double side = k.periodic_side;
  const Vec3 wall_velocity(0, 0, wall.velocity);

#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) {
    const Vec3 ri(r.x[i], r.y[i], r.z[i]);
    const Vec3 vi(v.x[i], v.y[i], v.z[i]);
    const double radius_i = p.radius[i], inv_radius_i = k.inv_radius[i];
    const double inv_mass_i = p.inv_mass[i];
    Vec3 spin_i = Vec3::Zero();
    if constexpr (Rotation) spin_i = radius_i * Vec3(w.x[i], w.y[i], w.z[i]);
    Vec3 force = Vec3::Zero(), torque = Vec3::Zero();

    for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
      const int j = neighbors[e];
      Vec3 d = ri - Vec3(r.x[j], r.y[j], r.z[j]);
      if constexpr (Periodic) {
        d.x() -= side * std::floor(d.x() / side + 0.5);
        d.y() -= side * std::floor(d.y() / side + 0.5);
      }
      const double reach = radius_i + p.radius[j];
      const double distance2 = d.squaredNorm();
      if (distance2 >= reach * reach) continue;
      const double distance = std::sqrt(distance2);
      Vec3 spin = spin_i;
      if constexpr (Rotation) spin += p.radius[j] * Vec3(w.x[j], w.y[j], w.z[j]);
      detail::add_contact<GrainFriction, Rotation>(
          reach - distance, d / distance, vi - Vec3(v.x[j], v.y[j], v.z[j]), spin,
          contact::hertz_stiffness(k.grain.modulus, inv_radius_i, k.inv_radius[j]),
          contact::reduced_mass(inv_mass_i, p.inv_mass[j]), k.grain, k.normal_floor, radius_i, force,
          torque);
    }

    const double floor_overlap = radius_i - (ri.z() - wall.z);
    if (floor_overlap > 0) {
      detail::add_contact<true, Rotation>(floor_overlap, Vec3(0, 0, 1), vi - wall_velocity, spin_i,
                                          contact::hertz_stiffness(k.wall.modulus, inv_radius_i, k.inv_wall_radius), 1.0 / inv_mass_i,
                                          k.wall, k.normal_floor, radius_i, force, torque);
    }
    if constexpr (LateralWall) {
      const double axial = std::sqrt(ri.x() * ri.x() + ri.y() * ri.y());
      const double lateral_overlap = radius_i - (k.cylinder_radius - axial);
      if (lateral_overlap > 0) {
        const Vec3 inward(-ri.x() / axial, -ri.y() / axial, 0);
        detail::add_contact<WallFriction, Rotation>(
            lateral_overlap, inward, vi - wall_velocity, spin_i,
            contact::hertz_stiffness(k.wall.modulus, inv_radius_i, k.inv_wall_radius), 1.0 / inv_mass_i, k.wall, k.normal_floor,
            radius_i, force, torque);
      }
    }

    acceleration.x[i] = force.x() * inv_mass_i;
    acceleration.y[i] = force.y() * inv_mass_i;
    acceleration.z[i] = force.z() * inv_mass_i;
    if constexpr (Gravity) acceleration.z[i] -= k.gravity;
    if constexpr (Rotation) {
      angular_acceleration.x[i] = torque.x() * p.inv_inertia[i];
      angular_acceleration.y[i] = torque.y() * p.inv_inertia[i];
      angular_acceleration.z[i] = torque.z() * p.inv_inertia[i];
    }
  }
}

}  // namespace segsweep
