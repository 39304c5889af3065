#pragma once
// The contact law of Gallas et al. (1996), as small stateless functions shared
// by the force loop, the diagnostics and the stability estimates.
//
//   N = [ Y ξ^{3/2} − γ_n m_ij (v_ij·n) ] n,           Y = 𝒴 / sqrt(1/R_i + 1/R_j)
//   S = −min(γ_s m_ij |V|, μ |N|) V/|V|,
//   V = v_ij − (v_ij·n) n + n × (R_i Ω_i + R_j Ω_j)     (the paper's (r_i − r_j) is n)

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace segsweep::contact {

using Vec3 = Eigen::Vector3d;

// Hertz prefactor Y for inverse radii; a wall grain enters with its own radius.
[[gnu::always_inline]] inline double hertz_stiffness(double modulus, double inv_radius_i, double inv_radius_j) {
  return modulus / std::sqrt(inv_radius_i + inv_radius_j);
}

[[gnu::always_inline]] inline double reduced_mass(double inv_mass_i, double inv_mass_j) {
  return 1.0 / (inv_mass_i + inv_mass_j);
}

// Scalar normal force along n: elastic Hertz term minus mass-proportional damping.
// `floor` is −∞ in paper mode and 0 when attractive forces are clamped, so that
// the choice costs a max, not a branch.
[[gnu::always_inline]] inline double normal_force(double stiffness, double overlap, double gamma_n, double reduced_mass,
                           double normal_speed, double floor) {
  const double elastic = stiffness * overlap * std::sqrt(overlap);
  return std::max(elastic - gamma_n * reduced_mass * normal_speed, floor);
}

// S = −s V: viscous shear, s = γ_s m_ij, capped by Coulomb friction, s ≤ μ|N| / |V|;
// zero when the surfaces do not slide. Scalar, so that SIMD loops share it.
[[gnu::always_inline]] inline double shear_scale(double sliding_speed, double gamma_s, double reduced_mass,
                                                 double friction, double normal) {
  const double magnitude = std::min(gamma_s * reduced_mass * sliding_speed, friction * std::abs(normal));
  return sliding_speed > 0 ? magnitude / sliding_speed : 0.0;
}

// Duration of an elastic Hertz impact and its largest overlap (Landau-Lifshitz):
// ξ_max = (5 m v² / (4 Y))^{2/5}, t = 2.9432 ξ_max / v.
inline double hertz_max_overlap(double stiffness, double reduced_mass, double speed) {
  return std::pow(5.0 * reduced_mass * speed * speed / (4.0 * stiffness), 0.4);
}
inline double hertz_contact_time(double stiffness, double reduced_mass, double speed) {
  return 2.9432 * hertz_max_overlap(stiffness, reduced_mass, speed) / speed;
}

}  // namespace segsweep::contact
