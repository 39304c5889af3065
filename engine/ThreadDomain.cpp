#include "ThreadDomain.h"

#include "EntryRows.h"
#include "PeriodicImage.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <functional>
#include <numeric>
#include <utility>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace segsweep {

namespace {

// What moves: what a rebuild and other domains' contacts read of a particle,
// besides its constant radius and mass (Ω only in a rotating set).
constexpr Vec3Array Particles::*moving_state[] = {&Particles::position, &Particles::velocity, &Particles::omega};
constexpr AlignedArray<double> Vec3Array::*axes[] = {&Vec3Array::x, &Vec3Array::y, &Vec3Array::z};

// copy[first + k] = source[which[k]]: a domain's members, or its ghosts, out of the bed's arrays.
void take(const AlignedArray<double>& source, AlignedArray<double>& copy, const std::vector<int>& which, int first) {
  for (std::size_t k = 0; k < which.size(); ++k) copy[first + k] = source[which[k]];
}

// A domain's particle set shaped as the bed's `p`, with the same arrays in
// arrays(). arrays() lists Ω only for a rotating set; resizing would cut a
// kept Ω.
void shape_like(Particles& local, const Particles& p) {
  local.grain_count = 0;  // unused: grains and intruders are told apart by index in p
  local.position_derivatives.resize(p.position_derivatives.size());
  local.omega_derivatives.resize(p.omega_derivatives.size());
  if (local.rotating() != p.rotating()) local.omega.resize(p.rotating() ? 1 : 0);
}

// Thread `thread`'s range of the bed's `n` particles, for storing into the
// shared arrays.
std::pair<int, int> share(int n, int thread, int threads) {
  return {int(std::int64_t(n) * thread / threads), int(std::int64_t(n) * (thread + 1) / threads)};
}

}  // namespace

void ThreadDomain::enter(Particles& p, const NeighborList& lists, const ForceParameters& k, bool rotation,
                         const DomainPartition& partition, int thread) {
  // Back from a rebuild with the same members: only the positions, which the
  // rebuild may have wrapped, come back from `p`.
  const bool kept = kept_ && partition.epoch() == epoch_;
  kept_ = false;
  epoch_ = partition.epoch();
  members_ = partition.members(thread);
  const int m = own();
  const int* offsets = lists.neighbor_offsets().data();
  const int* neighbors = lists.neighbors().data();
  ghosts_.clear(), exported_.clear();
  // Only a team of one may take `p`: with fewer particles than threads one
  // domain can hold them all while the others still read `p`.
  whole_ = partition.threads() == 1;
  if (whole_) {
    std::swap(particles, p);
    list = {offsets, neighbors, m};
  } else {
    // Lists are symmetric: a member with a partner elsewhere is that
    // partner's ghost in the other domain. Ghosts are marked in a map of the
    // whole bed, then numbered in ascending order by a pass over it: no sort,
    // no search per list entry.
    const int n = int(p.size());
    const std::vector<int>& owner = partition.owner();
    local_of_.resize(n, 0);  // 0 outside a call: 1 marks a ghost, then m + its rank
    for (int local = 0; local < m; ++local) {
      const int i = members_[local];
      bool read_elsewhere = false;
      for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
        const int j = neighbors[e];
        if (owner[j] != thread) local_of_[j] = 1, read_elsewhere = true;
      }
      if (read_elsewhere) exported_.push_back(local);
    }
    for (int j = 0; j < n; ++j)
      if (local_of_[j]) local_of_[j] = m + int(ghosts_.size()), ghosts_.push_back(j);
    for (int local = 0; local < m; ++local) local_of_[members_[local]] = local;
    offsets_.resize(m + 1);
    offsets_[0] = 0;
    for (int local = 0; local < m; ++local) {
      const int i = members_[local];
      offsets_[local + 1] = offsets_[local] + offsets[i + 1] - offsets[i];
    }
    neighbors_.resize(offsets_[m]);
    for (int local = 0; local < m; ++local) {
      const int i = members_[local];
      std::transform(neighbors + offsets[i], neighbors + offsets[i + 1], neighbors_.begin() + offsets_[local],
                     [&](int j) { return local_of_[j]; });
    }
    for (int j : ghosts_) local_of_[j] = 0;
    for (int i : members_) local_of_[i] = 0;
    list = {offsets_.data(), neighbors_.data(), m};

    shape_like(particles, p);
    const auto from = p.arrays();
    const auto to = particles.arrays();
    for (std::size_t a = 0; a < from.size(); ++a) {
      to[a].second->resize(std::size_t(m) + ghosts_.size());
      if (!kept) take(*from[a].second, *to[a].second, members_, 0);
    }
    if (kept)
      for (auto axis : axes) take(p.position.*axis, particles.position.*axis, members_, 0);
    // Of a ghost, contacts read these alone; its derivatives stay unset.
    take(p.radius, particles.radius, ghosts_, m), take(p.inv_mass, particles.inv_mass, ghosts_, m);
    for (auto state : moving_state)
      for (auto axis : axes)
        if ((p.*state).size()) take(p.*state.*axis, particles.*state.*axis, ghosts_, m);
  }

  reference.resize(m), half_skin.resize(m);
  for (auto axis : axes) take(lists.reference().*axis, reference.*axis, members_, 0);
  for (int k = 0; k < m; ++k) half_skin[k] = 0.5 * lists.skins()[members_[k]];
  ready(k, rotation);
}

