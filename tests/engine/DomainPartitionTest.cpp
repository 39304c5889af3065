// The threads' domains are slabs of the bed cut across its longest extent in
// pairs (DomainPartition.h); that the bits do not depend on the cut is
// DeterminismTest's.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

#include "BlockBalance.h"
#include "DomainPartition.h"
#include "NeighborList.h"
#include "Particles.h"
#include "ThreadDomain.h"

namespace segsweep {
namespace {

constexpr double radius = 5e-4, spacing = 1.05e-3;  // neighbours on the lattice are listed (skin 0.1 mm)

// Grains on a cubic lattice of nx × ny × nz sites, numbered layer by layer
// (z slowest, as a settled bed is), with their lists.
struct Lattice {
  Particles grains;
  NeighborList lists{1e-4, 0.0};
  Lattice(int nx, int ny, int nz) {
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) grains.add(radius, 2000, i * spacing, j * spacing, k * spacing);
    grains.grain_count = grains.size();
    lists.build(grains, grains.position, lists.base_skins(grains.size()));
  }
};

// The largest coordinate of thread 0's particles lies below the smallest of
// thread 1's along `axis`.
bool slabs_along(const Lattice& lattice, const DomainPartition& partition, const AlignedArray<double> Vec3Array::*axis) {
  const AlignedArray<double>& c = lattice.grains.position.*axis;
  double top = -1, bottom = 1;
  for (int i : partition.members(0)) top = std::max(top, c[i]);
  for (int i : partition.members(1)) bottom = std::min(bottom, c[i]);
  return top < bottom;
}

TEST(DomainPartition, MembersTileTheBedInAscendingIndex) {
  const Lattice lattice(10, 6, 5);
  DomainPartition partition;
  partition.cut(lattice.grains, lattice.lists, BlockBalance{}, 3, true);
  ASSERT_EQ(partition.threads(), 3);
  std::vector<int> seen(lattice.grains.size(), 0);
  for (int t = 0; t < 3; ++t) {
    const std::vector<int>& members = partition.members(t);
    EXPECT_EQ(members.size(), 100u) << "even shares until measured";
    EXPECT_TRUE(std::is_sorted(members.begin(), members.end()));
    for (std::size_t k = 0; k < members.size(); ++k) {
      ++seen[members[k]];
      EXPECT_EQ(partition.owner()[members[k]], t);
      EXPECT_EQ(partition.local()[members[k]], int(k));
    }
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
}

// A bed long in x is cut across x, a column across z: the cut through the
// smallest cross-section leaves the fewest pairs across.
TEST(DomainPartition, CutsWhereFewestPairsCross) {
  const Lattice long_bed(16, 4, 4), column(4, 4, 16);
  DomainPartition partition;
  partition.cut(long_bed.grains, long_bed.lists, BlockBalance{}, 2, true);
  EXPECT_TRUE(slabs_along(long_bed, partition, &Vec3Array::x));
  partition.cut(column.grains, column.lists, BlockBalance{}, 2, true);
  EXPECT_TRUE(slabs_along(column, partition, &Vec3Array::z));
}

// Cut for new shares only, the bed keeps the axis it was last cut along.
TEST(DomainPartition, KeepsItsAxisUnlessToldToChoose) {
  const Lattice long_bed(16, 4, 4), column(4, 4, 16);
  DomainPartition partition;
  partition.cut(long_bed.grains, long_bed.lists, BlockBalance{}, 2, true);
  partition.cut(column.grains, column.lists, BlockBalance{}, 2, false);
  EXPECT_TRUE(slabs_along(column, partition, &Vec3Array::x));
  EXPECT_FALSE(slabs_along(column, partition, &Vec3Array::z));
}

// Numbered by layer, a bed cut across x gives each domain particles from
// every layer: the domains interleave in the bed's index, which the threads'
// sums must not feel.
TEST(DomainPartition, DomainsInterleaveInIndex) {
  const Lattice long_bed(16, 4, 4);
  DomainPartition partition;
  partition.cut(long_bed.grains, long_bed.lists, BlockBalance{}, 2, true);
  const std::vector<int>& first = partition.members(0);
  EXPECT_GT(first.back() - first.front() + 1, int(first.size()));
}

TEST(DomainPartition, EveryCutIsANewEpoch) {
  const Lattice lattice(4, 4, 4);
  DomainPartition partition;
  partition.cut(lattice.grains, lattice.lists, BlockBalance{}, 2, true);
  const long first = partition.epoch();
  partition.cut(lattice.grains, lattice.lists, BlockBalance{}, 2, true);
  EXPECT_NE(partition.epoch(), first);
}

// The axis two domains choose when they cut the bed anew themselves
// (ThreadDomain::try_slabs), the bed first cut across x.
int axis_the_domains_choose(Lattice& bed) {
  DomainPartition partition;
  partition.cut(bed.grains, bed.lists, BlockBalance{}, 2, false);
  std::vector<ThreadDomain> team(2);
  for (int t = 0; t < 2; ++t) team[t].enter(bed.grains, bed.lists, ForceParameters{}, false, partition, t);
  std::array<std::vector<std::pair<double, int>>, 3> keyed;
  for (int a = 0; a < 3; ++a) {
    keyed[a].resize(bed.grains.size());
    for (int t = 0; t < 2; ++t) team[t].offer_keys(team, t, a, keyed[a]);
  }
  for (int t = 0; t < 2; ++t)
    for (int a = 0; a < 3; ++a) team[t].try_slabs(keyed[a], a, BlockBalance{}, 2, true);
  return ThreadDomain::fewest_across(team, partition.axis());
}

// The domains choose as the whole bed does: a column is cut across z (16
// pairs across against 64 across x). But they keep their axis unless
// another parts fewer than 3/4 of its pairs: a new axis moves half the bed,
// and a bed 10 sites long in y and 8 in x parts 64 pairs across y against
// 80 across x.
TEST(DomainPartition, DomainsCutAcrossTheAxisFewestPairsCrossIfItIsWorthIt) {
  Lattice column(4, 4, 16), nearly_cube(8, 10, 8);
  EXPECT_EQ(axis_the_domains_choose(column), 2);
  EXPECT_EQ(axis_the_domains_choose(nearly_cube), 0);
}

TEST(DomainPartition, OneThreadOwnsAll) {
  const Lattice lattice(4, 4, 4);
  DomainPartition partition;
  partition.cut(lattice.grains, lattice.lists, BlockBalance{}, 1, true);
  ASSERT_EQ(partition.threads(), 1);
  EXPECT_EQ(partition.members(0).size(), lattice.grains.size());
}

}  // namespace
}  // namespace segsweep
