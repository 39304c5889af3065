#pragma once
// One thread's share of the bed between two cuts of it: the particles
// DomainPartition gives it, integrated in memory of the thread's own, and
// copies (ghosts) of the other threads' particles that its contacts read.
//
// Why: on shared arrays, the other core's reads of a block's boundary grains,
// and the hardware prefetchers reaching across the block's ends, made every
// store to the block a cache-line transfer between cores; a second thread then
// cost more than it computed on a bed of a thousand grains. Here the only
// shared data a step writes is each thread's outbox: the predicted positions,
// velocities and spins of its particles that another thread's contacts read,
// packed, in two copies used on alternate steps so that one barrier a step
// suffices.
//
// Locally, the domain's particles come first, then the ghosts, each in
// ascending index of the bed, and the lists keep the bed's order: a thread
// computes exactly what it would on the shared arrays, in the same order, the
// same bits for any number of threads.

#include <array>
#include <utility>
#include <vector>

#include "DomainPartition.h"
#include "ForceLoop.h"
#include "NeighborList.h"
#include "Particles.h"
#include "StampedDisplacement.h"

namespace segsweep {

class ThreadDomain {
 public:
  // Takes the particles of `p` that `partition` gives `thread` (back from a
  // rebuild with the same members, only their positions) and, as ghosts,
  // every other particle their lists name. The domain of a team of one takes
  // `p` itself (leave() gives it back): one thread copies nothing.
  void enter(Particles& p, const NeighborList& lists, const ForceParameters& k, bool rotation,
             const DomainPartition& partition, int thread);
  // Once every domain of the partition's team has entered: where each ghost
  // is published.
  void connect(const std::vector<ThreadDomain>& team, const DomainPartition& partition);

  // A neighbour build in the domains, for a team whose members stay, cut
  // along an axis that is not periodic: nothing leaves the cores but what
  // the other domains' lists may need. Four stages, each begun once every
  // domain has finished the one before, then connect(). The lists and skins
  // are those NeighborList gives the whole bed: the mean velocity is summed
  // exactly and the fastest tenth found by selection, so the rebuild
  // schedule ignores the thread count.
  // 1. Wraps the members into a periodic box's sides; their grains' extent
  //    along `axis` and velocity sum, and their intruders' positions.
  //    `radius_max`, the largest grain's, bounds a grain's R + s/2
  //    (NeighborList::skins_for).
  void begin_build(const NeighborList& lists, int axis, int grains, double radius_max);
  // 2. Their grains' squared speeds relative to the team's mean velocity,
  //    and the fastest of them that may rank among the bed's fastest
  //    (NeighborList::ranked).
  void measure_speeds(const std::vector<ThreadDomain>& team, int grains);
  // 3. Their skins, the bed's fastest tenth found among the team's fastest;
  //    published, with their state, if another domain's members may reach
  //    them.
  void choose_skins(const NeighborList& lists, const std::vector<ThreadDomain>& team, int thread, int grains);
  // 4. Their lists from their own state and the others' published; ghosts
  //    and contacts taken as enter() takes them. `p` gives radii and masses.
  void finish_build(const std::vector<ThreadDomain>& team, int thread, const Particles& p, const NeighborList& lists,
                    const ForceParameters& k, bool rotation);
  // A cut anew without leaving the domains, just before a build in them,
  // for a team whose shares moved or whose slabs have mixed: slabs as
  // DomainPartition::cut makes them, from the members' present positions,
  // along the partition's axis or, if the axis is chosen, along the one
  // whose slabs leave the fewest entries of the lists across them. Stages,
  // each begun once every domain has finished the one before; then the
  // partition takes slab_owner().
  // 1. The members' coordinates along `axis`, into the team's `keyed`
  //    (one per particle of the bed), domain after domain; along each axis
  //    if it is chosen.
  void offer_keys(const std::vector<ThreadDomain>& team, int thread, int axis,
                  std::vector<std::pair<double, int>>& keyed) const;
  // 2. The thread of each particle's slab along `axis`, from the team's
  //    `keyed` (a copy of its own, which the selection reorders); if the
  //    axis is chosen, along each axis, and the entries of this domain's
  //    lists whose two particles those slabs part.
  void try_slabs(const std::vector<std::pair<double, int>>& keyed, int axis, const BlockBalance& balance,
                 int threads, bool count);
  //    Choosing: the axis whose slabs part the team's fewest entries, the
  //    partition's own unless another parts fewer than 3/4 of its: x and y
  //    part about as many in a cylinder, and a new axis moves half the bed.
  //    Every domain finds the same.
  static int fewest_across(const std::vector<ThreadDomain>& team, int axis);
  // 3. The state of the particles that come to this thread's slab along
  //    `axis` from the other domains (by `partition`, still the old cut),
  //    set aside. `p`, the bed, gives the arrays' shape.
  void take_slab(const std::vector<ThreadDomain>& team, int thread, const DomainPartition& partition, int axis,
                 const Particles& p);
  // 4. The slab's particles become the members: those that stay and those
  //    that came, in ascending index.
  void hold_slab(const Particles& p);
  const std::vector<int>& slab_owner() const { return slab_owner_; }

