#pragma once
// How a thread waits for another in the step loop and the build's stages:
// spinning, as the wait is shorter than any system call, but past a while
// giving the core to the thread awaited, for a team with more threads than
// free cores. The while is a time, not a count of tries: 4096 tries took
// 1.2 µs on a virtual machine whose cores pass a cache line back and forth
// in 0.3 to 1.5 µs, so that ordinary waits of a step yielded, each yield a
// system call of another 1.2 µs.

#include <chrono>
#include <cstdint>
#include <thread>

namespace segsweep {

// How long a thread spins before it yields, set for its team by
// CorePinning::pin(). A team that may share cores (more threads than CPUs,
// or placed by OpenMP) loses at most the short one per wait. One with a core
// per thread waits longer: within 10 µs, the waits for a thread whose slab
// had just been cut anew, or that took a page fault (8 µs here), yielded, and
// two threads ran about 1.2 % slower than within 100 µs (four rounds of 10 to
// 12 alternating pairs: +2.0, +1.2, −0.3, +1.3 %; 28 of 44 pairs in favour);
// 1 ms was no better (10 pairs, 5 in favour).
inline constexpr std::chrono::microseconds shared_core_patience{10}, own_core_patience{100};
inline thread_local std::chrono::microseconds spin_patience = shared_core_patience;

template <class Done>
void spin_until(Done done) {
  using Clock = std::chrono::steady_clock;
  const std::chrono::microseconds patience = spin_patience;
  // Tries between clock reads, each read costing some 25 ns here: a wait
  // that ends within them reads no clock at all.
  constexpr std::uint64_t tries = 256;
  Clock::time_point give_up{};
  for (std::uint64_t spin = 1; !done(); ++spin) {
    if (spin % tries) continue;
    const Clock::time_point now = Clock::now();
    if (spin == tries) give_up = now + patience;
    else if (now >= give_up) std::this_thread::yield();
  }
}

}  // namespace segsweep
