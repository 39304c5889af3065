#include "CorePinning.h"

#include "SpinWait.h"

#include <omp.h>

#if defined(__linux__)
#include <pthread.h>
#include <sched.h>
#endif

namespace segsweep {

namespace {

// The CPU this thread was pinned to, or −1: a pinned thread is not pinned
// again at every region.
thread_local int pinned_cpu = -1;

#if defined(__linux__)
bool set_affinity(const cpu_set_t& set) { return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0; }
thread_local cpu_set_t own_set;  // the opening thread's mask, to give back
#endif

}  // namespace

CorePinning::CorePinning() {
#if defined(__linux__)
  if (omp_get_proc_bind() != omp_proc_bind_false) return;  // OpenMP binds them
  cpu_set_t set;
  if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) return;
  if (pinned_cpu < 0) own_set = set;
  else set = own_set;  // a guard inside another's scope: the same CPUs
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &set)) cpus_.push_back(cpu);
#endif
}

CorePinning::~CorePinning() {
#if defined(__linux__)
  if (pinned_cpu >= 0 && !cpus_.empty() && set_affinity(own_set)) pinned_cpu = -1;
#endif
}

void CorePinning::pin(int thread, int threads) const {
  const bool own_core = threads >= 2 && threads == int(cpus_.size());
  spin_patience = own_core ? own_core_patience : shared_core_patience;
#if defined(__linux__)
  if (!own_core || pinned_cpu == cpus_[thread]) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpus_[thread], &set);
  if (set_affinity(set)) pinned_cpu = cpus_[thread];
#else
  (void)thread;
#endif
}

}  // namespace segsweep
