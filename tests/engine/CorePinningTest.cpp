// A team as large as the CPUs its caller may use takes one CPU each and
// spins longer before it yields; the caller, a sweep's worker perhaps, gets
// its CPUs back; a smaller team is left to the scheduler.
#include <gtest/gtest.h>
#include <omp.h>
#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <vector>

#include "CorePinning.h"
#include "SpinWait.h"
#include "Simulation.h"

using namespace segsweep;

namespace {

cpu_set_t own_cpus() {
  cpu_set_t set;
  pthread_getaffinity_np(pthread_self(), sizeof set, &set);
  return set;
}

std::vector<int> members(const cpu_set_t& set) {
  std::vector<int> cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  return cpus;
}

// Each thread's CPUs inside a region of `threads` that pins, and how long
// it spins before it yields.
struct Placement {
  std::vector<int> cpus;
  std::chrono::microseconds patience;
};

std::vector<Placement> team_placement(int threads) {
  std::vector<Placement> seen(threads);
  const CorePinning pinning;
#pragma omp parallel num_threads(threads)
  {
    pinning.pin(omp_get_thread_num(), omp_get_num_threads());
    seen[omp_get_thread_num()] = {members(own_cpus()), spin_patience};
  }
  return seen;
}

class CorePinningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (omp_get_proc_bind() != omp_proc_bind_false) GTEST_SKIP() << "OpenMP binds the threads itself";
    if (members(before).size() < 2) GTEST_SKIP() << "one CPU: nothing to pin";
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(members(before).front(), &one);
    const bool settable = pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0 && members(own_cpus()).size() == 1;
    pthread_setaffinity_np(pthread_self(), sizeof before, &before);
    if (!settable) GTEST_SKIP() << "this system does not let a thread choose its CPUs";
  }
  const cpu_set_t before = own_cpus();
};

TEST_F(CorePinningTest, AFullTeamTakesOneCpuEachAndTheCallerGetsItsOwnBack) {
  const std::vector<int> cpus = members(before);
  const auto seen = team_placement(int(cpus.size()));
  for (std::size_t t = 0; t < cpus.size(); ++t) {
    EXPECT_EQ(seen[t].cpus, std::vector<int>{cpus[t]}) << "thread " << t;
    EXPECT_EQ(seen[t].patience, own_core_patience) << "thread " << t;
  }
  const cpu_set_t after = own_cpus();
  EXPECT_TRUE(CPU_EQUAL(&before, &after));
}

TEST_F(CorePinningTest, ASmallerTeamIsLeftToTheScheduler) {
  const std::vector<int> cpus = members(before);
  const auto seen = team_placement(int(cpus.size()) - 1);
  for (std::size_t t = 0; t < seen.size(); ++t) EXPECT_EQ(seen[t].cpus, cpus) << "thread " << t;
}

// A thread that may share its CPU with a thread it waits for yields soon;
// the full team's threads, pinned before, learn that they no longer have a
// CPU each.
TEST_F(CorePinningTest, ATeamLargerThanTheCpusYieldsSoonerThanAFullOne) {
  const int cpus = int(members(before).size());
  team_placement(cpus);
  for (const Placement& seen : team_placement(cpus + 1)) EXPECT_EQ(seen.patience, shared_core_patience);
}

TEST_F(CorePinningTest, ASimulationGivesItsCallerItsCpusBack) {
  Scene scene;
  scene.bed.intruders.clear();
  Particles p;
  for (int k = 0; k < 4; ++k) p.add(7.5e-4, 2000, 1.6e-3 * k, 0, 1e-3);
  p.grain_count = p.size();
  omp_set_num_threads(int(members(before).size()));
  Simulation sim(scene, p);
  sim.advance(200);
  const cpu_set_t after = own_cpus();
  EXPECT_TRUE(CPU_EQUAL(&before, &after));
}

}  // namespace
