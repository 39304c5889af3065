#pragma once
// Asks for a cache line to write, without waiting for it: a line another core
// holds (it read it) comes back here, its copy there invalidated, while this
// core works on. A store to it later finds the line here instead of holding
// up every store behind it (stores leave a core in order) for a round trip
// between cores.

namespace segsweep {

inline void prefetch_for_write(const void* line) {
#if defined(__x86_64__)
  // PREFETCHW; a plain __builtin_prefetch(line, 1) emits it only when the
  // build targets it (-mprfchw), and a read prefetch otherwise.
  asm volatile("prefetchw %0" ::"m"(*static_cast<const char*>(line)));
#else
  __builtin_prefetch(line, 1);
#endif
}

}  // namespace segsweep
