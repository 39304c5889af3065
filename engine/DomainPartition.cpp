#include "DomainPartition.h"

#include <algorithm>

namespace segsweep {

long DomainPartition::across(const std::vector<int>& owner, const NeighborList& lists) {
  const std::vector<int>& offsets = lists.offsets();
  const std::vector<int>& partners = lists.partners();
  long count = 0;
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i)
    for (int e = offsets[i]; e < offsets[i + 1]; ++e) count += owner[partners[e]] != owner[i];
  return count;
}

void DomainPartition::cut(const Particles& p, const NeighborList& lists, const BlockBalance& balance, int threads,
                          bool choose_axis) {
  const int n = int(p.size());
  owner_.assign(n, 0);
  const AlignedArray<double>* coordinates[] = {&p.position.x, &p.position.y, &p.position.z};
  long fewest = -1;
  for (int axis = 0; axis < 3 && threads > 1; ++axis) {
    if (!choose_axis && axis != axis_) continue;
    keyed_.resize(n);
    for (int i = 0; i < n; ++i) keyed_[i] = {(*coordinates[axis])[i], i};
    slabs(keyed_, balance, threads, trial_);
    const long count = choose_axis ? across(trial_, lists) : 0;
    if (fewest < 0 || count < fewest) fewest = count, axis_ = axis, std::swap(trial_, owner_);
  }
  assign_members(threads);
}

void DomainPartition::slabs(std::vector<std::pair<double, int>>& keyed, const BlockBalance& balance, int threads,
                            std::vector<int>& owner) {
  // Each slab's particles, not their order within it: a selection per slab.
  const int n = int(keyed.size());
  owner.resize(n);
  int begin = 0, end = 0;
  for (int t = 0; t < threads; ++t) {
    balance.block(n, t, threads, begin, end);
    if (end < n) std::nth_element(keyed.begin() + begin, keyed.begin() + end, keyed.end());
    for (int k = begin; k < end; ++k) owner[keyed[k].second] = t;
  }
}

void DomainPartition::assign_members(int threads) {
  const int n = int(owner_.size());
  members_.assign(threads, {});
  local_.resize(n);
  for (int i = 0; i < n; ++i) {
    std::vector<int>& members = members_[owner_[i]];
    local_[i] = int(members.size());
    members.push_back(i);
  }
  ++epoch_;
}

}  // namespace segsweep