void ThreadDomain::ready(const ForceParameters& k, bool rotation) {
  const std::size_t local_count = particles.size();
  inv_radius_.resize(local_count);
  for (std::size_t i = 0; i < local_count; ++i) inv_radius_[i] = 1.0 / particles.radius[i];
  force = k;
  force.inv_radius = inv_radius_.data();
  contacts.prepare(particles, list, force, rotation);
  acceleration.resize(own());
  if (rotation) angular_acceleration.resize(own());
  moved[0].displacement = moved[1].displacement = {};
  stride_ = rotation ? 9 : 6;
  for (auto& box : outbox_) box.resize(exported_.size() * stride_);
}

void ThreadDomain::offer_keys(const std::vector<ThreadDomain>& team, int thread, int axis,
                              std::vector<std::pair<double, int>>& keyed) const {
  int before = 0;
  for (int u = 0; u < thread; ++u) before += team[u].own();
  const AlignedArray<double>& x = particles.position.*axes[axis];
  for (int k = 0; k < own(); ++k) keyed[before + k] = {x[k], members_[k]};
}

void ThreadDomain::try_slabs(const std::vector<std::pair<double, int>>& keyed, int axis, const BlockBalance& balance,
                             int threads, bool count) {
  trial_keys_ = keyed;
  std::vector<int>& owner = trial_owner_[axis];
  DomainPartition::slabs(trial_keys_, balance, threads, owner);
  if (!count) return;
  const int m = own();
  long across = 0;
  for (int a = 0; a < m; ++a) {
    const int home = owner[members_[a]];
    for (int e = offsets_[a]; e < offsets_[a + 1]; ++e) across += owner[global(neighbors_[e])] != home;
  }
  across_[axis] = across;
}

int ThreadDomain::fewest_across(const std::vector<ThreadDomain>& team, int axis) {
  std::array<long, 3> across{};
  for (const ThreadDomain& u : team)
    for (int a = 0; a < 3; ++a) across[a] += u.across_[a];
  int fewest = 0;
  for (int a = 1; a < 3; ++a)
    if (across[a] < across[fewest]) fewest = a;
  return 4 * across[fewest] < 3 * across[axis] ? fewest : axis;
}

