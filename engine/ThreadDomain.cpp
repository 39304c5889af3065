#include "ThreadDomain.h"

#include <omp.h>

#include <algorithm>
#include <bit>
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

}  // namespace

void ThreadDomain::enter(Particles& p, const NeighborList& lists, const ForceParameters& k, bool rotation, int begin,
                         int end) {
  // Back from a rebuild with the same block: only the positions, which the
  // rebuild may have wrapped, come back from `p`.
  const bool kept = kept_ && begin == begin_ && end == end_;
  kept_ = false;
  begin_ = begin, end_ = end;
  const int m = own();
  const int* offsets = lists.neighbor_offsets().data();
  const int* neighbors = lists.neighbors().data();
  ghosts_.clear(), exported_.clear();
  // Only a team of one may take `p`: with fewer particles than threads one
  // block can hold them all while the others still read `p`.
  whole_ = omp_get_num_threads() == 1;
  if (whole_) {
    std::swap(particles, p);
    list = {offsets, neighbors, m};
  } else {
    // Lists are symmetric: a block particle with a partner elsewhere is that
    // partner's ghost in the other domain. Ghosts are marked in a map of the
    // whole bed, then numbered in ascending order by a pass over it: no sort,
    // no search per list entry.
    const int n = int(p.size());
    local_of_.resize(n, 0);  // 0 outside a call: 1 marks a ghost, then m + its rank
    for (int i = begin; i < end; ++i) {
      bool read_elsewhere = false;
      for (int e = offsets[i]; e < offsets[i + 1]; ++e) {
        const int j = neighbors[e];
        if (j < begin || j >= end) local_of_[j] = 1, read_elsewhere = true;
      }
      if (read_elsewhere) exported_.push_back(i - begin);
    }
    auto number_ghosts = [&](int from, int to) {
      for (int j = from; j < to; ++j)
        if (local_of_[j]) local_of_[j] = m + int(ghosts_.size()), ghosts_.push_back(j);
    };
    number_ghosts(0, begin), number_ghosts(end, n);
    for (int i = begin; i < end; ++i) local_of_[i] = i - begin;
    const int first = offsets[begin];
    offsets_.resize(m + 1);
    for (int i = 0; i <= m; ++i) offsets_[i] = offsets[begin + i] - first;
    neighbors_.resize(offsets[end] - first);
    for (int e = first; e < offsets[end]; ++e) neighbors_[e - first] = local_of_[neighbors[e]];
    for (int j : ghosts_) local_of_[j] = 0;
    std::fill(local_of_.begin() + begin, local_of_.begin() + end, 0);
    list = {offsets_.data(), neighbors_.data(), m};

    particles.grain_count = 0;  // unused: the block's grains and intruders are told apart by index in p
    particles.position_derivatives.resize(p.position_derivatives.size());
    particles.omega_derivatives.resize(p.omega_derivatives.size());
    // arrays() lists Ω only for a rotating set; resizing would zero a kept Ω.
    if (particles.rotating() != p.rotating()) particles.omega.resize(p.rotating() ? 1 : 0);
    auto take_block = [&](const AlignedArray<double>& source, AlignedArray<double>& copy) {
      std::copy(source.begin() + begin, source.begin() + end, copy.begin());
    };
    const auto from = p.arrays();
    const auto to = particles.arrays();
    for (std::size_t a = 0; a < from.size(); ++a) {
      to[a].second->resize(std::size_t(m) + ghosts_.size());
      if (!kept) take_block(*from[a].second, *to[a].second);
    }
    if (kept)
      for (auto axis : axes) take_block(p.position.*axis, particles.position.*axis);
    // Of a ghost, contacts read these alone; its derivatives stay unset.
    auto take_ghosts = [&](const AlignedArray<double>& source, AlignedArray<double>& copy) {
      for (std::size_t g = 0; g < ghosts_.size(); ++g) copy[m + g] = source[ghosts_[g]];
    };
    take_ghosts(p.radius, particles.radius), take_ghosts(p.inv_mass, particles.inv_mass);
    for (auto state : moving)
      for (auto axis : axes)
        if ((p.*state).size()) take_ghosts(p.*state.*axis, particles.*state.*axis);
  }

  const std::size_t local_count = particles.size();
  inv_radius_.resize(local_count);
  for (std::size_t i = 0; i < local_count; ++i) inv_radius_[i] = 1.0 / particles.radius[i];
  force = k;
  force.inv_radius = inv_radius_.data();
  contacts.prepare(particles, list, force, rotation);
  acceleration.resize(m);
  if (rotation) angular_acceleration.resize(m);
  const Vec3Array& at_build = lists.reference();
  reference.x.assign(at_build.x.begin() + begin, at_build.x.begin() + end);
  reference.y.assign(at_build.y.begin() + begin, at_build.y.begin() + end);
  reference.z.assign(at_build.z.begin() + begin, at_build.z.begin() + end);
  weight.assign(lists.weights().begin() + begin, lists.weights().begin() + end);
  moved[0] = moved[1] = {};
  stride_ = rotation ? 9 : 6;
  for (auto& box : outbox_) box.resize(exported_.size() * stride_);
}

void ThreadDomain::connect(const std::vector<ThreadDomain>& team, int threads) {
  ghost_owner_.resize(ghosts_.size()), ghost_slot_.resize(ghosts_.size());
  read_.assign(threads, {0, 0});
  for (std::size_t g = 0; g < ghosts_.size(); ++g) {
    const int j = ghosts_[g];
    int owner = 0;
    while (owner + 1 < threads && team[owner + 1].begin_ <= j) ++owner;
    const std::vector<int>& published = team[owner].exported_;
    ghost_owner_[g] = owner;
    ghost_slot_[g] = int(std::lower_bound(published.begin(), published.end(), j - team[owner].begin_) -
                         published.begin());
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

void ThreadDomain::leave(Particles& p, bool rebuild_follows) {
  if (whole_) {
    std::swap(particles, p);
    return;
  }
  auto put = [&](const AlignedArray<double>& from, AlignedArray<double>& to) {
    std::copy(from.begin(), from.begin() + own(), to.begin() + begin_);
  };
  if (rebuild_follows) {
    for (auto state : moving)
      for (auto axis : axes)
        if ((p.*state).size()) put(particles.*state.*axis, p.*state.*axis);
    kept_ = true;
    return;
  }
  const auto from = particles.arrays();
  const auto to = p.arrays();
  for (std::size_t a = 0; a < from.size(); ++a) put(*from[a].second, *to[a].second);
}

}  // namespace segsweep
