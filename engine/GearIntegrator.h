#pragma once
// Gear predictor-corrector as in Allen & Tildesley, on unscaled derivatives:
// translation with 5 values (x, v, a, ȧ, ä: 4th order, 2nd-order ODE), rotation
// with 5 values (Ω, Ω̇, Ω̈, Ω⃛, Ω⁗: 1st-order ODE dΩ/dt = T/I). Forces are
// evaluated at the predicted positions and predicted velocities.
//
// The scaled corrector r_k += c_k Δr_n becomes, unscaled, d^k y += c_k k!/dt^k Δr_n,
// with Δr_2 = dt²/2 Δa for translation and Δr_1 = dt ΔΩ̇ for rotation.

#include "HotLoop.h"
#include "Particles.h"
#include "Scene.h"

namespace segsweep {

class GearIntegrator {
 public:
  static constexpr int position_derivatives = 3;  // a, ȧ, ä
  static constexpr int omega_derivatives = 4;     // Ω̇, Ω̈, Ω⃛, Ω⁗

  GearIntegrator(double dt, GearPositionCorrector corrector) {
    const double c0 = corrector == GearPositionCorrector::velocity_forces ? 19.0 / 90.0 : 19.0 / 120.0;
    const double taylor[4] = {dt, dt * dt / 2, dt * dt * dt / 6, dt * dt * dt * dt / 24};
    for (int k = 0; k < 4; ++k) translation_.taylor[k] = rotation_.taylor[k] = taylor[k];
    // 2nd-order ODE, 5 values: c = (c0, 3/4, 1, 1/2, 1/12); gain_k = c_k k!/dt^k · dt²/2
    translation_.gain[0] = c0 * dt * dt / 2;
    translation_.gain[1] = 0.75 * dt / 2;
    translation_.gain[3] = 0.5 * 3.0 / dt;
    translation_.gain[4] = (1.0 / 12.0) * 12.0 / (dt * dt);
    // 1st-order ODE, 5 values: c = (251/720, 1, 11/12, 1/3, 1/24); gain_k = c_k k!/dt^k · dt
    rotation_.gain[0] = 251.0 / 720.0 * dt;
    rotation_.gain[2] = 11.0 / 12.0 * 2.0 / dt;
    rotation_.gain[3] = 1.0 / 3.0 * 6.0 / (dt * dt);
    rotation_.gain[4] = 1.0 / 24.0 * 24.0 / (dt * dt * dt);
  }

  // Raw pointers into the particle arrays, per axis: y[k][axis] is the k-th
  // time derivative of position (k = 0..4) or, in w, of angular velocity.
  struct View {
    double* y[5][3];
    double* w[5][3];
  };

  View bind(Particles& p) const {
    View view{};
    auto axes = [](Vec3Array& a, double* (&out)[3]) {
      out[0] = a.x.data(), out[1] = a.y.data(), out[2] = a.z.data();
    };
    axes(p.position, view.y[0]), axes(p.velocity, view.y[1]);
    for (int k = 0; k < 3; ++k) axes(p.position_derivatives[k], view.y[k + 2]);
    if (p.rotating()) {
      axes(p.omega, view.w[0]);
      for (int k = 0; k < 4; ++k) axes(p.omega_derivatives[k], view.w[k + 1]);
    }
    return view;
  }

  template <bool Rotation>
  void predict(const View& q, int begin, int end) const {
    for (int d = 0; d < 3; ++d) advance<2, false, true>(translation_, q.y, d, nullptr, begin, end);
    if constexpr (Rotation)
      for (int d = 0; d < 3; ++d) advance<1, false, true>(rotation_, q.w, d, nullptr, begin, end);
  }

  // Corrects with the accelerations computed at the prediction (`acceleration`
  // and `angular`, per axis); with Predict, also predicts the next step in the
  // same pass over memory.
  template <bool Rotation, bool Predict>
  void correct(const View& q, int begin, int end, const double* const (&acceleration)[3],
               const double* const (&angular)[3]) const {
    for (int d = 0; d < 3; ++d) advance<2, true, Predict>(translation_, q.y, d, acceleration[d], begin, end);
    if constexpr (Rotation)
      for (int d = 0; d < 3; ++d) advance<1, true, Predict>(rotation_, q.w, d, angular[d], begin, end);
  }

 private:
  struct Coefficients {
    double taylor[4];  // dt^k / k!, k = 1..4
    double gain[5];    // corrector gain per derivative order; the target's order has none
  };

  template <int Target, bool Correct, bool Predict>
  static void advance(const Coefficients& c, double* const (&y)[5][3], int axis,
                      const double* target, int begin, int end) {
    step<Target, Correct, Predict>(c, y[0][axis], y[1][axis], y[2][axis], y[3][axis], y[4][axis],
                                   target, begin, end);
  }

  // Restrict-qualified parameters and coefficients by value let the loop
  // vectorize without alias checks.
  template <int Target, bool Correct, bool Predict>
  SEGSWEEP_HOT_LOOP static void step(const Coefficients c, double* __restrict y0, double* __restrict y1,
                   double* __restrict y2, double* __restrict y3, double* __restrict y4,
                   const double* __restrict target, int begin, int end) {
    for (int i = begin; i < end; ++i) {
      double v[5] = {y0[i], y1[i], y2[i], y3[i], y4[i]};
      if constexpr (Correct) {
        const double delta = target[i] - v[Target];
        for (int k = 0; k < 5; ++k) v[k] = k == Target ? target[i] : v[k] + c.gain[k] * delta;
      }
      if constexpr (Predict) {
        v[0] += c.taylor[0] * v[1] + c.taylor[1] * v[2] + c.taylor[2] * v[3] + c.taylor[3] * v[4];
        v[1] += c.taylor[0] * v[2] + c.taylor[1] * v[3] + c.taylor[2] * v[4];
        v[2] += c.taylor[0] * v[3] + c.taylor[1] * v[4];
        v[3] += c.taylor[0] * v[4];
      }
      y0[i] = v[0], y1[i] = v[1], y2[i] = v[2], y3[i] = v[3], y4[i] = v[4];
    }
  }

  Coefficients translation_{}, rotation_{};
};

}  // namespace segsweep
