#pragma once
// A domain's displacement at the end of a step, stamped with the step: the
// other domains wait for the stamp where they would wait at a barrier. A
// barrier's flag and then the displacement were two cache-line transfers
// between cores, one after the other, on every step; here the stamp's two
// lines, the displacement in the first, cross together, as the waiter asks
// for both at once. The displacement and one stamp in a single line ran two
// threads 1–3 % slower (10 alternating pairs, 2 in favour).
//
// The one who writes a copy again (two steps on: there are two by parity) has
// waited for the reader's next stamp, so a reader never sees a newer one
// than the step it waits for.

#include <atomic>
#include <cstdint>

#include "NeighborList.h"
#include "SpinWait.h"

namespace segsweep {

class alignas(64) StampedDisplacement {
  // A stamp in each of the two lines, so that a waiter asks for both.
  std::atomic<std::int64_t> head_{-1};

 public:
  Displacement displacement;

  StampedDisplacement() = default;
  // Domains are copied only while no thread steps them.
  StampedDisplacement(const StampedDisplacement& other) { *this = other; }
  StampedDisplacement& operator=(const StampedDisplacement& other) {
    displacement = other.displacement;
    head_.store(other.head_.load(std::memory_order_relaxed), std::memory_order_relaxed);
    tail_.store(other.tail_.load(std::memory_order_relaxed), std::memory_order_relaxed);
    return *this;
  }

  // After whatever else the step publishes, fence included: the displacement
  // and its stamps go out together. Stored before the outbox's fence, the
  // displacement took the lines from a thread spinning on them, which took
  // them back while the fence waited, so that the stamps needed them once
  // more (stored here: two threads 1.1 % faster, 10 alternating pairs, 8 in
  // favour).
  void stamp(const Displacement& moved, std::int64_t step) {
    displacement = moved;
    tail_.store(step, std::memory_order_release);
    head_.store(step, std::memory_order_release);
  }
  // Asks for both lines without waiting: a stamp written by then arrives
  // while the caller works, and await() finds it in the caller's cache
  // instead of waiting a transfer between cores for it.
  void prefetch() const {
    __builtin_prefetch(this);
    __builtin_prefetch(reinterpret_cast<const char*>(this) + 64);
  }
  // Returns once `step` is stamped.
  void await(std::int64_t step) const {
    spin_until([&] {
      return head_.load(std::memory_order_acquire) >= step && tail_.load(std::memory_order_acquire) >= step;
    });
  }

 private:
  std::atomic<std::int64_t> tail_{-1};
};

static_assert(sizeof(StampedDisplacement) == 128, "the stamps must sit in the first and the last of two lines");

}  // namespace segsweep
