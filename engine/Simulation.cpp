#include "Simulation.h"


#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "CorePinning.h"
#include "FlushDenormals.h"
#include "GearIntegrator.h"
#include "PeriodicImage.h"
#include "TeamBarrier.h"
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
  const FlushDenormals flush;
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
  set_force_parameters();
  rebuild_neighbors();
  if (fresh)
    with_effects(effects_.mask(), [&](auto e) { store_accelerations<decltype(e)>(); },
                 std::make_integer_sequence<unsigned, 256>{});
}

Simulation::Simulation(const Scene& scene, SimulationState state)
    : scene_(scene),
      effects_(Effects::of(scene, state.particles)),
      particles_(std::move(state.particles)),
      neighbors_(scene.skin, effects_.periodic_sides ? scene.container.side : 0.0),
      step_(state.step),
      centre_(state.neighbor_centre) {
  const FlushDenormals flush;
  check_sizes(particles_);
  const bool shaped =
      int(particles_.position_derivatives.size()) == position_derivative_count(scene_.integrator) &&
      particles_.rotating() == effects_.rotation &&
      (!effects_.rotation ||
       int(particles_.omega_derivatives.size()) == omega_derivative_count(scene_.integrator));
  if (!shaped || state.neighbor_reference.size() != particles_.size())
    throw std::invalid_argument("saved state does not match the scene's integrator and effects");
  set_force_parameters();
  neighbors_.build(particles_, state.neighbor_reference,
                   state.neighbor_skin.empty() ? neighbors_.base_skins(particles_.size())
                                               : std::move(state.neighbor_skin));
}

void Simulation::set_force_parameters() {
  force_parameters_ = {scene_.grain,
                       scene_.wall,
                       1.0 / scene_.container.wall_radius,
                       scene_.container.radius,
                       scene_.container.side,
                       scene_.gravity,
                       scene_.clamp_attractive_normal ? 0.0 : -std::numeric_limits<double>::infinity(),
                       nullptr};  // each ThreadDomain points it at its own inverse radii
}

WallMotion Simulation::wall() const {
  return effects_.vibration ? WallMotion::at<true>(scene_.vibration, time()) : WallMotion{};
}

void Simulation::rebuild_neighbors() {
  if (effects_.periodic_sides) {
    const double side = scene_.container.side;
    auto wrap = [side](AlignedArray<double>& x) {
      for (double& c : x) c = wrapped(c, side);
    };
    wrap(particles_.position.x);
    wrap(particles_.position.y);
  }
  neighbors_.build(particles_, particles_.position, neighbors_.skins_for(particles_));
  centre_ = {};
  lists_stale_ = false;
}

// The bed is cut anew when due (one thread cuts once all have read that it
// is); each thread takes its domain; the last barrier lets every domain find
// where its ghosts are published.
void Simulation::enter_domain(ThreadDomain& domain, TeamBarrier& barrier) {
  const int t = omp_get_thread_num(), threads = omp_get_num_threads();
  const bool new_team = partition_.threads() != threads;
  const bool cut = repartition_ || new_team;
  barrier.wait(t, threads);
  if (cut) {
#pragma omp master
    {
      const bool choose_axis = new_team || builds_since_axis_ >= builds_per_axis;
      partition_.cut(particles_, neighbors_, balance_, threads, choose_axis);
      if (choose_axis) builds_since_axis_ = 0;
      builds_since_cut_ = 0;
      repartition_ = false;
    }
    barrier.wait(t, threads);
  }
  domain.enter(particles_, neighbors_, force_parameters_, effects_.rotation, partition_, t);
  barrier.wait(t, threads);
  domain.connect(domains_, partition_);
}

Displacement Simulation::moved(int threads, int parity) const {
  Displacement all;
  for (int t = 0; t < threads; ++t) all.include(domains_[t].moved[parity].displacement);
  return all;
}