void ThreadDomain::take_slab(const std::vector<ThreadDomain>& team, int thread, const DomainPartition& partition,
                             int axis, const Particles& p) {
  slab_owner_.swap(trial_owner_[axis]);
  slab_members_.clear();
  for (int i = 0; i < int(slab_owner_.size()); ++i)
    if (slab_owner_[i] == thread) slab_members_.push_back(i);
  const std::vector<int>& owner = partition.owner();
  const std::vector<int>& local = partition.local();
  // Consecutive local indices of one domain are copied as one run, not
  // element by element (the cut then took 155 cycle-counter ticks of a
  // two-thread step against 229): the arrivals from the others' arrays into
  // slab_, then, in hold_slab(), they and the members that stay.
  arrivals_.clear(), merge_.clear();
  auto extend = [](std::vector<Run>& runs, int first, int source, int index) {
    if (!runs.empty() && runs.back().source == source && runs.back().index + runs.back().count == index)
      ++runs.back().count;
    else
      runs.push_back({first, source, index, 1});
  };
  int arrived = 0;
  for (int k = 0; k < int(slab_members_.size()); ++k) {
    const int i = slab_members_[k];
    if (owner[i] == thread) {
      extend(merge_, k, 0, local[i]);
    } else {
      extend(arrivals_, arrived, owner[i], local[i]);
      extend(merge_, k, 1, arrived++);
    }
  }
  shape_like(slab_, p);
  const auto to = slab_.arrays();
  for (const auto& named : to) named.second->resize(arrived);
  // Domains with members have the bed's arrays, in its order.
  std::vector<std::vector<std::pair<std::string, const AlignedArray<double>*>>> from(team.size());
  for (std::size_t u = 0; u < team.size(); ++u)
    if (team[u].own()) from[u] = std::as_const(team[u].particles).arrays();
  for (std::size_t a = 0; a < to.size(); ++a) {
    double* copy = to[a].second->data();
    for (const Run& run : arrivals_) {
      const double* source = from[run.source][a].second->data() + run.index;
      std::copy(source, source + run.count, copy + run.first);
    }
  }
}

// In place: a fresh copy of the whole slab wrote some 200 kB of lines cold
// since the cut before, 70–150 k cycle-counter ticks of each cut, where
// the members' own arrays are in the core's cache.
void ThreadDomain::hold_slab(const Particles& p) {
  const int stay = own();
  // Either may hold no particle, and then no Ω.
  shape_like(particles, p), shape_like(slab_, p);
  const auto to = particles.arrays();
  const auto arrived = slab_.arrays();
  for (std::size_t a = 0; a < to.size(); ++a) {
    AlignedArray<double>& array = *to[a].second;
    scratch_.assign(array.begin(), array.begin() + stay);
    array.resize(slab_members_.size());
    const double* source[2] = {scratch_.data(), arrived[a].second->data()};
    for (const Run& run : merge_)
      std::copy(source[run.source] + run.index, source[run.source] + run.index + run.count, array.data() + run.first);
  }
  members_.swap(slab_members_);
}

void ThreadDomain::begin_build(const NeighborList& lists, int axis, int grains, double radius_max) {
  const int m = own();
  const double periodic_side = lists.periodic_side(), skin = lists.base_skin();
  if (periodic_side > 0)
    for (auto axis : {&Vec3Array::x, &Vec3Array::y})
      for (int i = 0; i < m; ++i) (particles.position.*axis)[i] = wrapped((particles.position.*axis)[i], periodic_side);
  axis_ = axis, radius_max_ = radius_max, skin_ = skin, side_ = periodic_side;
  const AlignedArray<double>& x = particles.position.*axes[axis];
  own_grains_ = int(std::lower_bound(members_.begin(), members_.end(), grains) - members_.begin());
  low_ = Displacement::inf, high_ = -Displacement::inf;
  for (int i = 0; i < own_grains_; ++i) low_ = std::min(low_, x[i]), high_ = std::max(high_, x[i]);
  intruders_.clear();
  for (int i = own_grains_; i < m; ++i)
    intruders_.push_back({particles.position.x[i], particles.position.y[i], particles.position.z[i],
                          NeighborList::reach(particles.radius[i], skin)});
  velocity_sum_ = {};
  NeighborList::add_velocities(particles.velocity, 0, own_grains_, velocity_sum_);
}

// The bed's fastest are among each domain's fastest: every thread ranks its
// own grains, and then only the few each found, not the whole bed's.
void ThreadDomain::measure_speeds(const std::vector<ThreadDomain>& team, int grains) {
  NeighborList::VelocitySum sum{};
  for (const ThreadDomain& u : team)
    for (int a = 0; a < 3; ++a) sum[a] += u.velocity_sum_[a];
  speed2_.resize(own_grains_);
  NeighborList::relative_speeds2(particles.velocity, 0, own_grains_, NeighborList::mean_velocity(sum, grains),
                                 speed2_.data());
  fastest_ = speed2_;
  const auto kept = fastest_.begin() + std::min(own_grains_, NeighborList::ranked(grains));
  std::nth_element(fastest_.begin(), kept, fastest_.end(), std::greater<>());
  fastest_.erase(kept, fastest_.end());
}

