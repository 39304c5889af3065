#pragma once
// Contact forces and torques on every particle, as accelerations. One
// instantiation per set of active effects: an effect that is off has no branch
// and reads no memory here (rotation off never touches an Ω array).
//
// Each thread computes the forces on the particles of its own ThreadDomain:
// each contact once (ContactData says by which body), summed by every body in
// the list's fixed order, then their wall contacts and gravity. Same bits for
// any thread count, no atomics.
//
// Walls are smeared wall grains (DESIGN §1): a grain touching the floor or the
// cylinder's inner surface meets a sphere of radius R_w, infinitely massive, not
// rotating, moving with the container. Contact begins at the inner surface, so
// ξ = R_i − d for a surface at distance d from the centre; R_eff pairs R_i with
// R_w, the reduced mass is m_i, and the wall velocity (0, 0, ż) replaces v_j.

#include <Eigen/Core>
#include <algorithm>
#include <bit>
#include <cstdint>
#include <type_traits>

#include "PeriodicImage.h"
#include "ContactLaw.h"
#include "Effects.h"
#include "HotLoop.h"
#include "Lanes.h"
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

// The pairs a domain computes, fixed between neighbour builds, and each
// step's contacts.
//
// Each contact is computed once, by one of its bodies: a pair of the
// domain's own particles by the lower local index, a pair with a ghost by the
// domain's particle. The partner takes the force negated, which is the force
// computed from its own side to the last bit (every term changes sign
// exactly, and n × S is the same). A particle sums its contacts in its
// list's order, ascending in the whole bed, whichever body computed them.
//
// The pairs of the domain's own particles come first, then those with
// ghosts: the own ones need nothing from other threads, so a thread finds and
// computes them while the ghosts' states are on their way.
struct ContactData {
  // Per computed pair: the bodies, Y_ij, m_ij and (R_i + R_j)², in contact
  // below it. The own pairs from 0 to own_pairs(), then the ghost pairs,
  // each in list order of their computing particle.
  std::vector<int> pair_particle, pair_partner;
  std::vector<double> stiffness, reduced_mass, reach2;
  // How a particle finds its contacts in list order: its own pairs from
  // own_begin, after its contacts computed by lower partners, which each step
  // collects from incoming_begin. A particle with ghosts in its list, whose
  // indices interleave with the domain's in the bed, goes by entry instead:
  // per list entry, the pair it names, h if its particle computes it, ~h if
  // the partner does.
  std::vector<int> own_begin, incoming_begin, incoming, incoming_count;
  std::vector<int> entry_pair;
  std::vector<char> reads_ghosts;  // per particle
  // Each step: the pairs in contact, compacted, with the force on the
  // computing particle and n × S (the force kernel runs over contacts only, in
  // SIMD lanes); per pair the contacts before it (pair h is in contact when
  // contacts_before[h + 1] exceeds contacts_before[h]).
  std::vector<int> contact_pair, contacts_before;
  std::vector<std::uint64_t> contact_bits;  // scratch of find_contacts: a bit per pair
  // Per particle and ghost: the sum pass's flags (flag_busy, ...), then the
  // particles it summed in full (`busy_count` of them; -1 after prepare(),
  // when every particle's accelerations are to be set).
  std::vector<int> touching;
  int busy_count = -1;
  int floor_count = 0, lateral_count = 0;  // of floor_particle and lateral_particle, so far this step
  Vec3Array contact_force, contact_moment;
  // Each step: the particles that may touch the floor, the lateral wall, in
  // ascending order, with their wall contacts' force, n × S and whether they
  // do touch.
  std::vector<int> floor_particle, lateral_particle, floor_touching, lateral_touching;
  Vec3Array floor_force, floor_moment, lateral_force, lateral_moment;

  int own_pairs() const { return own_pairs_; }
  int pairs() const { return int(pair_particle.size()); }
  bool ghosts() const { return pairs() > own_pairs(); }

  void prepare(const Particles& p, ListView list, const ForceParameters& k, bool rotation);

 private:
  // The entries of own pairs in the rows of particles that read ghosts
  // (those of ghost pairs are named as they are laid out).
  void name_own_entries(ListView list);

  int own_pairs_ = 0;
  std::vector<int> entry_particle_;  // scratch of prepare: each list entry's particle
};