template <class E>
void Simulation::store_accelerations() {
  domains_.resize(omp_get_max_threads());
  TeamBarrier barrier(omp_get_max_threads());
  const CorePinning pinning;
#pragma omp parallel
  {
    pinning.pin(omp_get_thread_num(), omp_get_num_threads());
    const FlushDenormals flush;
    ThreadDomain& d = domains_[omp_get_thread_num()];
    enter_domain(d, barrier);
    compute_accelerations<E>(d.particles, d.list, d.force, d.contacts,
                             WallMotion::at<E::vibration>(scene_.vibration, time()), d.acceleration,
                             d.angular_acceleration);
    auto store = [&](const Vec3Array& from, Vec3Array& to) {
      std::copy(from.x.begin(), from.x.end(), to.x.begin());
      std::copy(from.y.begin(), from.y.end(), to.y.begin());
      std::copy(from.z.begin(), from.z.end(), to.z.begin());
    };
    store(d.acceleration, d.particles.position_derivatives[0]);
    if constexpr (E::rotation) store(d.angular_acceleration, d.particles.omega_derivatives[0]);
    d.leave(particles_, false);
    barrier.wait(omp_get_thread_num(), omp_get_num_threads());
    ThreadDomain::collect(domains_, partition_, particles_, false, omp_get_thread_num());
  }
}

