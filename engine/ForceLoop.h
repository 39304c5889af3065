#pragma once
// Contact forces and torques on every particle, as accelerations. One
// instantiation per set of active effects: an effect that is off has no branch
// and reads no memory here (rotation off never touches an Ω array).
//
// Two passes in one parallel region: each pair's force is computed once, by
// the pair's owner, which sums it into its own total and stores it for the
// partner; then each particle gathers its partner pairs in a fixed order and
// adds its wall contacts and gravity. Same bits for any thread count, no atomics.
//
// Walls are smeared wall grains (DESIGN §1): a grain touching the floor or the
// cylinder's inner surface meets a sphere of radius R_w, infinitely massive, not
// rotating, moving with the container. Contact begins at the inner surface, so
// ξ = R_i − d for a surface at distance d from the centre; R_eff pairs R_i with
// R_w, the reduced mass is m_i, and the wall velocity (0, 0, ż) replaces v_j.

#include <omp.h>

#include <Eigen/Core>
#include <cstdint>

#include "PeriodicImage.h"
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

// Per-pair quantities that only change when the lists are rebuilt, and the
// per-pair results of the first pass.
struct PairData {
  std::vector<double> stiffness, reduced_mass;  // Y_ij, m_ij
  Vec3Array force;                              // on the pair's owner
  Vec3Array shear_moment;                       // n × S; the torque on either body is −R n × S
  Vec3Array owner_force, owner_moment;          // per particle: sums over the pairs it owns

  void prepare(const Particles& p, const NeighborList& list, const ForceParameters& k, bool rotation) {
    const std::size_t pairs = list.pair_count();
    stiffness.resize(pairs), reduced_mass.resize(pairs);
    const int n = int(p.size());
    force.resize(pairs), owner_force.resize(n);
    if (rotation) shear_moment.resize(pairs), owner_moment.resize(n);
    const int* offsets = list.offsets().data();
    const int* partners = list.partners().data();
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i)
      for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
        const int j = partners[e];
        stiffness[e] = contact::hertz_stiffness(k.grain.modulus, k.inv_radius[i], k.inv_radius[j]);
        reduced_mass[e] = contact::reduced_mass(p.inv_mass[i], p.inv_mass[j]);
      }
  }
};

namespace detail {

using contact::Vec3;

struct ContactResult {
  Vec3 force = Vec3::Zero();
  Vec3 shear_moment = Vec3::Zero();  // n × S
};

// One contact's force on particle i and n × S; `spin` is R_i Ω_i + R_j Ω_j.
template <bool Friction, bool Rotation>
[[gnu::always_inline]] inline ContactResult contact_force(double overlap, const Vec3& n,
                                                          const Vec3& relative_velocity,
                                                          const Vec3& spin, double stiffness,
                                                          double reduced_mass, const Material& material,
                                                          double normal_floor) {
  ContactResult out;
  const double normal_speed = relative_velocity.dot(n);
  const double normal = contact::normal_force(stiffness, overlap, material.gamma_n, reduced_mass,
                                              normal_speed, normal_floor);
  out.force = normal * n;
  if constexpr (Friction) {
    Vec3 sliding = contact::sliding_velocity(relative_velocity, n, normal_speed);
    if constexpr (Rotation) sliding += n.cross(spin);
    const Vec3 shear =
        contact::shear_force(sliding, material.gamma_s, reduced_mass, material.friction, normal);
    out.force += shear;
    if constexpr (Rotation) out.shear_moment = n.cross(shear);
  }
  return out;
}

inline Vec3 load(const Vec3Array& a, int i) { return Vec3(a.x[i], a.y[i], a.z[i]); }
inline void store(Vec3Array& a, int i, const Vec3& v) { a.x[i] = v.x(), a.y[i] = v.y(), a.z[i] = v.z(); }

template <bool Rotation, bool GrainFriction, bool Periodic>
void pair_pass(const Particles& p, const NeighborList& list, const ForceParameters& k, PairData& pairs) {
  const int n = int(p.size());
  const int* offsets = list.offsets().data();
  const int* partners = list.partners().data();
  const double side = k.periodic_side;
#pragma omp for schedule(static)
  for (int i = 0; i < n; ++i) {
    const Vec3 ri = load(p.position, i), vi = load(p.velocity, i);
    const double radius_i = p.radius[i];
    Vec3 spin_i = Vec3::Zero();
    if constexpr (Rotation) spin_i = radius_i * load(p.omega, i);
    Vec3 force = Vec3::Zero(), moment = Vec3::Zero();
    for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
      const int j = partners[e];
      Vec3 d = ri - load(p.position, j);
      if constexpr (Periodic) {
        d.x() = minimum_image(d.x(), side);
        d.y() = minimum_image(d.y(), side);
      }
      const double reach = radius_i + p.radius[j];
      const double distance2 = d.squaredNorm();
      ContactResult c;
      if (distance2 < reach * reach) {
        const double distance = std::sqrt(distance2);
        Vec3 spin = spin_i;
        if constexpr (Rotation) spin += p.radius[j] * load(p.omega, j);
        c = contact_force<GrainFriction, Rotation>(reach - distance, d * (1.0 / distance),
                                                   vi - load(p.velocity, j), spin, pairs.stiffness[e],
                                                   pairs.reduced_mass[e], k.grain, k.normal_floor);
      }
      store(pairs.force, e, c.force);
      force += c.force;
      if constexpr (Rotation) store(pairs.shear_moment, e, c.shear_moment), moment += c.shear_moment;
    }
    store(pairs.owner_force, i, force);
    if constexpr (Rotation) store(pairs.owner_moment, i, moment);
  }
}

