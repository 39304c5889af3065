#include "Simulation.h"


#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "GearIntegrator.h"
#include "VerletIntegrator.h"

namespace segsweep {

namespace {

template <unsigned Mask, class F>
void call_if_possible(F& f) {
  if constexpr (EffectSet<Mask>::possible) f(EffectSet<Mask>{});
  else throw std::logic_error("impossible effect combination");
}

// One comparison per possible effect set, once per advance(): inside, every
// effect is a compile-time constant.
template <class F, unsigned... Masks>
void with_effects(unsigned mask, F&& f, std::integer_sequence<unsigned, Masks...>) {
  ((mask == Masks ? call_if_possible<Masks>(f) : void()), ...);
}

int position_derivative_count(IntegratorKind kind) {
  return kind == IntegratorKind::gear ? GearIntegrator::position_derivatives
                                      : VerletIntegrator::position_derivatives;
}
int omega_derivative_count(IntegratorKind kind) {
  return kind == IntegratorKind::gear ? GearIntegrator::omega_derivatives
                                      : VerletIntegrator::omega_derivatives;
}

void check_sizes(const Particles& p) {
  const std::size_t n = p.size();
  bool ok = p.inv_mass.size() == n && p.inv_inertia.size() == n && p.position.size() == n &&
            p.velocity.size() == n && p.grain_count <= n;
  for (const auto& d : p.position_derivatives) ok = ok && d.size() == n;
  for (const auto& d : p.omega_derivatives) ok = ok && d.size() == n;
  ok = ok && (p.omega.size() == n || p.omega.size() == 0);
  if (!ok) throw std::invalid_argument("particle arrays have inconsistent lengths");
}

}  // namespace

Simulation::Simulation(const Scene& scene, Particles particles)
    : scene_(scene),
      effects_(Effects::of(scene, particles)),
      particles_(std::move(particles)),
      neighbors_(scene.skin, effects_.periodic_sides ? scene.container.side : 0.0) {
  check_sizes(particles_);
  const std::size_t n = particles_.size();
  const int translation_count = position_derivative_count(scene_.integrator);
  const int rotation_count = omega_derivative_count(scene_.integrator);
  const bool fresh = int(particles_.position_derivatives.size()) != translation_count ||
                     (effects_.rotation && int(particles_.omega_derivatives.size()) != rotation_count);
  if (fresh) {
    particles_.position_derivatives.assign(translation_count, {});
    for (auto& d : particles_.position_derivatives) d.resize(n);
    if (effects_.rotation) {
      if (particles_.omega.size() != n) particles_.omega.resize(n);
      particles_.omega_derivatives.assign(rotation_count, {});
      for (auto& d : particles_.omega_derivatives) d.resize(n);
    }
  }
  if (!effects_.rotation) {
    particles_.omega = {};
    particles_.omega_derivatives.clear();
  }
  prepare_arrays();
  rebuild_neighbors();
  if (fresh) {
    with_effects(effects_.mask(), [&](auto e) { accelerate<decltype(e)>(time()); },
                 std::make_integer_sequence<unsigned, 256>{});
    particles_.position_derivatives[0] = acceleration_;
    if (effects_.rotation) particles_.omega_derivatives[0] = angular_acceleration_;
  }
}

Simulation::Simulation(const Scene& scene, SimulationState state)
    : scene_(scene),
      effects_(Effects::of(scene, state.particles)),
      particles_(std::move(state.particles)),
      neighbors_(scene.skin, effects_.periodic_sides ? scene.container.side : 0.0),
      step_(state.step) {
  check_sizes(particles_);
  const bool shaped =
      int(particles_.position_derivatives.size()) == position_derivative_count(scene_.integrator) &&
      particles_.rotating() == effects_.rotation &&
      (!effects_.rotation ||
       int(particles_.omega_derivatives.size()) == omega_derivative_count(scene_.integrator));
  if (!shaped || state.neighbor_reference.size() != particles_.size())
    throw std::invalid_argument("saved state does not match the scene's integrator and effects");
  prepare_arrays();
  neighbors_.build(particles_, state.neighbor_reference);
  contacts_.prepare(particles_, neighbors_, force_parameters(), effects_.rotation);
}

void Simulation::prepare_arrays() {
  const std::size_t n = particles_.size();
  inv_radius_.resize(n);
  for (std::size_t i = 0; i < n; ++i) inv_radius_[i] = 1.0 / particles_.radius[i];
  acceleration_.resize(n);
  if (effects_.rotation) angular_acceleration_.resize(n);
  force_parameters_ = {scene_.grain,
                       scene_.wall,
                       1.0 / scene_.container.wall_radius,
                       scene_.container.radius,
                       scene_.container.side,
                       scene_.gravity,
                       scene_.clamp_attractive_normal ? 0.0 : -std::numeric_limits<double>::infinity(),
                       inv_radius_.data()};
}

// The pointer is refreshed on each use, so that a copied or moved Simulation
// reads its own radii.
const ForceParameters& Simulation::force_parameters() {
  force_parameters_.inv_radius = inv_radius_.data();
  return force_parameters_;
}

WallMotion Simulation::wall() const {
  return effects_.vibration ? WallMotion::at<true>(scene_.vibration, time()) : WallMotion{};
}

void Simulation::rebuild_neighbors() {
  if (effects_.periodic_sides) {
    const double side = scene_.container.side;
    auto wrap = [side](std::vector<double>& x) {
      for (double& c : x) c -= side * std::floor(c / side + 0.5);
    };
    wrap(particles_.position.x);
    wrap(particles_.position.y);
  }
  neighbors_.build(particles_, particles_.position);
  contacts_.prepare(particles_, neighbors_, force_parameters(), effects_.rotation);
}

template <class E>
void Simulation::accelerate(double at_time) {
  compute_accelerations<E::gravity, E::rotation, E::grain_friction, E::wall_friction,
                        E::lateral_wall, E::periodic_sides>(
      particles_, neighbors_, force_parameters(), contacts_,
      WallMotion::at<E::vibration>(scene_.vibration, at_time), acceleration_, angular_acceleration_);
}

// One parallel region from one neighbour build to the next, two barriers a
// step: after the forces (every thread reads every position until then), and
// after each thread has summed, corrected and predicted its own block and
// noted how far it moved since the build. Every thread then reads every thread's displacement and
// takes the same decision: go on, or leave the region for a rebuild (min and
// max are exact, so the rebuild schedule ignores the thread count).
// Synchronisation dominates a step of a thousand particles on two cores, so a
// step has no more barriers than the data needs, no fork or join, and no
// system call (TeamBarrier).
template <class Integrator, class E>
void Simulation::run(const Integrator& integrator, std::int64_t steps) {
  if (steps <= 0) return;
  const auto q = integrator.bind(particles_);
  const int n = int(particles_.size());
  const double* const acceleration[3] = {acceleration_.x.data(), acceleration_.y.data(),
                                         acceleration_.z.data()};
  const double* const angular[3] = {angular_acceleration_.x.data(), angular_acceleration_.y.data(),
                                    angular_acceleration_.z.data()};
  auto displacement = [&](int begin, int end) { return neighbors_.displacement(particles_.position, begin, end); };
  std::vector<Displacement> moved(omp_get_max_threads());
  auto lists_hold = [&](int threads) {
    Displacement all;
    for (int t = 0; t < threads; ++t) all.include(moved[t]);
    return neighbors_.holds(all);
  };
  int used_threads = 1;
#pragma omp parallel
  {
    int begin, end;
    thread_block(n, begin, end);
    integrator.template predict<E::rotation>(q, begin, end);
    moved[omp_get_thread_num()] = displacement(begin, end);
#pragma omp master
    used_threads = omp_get_num_threads();
  }
  bool hold = lists_hold(used_threads);
  const std::int64_t last = step_ + steps;
  while (step_ < last) {
    if (!hold) rebuild_neighbors();
    const ForceParameters& k = force_parameters();
    const std::int64_t first = step_;
    std::int64_t reached = first;
    TeamBarrier barrier(omp_get_max_threads());
#pragma omp parallel
    {
      const int t = omp_get_thread_num(), threads = omp_get_num_threads();
      for (std::int64_t step = first; step < last;) {
        const WallMotion wall = WallMotion::at<E::vibration>(scene_.vibration, double(step + 1) * scene_.time_step);
        const bool final = step + 1 == last;
        accelerate_in_region<E::gravity, E::rotation, E::grain_friction, E::wall_friction, E::lateral_wall,
                             E::periodic_sides>(
            particles_, neighbors_, k, contacts_, wall, acceleration_, angular_acceleration_, barrier,
            [&](int begin, int end) {
              if (final) {
                integrator.template correct<E::rotation, false>(q, begin, end, acceleration, angular);
                moved[t] = {};
              } else {
                integrator.template correct<E::rotation, true>(q, begin, end, acceleration, angular);
                moved[t] = displacement(begin, end);
              }
            });
        ++step;
        barrier.wait(t, threads);
        const bool holding = lists_hold(threads);
        if (!holding || step == last) {
#pragma omp master
          reached = step, hold = holding;
          break;
        }
      }
    }
    step_ = reached;
  }
}

void Simulation::advance(std::int64_t steps) {
  with_effects(
      effects_.mask(),
      [&](auto e) {
        using E = decltype(e);
        if (scene_.integrator == IntegratorKind::gear)
          run<GearIntegrator, E>(GearIntegrator(scene_.time_step, scene_.gear_corrector), steps);
        else
          run<VerletIntegrator, E>(VerletIntegrator(scene_.time_step), steps);
      },
      std::make_integer_sequence<unsigned, 256>{});
}

}  // namespace segsweep