  // Thread `thread`'s share of the bed's positions and skins at the
  // domains' last build (ranges as collect()).
  static void collect_build(const std::vector<ThreadDomain>& team, const DomainPartition& partition,
                            Vec3Array& reference, AlignedArray<double>& skins, int thread);
  // The bed's lists of the domains' last build, each particle's neighbours
  // in ascending index (NeighborList::neighbors()), once no domain steps.
  static void collect_lists(const std::vector<ThreadDomain>& team, const DomainPartition& partition,
                            std::vector<int>& offsets, std::vector<int>& neighbors);
  // Writes the state of the particles that other domains read into outbox
  // `parity` (the step's parity). Its stores drain some 500 cycle-counter
  // ticks after it returns, and every store after them waits until then.
  void publish(int parity);
  // Asks for the ghosts' lines in outboxes `parity` as soon as they are
  // published, so that gather() finds them here.
  void fetch(const std::vector<ThreadDomain>& team, int parity) const;
  // Reads the ghosts' state from their owners' outboxes `parity`.
  void gather(const std::vector<ThreadDomain>& team, int parity);
  // Ends the domain's part: a team of one gives `p` back; another domain
  // keeps its state, if `keep`, for the next enter() with the same members
  // or for the next run to go on in it.
  void leave(Particles& p, bool keep);
  // A team of one that goes on in its domain takes `p` back from leave().
  void rejoin(Particles& p) {
    if (whole_) std::swap(particles, p);
  }
  // Once every domain of the partition's team has stepped for the last
  // time: thread `thread`'s share of `p` back from the domains, only what a
  // rebuild and the other domains' ghosts read (positions, velocities, spins)
  // if `moving`. Each thread stores a range of its own: the domains' members
  // interleave, and storing them from each domain would share cache lines
  // between cores.
  static void collect(const std::vector<ThreadDomain>& team, const DomainPartition& partition, Particles& p,
                      bool moving, int thread);

  int own() const { return int(members_.size()); }
  // The bed's index of local particle k: a member, then a ghost.
  int global(int k) const { return k < own() ? members_[k] : ghosts_[k - own()]; }
  // Whether publish() writes anything: other domains read some members.
  bool publishes() const { return !exported_.empty(); }

  Particles particles;    // the domain's particles, then the ghosts
  ListView list;          // the domain's lists, in local indices
  ForceParameters force;  // with this domain's inverse radii
  ContactData contacts;
  Vec3Array acceleration, angular_acceleration;  // kept from step to step (sum_pass)
  Vec3Array reference;    // the domain's positions at the neighbour build
  AlignedArray<double> half_skin;  // and its skins' halves: how far each may move about the common displacement
  StampedDisplacement moved[2];  // since the build, at the last two steps (by parity)

