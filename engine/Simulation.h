#pragma once
// A running simulation of one scene: owns the particles, the neighbour list and
// the clock. advance() picks the compile-time instantiation of the step loop for
// the scene's effects once, then runs the steps.

#include <array>
#include <cstdint>
#include <optional>

#include "BlockBalance.h"
#include "DomainPartition.h"
#include "Effects.h"
#include "ForceLoop.h"
#include "NeighborList.h"
#include "Particles.h"
#include "Scene.h"
#include "TeamBarrier.h"
#include "ThreadDomain.h"
#include "WallMotion.h"

namespace segsweep {

// Everything a checkpoint holds: restoring it continues the run bit for bit.
struct SimulationState {
  Particles particles;
  std::int64_t step = 0;
  Vec3Array neighbor_reference;  // positions at the last neighbour-list build
  AlignedArray<double> neighbor_skin;  // each particle's skin at that build; empty: the scene's skin
  // The centre the next step's displacements are measured about (see
  // NeighborList::holds): it decides when the lists are rebuilt.
  std::array<double, 3> neighbor_centre{};
};

class Simulation {
 public:
  // Starts from particles whose integrator derivatives may be absent (then they
  // are created and the first accelerations computed) or carried over from an
  // earlier run of the same integrator, e.g. a settled bed.
  Simulation(const Scene& scene, Particles particles);
  // Continues exactly where `state` was taken.
  Simulation(const Scene& scene, SimulationState state);
  // Its domains point into their own arrays and outlive an advance: a copy
  // would run on the original's. Take state() instead.
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;
  Simulation(Simulation&&) = default;
  Simulation& operator=(Simulation&&) = default;

  void advance(std::int64_t steps);

  const Scene& scene() const { return scene_; }
  const Particles& particles() const { return particles_; }
  const Effects& effects() const { return effects_; }
  std::int64_t step() const { return step_; }
  double time() const { return double(step_) * scene_.time_step; }
  WallMotion wall() const;
  // The whole bed's lists. After a run whose domains built their own, they
  // are assembled from the domains' here, on the first call, not at every
  // advance: a job sampling every 200 steps on two threads spent some 77 k
  // cycle-counter ticks an advance on one thread assembling them, for the
  // sample's largest overlap alone, which for_each_listed_pair() finds in
  // the domains' lists. Not for several threads at once.
  const NeighborList& neighbors() const {
    if (lists_stale_) assemble_lists();
    return neighbors_;
  }
  // f(i, j) for every listed pair, once each, in no fixed order, either
  // particle first.
  template <class F>
  void for_each_listed_pair(F f) const;
  SimulationState state() const {
    const NeighborList& lists = neighbors();
    return {particles_, step_, lists.reference(), lists.skins(), centre_};
  }

  // A domain larger than this that publishes nothing (a team of one) is
  // summed and corrected in tiles of as many particles, each tile's
  // displacement measured right after it (a domain that reads ghosts
  // publishes too: the lists are symmetric). Gear's 30 arrays of a
  // 20 000-grain bed stream from L3 (5.8 MB a step against a core's 1 MB of
  // L2); the corrector then reads the positions the sum pass has just read
  // for the walls, and the displacement those the corrector has just
  // written, from L2 instead of streaming them again. The displacement in
  // tiles: one thread on 20 000 grains +1.6 % (the median of 17 alternating
  // pairs, 11 in favour, on a noisy host); the sum pass too: +5 % more
  // (10 pairs, 8 in favour). Smaller tiles cost more in restarted streams
  // than they save: 1000 grains in tiles of 256 ran 10 % slower. A domain
  // that publishes measures its displacement after publish(), whose stores
  // drain under it (run()): in tiles, two threads on 20 000 grains ran 2–7 %
  // slower (0 of 4 pairs).
  static constexpr int correction_tile = 1024;

 private:
  template <class Integrator, class E>
  void run(const Integrator& integrator, std::int64_t steps);
  template <class E>
  void store_accelerations();
  void enter_domain(ThreadDomain& domain, TeamBarrier& barrier);
  void build_in_domains(ThreadDomain& domain, TeamBarrier& barrier, bool cut);
  // Whether the domains build their lists for slabs cut across `axis`: not
  // across a periodic box's sides, whose slabs wrap. Where they may cut
  // across every axis, they choose it themselves when they cut.
  bool domains_build_across(int axis) const { return !(effects_.periodic_sides && axis < 2); }
  bool domains_choose_axis() const { return domains_build_across(0) && domains_build_across(1); }
  Displacement moved(int threads, int parity) const;  // every domain's, since the lists were built
  void assemble_lists() const;  // the whole bed's, from the domains' (lists_stale_)
  void rebuild_neighbors();
  void set_force_parameters();

  Scene scene_;
  Effects effects_;
  Particles particles_;
  mutable NeighborList neighbors_;  // assembled from the domains' on demand (neighbors())
  ForceParameters force_parameters_;
  std::vector<ThreadDomain> domains_;  // one per thread of the last parallel region
  BlockBalance balance_;
  DomainPartition partition_;
  bool repartition_ = true;  // the next region cuts the bed anew
  int builds_since_axis_ = 0;  // since the partition's axis was chosen
  int builds_since_cut_ = 0;   // since the bed was last cut, in the domains or not
  bool build_in_domains_ = false;  // the domains build the next lists themselves
  bool cut_in_domains_ = false;    // after cutting the bed anew
  std::array<std::vector<std::pair<double, int>>, 3> cut_keys_;  // ThreadDomain::offer_keys, per axis
  // The lists are the domains' (built_reference_ and built_skins_ are
  // theirs, collected): the whole bed's are assembled from the domains'
  // (ThreadDomain::collect_lists) when first read, not built again.
  mutable bool lists_stale_ = false;
  // The domains hold the bed as the last run left it, and the next run goes
  // on in them (see run()).
  bool resumable_ = false;
  Vec3Array built_reference_;
  AlignedArray<double> built_skins_;
  double grain_radius_max_ = 0;
  // A shaken bed mixes: slabs are cut anew every few builds, in the domains,
  // which choose the axis too, but in a periodic box the axis is chosen
  // anew, on the whole bed, every few of those. Once the domains chose the
  // axis, a cut every 16 builds instead of 8 ran two threads 1.3 % faster
  // (6 of 8 alternating pairs), every 32 1.0 %, every 4 2.2 % slower (0 of 4).
  static constexpr int builds_per_cut = 16;
  static constexpr int builds_per_axis = 64;
  std::int64_t step_ = 0;
  std::array<double, 3> centre_{};  // of the displacements, as SimulationState::neighbor_centre
};

template <class F>
void Simulation::for_each_listed_pair(F f) const {
  if (!lists_stale_) {
    const std::vector<int>& offsets = neighbors_.offsets();
    const std::vector<int>& partners = neighbors_.partners();
    for (int i = 0; i + 1 < int(offsets.size()); ++i)
      for (int e = offsets[i]; e < offsets[i + 1]; ++e) f(i, partners[e]);
    return;
  }
  // A pair is in the rows of both its particles, each in its owner's
  // domain; only the lower particle's row gives it.
  for (int t = 0; t < partition_.threads(); ++t) {
    const ThreadDomain& d = domains_[t];
    for (int a = 0; a < d.own(); ++a) {
      const int i = d.global(a);
      for (int e = d.list.offsets[a]; e < d.list.offsets[a + 1]; ++e) {
        const int j = d.global(d.list.neighbors[e]);
        if (j > i) f(i, j);
      }
    }
  }
}

}  // namespace segsweep
