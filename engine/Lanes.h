#pragma once
// Hand-written AVX-512 versions of the loops GCC leaves out of SIMD lanes,
// compactions above all (each store at a running count); HotLoop.h has GCC
// compile the other hot loops for each x86-64 level. They run where the CPU
// has AVX-512, and do the scalar loops' operations in their order: the same
// lists, the same bits.

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
#define SEGSWEEP_LANES 1
#define SEGSWEEP_LANES_TARGET [[gnu::target("avx512f,avx512vl")]]
#else
#define SEGSWEEP_LANES 0
#endif

namespace segsweep::lanes {

// Whether the hand-written lanes run: where the CPU has AVX-512, unless
// turned off by use().
extern bool on;
// Asks for them (they run only where the CPU has them) or not, for every
// loop after; returns whether they run. Tests run both ways.
bool use(bool wanted);

}  // namespace segsweep::lanes