template <bool Gravity, bool Rotation, bool WallFriction, bool LateralWall>
void gather_pass(const Particles& p, const NeighborList& list, const ForceParameters& k,
                 const PairData& pairs, WallMotion wall, Vec3Array& acceleration,
                 Vec3Array& angular_acceleration, int begin, int end) {
  const int* reverse_offsets = list.reverse_offsets().data();
  const int* reverse_pairs = list.reverse_pairs().data();
  const Vec3 wall_velocity(0, 0, wall.velocity);
  for (int i = begin; i < end; ++i) {
    Vec3 force = load(pairs.owner_force, i), moment = Vec3::Zero();
    if constexpr (Rotation) moment = load(pairs.owner_moment, i);
    for (int r = reverse_offsets[i]; r < reverse_offsets[i + 1]; ++r) {
      const int e = reverse_pairs[r];
      force -= load(pairs.force, e);
      if constexpr (Rotation) moment += load(pairs.shear_moment, e);
    }

    const Vec3 ri = load(p.position, i), vi = load(p.velocity, i);
    const double radius_i = p.radius[i], inv_radius_i = k.inv_radius[i];
    const double mass_i = 1.0 / p.inv_mass[i];
    Vec3 spin_i = Vec3::Zero();
    if constexpr (Rotation) spin_i = radius_i * load(p.omega, i);
    const double floor_overlap = radius_i - (ri.z() - wall.z);
    if (floor_overlap > 0) {
      const ContactResult c = contact_force<true, Rotation>(
          floor_overlap, Vec3(0, 0, 1), vi - wall_velocity, spin_i,
          contact::hertz_stiffness(k.wall.modulus, inv_radius_i, k.inv_wall_radius), mass_i, k.wall,
          k.normal_floor);
      force += c.force, moment += c.shear_moment;
    }
    if constexpr (LateralWall) {
      const double axial = std::sqrt(ri.x() * ri.x() + ri.y() * ri.y());
      const double lateral_overlap = radius_i - (k.cylinder_radius - axial);
      if (lateral_overlap > 0) {
        const ContactResult c = contact_force<WallFriction, Rotation>(
            lateral_overlap, Vec3(-ri.x() / axial, -ri.y() / axial, 0), vi - wall_velocity, spin_i,
            contact::hertz_stiffness(k.wall.modulus, inv_radius_i, k.inv_wall_radius), mass_i, k.wall,
            k.normal_floor);
        force += c.force, moment += c.shear_moment;
      }
    }

    Vec3 a = force * p.inv_mass[i];
    if constexpr (Gravity) a.z() -= k.gravity;
    store(acceleration, i, a);
    if constexpr (Rotation) store(angular_acceleration, i, (-radius_i * p.inv_inertia[i]) * moment);
  }
}

}  // namespace detail

// The same contiguous block of particles for a thread in every phase of a
// step, so that a thread integrates the particles whose forces it gathered
// without waiting for the others.
inline void thread_block(int n, int& begin, int& end) {
  const int t = omp_get_thread_num(), threads = omp_get_num_threads();
  begin = int(std::int64_t(n) * t / threads), end = int(std::int64_t(n) * (t + 1) / threads);
}

// Inside a parallel region: every pair's force (then a barrier: partners read
// them), then the accelerations of this thread's block. `Then(begin, end)` runs
// on the block right after, with no barrier between.
template <bool Gravity, bool Rotation, bool GrainFriction, bool WallFriction, bool LateralWall,
          bool Periodic, class Then>
void accelerate_in_region(const Particles& p, const NeighborList& list, const ForceParameters& k,
                          PairData& pairs, WallMotion wall, Vec3Array& acceleration,
                          Vec3Array& angular_acceleration, Then&& then) {
  detail::pair_pass<Rotation, GrainFriction, Periodic>(p, list, k, pairs);
  int begin, end;
  thread_block(int(p.size()), begin, end);
  detail::gather_pass<Gravity, Rotation, WallFriction, LateralWall>(p, list, k, pairs, wall, acceleration,
                                                                     angular_acceleration, begin, end);
  then(begin, end);
}

template <bool Gravity, bool Rotation, bool GrainFriction, bool WallFriction, bool LateralWall,
          bool Periodic>
void compute_accelerations(const Particles& p, const NeighborList& list, const ForceParameters& k,
                           PairData& pairs, WallMotion wall, Vec3Array& acceleration,
                           Vec3Array& angular_acceleration) {
#pragma omp parallel
  accelerate_in_region<Gravity, Rotation, GrainFriction, WallFriction, LateralWall, Periodic>(
      p, list, k, pairs, wall, acceleration, angular_acceleration, [](int, int) {});
}

}  // namespace segsweep
