#pragma once
// While it lives, the calling thread's arithmetic gives zero for a result
// below the smallest normal double (about 2.2e-308) and reads such an
// operand as zero.
//
// Why: in free flight a grain's acceleration is exactly (0, 0, −g), and
// Gear's corrector lets the higher derivatives it carried from its last
// contact (jerk and snap, the spin's derivatives) decay geometrically to
// zero, through the subnormal range. After the bench's 20 000 steps some
// 6 000 of the bed's derivative values were subnormal, and each costs the
// corrector more than a normal one. Flushed, one thread ran 1.3–2.4 % faster
// on the bench (three alternating pairs, all in favour), two −0.3 to +2.3 %.
//
// Every thread that computes a trajectory holds one, the calling thread
// too, so that the bits are the same for any thread count and whichever
// mode the caller runs in; the thread's own mode comes back when it ends.
// Elsewhere than x86 it does nothing.

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace segsweep {

class FlushDenormals {
 public:
  FlushDenormals(const FlushDenormals&) = delete;
  FlushDenormals& operator=(const FlushDenormals&) = delete;
#if defined(__SSE2__)
  static constexpr unsigned flush_to_zero = 1u << 15, denormals_are_zero = 1u << 6;  // MXCSR bits

  FlushDenormals() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | flush_to_zero | denormals_are_zero); }
  ~FlushDenormals() { _mm_setcsr(saved_); }

 private:
  unsigned saved_;
#else
  FlushDenormals() = default;
#endif
};

}  // namespace segsweep
