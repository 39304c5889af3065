#include "ThreadDomain.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <utility>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace segsweep {

namespace {

// What moves: what a rebuild and other domains' contacts read of a particle,
// besides its constant radius and mass (Ω only in a rotating set).
constexpr Vec3Array Particles::*moving[] = {&Particles::position, &Particles::velocity, &Particles::omega};
constexpr AlignedArray<double> Vec3Array::*axes[] = {&Vec3Array::x, &Vec3Array::y, &Vec3Array::z};

// copy[first + k] = source[which[k]]: a domain's members, or its ghosts, out of the bed's arrays.
void take(const AlignedArray<double>& source, AlignedArray<double>& copy, const std::vector<int>& which, int first) {
  for (std::size_t k = 0; k < which.size(); ++k) copy[first + k] = source[which[k]];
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

    particles.grain_count = 0;  // unused: grains and intruders are told apart by index in p
    particles.position_derivatives.resize(p.position_derivatives.size());
    particles.omega_derivatives.resize(p.omega_derivatives.size());
    // arrays() lists Ω only for a rotating set; resizing would zero a kept Ω.
    if (particles.rotating() != p.rotating()) particles.omega.resize(p.rotating() ? 1 : 0);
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
    for (auto state : moving)
      for (auto axis : axes)
        if ((p.*state).size()) take(p.*state.*axis, particles.*state.*axis, ghosts_, m);
  }

  const std::size_t local_count = particles.size();
  inv_radius_.resize(local_count);
  for (std::size_t i = 0; i < local_count; ++i) inv_radius_[i] = 1.0 / particles.radius[i];
  force = k;
  force.inv_radius = inv_radius_.data();
  contacts.prepare(particles, list, force, rotation);
  acceleration.resize(m);
  if (rotation) angular_acceleration.resize(m);
  reference.resize(m), weight.resize(m);
  for (auto axis : axes) take(lists.reference().*axis, reference.*axis, members_, 0);
  take(lists.weights(), weight, members_, 0);
  moved[0] = moved[1] = {};
  stride_ = rotation ? 9 : 6;
  for (auto& box : outbox_) box.resize(exported_.size() * stride_);
}

void ThreadDomain::connect(const std::vector<ThreadDomain>& team, const DomainPartition& partition) {
  const int threads = partition.threads();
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
// from the core that read it two steps ago, a core round trip per line.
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

void ThreadDomain::collect(const std::vector<ThreadDomain>& team, const DomainPartition& partition, Particles& p,
                           bool kept, int thread) {
  const int threads = partition.threads();
  if (threads == 1) return;
  const int n = int(p.size());
  const int begin = int(std::int64_t(n) * thread / threads), end = int(std::int64_t(n) * (thread + 1) / threads);
  const std::vector<int>& owner = partition.owner();
  const std::vector<int>& local = partition.local();
  std::vector<const double*> from(threads);
  auto put = [&](AlignedArray<double>& to) {
    for (int i = begin; i < end; ++i) to[i] = from[owner[i]][local[i]];
  };
  if (kept) {
    for (auto state : moving)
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