namespace detail {

using contact::Vec3;

// What the sum pass flags a particle for, in one word a particle: three
// arrays of flags were two more streams stored and loaded a step.
constexpr int flag_busy = 1, flag_floor = 2, flag_lateral = 4;

#if SEGSWEEP_LANES
// sum_pass's three compactions of particles begin..end, sixteen at a time
// (Lanes.h), after the `count`, `floor_count` and `lateral_count` before
// them: the scalar loop was about a twentieth of a step. `busy` may be
// `flagged` itself: a store at count <= i overwrites only flags already
// read. Each output has room for 16 more than the particles.
SEGSWEEP_LANES_TARGET inline void compact_in_lanes(const int* flagged, int begin, int end, int* busy,
                                                   int* floor_particle, int* lateral_particle, int& busy_count,
                                                   int& floor_total, int& lateral_total) {
  // Counted in locals: the stores through the outputs might alias the references.
  int count = busy_count, floor_count = floor_total, lateral_count = lateral_total;
  const __m512i busy_bit = _mm512_set1_epi32(flag_busy), floor_bit = _mm512_set1_epi32(flag_floor),
                lateral_bit = _mm512_set1_epi32(flag_lateral), sixteen = _mm512_set1_epi32(16);
  __m512i index = _mm512_add_epi32(_mm512_set1_epi32(begin),
                                   _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
  for (int i = begin; i < end; i += 16, index = _mm512_add_epi32(index, sixteen)) {
    const int left = end - i;
    const __mmask16 valid = left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1);
    // No lambda: it would not take the function's target.
    const __m512i flags = _mm512_maskz_loadu_epi32(valid, flagged + i);
    const __mmask16 touching = _mm512_mask_test_epi32_mask(valid, flags, busy_bit);
    const __mmask16 floor = _mm512_mask_test_epi32_mask(valid, flags, floor_bit);
    const __mmask16 lateral = _mm512_mask_test_epi32_mask(valid, flags, lateral_bit);
    _mm512_storeu_si512(busy + count, _mm512_maskz_compress_epi32(touching, index));
    _mm512_storeu_si512(floor_particle + floor_count, _mm512_maskz_compress_epi32(floor, index));
    _mm512_storeu_si512(lateral_particle + lateral_count, _mm512_maskz_compress_epi32(lateral, index));
    count += __builtin_popcount(touching);
    floor_count += __builtin_popcount(floor), lateral_count += __builtin_popcount(lateral);
  }
  busy_count = count, floor_total = floor_count, lateral_total = lateral_count;
}
#endif

// One contact's force on body i and n × S, on plain components so that the
// SIMD loops over grain and wall contacts share one formula (the vectoriser
// sees through no Eigen temporaries and no structs): overlap ξ, the unit
// normal n towards i, the relative velocity u = v_i − v_j, the spin
// o = R_i Ω_i + R_j Ω_j (read only with rotation), Y_ij and m_ij. Without
// friction n × S is zero.
template <bool Friction, bool Rotation>
[[gnu::always_inline]] inline void contact_force(double overlap, double nx, double ny, double nz, double ux, double uy,
                                                 double uz, double ox, double oy, double oz, double stiffness,
                                                 double reduced_mass, const Material& material, double normal_floor,
                                                 double& fx, double& fy, double& fz, double& mx, double& my,
                                                 double& mz) {
  const double normal_speed = ux * nx + uy * ny + uz * nz;
  const double normal =
      contact::normal_force(stiffness, overlap, material.gamma_n, reduced_mass, normal_speed, normal_floor);
  fx = normal * nx, fy = normal * ny, fz = normal * nz;
  mx = 0, my = 0, mz = 0;
  if constexpr (Friction) {
    double sx = ux - normal_speed * nx, sy = uy - normal_speed * ny, sz = uz - normal_speed * nz;
    if constexpr (Rotation) sx += ny * oz - nz * oy, sy += nz * ox - nx * oz, sz += nx * oy - ny * ox;
    const double scale = contact::shear_scale(std::sqrt(sx * sx + sy * sy + sz * sz), material.gamma_s,
                                              reduced_mass, material.friction, normal);
    const double tx = -scale * sx, ty = -scale * sy, tz = -scale * sz;
    fx += tx, fy += ty, fz += tz;
    if constexpr (Rotation) mx = ny * tz - nz * ty, my = nz * tx - nx * tz, mz = nx * ty - ny * tx;
  }
}

inline Vec3 load(const Vec3Array& a, int i) { return Vec3(a.x[i], a.y[i], a.z[i]); }
inline void store(Vec3Array& a, int i, const Vec3& v) { a.x[i] = v.x(), a.y[i] = v.y(), a.z[i] = v.z(); }

// The vector from particle j to particle i, the nearest image if periodic.
template <bool Periodic>
auto separation_in(const Particles& p, const ForceParameters& k) {
  const double side = k.periodic_side;
  const double *__restrict px = p.position.x.data(), *__restrict py = p.position.y.data(),
                           *__restrict pz = p.position.z.data();
  return [=](int i, int j, double& dx, double& dy, double& dz) {
    dx = px[i] - px[j], dy = py[i] - py[j], dz = pz[i] - pz[j];
    if constexpr (Periodic) dx = minimum_image(dx, side), dy = minimum_image(dy, side);
  };
}

// Finding contacts and computing their forces are two loops. find_contacts, a
// flat run over pairs h0..h1, compacts those in contact after the contacts
// before h0; contact_forces, free of the unpredictable contact branch,
// computes contacts c0..c1 in SIMD lanes. The first loop is most of a step's
// force time.
//
// The distance tests keep their outcomes in a word per 64 pairs, and only
// then are the contacts compacted: a domain searches its own pairs just
// after stamping its step, and until the other core gives up the stamp's
// lines every later store waits behind the stamp's (stores leave a core in
// order), so a store or two per pair from the first pair on stalled the
// search. Its first quarter ran at 6 cycle-counter ticks a pair against 3.3
// for the rest; searching in two passes, two threads ran 0.8–2.2 % faster
// (four sets of 6–10 alternating pairs, 22 of 30 in favour), one thread up
// to 0.9 %.
template <bool Periodic>
SEGSWEEP_HOT_LOOP void find_contacts(const Particles& p, const ForceParameters& k, ContactData& data, int h0,
                                     int h1) {
  const auto separation = separation_in<Periodic>(p, k);
  const int *__restrict particle = data.pair_particle.data(), *__restrict partner = data.pair_partner.data();
  const double* __restrict reach2 = data.reach2.data();
  std::uint64_t* __restrict bits = data.contact_bits.data();
  for (int base = h0; base < h1; base += 64) {
    const int end = std::min(base + 64, h1);
    std::uint64_t word = 0;
    for (int h = base; h < end; ++h) {
      double dx, dy, dz;
      separation(particle[h], partner[h], dx, dy, dz);
      word |= std::uint64_t(dx * dx + dy * dy + dz * dz < reach2[h]) << (h - base);
    }
    bits[(base - h0) >> 6] = word;
  }
  int *__restrict contact_pair = data.contact_pair.data(), *__restrict before = data.contacts_before.data();
  int contacts = before[h0];  // before[0] is 0
  // Runs of pairs out of contact take the count in lanes, not a store each.
  for (int base = h0; base < h1; base += 64) {
    const int end = std::min(base + 64, h1);
    int h = base;
    for (std::uint64_t word = bits[(base - h0) >> 6]; word; word &= word - 1) {
      const int next = base + std::countr_zero(word);
      std::fill(before + h, before + next + 1, contacts);
      contact_pair[contacts++] = next;
      h = next + 1;
    }
    std::fill(before + h, before + end, contacts);
  }
  before[h1] = contacts;
}

template <bool Rotation, bool GrainFriction, bool Periodic>
SEGSWEEP_HOT_LOOP void contact_forces(const Particles& p, const ForceParameters& k, ContactData& data, int c0,
                                      int c1) {
  const auto separation = separation_in<Periodic>(p, k);
  const double *__restrict vx = p.velocity.x.data(), *__restrict vy = p.velocity.y.data(),
                           *__restrict vz = p.velocity.z.data();
  const Vec3Array& omega = Rotation ? p.omega : p.velocity;  // read only with rotation
  const double *__restrict wx = omega.x.data(), *__restrict wy = omega.y.data(), *__restrict wz = omega.z.data();
  const double* __restrict radius = p.radius.data();
  const int *__restrict particle = data.pair_particle.data(), *__restrict partner = data.pair_partner.data();
  const int* __restrict contact_pair = data.contact_pair.data();
  const double* __restrict stiffness = data.stiffness.data();
  const double* __restrict reduced_mass = data.reduced_mass.data();
  double *__restrict fx = data.contact_force.x.data(), *__restrict fy = data.contact_force.y.data(),
                     *__restrict fz = data.contact_force.z.data();
  Vec3Array& moments = Rotation ? data.contact_moment : data.contact_force;  // written only with rotation
  double *__restrict mx = moments.x.data(), *__restrict my = moments.y.data(), *__restrict mz = moments.z.data();
  const Material grain = k.grain;
  const double normal_floor = k.normal_floor;
#pragma omp simd
  for (int c = c0; c < c1; ++c) {
    const int h = contact_pair[c], i = particle[h], j = partner[h];
    const double radius_i = radius[i], radius_j = radius[j];
    double dx, dy, dz;
    separation(i, j, dx, dy, dz);
    const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv = 1.0 / distance;
    double ox = 0, oy = 0, oz = 0;
    if constexpr (Rotation)
      ox = radius_i * wx[i] + radius_j * wx[j], oy = radius_i * wy[i] + radius_j * wy[j],
      oz = radius_i * wz[i] + radius_j * wz[j];
    double force_x, force_y, force_z, moment_x, moment_y, moment_z;
    contact_force<GrainFriction, Rotation>(radius_i + radius_j - distance, dx * inv, dy * inv, dz * inv,
                                           vx[i] - vx[j], vy[i] - vy[j], vz[i] - vz[j], ox, oy, oz, stiffness[h],
                                           reduced_mass[h], grain, normal_floor, force_x, force_y, force_z,
                                           moment_x, moment_y, moment_z);
    fx[c] = force_x, fy[c] = force_y, fz[c] = force_z;
    if constexpr (Rotation) mx[c] = moment_x, my[c] = moment_y, mz[c] = moment_z;
  }
}

// Each own partner learns its contacts, in ascending index of the body that
// computed them (its list order).
inline void collect_incoming(ContactData& data, int n) {
  const int* __restrict partner = data.pair_partner.data();
  const int* __restrict contact_pair = data.contact_pair.data();
  int *__restrict incoming = data.incoming.data(), *__restrict incoming_count = data.incoming_count.data();
  const int* __restrict incoming_begin = data.incoming_begin.data();
  std::fill(incoming_count, incoming_count + n, 0);
  const int contacts = data.contacts_before[data.own_pairs()];
  for (int c = 0; c < contacts; ++c) {
    const int j = partner[contact_pair[c]];
    incoming[incoming_begin[j] + incoming_count[j]++] = c;
  }
}

// The wall contacts of particles particle[w0..w1), in SIMD lanes: the
// floor's normal is (0, 0, 1), the lateral wall's points to the axis;
// touching[w] says whether particle[w] does touch (a lateral one was flagged
// within 1e-9 of the wall).
template <bool Lateral, bool Friction, bool Rotation>
SEGSWEEP_HOT_LOOP void wall_forces(const Particles& p, const ForceParameters& k, WallMotion wall,
                                   const int* __restrict particle, int w0, int w1, Vec3Array& force,
                                   Vec3Array& moment, int* __restrict touching) {
  const double *__restrict px = p.position.x.data(), *__restrict py = p.position.y.data(),
                           *__restrict pz = p.position.z.data();
  const double *__restrict vx = p.velocity.x.data(), *__restrict vy = p.velocity.y.data(),
                           *__restrict vz = p.velocity.z.data();
  const Vec3Array& omega = Rotation ? p.omega : p.velocity;  // read only with rotation
  const double *__restrict wx = omega.x.data(), *__restrict wy = omega.y.data(), *__restrict wz = omega.z.data();
  const double *__restrict radius = p.radius.data(), *__restrict inv_mass = p.inv_mass.data(),
                           *__restrict inv_radius = k.inv_radius;
  double *__restrict fx = force.x.data(), *__restrict fy = force.y.data(), *__restrict fz = force.z.data();
  double *__restrict mx = moment.x.data(), *__restrict my = moment.y.data(), *__restrict mz = moment.z.data();
  const Material material = k.wall;
#pragma omp simd
  for (int w = w0; w < w1; ++w) {
    const int i = particle[w];
    const double radius_i = radius[i];
    double overlap, nx, ny, nz;
    if constexpr (Lateral) {
      const double x = px[i], y = py[i];
      const double axial = std::sqrt(x * x + y * y);
      overlap = radius_i - (k.cylinder_radius - axial);
      nx = -x / axial, ny = -y / axial, nz = 0;
    } else {
      overlap = radius_i - (pz[i] - wall.z);
      nx = 0, ny = 0, nz = 1;
    }
    touching[w] = overlap > 0;
    double ox = 0, oy = 0, oz = 0;
    if constexpr (Rotation) ox = radius_i * wx[i], oy = radius_i * wy[i], oz = radius_i * wz[i];
    double force_x, force_y, force_z, moment_x, moment_y, moment_z;
    contact_force<Friction, Rotation>(overlap, nx, ny, nz, vx[i], vy[i], vz[i] - wall.velocity, ox, oy, oz,
                                      contact::hertz_stiffness(material.modulus, inv_radius[i], k.inv_wall_radius),
                                      1.0 / inv_mass[i], material, k.normal_floor, force_x, force_y, force_z,
                                      moment_x, moment_y, moment_z);
    fx[w] = force_x, fy[w] = force_y, fz[w] = force_z;
    if constexpr (Rotation) mx[w] = moment_x, my[w] = moment_y, mz[w] = moment_z;
  }
}

// Sums the contacts of particles begin..end in list order, adds their wall
// contacts and gravity, and stores their accelerations; a step's pass goes
// from 0 to the list's count in one call or in tiles, each just before the
// integrator's over the same particles, which then finds their positions
// in cache. Most grains of a shaken bed touch nothing at a given step, and
// keep the accelerations of touching nothing from the pass before: at
// begin = 0, the particles last summed in full are set back to those; then a
// loop in SIMD lanes flags those that may touch a wall (a grain clear of the
// cylinder by a relative 1e-9 cannot, so it takes no square root) or that
// receive a contact from a lower partner; the contacts flag the bodies that
// computed them; the wall contacts are computed in SIMD lanes over the
// particles flagged for each wall; a last loop sums the flagged ones in
// full. `acceleration` and `angular_acceleration` are the same arrays at
// every pass between two prepare()s of `data`. Ghosts: the domain has pairs
// with ghosts (a team of one has none), whose contacts, laid out after the
// own ones, flag their bodies in one call from 0 to the count only.
template <bool Gravity, bool Rotation, bool WallFriction, bool LateralWall, bool Ghosts>
SEGSWEEP_HOT_LOOP void sum_pass(const Particles& p, ListView list, const ForceParameters& k,
                                ContactData& data, WallMotion wall, Vec3Array& acceleration,
                                Vec3Array& angular_acceleration, int begin, int end) {
  const int n = list.count;
  const int *__restrict before = data.contacts_before.data(), *__restrict own_begin = data.own_begin.data();
  const int *__restrict incoming = data.incoming.data(), *__restrict incoming_count = data.incoming_count.data();
  const int *__restrict incoming_begin = data.incoming_begin.data(), *__restrict entry_pair = data.entry_pair.data();
  const int* __restrict offsets = list.offsets;
  const char* __restrict reads_ghosts = data.reads_ghosts.data();
  const double *__restrict px = p.position.x.data(), *__restrict py = p.position.y.data(),
                           *__restrict pz = p.position.z.data();
  const double *__restrict radius = p.radius.data(), *__restrict inv_mass = p.inv_mass.data(),
                           *__restrict inv_inertia = p.inv_inertia.data();
  double *__restrict ax = acceleration.x.data(), *__restrict ay = acceleration.y.data(),
                     *__restrict az = acceleration.z.data();
  Vec3Array& angular = Rotation ? angular_acceleration : acceleration;  // written only with rotation
  double *__restrict bx = angular.x.data(), *__restrict by = angular.y.data(), *__restrict bz = angular.z.data();
  int* __restrict flagged = data.touching.data();
  auto clear2 = [&](int i) {
    const double clear = (k.cylinder_radius - radius[i]) * (1 - 1e-9);
    return clear * clear;
  };
  // The last loop's accelerations with no force and no n × S, the same
  // operations written apart: one function for both cost one thread 1–2 %
  // (twice, five alternating pairs each, all against). Inlined by force:
  // called once the set-back sat in a branch, it took 5 % of a run's samples
  // (perf) and one thread on 1000 grains ran 2.5 % slower (10 pairs, all).
  auto at_rest = [&](int i) __attribute__((always_inline)) {
    ax[i] = 0.0 * inv_mass[i], ay[i] = 0.0 * inv_mass[i], az[i] = 0.0 * inv_mass[i];
    if constexpr (Gravity) az[i] -= k.gravity;
    if constexpr (Rotation) {
      const double scale = -radius[i] * inv_inertia[i];
      bx[i] = scale * 0.0, by[i] = scale * 0.0, bz[i] = scale * 0.0;
    }
  };
  if (begin == 0) {
    // Storing every particle's, step after step the same, streamed six
    // arrays more: one thread 5 % slower on the bench.
    if (data.busy_count < 0) {
#pragma omp simd
      for (int i = 0; i < n; ++i) at_rest(i);
    } else {
      for (int b = 0; b < data.busy_count; ++b) at_rest(flagged[b]);
    }
    data.busy_count = 0, data.floor_count = 0, data.lateral_count = 0;
  }
#pragma omp simd
  for (int i = begin; i < end; ++i) {
    const bool floor = radius[i] - (pz[i] - wall.z) > 0;
    bool lateral = false;
    if constexpr (LateralWall) lateral = px[i] * px[i] + py[i] * py[i] > clear2(i);
    flagged[i] = (incoming_count[i] > 0 || floor || lateral) * flag_busy + floor * flag_floor + lateral * flag_lateral;
  }
  // A few dozen contacts a step flag the bodies that computed them, where
  // counting each particle's contacts would take a gather per particle.
  const int* __restrict particle = data.pair_particle.data();
  const int* __restrict contact_pair = data.contact_pair.data();
  const int last_contact = end == n ? before[data.pairs()] : before[own_begin[end]];
  for (int c = before[own_begin[begin]]; c < last_contact; ++c) flagged[particle[contact_pair[c]]] |= flag_busy;
  int* const busy = flagged;  // compacted in place: busy[b] is written after flagged[b] is read
  int *__restrict floor_particle = data.floor_particle.data(), *__restrict lateral_particle = data.lateral_particle.data();
  const int first_busy = data.busy_count, first_floor = data.floor_count, first_lateral = data.lateral_count;
  int count = first_busy, floor_count = first_floor, lateral_count = first_lateral;
#if SEGSWEEP_LANES
  if (lanes::on)
    compact_in_lanes(flagged, begin, end, busy, floor_particle, lateral_particle, count, floor_count, lateral_count);
  else
#endif
    for (int i = begin; i < end; ++i) {
      const int flags = flagged[i];
      busy[count] = i, floor_particle[floor_count] = i, lateral_particle[lateral_count] = i;
      count += (flags & flag_busy) != 0, floor_count += (flags & flag_floor) != 0,
          lateral_count += (flags & flag_lateral) != 0;
    }
  wall_forces<false, true, Rotation>(p, k, wall, floor_particle, first_floor, floor_count, data.floor_force,
                                     data.floor_moment, data.floor_touching.data());
  if constexpr (LateralWall)
    wall_forces<true, WallFriction, Rotation>(p, k, wall, lateral_particle, first_lateral, lateral_count,
                                              data.lateral_force, data.lateral_moment,
                                              data.lateral_touching.data());

  const double *__restrict cfx = data.contact_force.x.data(), *__restrict cfy = data.contact_force.y.data(),
                           *__restrict cfz = data.contact_force.z.data();
  const Vec3Array& contact_moment = Rotation ? data.contact_moment : data.contact_force;  // read only with rotation
  const double *__restrict cmx = contact_moment.x.data(), *__restrict cmy = contact_moment.y.data(),
                           *__restrict cmz = contact_moment.z.data();
  int next_floor = first_floor, next_lateral = first_lateral;
  // Each wall's contacts were computed above for its particles in ascending order.
  auto add_wall = [&](int i, const int* wall_particle, int wall_count, int& next, const std::vector<int>& touching,
                      const Vec3Array& wall_force, const Vec3Array& wall_moment, Vec3& force, Vec3& moment) {
    if (next == wall_count || wall_particle[next] != i) return;
    if (touching[next]) {
      force += load(wall_force, next);
      if constexpr (Rotation) moment += load(wall_moment, next);
    }
    ++next;
  };
  for (int b = first_busy; b < count; ++b) {
    const int i = busy[b];
    // A contact a partner computed acts on i negated; n × S is the same.
    double force_x = 0, force_y = 0, force_z = 0, moment_x = 0, moment_y = 0, moment_z = 0;
    auto add = [&](int c, bool computed_here) {
      if (computed_here) force_x += cfx[c], force_y += cfy[c], force_z += cfz[c];
      else force_x -= cfx[c], force_y -= cfy[c], force_z -= cfz[c];
      if constexpr (Rotation) moment_x += cmx[c], moment_y += cmy[c], moment_z += cmz[c];
    };
    if (Ghosts && reads_ghosts[i]) {
      for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
        const int named = entry_pair[e];
        const int h = named >= 0 ? named : ~named;
        if (before[h + 1] > before[h]) add(before[h], named >= 0);
      }
    } else {
      for (int slot = incoming_begin[i]; slot < incoming_begin[i] + incoming_count[i]; ++slot)
        add(incoming[slot], false);
      for (int c = before[own_begin[i]]; c < before[own_begin[i + 1]]; ++c) add(c, true);
    }
    Vec3 force(force_x, force_y, force_z), moment(moment_x, moment_y, moment_z);

    add_wall(i, floor_particle, floor_count, next_floor, data.floor_touching, data.floor_force, data.floor_moment,
             force, moment);
    if constexpr (LateralWall)
      add_wall(i, lateral_particle, lateral_count, next_lateral, data.lateral_touching, data.lateral_force,
               data.lateral_moment, force, moment);

    const double radius_i = radius[i];
    Vec3 a = force * inv_mass[i];
    if constexpr (Gravity) a.z() -= k.gravity;
    store(acceleration, i, a);
    if constexpr (Rotation) store(angular_acceleration, i, (-radius_i * inv_inertia[i]) * moment);
  }
  data.busy_count = count, data.floor_count = floor_count, data.lateral_count = lateral_count;
}

}  // namespace detail

