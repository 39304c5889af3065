#pragma once
// Contact forces and torques on every particle, as accelerations. One
// instantiation per set of active effects: an effect that is off has no branch
// and reads no memory here (rotation off never touches an Ω array).
//
// Two passes in one parallel region: each pair's force is computed once, by
// the thread of the pair's owner, and stored; then each particle gathers the
// pairs it owns and those it is partner in, in a fixed order, and adds its wall
// contacts and gravity. Same bits for any thread count, no atomics.
//
// Walls are smeared wall grains (DESIGN §1): a grain touching the floor or the
// cylinder's inner surface meets a sphere of radius R_w, infinitely massive, not
// rotating, moving with the container. Contact begins at the inner surface, so
// ξ = R_i − d for a surface at distance d from the centre; R_eff pairs R_i with
// R_w, the reduced mass is m_i, and the wall velocity (0, 0, ż) replaces v_j.

#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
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
  // The pairs in contact this step, compacted within each thread's own range of
  // pairs, with both bodies, and their results before they are scattered to the
  // pairs: the force kernel runs over contacts only, in SIMD lanes.
  std::vector<int> contact_pair, contact_owner, contact_partner;
  Vec3Array contact_force, contact_moment;

  void prepare(const Particles& p, const NeighborList& list, const ForceParameters& k, bool rotation) {
    const std::size_t pairs = list.pair_count();
    stiffness.resize(pairs), reduced_mass.resize(pairs);
    contact_pair.resize(pairs), contact_owner.resize(pairs), contact_partner.resize(pairs);
    const int n = int(p.size());
    force.resize(pairs), contact_force.resize(pairs);
    if (rotation) shear_moment.resize(pairs), contact_moment.resize(pairs);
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

// The same contiguous block of particles for a thread in every phase of a
// step, so that a thread integrates the particles whose forces it gathered
// without waiting for the others.
inline void thread_block(int n, int& begin, int& end) {
  const int t = omp_get_thread_num(), threads = omp_get_num_threads();
  begin = int(std::int64_t(n) * t / threads), end = int(std::int64_t(n) * (t + 1) / threads);
}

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

// Two loops over this thread's block of owners. The first finds the listed
// pairs in contact and compacts them; the second, free of the unpredictable
// contact branch, computes their forces in SIMD lanes (on plain components:
// the vectoriser sees through no Eigen temporaries, nor through stores to
// scattered pairs, which a third loop makes). Pairs out of contact keep a
// zero force. The arithmetic is contact_force's, operation for operation.
template <bool Rotation, bool GrainFriction, bool Periodic>
void pair_pass(const Particles& p, const NeighborList& list, const ForceParameters& k, PairData& pairs) {
  int begin, end;
  thread_block(int(p.size()), begin, end);
  const int* offsets = list.offsets().data();
  const int* partners = list.partners().data();
  const int first = offsets[begin], last = offsets[end];
  const double side = k.periodic_side;
  const double *__restrict px = p.position.x.data(), *__restrict py = p.position.y.data(),
                           *__restrict pz = p.position.z.data();
  const double *__restrict vx = p.velocity.x.data(), *__restrict vy = p.velocity.y.data(),
                           *__restrict vz = p.velocity.z.data();
  const Vec3Array& spin = Rotation ? p.omega : p.velocity;  // read only with rotation
  const double *__restrict wx = spin.x.data(), *__restrict wy = spin.y.data(), *__restrict wz = spin.z.data();
  const double* __restrict radius = p.radius.data();
  auto separation = [=](int i, int j, double& dx, double& dy, double& dz) {
    dx = px[i] - px[j], dy = py[i] - py[j], dz = pz[i] - pz[j];
    if constexpr (Periodic) dx = minimum_image(dx, side), dy = minimum_image(dy, side);
  };

  int* __restrict contact_pair = pairs.contact_pair.data() + first;
  int* __restrict contact_owner = pairs.contact_owner.data() + first;
  int* __restrict contact_partner = pairs.contact_partner.data() + first;
  int contacts = 0;
  for (int i = begin; i < end; ++i)
    for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
      const int j = partners[e];
      const double reach = radius[i] + radius[j];
      double dx, dy, dz;
      separation(i, j, dx, dy, dz);
      contact_pair[contacts] = e, contact_owner[contacts] = i, contact_partner[contacts] = j;
      contacts += dx * dx + dy * dy + dz * dz < reach * reach;
    }

  const double* __restrict stiffness = pairs.stiffness.data();
  const double* __restrict reduced_mass = pairs.reduced_mass.data();
  double *__restrict fx = pairs.contact_force.x.data() + first, *__restrict fy = pairs.contact_force.y.data() + first,
                     *__restrict fz = pairs.contact_force.z.data() + first;
  Vec3Array& moments = Rotation ? pairs.contact_moment : pairs.contact_force;  // written only with rotation
  double *__restrict mx = moments.x.data() + first, *__restrict my = moments.y.data() + first,
                     *__restrict mz = moments.z.data() + first;
  const Material grain = k.grain;
  const double normal_floor = k.normal_floor;
#pragma omp simd
  for (int c = 0; c < contacts; ++c) {
    const int e = contact_pair[c], i = contact_owner[c], j = contact_partner[c];
    double dx, dy, dz;
    separation(i, j, dx, dy, dz);
    const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv = 1.0 / distance;
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
    const double ux = vx[i] - vx[j], uy = vy[i] - vy[j], uz = vz[i] - vz[j];
    const double normal_speed = ux * nx + uy * ny + uz * nz;
    const double normal = contact::normal_force(stiffness[e], radius[i] + radius[j] - distance, grain.gamma_n,
                                                reduced_mass[e], normal_speed, normal_floor);
    double force_x = normal * nx, force_y = normal * ny, force_z = normal * nz;
    if constexpr (GrainFriction) {
      double sx = ux - normal_speed * nx, sy = uy - normal_speed * ny, sz = uz - normal_speed * nz;
      if constexpr (Rotation) {
        const double ox = radius[i] * wx[i] + radius[j] * wx[j], oy = radius[i] * wy[i] + radius[j] * wy[j],
                     oz = radius[i] * wz[i] + radius[j] * wz[j];
        sx += ny * oz - nz * oy, sy += nz * ox - nx * oz, sz += nx * oy - ny * ox;
      }
      const double scale = contact::shear_scale(std::sqrt(sx * sx + sy * sy + sz * sz), grain.gamma_s,
                                                reduced_mass[e], grain.friction, normal);
      const double tx = -scale * sx, ty = -scale * sy, tz = -scale * sz;
      force_x += tx, force_y += ty, force_z += tz;
      if constexpr (Rotation) mx[c] = ny * tz - nz * ty, my[c] = nz * tx - nx * tz, mz[c] = nx * ty - ny * tx;
    }
    fx[c] = force_x, fy[c] = force_y, fz[c] = force_z;
  }

  auto scatter = [&](const double* per_contact, std::vector<double>& per_pair) {
    std::fill(per_pair.begin() + first, per_pair.begin() + last, 0.0);
    for (int c = 0; c < contacts; ++c) per_pair[contact_pair[c]] = per_contact[c];
  };
  scatter(fx, pairs.force.x), scatter(fy, pairs.force.y), scatter(fz, pairs.force.z);
  if constexpr (Rotation)
    scatter(mx, pairs.shear_moment.x), scatter(my, pairs.shear_moment.y), scatter(mz, pairs.shear_moment.z);
}

