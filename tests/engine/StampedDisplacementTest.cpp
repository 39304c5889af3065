// Each step a domain waits for the others' stamps, not at a barrier
// (StampedDisplacement.h): what it reads after the wait must be the step it
// waited for, in both copies, however the threads drift apart.

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

#include "StampedDisplacement.h"

namespace segsweep {
namespace {

// As Simulation::run steps: write and stamp the step's copy (by parity),
// wait for the other's, read it. Every field carries the step, so a read of
// the copy of two steps before, or of one half-written, shows.
void step_against(StampedDisplacement (&mine)[2], const StampedDisplacement (&theirs)[2], std::int64_t steps,
                  int& wrong) {
  for (std::int64_t step = 1; step <= steps; ++step) {
    const int parity = int(step & 1);
    const double value = double(step);
    Displacement d;
    d.beyond = value;
    for (int a = 0; a < 3; ++a) d.low[a] = d.high[a] = value;
    mine[parity].stamp(d, step);
    theirs[parity].await(step);
    const Displacement& read = theirs[parity].displacement;
    bool same = read.beyond == value;
    for (int a = 0; a < 3; ++a) same = same && read.low[a] == value && read.high[a] == value;
    wrong += !same;
  }
}

TEST(StampedDisplacement, AWaiterReadsTheStepItWaitedFor) {
  constexpr std::int64_t steps = 200000;
  StampedDisplacement a[2], b[2];
  int wrong_a = 0, wrong_b = 0;
  std::thread other([&] { step_against(b, a, steps, wrong_b); });
  step_against(a, b, steps, wrong_a);
  other.join();
  EXPECT_EQ(wrong_a, 0);
  EXPECT_EQ(wrong_b, 0);
}

}  // namespace
}  // namespace segsweep
