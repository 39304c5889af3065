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

template <class Done>
void spin_until(Done done) {
  using Clock = std::chrono::steady_clock;
  // Longer than a step's waits of a team with a core each; a team with
  // more threads than cores loses at most this much per wait.
  constexpr std::chrono::microseconds patience{10};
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
