#pragma once
// Storage for the arrays the hot loops stream through, each starting on a
// cache line. The loops run in 64-byte SIMD lanes: on arrays that began 16
// bytes past a line, as malloc placed them, every other load straddled two
// lines and Gear's corrector took 20 % longer (3.2 against 2.6 ns a
// particle-step on 500 particles); the paper scene ran 5 % faster on one
// thread once the particles' arrays were aligned, and where malloc happened
// to put them had moved a step's time by ±5 % between builds.

#include <cstddef>
#include <new>
#include <vector>

namespace segsweep {

template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t line{64};

  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}

  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), line)); }
  void deallocate(T* p, std::size_t n) { ::operator delete(p, n * sizeof(T), line); }
  template <class U>
  bool operator==(const CacheLineAllocator<U>&) const {
    return true;
  }
};

template <class T>
using AlignedArray = std::vector<T, CacheLineAllocator<T>>;

}  // namespace segsweep
