#pragma once
// One thread per CPU, each kept on its own. A team that takes every CPU the
// calling thread may run on pins its thread t to the t-th of them, unless
// the user asked OpenMP itself to bind threads (OMP_PROC_BIND, OMP_PLACES).
//
// Why: each domain's data lives in its thread's caches, and a thread the
// scheduler moves leaves them behind. On the 2-core VM two threads of a
// 1000-grain job ran 1.56–1.61e8 particle-steps/s pinned against 1.53–1.56e8
// unpinned, alternating. A smaller team (a sweep running several jobs side
// by side) is left to the scheduler: pinned alike, their threads would share
// CPUs.
//
// The calling thread gets its own affinity back when the guard ends, so that
// a sweep's worker is not left on one CPU for its next job; OpenMP's pool
// threads stay where they were pinned, ready for the next region.

#include <vector>

namespace segsweep {

class CorePinning {
 public:
  CorePinning();  // on the thread that opens the parallel regions
  ~CorePinning();
  CorePinning(const CorePinning&) = delete;
  CorePinning& operator=(const CorePinning&) = delete;

  // By each thread of a region, with its omp_get_thread_num() and the
  // team's size; it also sets how long the thread spins before it yields
  // (spin_patience, SpinWait.h): longer when it has a CPU of its own.
  void pin(int thread, int threads) const;

 private:
  std::vector<int> cpus_;  // the calling thread's, ascending; empty: pin nothing
};

}  // namespace segsweep
