// The contact search (ForceLoop.h's find_contacts) against a direct test of
// every listed pair: the contacts are the pairs closer than the sum of their
// radii, in list order, and each pair knows how many contacts come before it.
// The search keeps its distance tests as bits, a word per 64 pairs, before it
// compacts them; a row of grains lists enough pairs for several words, and
// is searched whole and in two ranges split inside a word, as a domain
// searches its own pairs and then those with ghosts.

#include <gtest/gtest.h>

#include <vector>

#include "ForceLoop.h"
#include "NeighborList.h"
#include "Particles.h"

namespace segsweep {
namespace {

struct Row {
  Particles particles;
  NeighborList lists{4e-4, 0.0};
  std::vector<double> inv_radius;
  ForceParameters force{};
  ContactData contacts;

  // 300 grains of radius R along x, neighbours 1.9 R apart (overlapping) at
  // every seventh grain and a few others, 2.2 R (apart, but listed) elsewhere.
  Row() {
    const double radius = 5e-4;
    double x = 0;
    for (int i = 0; i < 300; ++i) {
      particles.add(radius, 2500, x, 0, 0);
      x += (i % 7 == 0 || i % 11 == 3) ? 1.9 * radius : 2.2 * radius;
    }
    particles.grain_count = particles.size();
    lists.build(particles, particles.position, lists.base_skins(particles.size()));
    for (double r : particles.radius) inv_radius.push_back(1 / r);
    force.inv_radius = inv_radius.data();
    contacts.prepare(particles, view(), force, false);
  }
  ListView view() const { return {lists.neighbor_offsets().data(), lists.neighbors().data(), int(particles.size())}; }
  // Whether listed pair h overlaps, computed here from the positions and radii.
  bool overlaps(int h) const {
    const int i = contacts.pair_particle[h], j = contacts.pair_partner[h];
    const double dx = particles.position.x[i] - particles.position.x[j];
    const double reach = particles.radius[i] + particles.radius[j];
    return dx * dx < reach * reach;
  }
};

void expect_contacts_found(const Row& row) {
  const ContactData& c = row.contacts;
  int found = 0;
  for (int h = 0; h < c.pairs(); ++h) {
    ASSERT_EQ(c.contacts_before[h], found) << "pair " << h;
    if (row.overlaps(h)) {
      ASSERT_EQ(c.contact_pair[found], h) << "contact " << found;
      ++found;
    }
  }
  EXPECT_EQ(c.contacts_before[c.pairs()], found);
  EXPECT_GT(found, 40);                  // enough contacts to cross words
  EXPECT_LT(found, c.pairs() - 40);      // and enough pairs apart between them
}

TEST(ContactSearchTest, FindsExactlyTheOverlappingPairsInListOrder) {
  Row row;
  ASSERT_GT(row.contacts.pairs(), 4 * 64);
  detail::find_contacts<false>(row.particles, row.force, row.contacts, 0, row.contacts.pairs());
  expect_contacts_found(row);
}

TEST(ContactSearchTest, ARangeBegunInsideAWordContinuesTheCount) {
  Row row;
  const int split = 70;  // not a multiple of 64
  detail::find_contacts<false>(row.particles, row.force, row.contacts, 0, split);
  detail::find_contacts<false>(row.particles, row.force, row.contacts, split, row.contacts.pairs());
  expect_contacts_found(row);
}

}  // namespace
}  // namespace segsweep
