#pragma once
// How much of the bed each thread's domain takes (DomainPartition cuts it
// into slabs of these shares). Each thread's share follows its measured
// speed: the two cores of a cloud VM were seen to differ by 20–35 % for hours, and with equal blocks the faster thread waited
// at every barrier for the slower one. The cut changes no bit: a thread
// computes what it would on the shared arrays, in the same order
// (ThreadDomain).
//
// The estimate moves toward equal busy times, a thread's speed taken as its
// particles over its busy time; with a fixed cost per step besides the
// particles' the speeds are off, but the only fixed point is still equal busy
// times. It moves half way at a time, so that one noisy region does not swing
// it, and the cut follows once a boundary would move by 5 % of the bed, at
// the next build, where the domains trade the particles that change slabs
// (ThreadDomain::take_slab), or at the next cut due anyway. Moving it at 2 %
// ran no faster on a thousand grains (four alternating rounds of the
// bench's 20 000 steps).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace segsweep {

class BlockBalance {
 public:
  // Places begin..end of `n` (in DomainPartition's order along its axis)
  // for `thread` of a team of `threads`; the same for every thread between
  // two rebalance() calls.
  void block(int n, int thread, int threads, int& begin, int& end) const {
    begin = edge(cut_, n, thread, threads), end = edge(cut_, n, thread + 1, threads);
  }

  // Before a parallel region of up to `capacity` threads.
  void open(int capacity) { cost_.assign(capacity, 0.0); }
  // By each thread at the end of the region: `busy` seconds of computing for
  // `particles` particles, over the steps it timed (0 if none).
  void record(int thread, double busy, int particles) {
    cost_[thread] = particles > 0 && busy > 0 ? busy / particles : 0.0;
  }
  // By one thread, once every thread has recorded; `n` particles. Whether
  // the cut moved. A bed about to be cut anyway (`cutting`) is cut by the
  // estimate, however little it moved: that costs nothing more, and on the
  // bench's shaken bed, whose lower slab costs up to a third more a
  // particle, the cut otherwise stayed 1–2 % of the bed off the estimate
  // for thousands of steps.
  bool rebalance(int n, int threads, bool cutting) {
    if (threads < 2 || threads > int(cost_.size())) return false;
    if (std::any_of(cost_.begin(), cost_.begin() + threads, [](double c) { return c <= 0; })) return false;
    if (int(estimate_.size()) != threads) estimate_.assign(threads, 1.0 / threads), cut_ = estimate_;
    double speeds = 0;
    for (int t = 0; t < threads; ++t) speeds += 1 / cost_[t];
    for (int t = 0; t < threads; ++t) estimate_[t] = 0.5 * (estimate_[t] + 1 / cost_[t] / speeds);
    // No thread below a quarter of an even share, the others giving it up
    // in proportion: a stalled measurement must not empty a block.
    const double floor = 0.25 / threads;
    double spare = 1, above = 0;
    for (double s : estimate_) {
      if (s < floor) spare -= floor;
      else above += s;
    }
    for (double& s : estimate_) s = s < floor ? floor : s * spare / above;
    bool moved = cutting;
    for (int t = 1; t < threads; ++t)
      moved = moved || std::abs(edge(estimate_, n, t, threads) - edge(cut_, n, t, threads)) > n / 20;
    if (moved) cut_ = estimate_;
    return moved;
  }

 private:
  // Where block `t` begins for `shares` (even if they are not for this team).
  static int edge(const std::vector<double>& shares, int n, int t, int threads) {
    if (int(shares.size()) != threads) return int(std::int64_t(n) * t / threads);
    if (t == threads) return n;
    double before = 0;
    for (int u = 0; u < t; ++u) before += shares[u];
    return std::clamp(int(before * n + 0.5), 0, n);
  }

  std::vector<double> estimate_;  // per thread, summing to 1; even until measured
  std::vector<double> cut_;       // the shares blocks are cut by
  std::vector<double> cost_;      // per thread, busy seconds per particle in the last region
};

}  // namespace segsweep
