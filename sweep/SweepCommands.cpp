#include "SweepCommands.h"

#include <omp.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "FileLock.h"
#include "JobRunner.h"
#include "ProgressBoard.h"
#include "ResultsTree.h"
#include "Spec.h"
#include "Summary.h"

namespace segsweep::cli {

namespace fs = std::filesystem;

namespace {

// Exit codes a script can rely on.
constexpr int exit_invalid_spec = 2, exit_jobs_failed = 3, exit_interrupted = 130;

std::atomic<bool> stop_requested{false};
extern "C" void request_stop(int) { stop_requested.store(true); }

struct Loaded {
  SweepSpec spec;
  std::vector<Job> jobs;
  nlohmann::json resolved;  // the spec with its base scene, run and analysis filled in
};

Loaded load(const fs::path& file) {
  Loaded out;
  out.spec = load_spec(file);
  out.jobs = expand(out.spec);
  std::ifstream in(file);
  out.resolved = nlohmann::json::parse(in, nullptr, true, true);
  out.resolved["scene"] = out.spec.scene;
  out.resolved["run"] = out.jobs.front().parameters["run"];
  out.resolved["analysis"] = out.jobs.front().parameters["analysis"];
  return out;
}

Loaded load_tree(const ResultsTree& tree) {
  return load(tree.spec_file());
}

// CLI11 callbacks cannot return an exit code: throw one.
[[noreturn]] void exit_with(int code) { throw CLI::RuntimeError(code); }

// A spec the user wrote: its problems are printed, each with its JSON path.
Loaded load_or_exit(const fs::path& file) {
  try {
    return load(file);
  } catch (const SpecError& e) {
    std::cerr << e.what() << "\n";
    exit_with(exit_invalid_spec);
  }
}

struct Scheduling {
  int jobs = 0, threads = 0;  // 0: decide from the cores
  bool plots = true;
};

// Every core busy, jobs before threads: independent runs scale perfectly,
// threads within a run less so.
std::pair<int, int> decide(const Scheduling& s, std::size_t pending) {
  const int cores = std::max(1, omp_get_num_procs());
  int jobs = s.jobs, threads = s.threads;
  if (jobs == 0 && threads == 0) jobs = int(std::min<std::size_t>(std::max<std::size_t>(pending, 1), cores));
  if (jobs == 0) jobs = std::max(1, cores / threads);
  if (threads == 0) threads = std::max(1, cores / jobs);
  return {jobs, threads};
}

// The plots come from tools/plot.py on Debian's python3 (matplotlib, h5py).
void plot(const ResultsTree& tree) {
  const fs::path script = fs::path(SEGSWEEP_SOURCE_DIR) / "tools" / "plot.py";
  const std::string command = "/usr/bin/python3 " + script.string() + " " + tree.root().string();
  if (!fs::exists("/usr/bin/python3") || !fs::exists(script)) {
    std::cerr << "segsweep: plots skipped (needs /usr/bin/python3 and " << script.string() << "): " << command << "\n";
    return;
  }
  if (std::system((command + " >&2").c_str()) != 0)
    std::cerr << "segsweep: plotting failed; the tables are written. Retry: " << command << "\n";
}

// Taken before anything in the folder changes: a refused command leaves it as it was.
FileLock lock_folder(const ResultsTree& tree, FileLock::Mode mode) {
  fs::create_directories(tree.root());
  FileLock lock(tree.lock_file(), mode, false);
  if (!lock.locked())
    throw std::runtime_error(tree.root().string() + " is in use by " +
                             (mode == FileLock::Mode::exclusive ? "another segsweep run or run-job" : "a `segsweep run`") +
                             "; wait for it or stop it first");
  return lock;
}

int run_jobs(const ResultsTree& tree, const Loaded& loaded, const Scheduling& scheduling, bool plots) {
  std::vector<std::size_t> todo;
  double work = 0;
  std::size_t finished = 0;
  for (std::size_t k = 0; k < loaded.jobs.size(); ++k) {
    if (tree.status(loaded.jobs[k]).state == JobState::done) {
      ++finished;
    } else {
      todo.push_back(k);
      work += loaded.jobs[k].run.shake_time;
    }
  }
  const auto [jobs, threads] = decide(scheduling, todo.size());
  std::cerr << "segsweep: " << loaded.jobs.size() << " jobs in " << tree.root().string() << ": " << finished
            << " already done, " << todo.size() << " to run, " << jobs << " at a time x " << threads
            << " thread" << (threads > 1 ? "s" : "") << "\n";
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);

