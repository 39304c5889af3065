#pragma once
// Contact forces and torques on every particle, as accelerations. One
// instantiation per set of active effects: an effect that is off has no branch
// and reads no memory here (rotation off never touches an Ω array).
//
// Each thread computes the forces on the particles of its own ThreadDomain:
// their neighbours in contact, in the list's fixed order, then their wall
// contacts and gravity. Same bits for any thread count, no atomics.
//
// Walls are smeared wall grains (DESIGN §1): a grain touching the floor or the
// cylinder's inner surface meets a sphere of radius R_w, infinitely massive, not
// rotating, moving with the container. Contact begins at the inner surface, so
// ξ = R_i − d for a surface at distance d from the centre; R_eff pairs R_i with
// R_w, the reduced mass is m_i, and the wall velocity (0, 0, ż) replaces v_j.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>

#include "PeriodicImage.h"
#include "ContactLaw.h"
#include "HotLoop.h"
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

// Neighbour lists of particles 0..count−1 of a particle set: `neighbors` from
// offsets[i] to offsets[i+1], in ascending order of the partners' indices in
// the whole bed (the summation order, whatever the local numbering).
struct ListView {
  const int* offsets;
  const int* neighbors;
  int count;
};

// Per-neighbour quantities that only change when the lists are rebuilt, and
// each step's contacts.
struct ContactData {
  std::vector<double> stiffness, reduced_mass;  // Y_ij, m_ij of each neighbour entry
  std::vector<double> reach2;                   // (R_i + R_j)²: in contact below it
  // The entries in contact this step, compacted within each thread's own range
  // of entries, with both bodies, and their force on the particle and n × S:
  // the force kernel runs over contacts only, in SIMD lanes.
  std::vector<int> contact_entry, contact_particle, contact_partner;
  std::vector<int> contacts_end;  // per particle, one past its last contact
  std::vector<int> touching;      // per particle, scratch of the sum pass
  Vec3Array contact_force, contact_moment;