// One parallel region from one cut of the bed into domains to the next, one
// wait a step: each thread computes the forces on its domain, corrects and
// predicts it, notes how far it moved since the build, publishes what the
// other domains read and stamps its displacement with the step; once every
// domain's is stamped, every thread reads them all and takes the same
// decision: go on (reading its ghosts), or rebuild the lists (min and max are
// exact, so the rebuild schedule ignores the thread count). The domains
// rebuild them themselves (ThreadDomain::begin_build), trading particles
// first when the slabs are cut anew (ThreadDomain::take_slab), unless they
// cannot: then the region ends, and the lists are built on the whole bed.
// Choosing the axis there, every 64 builds, cost a region end each time
// (about 520 k cycle-counter ticks), and a bed settled and then shaken kept
// its settled bed's axis, across which 206 listed pairs lay, for a quarter
// of the bench's 20 000 steps, where a cut across z soon parts 5 to 30: the
// domains choose it at their cuts (two threads +0.6 % and +1.4 %, 8 of 11
// alternating pairs). Outboxes and
// displacements alternate between two copies, so a thread may publish step
// s + 1 while another still reads step s. Synchronisation dominates a step
// of a thousand particles on two cores, so a step waits once, for the stamps
// (StampedDisplacement), with no fork or join and no system call. The run's
// last step predicts and stamps nothing: a team that goes on in its domains
// stamps that step once it has predicted the next (each stamp is written
// once, so a waiter never mistakes an old one for it).
template <class Integrator, class E>
void Simulation::run(const Integrator& integrator, std::int64_t steps) {
  if (steps <= 0) return;
  const int n = int(particles_.size());
  // Lists the last run left in the domains are assembled first, unless the
  // same team goes on in them: entering the domains anew reads the whole
  // bed's lists, and a new team may drop a domain.
  if (lists_stale_ && !(resumable_ && omp_get_max_threads() == partition_.threads() && !omp_get_dynamic()))
    assemble_lists();
  domains_.resize(omp_get_max_threads());
  const CorePinning pinning;
  // The run's first step is predicted in the domains, which then decide
  // whether the lists hold, as after any other step. A run that samples
  // every few hundred steps would otherwise pay, at every start, for
  // entering the domains anew: a team that still holds the bed goes on in
  // its domains.
  const bool resume = resumable_;
  resumable_ = false;
  // A region ends at the run's last step or for a build on the whole bed:
  // every region after the first follows one.
  bool first_region = true;
  grain_radius_max_ = NeighborList::largest_grain_radius(particles_);
  built_reference_.resize(n), built_skins_.resize(n);  // kept while the lists are the domains'
  for (auto& keys : cut_keys_) keys.resize(n);
  const std::int64_t last = step_ + steps;
  while (step_ < last) {
    if (!first_region) rebuild_neighbors();
    const std::int64_t first = step_;
    std::int64_t reached = first;
    TeamBarrier barrier(omp_get_max_threads());
    balance_.open(omp_get_max_threads());
#pragma omp parallel
    {
      const int t = omp_get_thread_num(), threads = omp_get_num_threads();
      pinning.pin(t, threads);
      const FlushDenormals flush;
      ThreadDomain& d = domains_[t];
      // Every thread reads the partition before any cuts it anew.
      if (resume && first_region && threads == partition_.threads()) d.rejoin(particles_);
      else enter_domain(d, barrier);
      bool unpredicted = first_region;  // the run's first step, predicted here
      bool rebuild_follows = false;
      bool unconnected = false;  // built in the domains: connect() once the others are through
      std::array<double, 3> centre = centre_;  // every thread's the same
      std::int64_t step = first;
      for (;;) {  // from one neighbour build to the next
        const int own = d.own();  // a cut in the domains changes it
        const auto q = integrator.bind(d.particles);
        const double* const acceleration[3] = {d.acceleration.x.data(), d.acceleration.y.data(),
                                               d.acceleration.z.data()};
        const double* const angular[3] = {d.angular_acceleration.x.data(), d.angular_acceleration.y.data(),
                                          d.angular_acceleration.z.data()};
        // The first step's ghosts came with the domain, or come once it is
        // predicted here. After a build in the domains (a later step) its own
        // contacts are found already.
        if (!unpredicted && step == first) {
          find_own_contacts<E>(d.particles, d.force, d.contacts);
          compute_own_contacts<E>(d.particles, d.list, d.force, d.contacts);
        }
        // One step in eight is timed, from the end of a step's wait to the
        // start of the next: its two clock reads cost about 1 % of a step.
        using Clock = std::chrono::steady_clock;
        Clock::time_point resumed{};
        Clock::duration busy{};
        bool timed = false;
        while (step < last) {
          // The step the displacement and outbox are of: the one predicted
          // (the last run's, for the run's first step).
          const int parity = int((step - unpredicted) & 1);
          Displacement tiles_moved;  // of the tiles corrected before the last
          int last_tile = 0;
          if (unpredicted) {
            integrator.template predict<E::rotation>(q, 0, own);
            unpredicted = false;
          } else {
            const WallMotion wall =
                WallMotion::at<E::vibration>(scene_.vibration, double(step + 1) * scene_.time_step);
            compute_ghost_contacts<E>(d.particles, d.force, d.contacts);
            auto sum = [&](int begin, int end) {
              sum_accelerations<E>(d.particles, d.list, d.force, d.contacts, wall, d.acceleration,
                                   d.angular_acceleration, begin, end);
            };
            if (step + 1 == last) {  // predicts nothing: the centre stays; the region's end waits
              sum(0, own);
              integrator.template correct<E::rotation, false>(q, 0, own, acceleration, angular);
              ++step;
#pragma omp master
              reached = step, centre_ = centre;
              rebuild_follows = false;
              break;
            }
            for (; !d.publishes() && own - last_tile > correction_tile; last_tile += correction_tile) {
              const int end = last_tile + correction_tile;
              sum(last_tile, end);
              integrator.template correct<E::rotation, true>(q, last_tile, end, acceleration, angular);
              tiles_moved =
                  displacement(d.particles.position, d.reference, d.half_skin, last_tile, end, centre, tiles_moved);
            }
            sum(last_tile, own);
            integrator.template correct<E::rotation, true>(q, last_tile, own, acceleration, angular);
            ++step;
          }
          // Published before the displacement is measured, which only loads
          // while publish()'s stores drain: the own search after the stamp
          // ran 100–190 cycle-counter ticks faster (probe), two threads
          // 0.8–1.2 % (7 of 11 alternating pairs at round trips of 330–430 ns)
          // and 0.4 % near 100 ns (3 of 5).
          d.publish(parity);
          const Displacement moved_now =
              displacement(d.particles.position, d.reference, d.half_skin, last_tile, own, centre, tiles_moved);
          d.moved[parity].stamp(moved_now, step);
          // The others' stamps of this step, asked for before the search:
          // 1.9 % more steps a second at 2 threads on the bench.
          for (int u = 0; u < threads; ++u)
            if (u != t) domains_[u].moved[parity].prefetch();
          // The next step's own contacts, found while the others publish;
          // lost if the lists must be rebuilt.
          find_own_contacts<E>(d.particles, d.force, d.contacts);
          if (timed) busy += Clock::now() - resumed;
          for (int u = 0; u < threads; ++u)
            if (u != t) domains_[u].moved[parity].await(step);
          if (unconnected) d.connect(domains_, partition_), unconnected = false;
          timed = threads > 1 && (step & 7) == 0;
          if (timed) resumed = Clock::now();
          const Displacement all = moved(threads, parity);
          if (!neighbors_.holds(all)) {
#pragma omp master
            reached = step, centre_ = centre;
            rebuild_follows = true;
            break;
          }
          centre = all.middle();
          d.fetch(domains_, parity);
          compute_own_contacts<E>(d.particles, d.list, d.force, d.contacts);
          d.gather(domains_, parity);
        }
        // The domains build their lists themselves and go on, having cut
        // the bed anew when the shares change and every few builds as it
        // mixes, along the axis that is best by then. Where domains cannot
        // build, and in a periodic box every few of their cuts (they cut it
        // along z alone), the region ends and the bed is cut on the whole
        // bed.
        balance_.record(t, std::chrono::duration<double>(busy).count(), own);
        barrier.wait(t, threads);
        if (unconnected) d.connect(domains_, partition_), unconnected = false;
#pragma omp master
        {
          builds_since_axis_ += rebuild_follows, builds_since_cut_ += rebuild_follows;
          const bool axis_due = !domains_choose_axis() && builds_since_axis_ >= builds_per_axis;
          const bool cut_anyway = builds_since_cut_ >= builds_per_cut || axis_due;
          const bool cut_due = balance_.rebalance(n, threads, cut_anyway) || cut_anyway;
          const bool in_domains =
              rebuild_follows && threads > 1 && domains_build_across(partition_.axis());
          repartition_ = (cut_due && !in_domains) || axis_due;
          build_in_domains_ = in_domains && !repartition_;
          cut_in_domains_ = build_in_domains_ && cut_due;
          if (cut_in_domains_) builds_since_cut_ = 0;
        }
        barrier.wait(t, threads);
        if (!build_in_domains_) break;
        build_in_domains(d, barrier, cut_in_domains_);
        // A domain through with its lists steps on, instead of waiting for
        // the others': its first step's ghosts came with the lists, and the
        // others' stamp of that step says their lists are built, so it
        // connects to their outboxes then, or at the region's end. Its own
        // contacts are found here rather than by the loop's first test (one
        // call site for both): that cost two threads 0.7 % (12 alternating
        // pairs, 11 against), the code laid out otherwise.
        find_own_contacts<E>(d.particles, d.force, d.contacts);
        compute_own_contacts<E>(d.particles, d.list, d.force, d.contacts);
        unconnected = true;
        centre = {};
      }
      // A domain cut anew takes all its state from the shared arrays; one
      // that stays gives back, for a rebuild, only what moves.
      const bool keep = !repartition_;
      d.leave(particles_, keep);
      ThreadDomain::collect(domains_, partition_, particles_, keep && rebuild_follows, t);
      if (lists_stale_ && !rebuild_follows)
        ThreadDomain::collect_build(domains_, partition_, built_reference_, built_skins_, t);
    }
    step_ = reached;
    first_region = false;
    resumable_ = step_ == last && !repartition_;
  }
}