  std::atomic<std::size_t> next{0};
  std::atomic<int> failed{0}, interrupted{0}, busy{0};
  {
    ProgressBoard board(loaded.jobs.size(), finished, work);
    std::vector<std::thread> workers;
    for (int w = 0; w < std::min<int>(jobs, int(todo.size())); ++w) {
      workers.emplace_back([&, w] {
        JobRunner runner(tree, threads, stop_requested, [&](const JobProgress& p) { board.update(w, p); });
        for (std::size_t k; !stop_requested && (k = next++) < todo.size();) {
          const Job& job = loaded.jobs[todo[k]];
          const JobReport report = runner.run(job);
          if (report.outcome == JobOutcome::failed) ++failed;
          if (report.outcome == JobOutcome::interrupted) ++interrupted;
          if (report.outcome == JobOutcome::busy) ++busy;
          board.finish(w, job.label, report, report.outcome == JobOutcome::done ? job.run.shake_time : 0.0);
        }
      });
    }
    for (auto& worker : workers) worker.join();
  }
  tree.write_manifest(loaded.jobs);
  if (stop_requested) {
    std::cerr << "segsweep: stopped; " << interrupted << " running job(s) checkpointed. Continue with: segsweep resume "
              << tree.root().string() << "\n";
    return exit_interrupted;
  }
  print_summary(tree, loaded.jobs, std::cout);
  if (plots) plot(tree);
  if (failed > 0) {
    std::cerr << "segsweep: " << failed << " job(s) failed; see `segsweep status " << tree.root().string() << "`\n";
    return exit_jobs_failed;
  }
  if (busy > 0) {
    std::cerr << "segsweep: " << busy << " job(s) left undone: another process holds them\n";
    return 1;
  }
  return 0;
}

void add_scheduling(CLI::App* cmd, Scheduling& s) {
  cmd->add_flag("!--no-plots", s.plots, "write the tables only, not the PNGs");
  cmd->add_option("--jobs", s.jobs, "jobs run at once (default: as many as cores)")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", s.threads, "OpenMP threads per job (default: cores / jobs)")->check(CLI::PositiveNumber);
}

std::string hhmmss(double seconds) {
  char text[32];
  const long s = std::lround(seconds);
  std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  return text;
}

void write_slurm(const ResultsTree& tree, const Loaded& loaded, int threads, const std::string& limit,
                 const std::string& self) {
  const fs::path script = tree.root() / "slurm.sbatch";
  std::ofstream out(script);
  out << "#!/bin/bash\n"
      << "# Job array for sweep '" << loaded.spec.name << "': one task per job; finished jobs return at once.\n"
      << "# Submit: sbatch " << script.string() << "\n"
      << "#SBATCH --job-name=segsweep-" << loaded.spec.name << "\n"
      << "#SBATCH --array=0-" << loaded.jobs.size() - 1 << "\n"
      << "#SBATCH --cpus-per-task=" << threads << "\n"
      << "#SBATCH --time=" << limit << "\n"
      << "# SIGTERM two minutes before the limit: the task checkpoints and exits; resubmit to continue.\n"
      << "#SBATCH --signal=B:TERM@120\n"
      << "#SBATCH --output=" << (tree.root() / "slurm-%A_%a.out").string() << "\n"
      << "export OMP_NUM_THREADS=" << threads << "\n"
      << "export HDF5_USE_FILE_LOCKING=FALSE\n"
      << "exec " << self << " run-job " << fs::absolute(tree.root()).string()
      << " --index \"$SLURM_ARRAY_TASK_ID\" --threads " << threads << "\n";
  fs::permissions(script, fs::perms::owner_exec, fs::perm_options::add);
  std::cout << "wrote " << script.string() << " (" << loaded.jobs.size() << " array tasks)\n";
}

}  // namespace

