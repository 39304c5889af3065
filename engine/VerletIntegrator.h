#pragma once
// Velocity Verlet, the baseline of LAMMPS, LIGGGHTS and MercuryDPM. The
// velocity-dependent forces see the half-step velocity, as in those codes.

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
  void predict(const View& q, int i) const {
    for (int d = 0; d < 3; ++d) {
      q.v[d][i] += half_ * q.a[d][i];
      q.x[d][i] += dt_ * q.v[d][i];
    }
    if constexpr (Rotation)
      for (int d = 0; d < 3; ++d) q.w[d][i] += half_ * q.w1[d][i];
  }

  // Second half kick with the new accelerations.
  template <bool Rotation>
  void correct(const View& q, int i, const double* const (&acceleration)[3],
               const double* const (&angular)[3]) const {
    for (int d = 0; d < 3; ++d) {
      q.a[d][i] = acceleration[d][i];
      q.v[d][i] += half_ * acceleration[d][i];
    }
    if constexpr (Rotation) {
      for (int d = 0; d < 3; ++d) {
        q.w1[d][i] = angular[d][i];
        q.w[d][i] += half_ * angular[d][i];
      }
    }
  }

 private:
  double dt_, half_;
};

}  // namespace segsweep