void Simulation::assemble_lists() const {
  std::vector<int> offsets, neighbors;
  ThreadDomain::collect_lists(domains_, partition_, offsets, neighbors);
  neighbors_.adopt(built_reference_, built_skins_, std::move(offsets), std::move(neighbors));
  lists_stale_ = false;
}

// The stages of ThreadDomain's build, a barrier between each two: every
// domain reads what the others wrote in the stage before; first those of its
// cut, if `cut`. The caller connects the domain once the others' stamps
// of the next step, or the region's end, say their lists are built.
void Simulation::build_in_domains(ThreadDomain& domain, TeamBarrier& barrier, bool cut) {
  const int t = omp_get_thread_num(), threads = omp_get_num_threads();
  const int grains = int(particles_.grain_count);
  int axis = partition_.axis();
  if (cut) {
    const bool choose = domains_choose_axis();
    for (int a = 0; a < 3; ++a)
      if (choose || a == axis) domain.offer_keys(domains_, t, a, cut_keys_[a]);
    barrier.wait(t, threads);
    for (int a = 0; a < 3; ++a)
      if (choose || a == axis) domain.try_slabs(cut_keys_[a], a, balance_, threads, choose);
    if (choose) {
      barrier.wait(t, threads);
      axis = ThreadDomain::fewest_across(domains_, axis);
    }
    domain.take_slab(domains_, t, partition_, axis, particles_);
    barrier.wait(t, threads);
    domain.hold_slab(particles_);
    // No domain reads the partition again before connect().
#pragma omp master
    {
      partition_.reassign(domain.slab_owner(), axis);
      if (choose) builds_since_axis_ = 0;
    }
  }
  domain.begin_build(neighbors_, axis, grains, grain_radius_max_);
  barrier.wait(t, threads);
  domain.measure_speeds(domains_, grains);
  barrier.wait(t, threads);
  domain.choose_skins(neighbors_, domains_, t, grains);
  barrier.wait(t, threads);
  domain.finish_build(domains_, t, particles_, neighbors_, force_parameters_, effects_.rotation);
#pragma omp master
  {
    neighbors_.note_build();
    lists_stale_ = true;
  }
}

void Simulation::advance(std::int64_t steps) {
  const FlushDenormals flush;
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