// Bounding every member's reach by an intruder's would widen the halo by the
// intruder's radius along the whole cut (the halo then held 1.7 times the
// rows on the paper's bed), and its rows would mostly be listed only with
// one another: the grains are bounded along the axis, each intruder in a box.
void ThreadDomain::mark_reachable(const double* x, const double* y, const double* z, int stride,
                                  const double* reach, int count, char* marked) const {
  // A member grain reaches R_max + s/2 at most (NeighborList::skin_of). A
  // thousandth of the base skin more (a quarter of a micrometre on the
  // paper's bed) is far beyond any rounding of either test, about 1e-16 of
  // a coordinate; a whole skin more took 1.3 % off two threads' speed in
  // halo rows that no member lists.
  const double margin = 1e-3 * skin_, grain_reach = NeighborList::reach(radius_max_, skin_);
  const double* along = axis_ == 0 ? x : axis_ == 1 ? y : z;
#pragma omp simd
  for (int k = 0; k < count; ++k) {
    const double v = along[std::size_t(k) * stride], far = reach[k] + grain_reach + margin;
    marked[k] |= (v > low_ - far) & (v < high_ + far);
  }
  const double side = side_;
  for (const auto& intruder : intruders_) {
    auto apart = [&](const double* c, int a, int k) {
      const double separation = c[std::size_t(k) * stride] - intruder[a];
      return std::abs(side > 0 && a < 2 ? minimum_image(separation, side) : separation);
    };
#pragma omp simd
    for (int k = 0; k < count; ++k) {
      const double close = reach[k] + intruder[3] + margin;
      marked[k] |= (apart(x, 0, k) < close) & (apart(y, 1, k) < close) & (apart(z, 2, k) < close);
    }
  }
}

void ThreadDomain::choose_skins(const NeighborList& lists, const std::vector<ThreadDomain>& team, int thread,
                                int grains) {
  const int m = own();
  ranked_.clear();
  for (const ThreadDomain& u : team) ranked_.insert(ranked_.end(), u.fastest_.begin(), u.fastest_.end());
  const double next2 = NeighborList::next_after_fastest(ranked_, grains);
  skins_.resize(m), reach_.resize(m), marked_.assign(m, 0);
  for (int i = 0; i < m; ++i) {
    skins_[i] = i < own_grains_ ? lists.skin_of(speed2_[i], next2, particles.radius[i], radius_max_)
                                : lists.base_skin();
    reach_[i] = NeighborList::reach(particles.radius[i], skins_[i]);
  }
  const bool spin = particles.rotating();
  row_ = spin ? 11 : 8;
  const Vec3Array& r = particles.position;
  for (std::size_t u = 0; u < team.size(); ++u)
    if (int(u) != thread)
      team[u].mark_reachable(r.x.data(), r.y.data(), r.z.data(), 1, reach_.data(), m, marked_.data());
  export_.clear();
  for (int i = 0; i < m; ++i) {
    if (!marked_[i]) continue;
    const Particles& q = particles;
    // In the order of Row.
    const double row[] = {double(members_[i]), q.position.x[i], q.position.y[i], q.position.z[i], skins_[i],
                          q.velocity.x[i], q.velocity.y[i], q.velocity.z[i],
                          spin ? q.omega.x[i] : 0.0, spin ? q.omega.y[i] : 0.0, spin ? q.omega.z[i] : 0.0};
    export_.insert(export_.end(), row, row + row_);
  }
}