  void prepare(const Particles& p, ListView list, const ForceParameters& k, bool rotation) {
    const std::size_t entries = std::size_t(list.offsets[list.count]);
    const int n = list.count;
    stiffness.resize(entries), reduced_mass.resize(entries), reach2.resize(entries);
    contact_entry.resize(entries), contact_particle.resize(entries), contact_partner.resize(entries);
    contacts_end.resize(n), touching.resize(n);
    contact_force.resize(entries);
    if (rotation) contact_moment.resize(entries);
    const int *offsets = list.offsets, *neighbors = list.neighbors;
    for (int i = 0; i < n; ++i)
      for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
        const int j = neighbors[e];
        stiffness[e] = contact::hertz_stiffness(k.grain.modulus, k.inv_radius[i], k.inv_radius[j]);
        reduced_mass[e] = contact::reduced_mass(p.inv_mass[i], p.inv_mass[j]);
        const double reach = p.radius[i] + p.radius[j];
        reach2[e] = reach * reach;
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

// Two loops over this thread's block. The first finds the listed neighbours
// in contact and compacts them; the second, free of the unpredictable contact
// branch, computes their forces in SIMD lanes (on plain components: the
// vectoriser sees through no Eigen temporaries). The arithmetic is
// contact_force's, operation for operation. Each contact is computed by both
// its bodies, each from its own side: every term is the other side's negated
// exactly (n × S is the same), so the two forces are equal and opposite to
// the last bit.
template <bool Rotation, bool GrainFriction, bool Periodic>
SEGSWEEP_HOT_LOOP void contact_pass(const Particles& p, ListView list, const ForceParameters& k,
                                    ContactData& data, int begin, int end) {
  const int *offsets = list.offsets, *neighbors = list.neighbors;
  const int first = offsets[begin];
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

  int* __restrict contact_entry = data.contact_entry.data() + first;
  int* __restrict contact_particle = data.contact_particle.data() + first;
  int* __restrict contact_partner = data.contact_partner.data() + first;
  int* __restrict contacts_end = data.contacts_end.data();
  const double* __restrict reach2 = data.reach2.data();
  int contacts = 0;
  for (int i = begin; i < end; ++i) {
    for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
      const int j = neighbors[e];
      double dx, dy, dz;
      separation(i, j, dx, dy, dz);
      contact_entry[contacts] = e, contact_particle[contacts] = i, contact_partner[contacts] = j;
      contacts += dx * dx + dy * dy + dz * dz < reach2[e];
    }
    contacts_end[i] = first + contacts;
  }

  const double* __restrict stiffness = data.stiffness.data();
  const double* __restrict reduced_mass = data.reduced_mass.data();
  double *__restrict fx = data.contact_force.x.data() + first, *__restrict fy = data.contact_force.y.data() + first,
                     *__restrict fz = data.contact_force.z.data() + first;
  Vec3Array& moments = Rotation ? data.contact_moment : data.contact_force;  // written only with rotation
  double *__restrict mx = moments.x.data() + first, *__restrict my = moments.y.data() + first,
                     *__restrict mz = moments.z.data() + first;
  const Material grain = k.grain;
  const double normal_floor = k.normal_floor;
#pragma omp simd
  for (int c = 0; c < contacts; ++c) {
    const int e = contact_entry[c], i = contact_particle[c], j = contact_partner[c];
    const double radius_i = radius[i], radius_j = radius[j];
    double dx, dy, dz;
    separation(i, j, dx, dy, dz);
    const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv = 1.0 / distance;
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
    const double ux = vx[i] - vx[j], uy = vy[i] - vy[j], uz = vz[i] - vz[j];
    const double normal_speed = ux * nx + uy * ny + uz * nz;
    const double normal = contact::normal_force(stiffness[e], radius_i + radius_j - distance, grain.gamma_n,
                                                reduced_mass[e], normal_speed, normal_floor);
    double force_x = normal * nx, force_y = normal * ny, force_z = normal * nz;
    if constexpr (GrainFriction) {
      double sx = ux - normal_speed * nx, sy = uy - normal_speed * ny, sz = uz - normal_speed * nz;
      if constexpr (Rotation) {
        const double ox = radius_i * wx[i] + radius_j * wx[j], oy = radius_i * wy[i] + radius_j * wy[j],
                     oz = radius_i * wz[i] + radius_j * wz[j];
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
}

// Sums each particle's contacts in list order, adds its wall contacts and
// gravity, and stores its accelerations. Most grains of a shaken bed touch
// nothing at a given step: a first loop, in SIMD lanes, gives every particle
// the accelerations of touching nothing and flags those that may touch a grain
// or a wall (a grain clear of the cylinder by a relative 1e-9 cannot, so it
// takes no square root); a second loop computes the flagged ones in full.
template <bool Gravity, bool Rotation, bool WallFriction, bool LateralWall>
SEGSWEEP_HOT_LOOP void sum_pass(const Particles& p, ListView list, const ForceParameters& k,
                                ContactData& data, WallMotion wall, Vec3Array& acceleration,
                                Vec3Array& angular_acceleration, int begin, int end) {
  const int first = list.offsets[begin];
  const int* __restrict contacts_end = data.contacts_end.data();
  const double *__restrict px = p.position.x.data(), *__restrict py = p.position.y.data(),
                           *__restrict pz = p.position.z.data();
  const double *__restrict radius = p.radius.data(), *__restrict inv_mass = p.inv_mass.data(),
                           *__restrict inv_inertia = p.inv_inertia.data();
  double *__restrict ax = acceleration.x.data(), *__restrict ay = acceleration.y.data(),
                     *__restrict az = acceleration.z.data();
  Vec3Array& angular = Rotation ? angular_acceleration : acceleration;  // written only with rotation
  double *__restrict bx = angular.x.data(), *__restrict by = angular.y.data(), *__restrict bz = angular.z.data();
  int* __restrict flagged = data.touching.data() + begin;
  auto contacts_begin = [&](int i) { return i == begin ? first : contacts_end[i - 1]; };
  auto clear2 = [&](int i) {
    const double clear = (k.cylinder_radius - radius[i]) * (1 - 1e-9);
    return clear * clear;
  };
#pragma omp simd
  for (int i = begin; i < end; ++i) {
    bool touching = contacts_end[i] > contacts_begin(i) || radius[i] - (pz[i] - wall.z) > 0;
    if constexpr (LateralWall) touching = touching || px[i] * px[i] + py[i] * py[i] > clear2(i);
    flagged[i - begin] = touching;
    ax[i] = 0.0 * inv_mass[i], ay[i] = 0.0 * inv_mass[i], az[i] = 0.0 * inv_mass[i];
    if constexpr (Gravity) az[i] -= k.gravity;
    if constexpr (Rotation) {
      const double scale = -radius[i] * inv_inertia[i];
      bx[i] = scale * 0.0, by[i] = scale * 0.0, bz[i] = scale * 0.0;
    }
  }
  int* const busy = flagged;  // compacted in place: busy[b] is written after flagged[b] is read
  int count = 0;
  for (int i = begin; i < end; ++i) {
    const int touching = flagged[i - begin];
    busy[count] = i;
    count += touching;
  }

  const Vec3 wall_velocity(0, 0, wall.velocity);
  for (int b = 0; b < count; ++b) {
    const int i = busy[b];
    Vec3 force = Vec3::Zero(), moment = Vec3::Zero();
    for (int c = contacts_begin(i); c < contacts_end[i]; ++c) {
      force += load(data.contact_force, c);
      if constexpr (Rotation) moment += load(data.contact_moment, c);
    }

    const double radius_i = radius[i], inv_radius_i = k.inv_radius[i];
    auto spin = [&] {
      Vec3 s = Vec3::Zero();
      if constexpr (Rotation) s = radius_i * load(p.omega, i);
      return s;
    };
    const double floor_overlap = radius_i - (pz[i] - wall.z);
    if (floor_overlap > 0) {
      const Vec3 vi = load(p.velocity, i), spin_i = spin();
      const ContactResult c = contact_force<true, Rotation>(
          floor_overlap, Vec3(0, 0, 1), vi - wall_velocity, spin_i,
          contact::hertz_stiffness(k.wall.modulus, inv_radius_i, k.inv_wall_radius), 1.0 / inv_mass[i], k.wall,
          k.normal_floor);
      force += c.force, moment += c.shear_moment;
    }
    if constexpr (LateralWall) {
      const double x = px[i], y = py[i];
      const double axial = std::sqrt(x * x + y * y);
      const double lateral_overlap = radius_i - (k.cylinder_radius - axial);
      if (lateral_overlap > 0) {
        const Vec3 vi = load(p.velocity, i), spin_i = spin();
        const ContactResult c = contact_force<WallFriction, Rotation>(
            lateral_overlap, Vec3(-x / axial, -y / axial, 0), vi - wall_velocity, spin_i,
            contact::hertz_stiffness(k.wall.modulus, inv_radius_i, k.inv_wall_radius), 1.0 / inv_mass[i], k.wall,
            k.normal_floor);
        force += c.force, moment += c.shear_moment;
      }
    }

    Vec3 a = force * inv_mass[i];
    if constexpr (Gravity) a.z() -= k.gravity;
    store(acceleration, i, a);
    if constexpr (Rotation) store(angular_acceleration, i, (-radius_i * inv_inertia[i]) * moment);
  }
}

}  // namespace detail

// The accelerations of particles begin..end of a particle set.
template <bool Gravity, bool Rotation, bool GrainFriction, bool WallFriction, bool LateralWall,
          bool Periodic>
void compute_accelerations(const Particles& p, ListView list, const ForceParameters& k, ContactData& data,
                           WallMotion wall, Vec3Array& acceleration, Vec3Array& angular_acceleration, int begin,
                           int end) {
  detail::contact_pass<Rotation, GrainFriction, Periodic>(p, list, k, data, begin, end);
  detail::sum_pass<Gravity, Rotation, WallFriction, LateralWall>(p, list, k, data, wall, acceleration,
                                                                 angular_acceleration, begin, end);
}

}  // namespace segsweep