 private:
  int stride_ = 0;        // doubles per published particle
  bool whole_ = false;    // took `p` itself
  bool kept_ = false;     // left for a rebuild, keeping the domain's state
  long epoch_ = -1;       // of the partition its members came from
  std::vector<int> members_;              // global indices, ascending
  std::vector<double> inv_radius_;
  std::vector<int> offsets_, neighbors_;  // the domain's lists, in local indices
  std::vector<int> ghosts_;               // global indices, ascending
  std::vector<int> local_of_;             // per particle of the bed, its local index while entering; else 0
  std::vector<int> exported_;             // local indices, ascending, of particles other domains read
  std::vector<int> ghost_owner_, ghost_slot_;
  std::vector<std::pair<int, int>> read_;  // per owner, the doubles of its outbox read here
  std::vector<double> outbox_[2];
  // A cut in the domains (offer_keys() to hold_slab()):
  std::array<std::vector<int>, 3> trial_owner_;  // per axis tried, per particle its slab's thread
  std::array<long, 3> across_{};                  // per axis tried, the entries its slabs part
  std::vector<std::pair<double, int>> trial_keys_;
  std::vector<int> slab_owner_, slab_members_;  // per particle its slab's thread; this thread's, ascending
  Particles slab_;                               // the state of those that come from other domains
  struct Run {  // count elements from `source` at `index` on, to `first` on
    int first, source, index, count;
  };
  std::vector<Run> arrivals_;  // from the domains (by thread) into slab_
  std::vector<Run> merge_;     // into the members, from their old place (0) or slab_ (1)
  AlignedArray<double> scratch_;  // an array's members before the merge
  void ready(const ForceParameters& k, bool rotation);  // what enter() and finish_build() share

  // A build in the domain (begin_build() to finish_build()):
  int axis_ = 0;
  double radius_max_ = 0;       // the largest grain's
  double low_ = 0, high_ = 0;   // the member grains' extent along the axis
  std::vector<std::array<double, 4>> intruders_;  // the member intruders' positions and R + s/2
  double skin_ = 0;             // the base skin
  double side_ = 0;             // periodic in x and y, if > 0
  // Marks each of `count` particles that may be listed with a member: near
  // the member grains' extent along the axis, or an intruder's box. The k-th
  // is at (x, y, z)[k * stride] and reaches reach[k]. Flat loops, the extent
  // and then each intruder's box: a call a particle, members and halo rows
  // together, took 8 k cycle-counter ticks more of a build (medians).
  void mark_reachable(const double* x, const double* y, const double* z, int stride, const double* reach,
                      int count, char* marked) const;
  // Scratch of mark_reachable's callers: R + s/2 of the particles tested, and their marks.
  std::vector<double> reach_;
  std::vector<char> marked_;
  int own_grains_ = 0;          // members that are grains: the first ones
  NeighborList::VelocitySum velocity_sum_{};
  std::vector<double> speed2_;  // of the member grains
  std::vector<double> fastest_;  // the largest of speed2_, as many as may rank among the bed's
  std::vector<double> ranked_;   // the team's fastest_, all together
  AlignedArray<double> skins_;  // of the members
  // What a domain publishes of each member that another domain's members may reach.
  enum Row { row_index, row_position, row_skin = 4, row_velocity, row_omega = 8 };
  std::vector<double> export_;
  int row_ = 0;  // doubles per row: 8, or 11 with Ω
  std::vector<const double*> halo_;  // the others' rows that reach the members, by index
  Particles near_;              // members and halo, by index: radii and positions
  AlignedArray<double> near_skins_;
  std::vector<int> near_local_;  // per near particle: a member's local index, or ~ its halo rank
  std::vector<int> member_near_;  // per member, its near index
  std::vector<int> entry_near_;   // per entry of the near lists, its near particle
  std::vector<int> ghost_rank_;  // per halo rank: 1 + its rank among the ghosts, or 0 if no member lists it
  std::vector<char> lists_ghost_;  // per member: whether its row names a ghost
  NeighborList near_lists_{0, 0};
};

}  // namespace segsweep