void add_sweep_commands(CLI::App& app) {
  {
    auto file = std::make_shared<std::string>();
    CLI::App* cmd = app.add_subcommand("validate", "Check a sweep spec: every problem with its JSON path");
    cmd->add_option("spec", *file, "sweep spec (JSON)")->required();
    cmd->callback([file] {
      const Loaded loaded = load_or_exit(*file);
      std::set<std::string> beds;
      for (const Job& job : loaded.jobs) beds.insert(job.settle_id);
      std::cout << *file << ": valid; " << loaded.jobs.size() << " jobs, " << beds.size() << " settled bed(s)\n";
    });
  }
  {
    struct Options {
      std::string spec, results = "results", limit = "24:00:00";
      bool slurm = false;
      int threads = 1;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("plan", "List a spec's jobs and prepare its results folder; --slurm writes a job array");
    cmd->add_option("spec", o->spec, "sweep spec (JSON)")->required();
    cmd->add_option("--results", o->results, "folder holding results/<name>")->capture_default_str();
    cmd->add_flag("--slurm", o->slurm, "write results/<name>/slurm.sbatch, one array task per job");
    cmd->add_option("--threads", o->threads, "threads per Slurm task")->check(CLI::PositiveNumber)->capture_default_str();
    cmd->add_option("--time", o->limit, "Slurm time limit per task")->capture_default_str();
    cmd->callback([o] {
      const Loaded loaded = load_or_exit(o->spec);
      const ResultsTree tree = ResultsTree::for_spec(loaded.spec, o->results);
      const FileLock lock = lock_folder(tree, FileLock::Mode::exclusive);
      tree.prepare(loaded.resolved, loaded.jobs);
      tree.write_manifest(loaded.jobs);
      std::printf("%5s  %-16s  %8s  %-11s  %s\n", "index", "id", "Gamma", "state", "job");
      for (std::size_t k = 0; k < loaded.jobs.size(); ++k) {
        const Job& job = loaded.jobs[k];
        std::printf("%5zu  %-16s  %8.3f  %-11s  %s\n", k, job.id.c_str(), job.gamma,
                    to_string(tree.status(job).state).c_str(), job.label.c_str());
      }
      if (o->slurm) write_slurm(tree, loaded, o->threads, o->limit, fs::canonical("/proc/self/exe").string());
    });
  }
  {
    struct Options {
      std::string spec, results = "results";
      Scheduling scheduling;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("run", "Run every unfinished job of a spec (finished ones are reused), then summarize");
    cmd->add_option("spec", o->spec, "sweep spec (JSON)")->required();
    cmd->add_option("--results", o->results, "folder holding results/<name>")->capture_default_str();
    add_scheduling(cmd, o->scheduling);
    cmd->callback([o] {
      const Loaded loaded = load_or_exit(o->spec);
      const ResultsTree tree = ResultsTree::for_spec(loaded.spec, o->results);
      const FileLock lock = lock_folder(tree, FileLock::Mode::exclusive);
      tree.prepare(loaded.resolved, loaded.jobs);
      if (const int code = run_jobs(tree, loaded, o->scheduling, o->scheduling.plots)) exit_with(code);
    });
  }
  {
    struct Options {
      std::string folder;
      Scheduling scheduling;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("resume", "Continue every unfinished job of a results folder from its last checkpoint");
    cmd->add_option("folder", o->folder, "results/<name>")->required();
    add_scheduling(cmd, o->scheduling);
    cmd->callback([o] {
      const ResultsTree tree(o->folder);
      const FileLock lock = lock_folder(tree, FileLock::Mode::exclusive);
      if (const int code = run_jobs(tree, load_tree(tree), o->scheduling, o->scheduling.plots)) exit_with(code);
    });
  }
  {
    auto folder = std::make_shared<std::string>();
    CLI::App* cmd = app.add_subcommand("summarize", "Regime tables of a results folder (CSV, Markdown) and its plots");
    cmd->add_option("folder", *folder, "results/<name>")->required();
    cmd->callback([folder] {
      const ResultsTree tree(*folder);
      const Loaded loaded = load_tree(tree);
      print_summary(tree, loaded.jobs, std::cout);
      plot(tree);
    });
  }
  {
    auto folder = std::make_shared<std::string>();
    CLI::App* cmd = app.add_subcommand("status", "Jobs done, running, failed and left, with time spent and ETA");
    cmd->add_option("folder", *folder, "results/<name>")->required();
    cmd->callback([folder] {
      const ResultsTree tree(*folder);
      const Loaded loaded = load_tree(tree);
      std::map<JobState, int> counts;
      double spent = 0, left = 0, rate_sum = 0;
      std::printf("%5s  %-11s  %15s  %10s  %s\n", "index", "state", "simulated [s]", "wall", "job");
      std::vector<std::pair<std::size_t, JobStatus>> rows;
      for (std::size_t k = 0; k < loaded.jobs.size(); ++k) {
        const Job& job = loaded.jobs[k];
        const JobStatus s = tree.status(job);
        ++counts[s.state];
        spent += s.wall_seconds;
        if (s.state != JobState::done) left += job.run.shake_time - s.simulated;
        if (s.simulated > 0) rate_sum += s.simulated / std::max(s.wall_seconds, 1e-9);
        std::printf("%5zu  %-11s  %7.2f/%-7.2f  %10s  %s%s\n", k, to_string(s.state).c_str(), s.simulated,
                    job.run.shake_time, hhmmss(s.wall_seconds).c_str(), job.label.c_str(),
                    s.reason.empty() ? "" : ("\n       reason: " + s.reason).c_str());
      }
      int measured = 0;
      for (const Job& job : loaded.jobs) measured += tree.status(job).simulated > 0;
      const double rate = measured ? rate_sum / measured : 0;  // simulated s per wall s, per job
      std::printf("\n%d done, %d running, %d interrupted, %d failed, %d pending; %s spent",
                  counts[JobState::done], counts[JobState::running], counts[JobState::interrupted],
                  counts[JobState::failed], counts[JobState::pending], hhmmss(spent).c_str());
      if (rate > 0 && left > 0) std::printf("; about %s of single-job time left", hhmmss(left / rate).c_str());
      std::printf("\n");
    });
  }
  {
    struct Options {
      std::string folder;
      std::size_t index = 0;
      int threads = 1;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("run-job", "Run one job of a prepared results folder (e.g. one Slurm array task)");
    cmd->add_option("folder", o->folder, "results/<name> (prepared by plan or run)")->required();
    cmd->add_option("--index", o->index, "job index, as `segsweep plan` lists it")->required();
    // One thread by default: with the Gear integrator a second thread does not
    // pay off yet at the paper's bed size (see the engine issue's notes).
    cmd->add_option("--threads", o->threads, "OpenMP threads")->check(CLI::PositiveNumber)->capture_default_str();
    cmd->callback([o] {
      const ResultsTree tree(o->folder);
      const Loaded loaded = load_tree(tree);
      if (o->index >= loaded.jobs.size())
        throw std::runtime_error("--index " + std::to_string(o->index) + " is out of range: " + tree.root().string() +
                                 " has jobs 0.." + std::to_string(loaded.jobs.size() - 1));
      const FileLock lock = lock_folder(tree, FileLock::Mode::shared);
      std::signal(SIGINT, request_stop);
      std::signal(SIGTERM, request_stop);
      const Job& job = loaded.jobs[o->index];
      const JobRunner runner(tree, o->threads, stop_requested,
                             [](const JobProgress& p) {
                               std::cerr << p.label << ": " << p.phase << " t=" << p.simulated << "/" << p.shake_time
                                         << " s, " << p.particle_steps_per_second << " particle-steps/s\n";
                             });
      const JobReport report = runner.run(job);
      std::cerr << job.label << ": " << (report.outcome == JobOutcome::done ? "done" : "stopped") << " "
                << report.message << "\n";
      if (report.outcome == JobOutcome::failed) exit_with(exit_jobs_failed);
      if (report.outcome == JobOutcome::interrupted) exit_with(exit_interrupted);
      if (report.outcome == JobOutcome::busy) exit_with(1);
    });
  }
}

}  // namespace segsweep::cli
