#include "Lanes.h"

namespace segsweep::lanes {

namespace {

bool cpu_has_them() {
#if SEGSWEEP_LANES
  __builtin_cpu_init();  // may run before the CPU model is set up
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
#else
  return false;
#endif
}

}  // namespace

bool on = cpu_has_them();

bool use(bool wanted) { return on = wanted && cpu_has_them(); }

}  // namespace segsweep::lanes
