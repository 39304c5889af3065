#pragma once
// The results folder of one sweep, results/<name>/:
//   spec.json                 the spec as last run, resolved (base scene filled in)
//   specs/<hash>.json         every version of the spec ever run under this name
//   manifest.json, manifest.md  id, key=value label, Γ and state of each job of the latest spec
//   jobs/<label>__<id>/       params.json (resolved parameters), job.h5, progress.json,
//                             failed.json (why a job stopped, if it did)
//   settle/<settle_id>.h5     settled beds shared by jobs
//   .lock                     held by a running `run` (exclusive) or `run-job` (shared)
// Jobs live by id, so a changed spec adds folders and never touches old ones.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "AtomicFile.h"
#include "Spec.h"

namespace segsweep {

enum class JobState { pending, running, interrupted, failed, done };
std::string to_string(JobState state);

struct JobStatus {
  JobState state = JobState::pending;
  double simulated = 0;      // shaking time reached [s]
  double wall_seconds = 0;   // time spent so far
  std::string reason;        // for failed jobs
};

class ResultsTree {
 public:
  explicit ResultsTree(std::filesystem::path root) : root_(std::move(root)) {}
  static ResultsTree for_spec(const SweepSpec& spec, const std::filesystem::path& base) {
    return ResultsTree(base / spec.name);
  }

  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path spec_file() const { return root_ / "spec.json"; }
  std::filesystem::path lock_file() const { return root_ / ".lock"; }
  std::filesystem::path job_dir(const Job& job) const;
  std::filesystem::path job_file(const Job& job) const { return job_dir(job) / "job.h5"; }
  std::filesystem::path job_lock(const Job& job) const { return job_dir(job) / ".lock"; }
  std::filesystem::path progress_file(const Job& job) const { return job_dir(job) / "progress.json"; }
  std::filesystem::path failure_file(const Job& job) const { return job_dir(job) / "failed.json"; }
  std::filesystem::path settle_file(const Job& job) const { return root_ / "settle" / (job.settle_id + ".h5"); }

  // Writes spec.json and the job folders with their params.json; refuses a
  // folder whose params.json disagrees with the job (a hash collision or a hand edit).
  void prepare(const nlohmann::json& resolved_spec, const std::vector<Job>& jobs) const;
  // The spec as last prepared here, for resume and run-job.
  SweepSpec load() const;

  JobStatus status(const Job& job) const;
  void write_manifest(const std::vector<Job>& jobs) const;

 private:
  std::filesystem::path root_;
};

}  // namespace segsweep
