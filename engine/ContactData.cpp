#include "ForceLoop.h"

#include "EntryRows.h"

#include <numeric>

namespace segsweep {

namespace {

// Y_ij, m_ij and (R_i + R_j)² of pairs 0..pairs−1, in SIMD lanes: a square
// root and two divisions a pair were most of a neighbour build's preparation.
SEGSWEEP_HOT_LOOP void pair_coefficients(int pairs, const int* __restrict particle, const int* __restrict partner,
                                         double modulus, const double* __restrict inv_radius,
                                         const double* __restrict inv_mass, const double* __restrict radius,
                                         double* __restrict stiffness, double* __restrict reduced_mass,
                                         double* __restrict reach2) {
#pragma omp simd
  for (int h = 0; h < pairs; ++h) {
    const int i = particle[h], j = partner[h];
    stiffness[h] = contact::hertz_stiffness(modulus, inv_radius[i], inv_radius[j]);
    reduced_mass[h] = contact::reduced_mass(inv_mass[i], inv_mass[j]);
    const double reach = radius[i] + radius[j];
    reach2[h] = reach * reach;
  }
}

}  // namespace

void ContactData::prepare(const Particles& p, ListView list, const ForceParameters& k, bool rotation) {
  const int n = list.count;
  const int *offsets = list.offsets, *neighbors = list.neighbors;
  const int entries = offsets[n];
  // Flat loops over list entries (EntryRows.h): per entry its particle;
  // each row's own pairs and lower partners are counted, and an own pair is
  // written at its place, the next entry overwriting what is not one (one
  // slot spare), without a branch.
  entry_rows(offsets, n, entry_particle_);
  own_begin.assign(n + 1, 0), incoming_begin.assign(n + 1, 0);
  pair_particle.resize(entries + 1), pair_partner.resize(entries + 1);
  int own = 0, ghost_pairs = 0;
  for (int e = 0; e < entries; ++e) {
    const int i = entry_particle_[e], j = neighbors[e];
    const bool own_pair = j > i && j < n;
    pair_particle[own] = i, pair_partner[own] = j;
    own += own_pair, own_begin[i + 1] += own_pair, incoming_begin[i + 1] += j < i, ghost_pairs += j >= n;
  }
  std::partial_sum(own_begin.begin(), own_begin.end(), own_begin.begin());
  std::partial_sum(incoming_begin.begin(), incoming_begin.end(), incoming_begin.begin());
  own_pairs_ = own;
  const int lower = incoming_begin[n];
  const int count = own + ghost_pairs;
  // Ghost pairs after the own ones, few enough for a branch.
  pair_particle.resize(count + 1), pair_partner.resize(count + 1), entry_pair.resize(entries);
  reads_ghosts.assign(n, 0);
  for (int e = 0, h = own; e < entries; ++e)
    if (const int j = neighbors[e]; j >= n) {
      const int i = entry_particle_[e];
      entry_pair[e] = h, pair_particle[h] = i, pair_partner[h++] = j;
      reads_ghosts[i] = 1;
    }
  pair_particle.resize(count), pair_partner.resize(count);
  stiffness.resize(count), reduced_mass.resize(count), reach2.resize(count);
  pair_coefficients(count, pair_particle.data(), pair_partner.data(), k.grain.modulus, k.inv_radius,
                    p.inv_mass.data(), p.radius.data(), stiffness.data(), reduced_mass.data(), reach2.data());
  if (ghosts()) name_own_entries(list);
  incoming.resize(lower), incoming_count.resize(n);
  contact_pair.resize(count), contacts_before.assign(count + 1, 0);
  contact_bits.resize((count + 63) / 64);  // a search covers at most every pair
  // Room for a store of sixteen lanes past the last (sum_pass).
  touching.resize(p.size() + 16);
  busy_count = -1;
  floor_particle.resize(n + 16), lateral_particle.resize(n + 16);
  floor_touching.resize(n), lateral_touching.resize(n);
  // Written each step before they are read: grown, never cleared.
  auto room = [n](Vec3Array& a) {
    if (a.size() < std::size_t(n)) a.resize(n);
  };
  room(floor_force), room(lateral_force);
  if (rotation) room(floor_moment), room(lateral_moment);
  contact_force.resize(count);
  if (rotation) contact_moment.resize(count);
}

// Only a particle that reads ghosts sums by entry (sum_pass), so only its
// entries are named. Own pairs were laid out in list order of their lower
// body, from own_begin: the upper body finds a pair's place by counting the
// own entries before its own in the lower body's row, a few entries long.
void ContactData::name_own_entries(ListView list) {
  const int n = list.count;
  const int *offsets = list.offsets, *neighbors = list.neighbors;
  for (int i = 0; i < n; ++i) {
    if (!reads_ghosts[i]) continue;
    for (int e = offsets[i], h = own_begin[i]; e < offsets[i + 1]; ++e) {
      const int j = neighbors[e];
      if (j >= n) continue;  // a ghost pair, named as it was laid out
      if (j > i) {
        entry_pair[e] = h++;
      } else {
        int pair = own_begin[j];
        for (int f = offsets[j]; neighbors[f] != i; ++f) pair += neighbors[f] > j && neighbors[f] < n;
        entry_pair[e] = ~pair;
      }
    }
  }
}

}  // namespace segsweep
