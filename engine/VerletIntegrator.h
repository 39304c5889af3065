#pragma once
// Velocity Verlet, the baseline of LAMMPS, LIGGGHTS and MercuryDPM. The
// velocity-dependent forces see the half-step velocity, as in those codes.

#include <algorithm>

#include "HotLoop.h"
#include "Particles.h"

namespace segsweep {

class VerletIntegrator {
 public:
  static constexpr int position_derivatives = 1;  // a
  static constexpr int omega_derivatives = 1;     // Ω̇

  explicit VerletIntegrator(double dt) : dt_(dt), half_(dt / 2) {}

  struct View {
    double *x[3], *v[3], *a[3];
    double *w[3], *w1[3];
  };

  View bind(Particles& p) const {
    View view{};
    auto axes = [](Vec3Array& a, double* (&out)[3]) {
      out[0] = a.x.data(), out[1] = a.y.data(), out[2] = a.z.data();
    };
    axes(p.position, view.x), axes(p.velocity, view.v), axes(p.position_derivatives[0], view.a);
    if (p.rotating()) axes(p.omega, view.w), axes(p.omega_derivatives[0], view.w1);
    return view;
  }

  // Half kick and drift: velocities to t + dt/2, positions to t + dt.
  template <bool Rotation>
  SEGSWEEP_HOT_LOOP void predict(const View& q, int begin, int end) const {
    for (int d = 0; d < 3; ++d) {
      double* __restrict x = q.x[d];
      double* __restrict v = q.v[d];
      const double* __restrict a = q.a[d];
      for (int i = begin; i < end; ++i) {
        v[i] += half_ * a[i];
        x[i] += dt_ * v[i];
      }
    }
    if constexpr (Rotation)
      for (int d = 0; d < 3; ++d) kick(q.w[d], q.w1[d], begin, end);
  }

  // Second half kick with the new accelerations; with Predict, also the next
  // step's half kick and drift.
  template <bool Rotation, bool Predict>
  void correct(const View& q, int begin, int end, const double* const (&acceleration)[3],
               const double* const (&angular)[3]) const {
    for (int d = 0; d < 3; ++d) {
      std::copy(acceleration[d] + begin, acceleration[d] + end, q.a[d] + begin);
      kick(q.v[d], acceleration[d], begin, end);
    }
    if constexpr (Rotation) {
      for (int d = 0; d < 3; ++d) {
        std::copy(angular[d] + begin, angular[d] + end, q.w1[d] + begin);
        kick(q.w[d], angular[d], begin, end);
      }
    }
    if constexpr (Predict) predict<Rotation>(q, begin, end);
  }

 private:
  SEGSWEEP_HOT_LOOP void kick(double* __restrict v, const double* __restrict a, int begin, int end) const {
    for (int i = begin; i < end; ++i) v[i] += half_ * a[i];
  }

  double dt_, half_;
};

}  // namespace segsweep
