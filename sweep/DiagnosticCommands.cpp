#include "DiagnosticCommands.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <cmath>
#include <iostream>
#include <latch>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <thread>

#include "Collision.h"
#include "CorePinning.h"
#include "Settling.h"
#include "Simulation.h"
#include "SpinWait.h"

namespace segsweep::cli {

namespace {

struct ContactOptions {
  CollisionSetup setup;
  Material material{};  // the pair's material: grain or wall, by --wall
  bool material_given[3] = {false, false, false};
  bool json = false;
  double time_step = 0;  // 0: a fine step from the Hertz estimate
  std::string integrator = "gear";
};

IntegratorKind parse_integrator(const std::string& name) {
  return name == "verlet" ? IntegratorKind::verlet : IntegratorKind::gear;
}

}  // namespace

void add_contact_command(CLI::App& app) {
  auto options = std::make_shared<ContactOptions>();
  CLI::App* cmd = app.add_subcommand(
      "contact", "Run one isolated collision and print restitution, contact time, largest overlap "
                 "and the recommended time step");
  CollisionSetup& s = options->setup;
  cmd->add_option("--radius-a", s.radius_a, "radius of grain a [m]")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--radius-b", s.radius_b, "radius of grain b [m]")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--speed", s.speed, "approach speed [m/s]")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--density", s.density, "grain density [kg/m^3]")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_flag("--wall", s.wall, "grain a hits the bottom wall instead of grain b");
  cmd->add_option("--modulus", options->material.modulus,
                  "modulus 𝒴 [Pa] (default: paper value, 1e7 grain, 4e7 wall)")->check(CLI::PositiveNumber);
  cmd->add_option("--gamma-n", options->material.gamma_n, "normal damping [1/s] (default 2500, wall 1e4)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--gamma-s", options->material.gamma_s, "shear damping [1/s] (default 1000, wall 4e3)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--wall-radius", s.scene.container.wall_radius, "radius of the smeared wall grains [m]")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--dt", options->time_step, "time step [s] (default: contact time / 2000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--integrator", options->integrator, "gear or verlet")
      ->check(CLI::IsMember({"gear", "verlet"}))->capture_default_str();
  cmd->add_flag("--json", options->json, "print JSON");
  cmd->callback([options, cmd] {
    ContactOptions& o = *options;
    CollisionSetup setup = o.setup;
    Material& target = setup.wall ? setup.scene.wall : setup.scene.grain;
    if (cmd->count("--modulus")) target.modulus = o.material.modulus;
    if (cmd->count("--gamma-n")) target.gamma_n = o.material.gamma_n;
    if (cmd->count("--gamma-s")) target.gamma_s = o.material.gamma_s;
    setup.scene.integrator = parse_integrator(o.integrator);
    const double mass = setup.density * 4.0 / 3.0 * std::numbers::pi;
    const double ma = mass * std::pow(setup.radius_a, 3), mb = mass * std::pow(setup.radius_b, 3);
    const double hertz = setup.wall
        ? hertz_contact_time(target, setup.radius_a, setup.scene.container.wall_radius, ma, INFINITY, setup.speed)
        : hertz_contact_time(target, setup.radius_a, setup.radius_b, ma, mb, setup.speed);
    setup.scene.time_step = o.time_step > 0 ? o.time_step : hertz / 2000;
    const CollisionResult r = collide(setup);
    const double recommended = r.contact_time / steps_per_contact;
    if (o.json) {
      nlohmann::json out{{"restitution", r.restitution},
                         {"contact_time", r.contact_time},
                         {"max_overlap", r.max_overlap},
                         {"separation_restitution", r.separated ? nlohmann::json(r.separation_restitution)
                                                                : nlohmann::json(nullptr)},
                         {"recommended_dt", recommended},
                         {"dt", r.time_step},
                         {"hertz_contact_time", hertz},
                         {"steps_per_contact_recommended", steps_per_contact}};
      std::cout << out.dump(2) << "\n";
    } else {
      std::cout << "restitution            " << r.restitution << "  (normal force first vanishes)\n"
                << "restitution at release " << (r.separated ? std::to_string(r.separation_restitution)
                                                             : std::string("never separates")) << "\n"
                << "contact time           " << r.contact_time << " s\n"
                << "largest overlap        " << r.max_overlap << " m\n"
                << "recommended dt         " << recommended << " s  (contact time / "
                << steps_per_contact << ")\n"
                << "measured with dt       " << r.time_step << " s\n";
    }
  });
}

namespace {

struct BenchOptions {
  std::vector<int> grains{1000};
  std::int64_t steps = 20000;
  std::vector<int> threads{1};
  int jobs = 1;
  int repeats = 1;
  std::int64_t sample_steps = 0;  // 0: all the steps in one advance
  double settle_time = 0.3;
  double skin = Scene{}.skin;
  double intruder_radius = Intruder{}.radius;
  int intruders = 1;
  bool json = false;
  std::string integrator = "gear";
};

Scene bench_scene(const BenchOptions& o, int grains) {
  Scene scene;
  scene.bed.grain_count = grains;
  scene.container.radius = 0.01 * std::sqrt(grains / 1000.0);
  scene.bed.settle_time = o.settle_time;
  scene.vibration = {2e-3, 30};
  scene.integrator = parse_integrator(o.integrator);
  scene.skin = o.skin;
  scene.bed.intruders.assign(o.intruders, Intruder{o.intruder_radius, Intruder{}.density});
  return scene;
}

struct BenchTiming {
  double seconds, rate, cpu_ns, steps_per_build;
};

// `jobs` copies of the bed shaken at once, each on its own thread with
// `threads` OpenMP threads, as a sweep runs its jobs: their particle-steps in
// all over the time until the last one ends. Side by side, no job waits for
// another, so one-thread jobs give what the cores give together, the most
// that as many threads on one job could give. Each copy advances
// `sample_steps` at a time, as a job does between samples.
BenchTiming time_bench(const Scene& scene, const Particles& bed, int jobs, int threads, std::int64_t steps,
                       std::int64_t sample_steps) {
  std::latch ready(jobs + 1);
  double steps_per_build = 0;  // the same for every copy
  std::vector<std::thread> workers;
  for (int j = 0; j < jobs; ++j)
    workers.emplace_back([&, j] {
      omp_set_num_threads(threads);
      Simulation sim(scene, bed);
      const long builds_before = sim.neighbors().builds();
      ready.arrive_and_wait();
      for (std::int64_t done = 0; done < steps; done += sample_steps)
        sim.advance(std::min(sample_steps, steps - done));
      if (j == 0) steps_per_build = double(steps) / double(sim.neighbors().builds() - builds_before);
    });
  ready.arrive_and_wait();
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  for (auto& worker : workers) worker.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu_seconds = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  const double particle_steps = double(jobs) * double(bed.size()) * double(steps);
  // CPU time per particle-step: robust to other load on a shared machine.
  return {seconds, particle_steps / seconds, 1e9 * cpu_seconds / particle_steps, steps_per_build};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// Time for a cache line to go from one OpenMP thread's core to another's and
// back: what every barrier and every grain published to the other thread
// pays. On one socket it is tens of nanoseconds; a virtual machine whose two
// cores sit on different chiplets pays hundreds, and a second thread on one
// small bed then gains little. The threads are pinned as a job's are, and
// the figure is the median of batches: unpinned, the two could share a core,
// and the mean of one long run took in every preemption of either. On the
// 2-core VM that mean read 92 ns to 2.1 µs within a day, and 356–1534 ns in
// four runs alternating with four of this median's, which read 338–371 ns.
double core_round_trip_ns() {
  constexpr int batches = 21, trips = 1000;
  alignas(64) std::atomic<int> turn{0};
  std::vector<double> ns(batches);
  const CorePinning pinning;
#pragma omp parallel num_threads(2)
  if (omp_get_num_threads() == 2) {
    const int me = omp_get_thread_num();
    pinning.pin(me, 2);
    for (int b = 0, k = 0; b < batches; ++b) {
#pragma omp barrier
      const auto start = std::chrono::steady_clock::now();
      for (int end = k + trips; k < end; ++k) {
        spin_until([&] { return turn.load(std::memory_order_acquire) == 2 * k + me; });
        turn.store(2 * k + me + 1, std::memory_order_release);
      }
      if (me == 0) ns[b] = 1e9 * std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / trips;
    }
  }
  return median(ns);
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Shake the settled paper scene (f = 30 Hz, A = 2 mm, dt = 5 us) and print particle-steps per second");
  cmd->add_option("--grains", options->grains,
                  "small grains (cylinder widened to keep the bed height); several, e.g. 1000,20000, compare their "
                  "cost per particle-step")
      ->delimiter(',')->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--steps", options->steps, "shaking steps to time")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--threads", options->threads, "OpenMP thread counts to compare, e.g. 1,2")
      ->delimiter(',')->check(CLI::PositiveNumber);
  cmd->add_option("--jobs", options->jobs,
                  "also time this many one-thread copies of each bed at once, as a sweep runs jobs side by side: "
                  "what the cores give with no job waiting for another, the ceiling of as many threads on one job")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--repeats", options->repeats,
                 "rounds over the runs (each bed at each thread count, and the jobs at once), alternating their order; "
                  "medians are printed")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--sample-steps", options->sample_steps,
                  "advance this many steps at a time, as a job does between samples (its sample interval over dt); "
                  "by default all the steps at once")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--settle-time", options->settle_time, "upper bound on settling before timing [s]")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--integrator", options->integrator, "gear or verlet")
      ->check(CLI::IsMember({"gear", "verlet"}))->capture_default_str();
  cmd->add_option("--intruder-radius", options->intruder_radius, "radius of each intruder [m]")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--intruders", options->intruders, "number of intruders, side by side on the floor")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--skin", options->skin, "neighbour-list skin [m]")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_flag("--json", options->json, "print JSON");
  cmd->callback([options] {
    const BenchOptions& o = *options;
    const std::int64_t sample_steps = o.sample_steps > 0 ? o.sample_steps : o.steps;
    struct Bed {
      Scene scene;
      SettledBed settled;
      double settle_seconds;
    };
    std::vector<Bed> beds;
    for (int grains : o.grains) {
      Bed bed{bench_scene(o, grains), {}, 0};
      const auto settle_start = std::chrono::steady_clock::now();
      bed.settled = settle(bed.scene);
      bed.settle_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - settle_start).count();
      beds.push_back(std::move(bed));
    }
    // On a shared machine the speed drifts within minutes, so the rounds
    // alternate the order of the runs (each bed at each thread count), and
    // each round's speedup and cost ratio are taken within the round.
    struct Run {
      std::size_t bed;
      int threads, jobs;
      std::vector<BenchTiming> timings;
      std::vector<double> speedups, cost_ratios;
    };
    std::vector<Run> runs;
    for (std::size_t b = 0; b < beds.size(); ++b) {
      for (int threads : o.threads) runs.push_back({b, threads, 1, {}, {}, {}});
      if (o.jobs > 1) runs.push_back({b, 1, o.jobs, {}, {}, {}});
    }
    const std::size_t counts = runs.size() / beds.size();
    for (int round = 0; round < o.repeats; ++round) {
      for (std::size_t c = 0; c < runs.size(); ++c) {
        Run& run = runs[round % 2 ? runs.size() - 1 - c : c];
        const Bed& bed = beds[run.bed];
        run.timings.push_back(
            time_bench(bed.scene, bed.settled.particles, run.jobs, run.threads, o.steps, sample_steps));
      }
      // Against the bed's first run, and the first bed's same run.
      for (std::size_t c = 0; c < runs.size(); ++c) {
        const double rate = runs[c].timings.back().rate;
        runs[c].speedups.push_back(rate / runs[c - c % counts].timings.back().rate);
        runs[c].cost_ratios.push_back(runs[c % counts].timings.back().rate / rate);
      }
    }
    auto median_of = [](const std::vector<BenchTiming>& t, double BenchTiming::*field) {
      std::vector<double> v;
      for (const BenchTiming& x : t) v.push_back(x.*field);
      return median(v);
    };
    nlohmann::json bed_reports = nlohmann::json::array(), run_reports = nlohmann::json::array();
    for (const Bed& bed : beds)
      bed_reports.push_back({{"grains", bed.scene.bed.grain_count},
                             {"particles", bed.settled.particles.size()},
                             {"settle_seconds", bed.settle_seconds},
                             {"settle_time", bed.settled.time},
                             {"settled", bed.settled.quiet}});
    for (const Run& run : runs) {
      nlohmann::json report{{"grains", beds[run.bed].scene.bed.grain_count},
                            {"threads", run.threads},
                            {"jobs", run.jobs},
                            {"seconds", median_of(run.timings, &BenchTiming::seconds)},
                            {"particle_steps_per_second", median_of(run.timings, &BenchTiming::rate)},
                            {"cpu_ns_per_particle_step", median_of(run.timings, &BenchTiming::cpu_ns)},
                            {"speedup", median(run.speedups)},
                            {"cost_ratio", median(run.cost_ratios)},
                            {"steps_per_neighbor_build", median_of(run.timings, &BenchTiming::steps_per_build)}};
      if (o.repeats > 1) {
        report["rounds"] = nlohmann::json::array();
        for (int r = 0; r < o.repeats; ++r)
          report["rounds"].push_back({{"particle_steps_per_second", run.timings[r].rate},
                                      {"speedup", run.speedups[r]},
                                      {"cost_ratio", run.cost_ratios[r]}});
      }
      run_reports.push_back(report);
    }
    const bool threaded = std::any_of(o.threads.begin(), o.threads.end(), [](int t) { return t > 1; });
    nlohmann::json out{{"steps", o.steps},
                       {"repeats", o.repeats},
                       {"sample_steps", sample_steps},
                       {"integrator", o.integrator},
                       {"beds", bed_reports},
                       {"runs", run_reports}};
    if (threaded) out["core_round_trip_ns"] = core_round_trip_ns();
    if (o.json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << "segsweep bench: " << o.steps << " steps, " << o.integrator
              << (o.repeats > 1 ? ", medians of " + std::to_string(o.repeats) + " rounds" : "") << "\n";
    for (std::size_t b = 0; b < beds.size(); ++b) {
      std::cout << "  " << beds[b].settled.particles.size() << " particles, settled in " << beds[b].settled.time
                << " s simulated (" << beds[b].settle_seconds << " s wall)\n";
      for (std::size_t c = 0; c < runs.size(); ++c) {
        if (runs[c].bed != b) continue;
        const nlohmann::json& run = run_reports[c];
        const bool side_by_side = runs[c].jobs > 1;
        if (side_by_side) std::cout << "    " << runs[c].jobs << " jobs at once, 1 thread each: ";
        else std::cout << "    threads " << run["threads"] << ": ";
        std::cout << run["particle_steps_per_second"].get<double>() << " particle-steps/s"
                  << (side_by_side ? " in all" : "") << "  (x" << run["speedup"].get<double>() << "), "
                  << run["cpu_ns_per_particle_step"].get<double>() << " CPU ns per particle-step";
        if (b > 0) std::cout << ", x" << run["cost_ratio"].get<double>() << " the first bed's cost per particle-step";
        std::cout << "\n";
      }
    }
    if (threaded)
      std::cout << "  a cache line goes to the other thread's core and back in "
                << out["core_round_trip_ns"].get<double>() << " ns\n";
  });
}

}  // namespace segsweep::cli
