// Isolated head-on collisions run by the engine (segsweep::collide) against
// the analytic elastic Hertz impact and against an independent high-accuracy
// integration of the 1-D normal law written here.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>


#include "Collision.h"
#include "TestSupport.h"

namespace segsweep {
namespace {

::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new test::OneThread);

using test::hertz_prefactor;
using test::sphere_mass;

constexpr double density = 2000;
const Material paper_grain{1e7, 2500, 1000, 0.2};
const Material paper_wall{4e7, 1e4, 4e3, 0.2};
constexpr double wall_radius = 1e-3;

// One pairing: grain a against grain b, or against the floor.
struct Pairing {
  std::string name;
  double radius_a, radius_b;
  bool wall;
};

const std::vector<Pairing> pairings{
    {"grain-grain", 7.5e-4, 7.5e-4, false},
    {"grain-intruder", 7.5e-4, 2.5e-3, false},
    {"grain-wall", 7.5e-4, 0, true},
};

// The 1-D normal problem of a pairing: ξ'' = −(Y/m) ξ^{3/2} − γ_n ξ'.
struct NormalProblem {
  double stiffness;     // Y
  double mass;          // m_ij (grain mass against the wall)
  double gamma;         // γ_n
};

NormalProblem normal_problem(const Pairing& p, const Material& grain, const Material& wall) {
  const double ma = sphere_mass(p.radius_a, density);
  if (p.wall) return {hertz_prefactor(wall.modulus, p.radius_a, wall_radius), ma, wall.gamma_n};
  const double mb = sphere_mass(p.radius_b, density);
  return {hertz_prefactor(grain.modulus, p.radius_a, p.radius_b), ma * mb / (ma + mb), grain.gamma_n};
}

// Landau–Lifshitz elastic impact: ξ_max = (5 m v0² / (4 Y))^{2/5}, t = 2.9432 ξ_max / v0.
double elastic_contact_time(const NormalProblem& q, double v0) {
  const double max_overlap = std::pow(5 * q.mass * v0 * v0 / (4 * q.stiffness), 0.4);
  return 2.9432 * max_overlap / v0;
}

struct Reference {
  double contact_time, restitution;
  double separation_restitution;  // at geometric separation ξ = 0, after the attractive tail
};

// Classical RK4 on (ξ, ξ') from ξ = 0, ξ' = v0 with `steps` steps per elastic
// contact time. The end of contact (total normal force Y ξ^{3/2} + γ m ξ' first
// ≤ 0) and the geometric separation (ξ first ≤ 0) are located by bisection on
// the length of the last RK4 step, so the results have the integrator's O(h⁴)
// accuracy and no interpolation error.
Reference reference_collision(const NormalProblem& q, double v0, int steps = 100000) {
  const double k = q.stiffness / q.mass;
  auto acceleration = [&](double x, double u) { return -k * std::pow(std::max(x, 0.0), 1.5) - q.gamma * u; };
  auto force = [&](double x, double u) { return k * std::pow(std::max(x, 0.0), 1.5) + q.gamma * u; };
  auto rk4 = [&](double& x, double& u, double h) {
    const double x1 = u, u1 = acceleration(x, u);
    const double x2 = u + 0.5 * h * u1, u2 = acceleration(x + 0.5 * h * x1, u + 0.5 * h * u1);
    const double x3 = u + 0.5 * h * u2, u3 = acceleration(x + 0.5 * h * x2, u + 0.5 * h * u2);
    const double x4 = u + h * u3, u4 = acceleration(x + h * x3, u + h * u3);
    x += h / 6 * (x1 + 2 * x2 + 2 * x3 + x4);
    u += h / 6 * (u1 + 2 * u2 + 2 * u3 + u4);
  };
  const double h = elastic_contact_time(q, v0) / steps;
  double x = 0, u = v0, t = 0;
  // Advances until `done(ξ, ξ')` first holds; returns the (time, ξ') of that instant.
  auto until = [&](auto done) -> std::pair<double, double> {
    for (long s = 0; s < 100L * steps; ++s) {
      double x1 = x, u1 = u;
      rk4(x1, u1, h);
      if (done(x1, u1)) {
        double lo = 0, hi = h;
        for (int it = 0; it < 80; ++it) {
          const double mid = 0.5 * (lo + hi);
          double xm = x, um = u;
          rk4(xm, um, mid);
          (done(xm, um) ? hi : lo) = mid;
        }
        double xe = x, ue = u;
        rk4(xe, ue, hi);
        return {t + hi, ue};
      }
      x = x1, u = u1, t += h;
    }
    return {NAN, NAN};
  };
  const auto [end, end_speed] = until([&](double xi, double ui) { return force(xi, ui) <= 0; });
  if (std::isnan(end)) ADD_FAILURE() << "reference collision never ended";
  const auto [separation, separation_speed] = until([](double xi, double) { return xi <= 0; });
  (void)separation;
  return {end, -end_speed / v0, -separation_speed / v0};
}

CollisionSetup setup(const Pairing& p, const Material& grain, const Material& wall, double v0,
                     IntegratorKind integrator, double dt,
                     GearPositionCorrector corrector = GearPositionCorrector::velocity_forces) {
  CollisionSetup s;
  s.scene.grain = grain;
  s.scene.wall = wall;
  s.scene.container.wall_radius = wall_radius;
  s.scene.integrator = integrator;
  s.scene.gear_corrector = corrector;
  s.scene.time_step = dt;
  s.radius_a = p.radius_a;
  s.radius_b = p.wall ? p.radius_a : p.radius_b;
  s.density = density;
  s.speed = v0;
  s.wall = p.wall;
  return s;
}

const char* name(IntegratorKind kind) { return kind == IntegratorKind::gear ? "gear" : "verlet"; }

// The reference itself: halving its step changes nothing at the 1e-7 level.
TEST(ReferenceCollision, IsConverged) {
  for (const Pairing& p : pairings) {
    const NormalProblem q = normal_problem(p, paper_grain, paper_wall);
    for (double v0 : {0.05, 0.5}) {
      const Reference a = reference_collision(q, v0, 20000), b = reference_collision(q, v0, 40000);
      EXPECT_NEAR(a.restitution, b.restitution, 1e-7) << p.name;
      EXPECT_NEAR(a.contact_time / b.contact_time, 1.0, 1e-7) << p.name;
      EXPECT_NEAR(a.separation_restitution, b.separation_restitution, 1e-7) << p.name;
      // The attractive tail of the damping slows the separating pair further.
      EXPECT_LT(a.separation_restitution, a.restitution) << p.name;
    }
    // Without damping the reference reproduces the analytic Hertz impact.
    NormalProblem elastic = q;
    elastic.gamma = 0;
    const Reference e = reference_collision(elastic, 0.1);
    EXPECT_NEAR(e.restitution, 1.0, 1e-9) << p.name;
    // Exact constant: 2 ∫₀¹ (1 − x^{5/2})^{−1/2} dx = (4/5) B(2/5, 1/2) = 2.94327…, of which 2.9432 is
    // the rounding quoted in the literature.
    const double exact = 0.8 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    EXPECT_NEAR(e.contact_time / (elastic_contact_time(elastic, 0.1) * exact / 2.9432), 1.0, 1e-7) << p.name;
  }
}

// 1. Elastic head-on Hertz collisions: t_c = 2.9432 ξ_max/v0 within 0.5 %, e = 1 within 1e-4.
TEST(Collision, ElasticHertzImpact) {
  Material grain = paper_grain, wall = paper_wall;
  grain.gamma_n = grain.gamma_s = 0;
  wall.gamma_n = wall.gamma_s = 0;
  for (IntegratorKind integrator : {IntegratorKind::gear, IntegratorKind::verlet})
    for (const Pairing& p : pairings)
      for (double v0 : {0.05, 0.1, 0.5}) {
        const NormalProblem q = normal_problem(p, grain, wall);
        const double expected = elastic_contact_time(q, v0);
        const CollisionResult r = collide(setup(p, grain, wall, v0, integrator, expected / 200));
        SCOPED_TRACE(std::string(name(integrator)) + " " + p.name + " v0=" + std::to_string(v0));
        EXPECT_TRUE(r.separated);
        EXPECT_NEAR(r.contact_time / expected, 1.0, 5e-3);
        EXPECT_NEAR(r.restitution, 1.0, 1e-4);
        std::printf("elastic %-6s %-14s v0=%.2f  t_c error %+.2e  e-1 %+.2e\n", name(integrator),
                    p.name.c_str(), v0, r.contact_time / expected - 1, r.restitution - 1);
      }
}

// 2. Damped collisions at paper values, both integrators, at contact time / 200:
// restitution and contact time within 1 % of the reference integration.
TEST(Collision, DampedMatchesReferenceAtFineStep) {
  for (IntegratorKind integrator : {IntegratorKind::gear, IntegratorKind::verlet})
    for (const Pairing& p : pairings)
      for (double v0 : {0.05, 0.1, 0.5}) {
        const NormalProblem q = normal_problem(p, paper_grain, paper_wall);
        const Reference ref = reference_collision(q, v0);
        const CollisionResult r =
            collide(setup(p, paper_grain, paper_wall, v0, integrator, ref.contact_time / 200));
        SCOPED_TRACE(std::string(name(integrator)) + " " + p.name + " v0=" + std::to_string(v0));
        EXPECT_NEAR(r.restitution / ref.restitution, 1.0, 0.01);
        EXPECT_NEAR(r.contact_time / ref.contact_time, 1.0, 0.01);
        // The speed at geometric separation, after the attractive tail, too.
        EXPECT_TRUE(r.separated);
        EXPECT_NEAR(r.separation_restitution / ref.separation_restitution, 1.0, 0.01);
        std::printf("damped %-6s %-14s v0=%.2f  e_ref=%.5f t_ref=%.3e s e_sep_ref=%.5f  e error %+.2e  "
                    "t_c error %+.2e  e_sep error %+.2e\n",
                    name(integrator), p.name.c_str(), v0, ref.restitution, ref.contact_time,
                    ref.separation_restitution, r.restitution / ref.restitution - 1,
                    r.contact_time / ref.contact_time - 1,
                    r.separation_restitution / ref.separation_restitution - 1);
      }
}

// 2b. Gear's position corrector c0 at coarse steps: the paper's 5 µs and t_c/20
// (a t_c/10 row, the engine's stability limit, is printed for information only).
struct CorrectorRow {
  std::string pairing;
  double v0, dt, steps;
  // relative errors of e (at force zero), t_c and e at geometric separation:
  // [0] c0 = 19/120, [1] c0 = 19/90 (default). The last is printed only: the
  // normal force jumps from the attractive damping term to zero at separation,
  // a discontinuity that no scheme crosses with better than first-order accuracy,
  // so that error depends on where in a step separation falls, not on c0.
  double de[2], dtc[2], dsep[2];
  bool informative;
};

const std::vector<CorrectorRow>& corrector_table() {
  static const std::vector<CorrectorRow> table = [] {
    std::vector<CorrectorRow> rows;
    std::printf("%-14s %5s %-9s %8s | %11s %11s | %11s %11s | %11s %11s\n", "pairing", "v0", "dt",
                "steps/tc", "de(19/120)", "de(19/90)", "dtc(19/120)", "dtc(19/90)", "dsep(19/120)",
                "dsep(19/90)");
    for (const Pairing& p : pairings)
      for (double v0 : {0.05, 0.1, 0.5}) {
        const NormalProblem q = normal_problem(p, paper_grain, paper_wall);
        const Reference ref = reference_collision(q, v0);
        for (double dt : {5e-6, ref.contact_time / 20, ref.contact_time / 10}) {
          CorrectorRow row{p.name, v0, dt, ref.contact_time / dt, {}, {}, {}, dt == ref.contact_time / 10};
          int k = 0;
          for (GearPositionCorrector c :
               {GearPositionCorrector::position_forces, GearPositionCorrector::velocity_forces}) {
            const CollisionResult r =
                collide(setup(p, paper_grain, paper_wall, v0, IntegratorKind::gear, dt, c));
            row.de[k] = r.restitution / ref.restitution - 1;
            row.dtc[k] = r.contact_time / ref.contact_time - 1;
            row.dsep[k] = r.separated ? r.separation_restitution / ref.separation_restitution - 1 : NAN;
            ++k;
          }
          std::printf("%-14s %5.2f %.3e %8.1f | %+11.4e %+11.4e | %+11.4e %+11.4e | %+11.4e %+11.4e%s\n",
                      p.name.c_str(), v0, dt, row.steps, row.de[0], row.de[1], row.dtc[0], row.dtc[1],
                      row.dsep[0], row.dsep[1], row.informative ? "  (info)" : "");
          rows.push_back(row);
        }
      }
    return rows;
  }();
  return table;
}

// Both coefficients stay within 1 % of the reference in e and t_c at ≥ 18 steps
// per contact. Why 1 %: the engine recommends 30 steps per contact for
// production (steps_per_contact) and accepts 10; DESIGN §1 distinguishes the
// restitution at force zero from the one at separation (0.78 vs 0.76 at
// 1e7 Pa, 0.1 m/s: 2.5 %), so the integration error must stay well below that
// to keep the two resolved; 1 % is that margin.
TEST(Collision, GearCorrectorsAccurateAtCoarseSteps) {
  constexpr double tolerance = 0.01;
  for (const CorrectorRow& row : corrector_table()) {
    if (row.informative) continue;
    SCOPED_TRACE(row.pairing + " v0=" + std::to_string(row.v0) + " dt=" + std::to_string(row.dt));
    for (int c = 0; c < 2; ++c) {
      EXPECT_LT(std::abs(row.de[c]), tolerance) << "corrector " << c;
      EXPECT_LT(std::abs(row.dtc[c]), tolerance) << "corrector " << c;
    }
  }
}

// The default (velocity_forces, c0 = 19/90) is chosen for the smaller total
// error: case by case it wins on contact time everywhere, while on restitution
// either coefficient may win by a fraction of a percent of the error.
TEST(Collision, GearDefaultCorrectorNotWorseOverall) {
  double sum_e[2] = {0, 0}, sum_t[2] = {0, 0}, sum_s[2] = {0, 0};
  int worse_e = 0, worse_t = 0, worse_s = 0, cases = 0;
  for (const CorrectorRow& row : corrector_table()) {
    if (row.informative) continue;
    ++cases;
    for (int c = 0; c < 2; ++c)
      sum_e[c] += std::abs(row.de[c]), sum_t[c] += std::abs(row.dtc[c]), sum_s[c] += std::abs(row.dsep[c]);
    worse_e += std::abs(row.de[1]) > std::abs(row.de[0]);
    worse_t += std::abs(row.dtc[1]) > std::abs(row.dtc[0]);
    worse_s += std::abs(row.dsep[1]) > std::abs(row.dsep[0]);
  }
  std::printf("sum |error| over %d cases: restitution 19/120 %.4e, 19/90 %.4e; contact time 19/120 %.4e, "
              "19/90 %.4e; (info) separation restitution 19/120 %.4e, 19/90 %.4e; cases where 19/90 is "
              "worse: restitution %d, contact time %d, (info) separation restitution %d\n",
              cases, sum_e[0], sum_e[1], sum_t[0], sum_t[1], sum_s[0], sum_s[1], worse_e, worse_t, worse_s);
  EXPECT_LE(sum_e[1], sum_e[0]);
  EXPECT_LE(sum_t[1], sum_t[0]);
  ::testing::Test::RecordProperty("restitution_error_sum_19_120", std::to_string(sum_e[0]));
  ::testing::Test::RecordProperty("restitution_error_sum_19_90", std::to_string(sum_e[1]));
  ::testing::Test::RecordProperty("contact_time_error_sum_19_120", std::to_string(sum_t[0]));
  ::testing::Test::RecordProperty("contact_time_error_sum_19_90", std::to_string(sum_t[1]));
}

}  // namespace
}  // namespace segsweep