template <bool Gravity, bool Rotation, bool WallFriction, bool LateralWall>
void gather_pass(const Particles& p, const NeighborList& list, const ForceParameters& k,
                 const PairData& pairs, WallMotion wall, Vec3Array& acceleration,
                 Vec3Array& angular_acceleration, int begin, int end) {
  const int* offsets = list.offsets().data();
  const int* reverse_offsets = list.reverse_offsets().data();
  const int* reverse_pairs = list.reverse_pairs().data();
  const Vec3 wall_velocity(0, 0, wall.velocity);
  for (int i = begin; i < end; ++i) {
    Vec3 force = Vec3::Zero(), moment = Vec3::Zero();
    for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
      force += load(pairs.force, e);
      if constexpr (Rotation) moment += load(pairs.shear_moment, e);
    }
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

// Inside a parallel region: every pair's force (then a barrier: partners read
// them), then the accelerations of this thread's block. `Then(begin, end)` runs
// on the block right after, with no barrier between.
template <bool Gravity, bool Rotation, bool GrainFriction, bool WallFriction, bool LateralWall,
          bool Periodic, class Then>
void accelerate_in_region(const Particles& p, const NeighborList& list, const ForceParameters& k,
                          PairData& pairs, WallMotion wall, Vec3Array& acceleration,
                          Vec3Array& angular_acceleration, Then&& then) {
  detail::pair_pass<Rotation, GrainFriction, Periodic>(p, list, k, pairs);
#pragma omp barrier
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
