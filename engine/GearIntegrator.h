#pragma once
// Gear predictor-corrector as in Allen & Tildesley, on unscaled derivatives:
// translation with 5 values (x, v, a, ȧ, ä: 4th order, 2nd-order ODE), rotation
// with 5 values (Ω, Ω̇, Ω̈, Ω⃛, Ω⁗: 1st-order ODE dΩ/dt = T/I). Forces are
// evaluated at the predicted positions and predicted velocities.
//
// The scaled corrector r_k += c_k Δr_n becomes, unscaled, d^k x += c_k k!/dt^k Δr_n,
// with Δr_2 = dt²/2 Δa for translation and Δr_1 = dt ΔΩ̇ for rotation.

#include "Particles.h"
#include "Scene.h"

namespace segsweep {

class GearIntegrator {
 public:
  static constexpr int position_derivatives = 3;  // a, ȧ, ä
  static constexpr int omega_derivatives = 4;     // Ω̇, Ω̈, Ω⃛, Ω⁗

  GearIntegrator(double dt, GearPositionCorrector corrector)
      : h1_(dt), h2_(dt * dt / 2), h3_(dt * dt * dt / 6), h4_(dt * dt * dt * dt / 24) {
    const double c0 = corrector == GearPositionCorrector::velocity_forces ? 19.0 / 90.0 : 19.0 / 120.0;
    // 2nd-order ODE, 5 values: c = (c0, 3/4, 1, 1/2, 1/12)
    x_gain_ = c0 * dt * dt / 2;
    v_gain_ = 0.75 * dt / 2;
    jerk_gain_ = 0.5 * 3.0 / dt;
    snap_gain_ = (1.0 / 12.0) * 12.0 / (dt * dt);
    // 1st-order ODE, 5 values: c = (251/720, 1, 11/12, 1/3, 1/24)
    w_gain_ = 251.0 / 720.0 * dt;
    w2_gain_ = 11.0 / 12.0 * 2.0 / dt;
    w3_gain_ = 1.0 / 3.0 * 6.0 / (dt * dt);
    w4_gain_ = 1.0 / 24.0 * 24.0 / (dt * dt * dt);
  }

  // Raw pointers into the particle arrays, per axis, for the per-particle steps.
  struct View {
    double *x[3], *v[3], *a[3], *j[3], *s[3];
    double *w[3], *w1[3], *w2[3], *w3[3], *w4[3];
  };

  View bind(Particles& p) const {
    View view{};
    auto axes = [](Vec3Array& a, double* (&out)[3]) {
      out[0] = a.x.data(), out[1] = a.y.data(), out[2] = a.z.data();
    };
    axes(p.position, view.x), axes(p.velocity, view.v);
    axes(p.position_derivatives[0], view.a), axes(p.position_derivatives[1], view.j);
    axes(p.position_derivatives[2], view.s);
    if (p.rotating()) {
      axes(p.omega, view.w), axes(p.omega_derivatives[0], view.w1);
      axes(p.omega_derivatives[1], view.w2), axes(p.omega_derivatives[2], view.w3);
      axes(p.omega_derivatives[3], view.w4);
    }
    return view;
  }

  template <bool Rotation>
  void predict(const View& q, int i) const {
    for (int d = 0; d < 3; ++d) {
      q.x[d][i] += h1_ * q.v[d][i] + h2_ * q.a[d][i] + h3_ * q.j[d][i] + h4_ * q.s[d][i];
      q.v[d][i] += h1_ * q.a[d][i] + h2_ * q.j[d][i] + h3_ * q.s[d][i];
      q.a[d][i] += h1_ * q.j[d][i] + h2_ * q.s[d][i];
      q.j[d][i] += h1_ * q.s[d][i];
    }
    if constexpr (Rotation) {
      for (int d = 0; d < 3; ++d) {
        q.w[d][i] += h1_ * q.w1[d][i] + h2_ * q.w2[d][i] + h3_ * q.w3[d][i] + h4_ * q.w4[d][i];
        q.w1[d][i] += h1_ * q.w2[d][i] + h2_ * q.w3[d][i] + h3_ * q.w4[d][i];
        q.w2[d][i] += h1_ * q.w3[d][i] + h2_ * q.w4[d][i];
        q.w3[d][i] += h1_ * q.w4[d][i];
      }
    }
  }

  // `acceleration` and `angular` are the per-axis targets computed at the prediction.
  template <bool Rotation>
  void correct(const View& q, int i, const double* const (&acceleration)[3],
               const double* const (&angular)[3]) const {
    for (int d = 0; d < 3; ++d) {
      const double delta = acceleration[d][i] - q.a[d][i];
      q.x[d][i] += x_gain_ * delta;
      q.v[d][i] += v_gain_ * delta;
      q.a[d][i] = acceleration[d][i];
      q.j[d][i] += jerk_gain_ * delta;
      q.s[d][i] += snap_gain_ * delta;
    }
    if constexpr (Rotation) {
      for (int d = 0; d < 3; ++d) {
        const double delta = angular[d][i] - q.w1[d][i];
        q.w[d][i] += w_gain_ * delta;
        q.w1[d][i] = angular[d][i];
        q.w2[d][i] += w2_gain_ * delta;
        q.w3[d][i] += w3_gain_ * delta;
        q.w4[d][i] += w4_gain_ * delta;
      }
    }
  }

 private:
  double h1_, h2_, h3_, h4_;
  double x_gain_, v_gain_, jerk_gain_, snap_gain_;
  double w_gain_, w2_gain_, w3_gain_, w4_gain_;
};

}  // namespace segsweep
