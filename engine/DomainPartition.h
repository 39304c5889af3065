#pragma once
// Which particles each thread's domain owns: the bed cut across one axis
// into slabs, one per thread, each slab's share of the particles from
// BlockBalance. The axis is the one whose cut leaves the fewest listed
// pairs across slabs: a pair across is computed by both of its domains and
// its two particles are copied between them at every step. (Domains that
// cut the bed anew themselves choose it so too, ThreadDomain::try_slabs.)
//
// Why not blocks of consecutive indices: a shaken bed mixes, and after a
// second of shaking a thousand grains had 28 % of their pairs across the
// two halves of the index range, against 5 % across a cut along x. The cut
// changes no bit: a domain sums each particle's contacts in ascending index
// of the whole bed, whoever owns them (ThreadDomain).

#include <utility>
#include <vector>

#include "BlockBalance.h"
#include "NeighborList.h"
#include "Particles.h"

namespace segsweep {

class DomainPartition {
 public:
  // Cuts the bed at its present positions for a team of `threads`: along
  // each axis, the pairs counted from `lists`, if `choose_axis`, else along
  // the last cut's axis (a cut for new shares).
  void cut(const Particles& particles, const NeighborList& lists, const BlockBalance& balance, int threads,
           bool choose_axis);
  // The slabs of a team of `threads` from (coordinate, particle) pairs
  // along an axis, one per particle: per particle, its slab's thread. Each
  // slab is a run of ranks in the order of the pairs, which are distinct, so
  // any order of `keyed` gives the same slabs.
  static void slabs(std::vector<std::pair<double, int>>& keyed, const BlockBalance& balance, int threads,
                    std::vector<int>& owner);
  // Takes `owner` (slabs() along `axis`) as the new cut.
  void reassign(const std::vector<int>& owner, int axis) {
    owner_ = owner, axis_ = axis;
    assign_members(threads());
  }

  int threads() const { return int(members_.size()); }
  int axis() const { return axis_; }  // the slabs' normal
  // The particles of thread t's domain, in ascending index.
  const std::vector<int>& members(int t) const { return members_[t]; }
  // Per particle, the thread whose domain owns it, and its rank among that
  // domain's members.
  const std::vector<int>& owner() const { return owner_; }
  const std::vector<int>& local() const { return local_; }
  // Changes at every cut: a domain whose members have not changed since it
  // last entered keeps its state.
  long epoch() const { return epoch_; }

 private:
  // The listed pairs whose particles `owner` gives to different threads.
  static long across(const std::vector<int>& owner, const NeighborList& lists);
  void assign_members(int threads);  // from owner_

  std::vector<std::vector<int>> members_;
  std::vector<int> owner_, local_, trial_;
  std::vector<std::pair<double, int>> keyed_;  // a coordinate and its particle
  int axis_ = 0;
  long epoch_ = 0;
};

}  // namespace segsweep
