// The threads' blocks follow their measured speeds (BlockBalance.h); that the
// bits do not depend on the cut is DeterminismTest's: its runs on two and
// three threads re-cut the bed at many of their builds.

#include <gtest/gtest.h>

#include <vector>

#include "BlockBalance.h"

namespace segsweep {
namespace {

constexpr int n = 1000;

// One region's measurement: thread t took seconds_per_particle[t] a particle.
void measure(BlockBalance& balance, const std::vector<double>& seconds_per_particle, bool cutting = false) {
  const int threads = int(seconds_per_particle.size());
  balance.open(threads);
  for (int t = 0; t < threads; ++t) {
    int begin, end;
    balance.block(n, t, threads, begin, end);
    balance.record(t, seconds_per_particle[t] * (end - begin), end - begin);
  }
  balance.rebalance(n, threads, cutting);
}

std::vector<int> sizes(const BlockBalance& balance, int threads) {
  std::vector<int> out;
  int previous_end = 0;
  for (int t = 0; t < threads; ++t) {
    int begin, end;
    balance.block(n, t, threads, begin, end);
    EXPECT_EQ(begin, previous_end) << "blocks tile the bed";
    previous_end = end;
    out.push_back(end - begin);
  }
  EXPECT_EQ(previous_end, n);
  return out;
}

TEST(BlockBalance, EvenUntilMeasured) {
  const BlockBalance balance;
  EXPECT_EQ(sizes(balance, 2), (std::vector<int>{500, 500}));
  EXPECT_EQ(sizes(balance, 3), (std::vector<int>{333, 333, 334}));
}

// Thread 1 twice as slow: equal busy times give thread 0 two thirds. Each
// region moves the estimate half way, so 20 regions leave 2^-20 of the gap.
TEST(BlockBalance, FasterThreadTakesMoreUntilBusyTimesAreEqual) {
  BlockBalance balance;
  measure(balance, {1e-9, 2e-9});
  const int first = sizes(balance, 2)[0];
  EXPECT_NEAR(first, n * 0.5 * (0.5 + 2.0 / 3), 1);
  for (int region = 0; region < 20; ++region) measure(balance, {1e-9, 2e-9});
  // The cut follows the estimate to within 5 % of the bed.
  EXPECT_NEAR(sizes(balance, 2)[0], n * 2.0 / 3, n / 20 + 1);
}

// Speeds 10 % apart move the estimate by 1.2 % of the bed: the cut stays,
// so the domains keep their members over the build.
TEST(BlockBalance, SmallDifferencesKeepTheCut) {
  BlockBalance balance;
  measure(balance, {1e-9, 1.1e-9});
  EXPECT_EQ(sizes(balance, 2), (std::vector<int>{500, 500}));
  // Repeated, the estimate drifts toward 52.4 % of the bed, still within 5 %.
  for (int region = 0; region < 20; ++region) measure(balance, {1e-9, 1.1e-9});
  EXPECT_EQ(sizes(balance, 2), (std::vector<int>{500, 500}));
  // 25 % apart it drifts toward 55.6 %, past 5 %, and the cut follows.
  for (int region = 0; region < 20; ++region) measure(balance, {1e-9, 1.25e-9});
  EXPECT_GT(sizes(balance, 2)[0], 550);
}

// A cut due anyway (every few builds) takes the estimate however little it
// moved: after speeds 10 % apart, half way from 50 % toward 52.4 %.
TEST(BlockBalance, CutDueAnywayTakesTheEstimate) {
  BlockBalance balance;
  measure(balance, {1e-9, 1.1e-9});
  EXPECT_EQ(sizes(balance, 2), (std::vector<int>{500, 500}));
  measure(balance, {1e-9, 1.1e-9}, true);
  const double estimate = 0.5 + 0.75 * (1 / 2.1 * 1.1 - 0.5);  // two half-way moves
  EXPECT_NEAR(sizes(balance, 2)[0], n * estimate, 1);
}

TEST(BlockBalance, ThreadThatTimedNothingLeavesTheCut) {
  BlockBalance balance;
  measure(balance, {1e-9, 3e-9});
  const std::vector<int> before = sizes(balance, 2);
  measure(balance, {1e-9, 0.0});
  EXPECT_EQ(sizes(balance, 2), before);
}

// A stalled thread (descheduled while timed) keeps a quarter of an even share.
TEST(BlockBalance, StalledThreadKeepsAQuarterShare) {
  BlockBalance balance;
  for (int region = 0; region < 30; ++region) measure(balance, {1e-9, 1e-9, 1.0});
  const std::vector<int> stalled = sizes(balance, 3);
  EXPECT_GE(stalled[2], n / 12);
  EXPECT_NEAR(stalled[0], stalled[1], 1);
}

}  // namespace
}  // namespace segsweep