void ThreadDomain::finish_build(const std::vector<ThreadDomain>& team, int thread, const Particles& p,
                                const NeighborList& lists, const ForceParameters& k, bool rotation) {
  const int m = own();
  // The others' rows that may reach a member, in ascending index.
  halo_.clear();
  for (std::size_t u = 0; u < team.size(); ++u) {
    if (int(u) == thread) continue;
    // Its stride: a domain without members may hold no Ω (Particles::rotating).
    const std::vector<double>& rows = team[u].export_;
    const int stride = team[u].row_, count = int(rows.size()) / stride;
    reach_.resize(count), marked_.assign(count, 0);
    for (int k = 0; k < count; ++k) {
      const double* row = rows.data() + std::size_t(k) * stride;
      reach_[k] = NeighborList::reach(p.radius[std::size_t(row[row_index])], row[row_skin]);
    }
    const double* at = rows.data() + row_position;
    mark_reachable(at, at + 1, at + 2, stride, reach_.data(), count, marked_.data());
    for (int k = 0; k < count; ++k)
      if (marked_[k]) halo_.push_back(rows.data() + std::size_t(k) * stride);
  }
  std::sort(halo_.begin(), halo_.end(),
            [](const double* a, const double* b) { return a[row_index] < b[row_index]; });
  // Members and halo merged in ascending index: lists of the near particles
  // in their own order are in the bed's order.
  const int h = int(halo_.size()), count = m + h;
  near_.radius.resize(count), near_.position.x.resize(count), near_.position.y.resize(count);
  near_.position.z.resize(count), near_skins_.resize(count), near_local_.resize(count);
  member_near_.resize(m);
  near_.grain_count = 0;
  for (int a = 0, b = 0, s = 0; s < count; ++s) {
    const bool member = b == h || (a < m && members_[a] < int(halo_[b][row_index]));
    const int index = member ? members_[a] : int(halo_[b][row_index]);
    near_.radius[s] = p.radius[index];
    near_.grain_count += index < int(p.grain_count);
    if (member) {
      near_.position.x[s] = particles.position.x[a], near_.position.y[s] = particles.position.y[a];
      near_.position.z[s] = particles.position.z[a], near_skins_[s] = skins_[a], near_local_[s] = a;
      member_near_[a++] = s;
    } else {
      const double* row = halo_[b];
      near_.position.x[s] = row[row_position], near_.position.y[s] = row[row_position + 1];
      near_.position.z[s] = row[row_position + 2], near_skins_[s] = row[row_skin], near_local_[s] = ~b++;
    }
  }
  if (near_lists_.base_skin() != lists.base_skin() || near_lists_.periodic_side() != lists.periodic_side())
    near_lists_ = NeighborList(lists.base_skin(), lists.periodic_side());
  near_lists_.build(near_, near_.position, near_skins_);

  // The members' rows, in local indices: the halo particles they name are
  // the ghosts, numbered in ascending index after the members. Flat loops
  // over members and over entries: a row holds two or three entries, and a
  // loop a row cost a mispredicted exit each (the translation then took 14 k
  // cycle-counter ticks of a build against 7 k, medians on the paper's bed).
  const int* offsets = near_lists_.neighbor_offsets().data();
  const int* neighbors = near_lists_.neighbors().data();
  const Vec3Array& at = near_lists_.reference();
  const double* near_skin = near_lists_.skins().data();
  offsets_.resize(m + 1);
  offsets_[0] = 0;
  reference.resize(m), half_skin.resize(m);
  for (int a = 0; a < m; ++a) {
    const int s = member_near_[a];
    offsets_[a + 1] = offsets[s + 1] - offsets[s];
    reference.x[a] = at.x[s], reference.y[a] = at.y[s], reference.z[a] = at.z[s];
    half_skin[a] = 0.5 * near_skin[s];
  }
  std::partial_sum(offsets_.begin(), offsets_.end(), offsets_.begin());
  // Every entry is written and a member's kept, the next entry overwriting
  // a halo row's; an entry that names no ghost marks the spare slot of
  // ghost_rank_, and a halo row's entries update that of lists_ghost_.
  const int near_entries = offsets[count];
  entry_rows(offsets, count, entry_near_);
  neighbors_.resize(near_entries + 1);
  ghost_rank_.assign(h + 1, 0), lists_ghost_.assign(m + 1, 0);
  for (int e = 0, kept = 0; e < near_entries; ++e) {
    const int row = near_local_[entry_near_[e]], j = near_local_[neighbors[e]];
    const bool member_row = row >= 0, ghost = member_row && j < 0;
    neighbors_[kept] = j;
    kept += member_row;
    ghost_rank_[ghost ? ~j : h] = 1;
    lists_ghost_[member_row ? row : m] |= ghost;
  }
  ghosts_.clear(), exported_.clear();
  for (int b = 0; b < h; ++b)
    if (ghost_rank_[b]) ghost_rank_[b] = 1 + int(ghosts_.size()), ghosts_.push_back(int(halo_[b][row_index]));
  for (int a = 0; a < m; ++a)
    if (lists_ghost_[a]) exported_.push_back(a);
  neighbors_.resize(offsets_[m]);
  for (int& j : neighbors_) j = j >= 0 ? j : m + ghost_rank_[~j] - 1;
  list = {offsets_.data(), neighbors_.data(), m};

  // The ghosts' state, from the rows; radii and masses from `p`, which no
  // thread writes while the domains run. Only the arrays contacts read have
  // ghost rows (the others keep at least the members'): resizing all 45,
  // through arrays(), took 9.5–9.8 k cycle-counter ticks of a build, these
  // eleven 1.4–2.5 k (means, a probe).
  const int g = int(ghosts_.size());
  particles.radius.resize(m + g), particles.inv_mass.resize(m + g);
  for (auto state : moving_state)
    if ((particles.*state).size())
      for (auto axis : axes) (particles.*state.*axis).resize(m + g);
  take(p.radius, particles.radius, ghosts_, m), take(p.inv_mass, particles.inv_mass, ghosts_, m);
  const bool spin = particles.rotating();
  for (int b = 0; b < h; ++b) {
    if (!ghost_rank_[b]) continue;
    const double* row = halo_[b];
    const int i = m + ghost_rank_[b] - 1;
    Particles& q = particles;
    for (int a = 0; a < 3; ++a) {
      (q.position.*axes[a])[i] = row[row_position + a], (q.velocity.*axes[a])[i] = row[row_velocity + a];
      if (spin) (q.omega.*axes[a])[i] = row[row_omega + a];
    }
  }
  ready(k, rotation);
}

