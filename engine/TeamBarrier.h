#pragma once
// A barrier for the threads of one parallel region that stays in user space.
// libgomp's makes a futex system call at every barrier, even when no thread
// sleeps: when each step of a thousand grains passed one, that was a quarter
// of the step (a step now waits on StampedDisplacement; these barriers stand
// between the stages of a neighbour build). This is a dissemination barrier:
// in round r each thread raises its own flag and waits for the flag of the
// thread 2^r below it, so a team of T threads passes in ⌈log2 T⌉ one-way
// cache-line transfers, and every flag has one writer. Flags count barriers
// passed, so nothing is ever reset.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>

#include "SpinWait.h"

namespace segsweep {

class TeamBarrier {
 public:
  // Room for teams of up to `capacity` threads; a new barrier for each region.
  explicit TeamBarrier(int capacity) : flags_(std::make_unique<Flags[]>(std::max(capacity, 1))) {}

  // Called by every thread of a team of `threads`, with its omp_get_thread_num().
  void wait(int thread, int threads) {
    Flags& mine = flags_[thread];
    ++mine.passed;
    for (int r = 0, distance = 1; distance < threads; ++r, distance *= 2) {
      mine.round[r].store(mine.passed, std::memory_order_release);
      const Flags& other = flags_[(thread - distance + threads) % threads];
      spin_until([&] { return other.round[r].load(std::memory_order_acquire) >= mine.passed; });
    }
  }

 private:
  static constexpr int max_rounds = 16;  // 65 536 threads
  struct alignas(64) Flags {
    std::atomic<std::int64_t> round[max_rounds] = {};
    std::int64_t passed = 0;
  };
  std::unique_ptr<Flags[]> flags_;
};

}  // namespace segsweep