// A step's accelerations of the particles a list covers, in four phases, for
// the effect set E. The first two read only the domain's own particles, so a
// thread runs them while the ghosts' states are on their way.
template <class E>
void find_own_contacts(const Particles& p, const ForceParameters& k, ContactData& data) {
  detail::find_contacts<E::periodic_sides>(p, k, data, 0, data.own_pairs());
}

template <class E>
void compute_own_contacts(const Particles& p, ListView list, const ForceParameters& k, ContactData& data) {
  detail::contact_forces<E::rotation, E::grain_friction, E::periodic_sides>(p, k, data, 0,
                                                                            data.contacts_before[data.own_pairs()]);
  detail::collect_incoming(data, list.count);
}

// With the ghosts' states in place: their pairs' contacts.
template <class E>
void compute_ghost_contacts(const Particles& p, const ForceParameters& k, ContactData& data) {
  detail::find_contacts<E::periodic_sides>(p, k, data, data.own_pairs(), data.pairs());
  detail::contact_forces<E::rotation, E::grain_friction, E::periodic_sides>(
      p, k, data, data.contacts_before[data.own_pairs()], data.contacts_before[data.pairs()]);
}

// Then the accelerations of particles begin..end, as sum_pass takes them.
template <class E>
void sum_accelerations(const Particles& p, ListView list, const ForceParameters& k, ContactData& data,
                       WallMotion wall, Vec3Array& acceleration, Vec3Array& angular_acceleration, int begin,
                       int end) {
  auto sum = [&](auto ghosts) {
    detail::sum_pass<E::gravity, E::rotation, E::wall_friction, E::lateral_wall, decltype(ghosts)::value>(
        p, list, k, data, wall, acceleration, angular_acceleration, begin, end);
  };
  if (data.ghosts()) sum(std::true_type{});
  else sum(std::false_type{});
}

template <class E>
void compute_accelerations(const Particles& p, ListView list, const ForceParameters& k, ContactData& data,
                           WallMotion wall, Vec3Array& acceleration, Vec3Array& angular_acceleration) {
  find_own_contacts<E>(p, k, data);
  compute_own_contacts<E>(p, list, k, data);
  compute_ghost_contacts<E>(p, k, data);
  sum_accelerations<E>(p, list, k, data, wall, acceleration, angular_acceleration, 0, list.count);
}

}  // namespace segsweep
