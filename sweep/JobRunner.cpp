#include "JobRunner.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <fstream>

#include "FileLock.h"
#include "HealthCheck.h"
#include "JobFile.h"
#include "Observables.h"
#include "Settling.h"
#include "Snapshots.h"
#include "Simulation.h"

namespace segsweep {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string code_version() { return SEGSWEEP_VERSION; }

namespace {

std::int64_t steps_of(double seconds, double dt) { return std::max<std::int64_t>(1, std::llround(seconds / dt)); }

// Settles once per settle id; jobs that share it wait on its lock, then read it.
Particles settled_bed(const ResultsTree& tree, const Job& job) {
  const fs::path file = tree.settle_file(job);
  fs::create_directories(file.parent_path());
  FileLock lock(file.string() + ".lock", FileLock::Mode::exclusive, true);
  if (fs::exists(file)) return read_state_file(file).particles;
  const SettledBed bed = settle(job.scene);
  nlohmann::json parameters = job.parameters["scene"];
  parameters["settled"] = {{"time", bed.time}, {"quiet", bed.quiet},
                           {"kinetic_energy_per_grain", bed.kinetic_energy_per_grain}};
  write_state_file(file, SimulationState{bed.particles, 0, bed.particles.position, {}, {}}, parameters);
  return bed.particles;
}

void write_progress(const fs::path& file, double simulated, double wall_seconds) {
  write_file_atomically(file, nlohmann::json{{"simulated", simulated}, {"wall_seconds", wall_seconds}}.dump() + "\n");
}

}  // namespace

JobReport JobRunner::run(const Job& job) const {
  fs::create_directories(tree_.job_dir(job));
  const FileLock lock = FileLock::within(tree_.job_lock(job), FileLock::Mode::exclusive, std::chrono::seconds(2));
  if (!lock.locked()) return {JobOutcome::busy, "another segsweep process is running this job"};
  try {
    omp_set_num_threads(threads_);
    return shake(job);
  } catch (const std::exception& e) {
    write_file_atomically(tree_.failure_file(job), nlohmann::json{{"reason", e.what()}}.dump(2) + "\n");
    return {JobOutcome::failed, e.what()};
  }
}

JobReport JobRunner::shake(const Job& job) const {
  const Scene& scene = job.scene;
  const double dt = scene.time_step;
  const std::int64_t total = steps_of(job.run.shake_time, dt);
  const std::int64_t per_sample = steps_of(job.run.sample_interval, dt);
  // Snapshots land on sample steps: their interval is rounded to whole samples.
  const std::int64_t per_snapshot =
      job.run.snapshot_interval > 0
          ? per_sample * std::max<std::int64_t>(1, std::llround(job.run.snapshot_interval / job.run.sample_interval))
          : 0;
  const std::int64_t per_checkpoint =
      per_sample * std::max<std::int64_t>(1, steps_of(job.run.checkpoint_interval, dt) / per_sample);

  JobRecord record;
  std::string resumed;
  if (auto found = recover_job_file(tree_.job_file(job))) {
    if (found->record.complete) return {JobOutcome::done, "already finished"};
    record = std::move(found->record);
    resumed = "resumed from " + found->from.filename().string() + " at t = " +
              std::to_string(double(record.checkpoint->step) * dt) + " s";
    for (const std::string& problem : found->problems) resumed += "; skipped " + problem;
    if (record.code_version != code_version())
      resumed += "; started by segsweep " + record.code_version + ", continued by " + code_version() +
                 ", whose trajectories differ in the last bits";
  }
  double wall_before = 0;
  if (fs::exists(tree_.progress_file(job))) {
    std::ifstream in(tree_.progress_file(job));
    wall_before = nlohmann::json::parse(in).value("wall_seconds", 0.0);
  }
  const auto started = Clock::now();
  auto wall = [&] { return wall_before + std::chrono::duration<double>(Clock::now() - started).count(); };

  JobProgress progress{job.label, 0, job.run.shake_time, 0, 0, "settling"};
  if (on_progress_) on_progress_(progress);
  Simulation sim = record.checkpoint ? Simulation(scene, *record.checkpoint)
                                     : Simulation(scene, settled_bed(tree_, job));
  if (!record.checkpoint) {
    record.parameters = job.parameters;
    record.code_version = code_version();
    record.series.push_back(observe(sim));
    if (per_snapshot) write_snapshot(tree_.job_dir(job), sim);
  }
  record.mean_small_radius = scene.bed.mean_small_radius();
  progress.phase = "shaking";
  auto checkpoint = [&](bool complete) {
    record.checkpoint = sim.state();
    record.complete = complete;
    if (per_snapshot) write_snapshot_index(tree_.job_dir(job));
    write_job_file(tree_.job_file(job), record);
    write_progress(tree_.progress_file(job), sim.time(), wall());
  };
  auto chunk_start = Clock::now();
  std::int64_t chunk_steps = 0;
  while (sim.step() < total) {
    const std::int64_t steps = std::min(per_sample, total - sim.step());
    sim.advance(steps);
    chunk_steps += steps;
    record.series.push_back(observe(sim));
    if (const auto breach = check_health(sim, record.series.back()))
      throw std::runtime_error("unstable, stopped; the last good checkpoint is kept: " + *breach);
    if (per_snapshot && sim.step() % per_snapshot == 0) write_snapshot(tree_.job_dir(job), sim);
    const bool stopping = stop_.load();
    if (sim.step() % per_checkpoint == 0 || stopping) checkpoint(false);
    const double seconds = std::chrono::duration<double>(Clock::now() - chunk_start).count();
    if (seconds > 0.5 || stopping) {
      progress.simulated = sim.time();
      progress.particle_steps_per_second = double(chunk_steps) * double(sim.particles().size()) / seconds;
      progress.simulated_per_second = double(chunk_steps) * dt / seconds;
      if (on_progress_) on_progress_(progress);
      chunk_start = Clock::now(), chunk_steps = 0;
    }
    if (stopping)
      return {JobOutcome::interrupted, "checkpointed at t = " + std::to_string(sim.time()) + " s"};
  }
  checkpoint(true);
  fs::remove(tree_.failure_file(job));
  return {JobOutcome::done, resumed};
}

}  // namespace segsweep
