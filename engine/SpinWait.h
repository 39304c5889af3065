#pragma once
// How a thread waits for another in the step loop and the build's stages:
// spinning, as the wait is shorter than any system call, but past a few
// thousand tries giving the core to the thread awaited, for a team with more
// threads than free cores.

#include <thread>

namespace segsweep {

template <class Done>
void spin_until(Done done) {
  for (int spin = 0; !done(); ++spin)
    if (spin > 4096) std::this_thread::yield();
}

}  // namespace segsweep