void ThreadDomain::connect(const std::vector<ThreadDomain>& team, const DomainPartition& partition) {
  const int threads = partition.threads();
  epoch_ = partition.epoch();  // a cut in the domains changed it
  ghost_owner_.resize(ghosts_.size()), ghost_slot_.resize(ghosts_.size());
  read_.assign(threads, {0, 0});
  for (std::size_t g = 0; g < ghosts_.size(); ++g) {
    const int j = ghosts_[g];
    const int owner = partition.owner()[j];
    const ThreadDomain& home = team[owner];
    // Its members ascend, and so do the local indices it exports.
    ghost_owner_[g] = owner;
    ghost_slot_[g] = int(std::lower_bound(home.exported_.begin(), home.exported_.end(), j,
                                          [&](int local, int global) { return home.members_[local] < global; }) -
                         home.exported_.begin());
    // Ghosts ascend, and so do their slots in each owner's outbox.
    auto& [first, last] = read_[owner];
    if (first == last) first = ghost_slot_[g] * stride_;
    last = (ghost_slot_[g] + 1) * stride_;
  }
}

namespace {

// Streaming stores: an outbox line goes out without first being fetched back
// from the core that read it two steps ago, a core round trip per line. They
// drain after the fence, and the stores that follow wait for them (publish());
// lines claimed for writing
// (PREFETCHW) at the step's start and stored plainly skip that wait, but the
// reader then fetches each line from this core instead of memory: two
// threads ran 2–3.5 % faster at round trips near 100 ns and 0.7–2.6 %
// slower at 320–410 ns.
#if defined(__x86_64__)
void stream(double* to, double value) {
  _mm_stream_si64(reinterpret_cast<long long*>(to), std::bit_cast<long long>(value));
}
void stream_fence() { _mm_sfence(); }  // before the barrier's flag: streaming stores are not ordered
#else
void stream(double* to, double value) { *to = value; }
void stream_fence() {}
#endif

}  // namespace

void ThreadDomain::publish(int parity) {
  double* out = outbox_[parity].data();
  const bool spin = stride_ == 9;
  auto put = [&](int slot, const Vec3Array& a, int i) {
    stream(out + slot, a.x[i]), stream(out + slot + 1, a.y[i]), stream(out + slot + 2, a.z[i]);
  };
  for (int i : exported_) {
    put(0, particles.position, i), put(3, particles.velocity, i);
    if (spin) put(6, particles.omega, i);
    out += stride_;
  }
  stream_fence();
}

