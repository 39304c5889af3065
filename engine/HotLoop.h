#pragma once
// The loops that take a step's time are compiled for three x86-64 levels
// (AVX-512, AVX2, baseline SSE2) and the best one the CPU has is picked when
// the program loads (GCC function multi-versioning), so that a portable binary
// uses the machine's SIMD width. With FP contraction off (no FMA unless
// written) and only IEEE-exact operations, every version gives the same bits.
// Loops GCC leaves out of SIMD lanes have hand-written versions (Lanes.h).

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SEGSWEEP_HOT_LOOP [[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
#else
#define SEGSWEEP_HOT_LOOP
#endif