void ThreadDomain::fetch(const std::vector<ThreadDomain>& team, int parity) const {
  for (std::size_t owner = 0; owner < read_.size(); ++owner) {
    const double* box = team[owner].outbox_[parity].data();
    for (int d = read_[owner].first; d < read_[owner].second; d += 8) __builtin_prefetch(box + d);
  }
}

void ThreadDomain::gather(const std::vector<ThreadDomain>& team, int parity) {
  const int m = own();
  const bool spin = stride_ == 9;
  for (std::size_t g = 0; g < ghosts_.size(); ++g) {
    const double* in = team[ghost_owner_[g]].outbox_[parity].data() + std::size_t(ghost_slot_[g]) * stride_;
    const std::size_t i = m + g;
    particles.position.x[i] = in[0], particles.position.y[i] = in[1], particles.position.z[i] = in[2];
    particles.velocity.x[i] = in[3], particles.velocity.y[i] = in[4], particles.velocity.z[i] = in[5];
    if (spin) particles.omega.x[i] = in[6], particles.omega.y[i] = in[7], particles.omega.z[i] = in[8];
  }
}

void ThreadDomain::leave(Particles& p, bool keep) {
  if (whole_) std::swap(particles, p);
  else kept_ = keep;
}

void ThreadDomain::collect_build(const std::vector<ThreadDomain>& team, const DomainPartition& partition,
                                 Vec3Array& reference, AlignedArray<double>& skins, int thread) {
  const std::vector<int>& owner = partition.owner();
  const std::vector<int>& local = partition.local();
  const auto [begin, end] = share(int(owner.size()), thread, partition.threads());
  for (int i = begin; i < end; ++i) {
    const ThreadDomain& d = team[owner[i]];
    const int l = local[i];
    reference.x[i] = d.reference.x[l], reference.y[i] = d.reference.y[l], reference.z[i] = d.reference.z[l];
    skins[i] = d.skins_[l];
  }
}

void ThreadDomain::collect_lists(const std::vector<ThreadDomain>& team, const DomainPartition& partition,
                                 std::vector<int>& offsets, std::vector<int>& neighbors) {
  const std::vector<int>& owner = partition.owner();
  const std::vector<int>& local = partition.local();
  const int n = int(owner.size());
  offsets.assign(n + 1, 0);
  for (int i = 0; i < n; ++i) {
    const ThreadDomain& d = team[owner[i]];
    offsets[i + 1] = offsets[i] + d.offsets_[local[i] + 1] - d.offsets_[local[i]];
  }
  neighbors.resize(offsets[n]);
  // A domain's lists keep the bed's order: its members, then its ghosts.
  for (int i = 0; i < n; ++i) {
    const ThreadDomain& d = team[owner[i]];
    int* out = neighbors.data() + offsets[i];
    for (int e = d.offsets_[local[i]]; e < d.offsets_[local[i] + 1]; ++e) *out++ = d.global(d.neighbors_[e]);
  }
}

void ThreadDomain::collect(const std::vector<ThreadDomain>& team, const DomainPartition& partition, Particles& p,
                           bool moving, int thread) {
  const int threads = partition.threads();
  if (threads == 1) return;
  const auto [begin, end] = share(int(p.size()), thread, threads);
  const std::vector<int>& owner = partition.owner();
  const std::vector<int>& local = partition.local();
  std::vector<const double*> from(threads);
  auto put = [&](AlignedArray<double>& to) {
    for (int i = begin; i < end; ++i) to[i] = from[owner[i]][local[i]];
  };
  if (moving) {
    for (auto state : moving_state)
      for (auto axis : axes)
        if ((p.*state).size()) {
          for (int t = 0; t < threads; ++t) from[t] = (team[t].particles.*state.*axis).data();
          put(p.*state.*axis);
        }
    return;
  }
  const auto to = p.arrays();
  std::vector<std::vector<std::pair<std::string, const AlignedArray<double>*>>> domain_arrays;
  for (int t = 0; t < threads; ++t) domain_arrays.push_back(std::as_const(team[t].particles).arrays());
  for (std::size_t a = 0; a < to.size(); ++a) {
    // A domain without members may hold no Ω (Particles::rotating), and
    // gives nothing.
    for (int t = 0; t < threads; ++t)
      if (team[t].own()) from[t] = domain_arrays[t][a].second->data();
    put(*to[a].second);
  }
}

}  // namespace segsweep
