#include "ResultsTree.h"

#include <fcntl.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "FileLock.h"
#include "JobFile.h"

namespace segsweep {

namespace fs = std::filesystem;

std::string to_string(JobState state) {
  switch (state) {
    case JobState::pending: return "pending";
    case JobState::running: return "running";
    case JobState::interrupted: return "interrupted";
    case JobState::failed: return "failed";
    case JobState::done: return "done";
  }
  return "?";
}


namespace {

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

std::string spec_hash(const nlohmann::json& spec) {
  std::uint64_t hash = 1469598103934665603ull;  // FNV-1a: a name for a version, not security
  for (unsigned char c : spec.dump()) hash = (hash ^ c) * 1099511628211ull;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

}  // namespace

// A job is its id; the label only helps a reader. A folder made under another
// label (before the spec gained an axis, say) holds the same job and is reused.
fs::path ResultsTree::job_dir(const Job& job) const {
  const fs::path jobs = root_ / "jobs";
  const fs::path named = jobs / ((job.label.empty() ? std::string("job") : job.label) + "__" + job.id);
  if (fs::exists(named) || !fs::exists(jobs)) return named;
  const std::string suffix = "__" + job.id;
  for (const auto& entry : fs::directory_iterator(jobs)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.size() > suffix.size() && name.ends_with(suffix)) return entry.path();
  }
  return named;
}

void ResultsTree::prepare(const nlohmann::json& resolved_spec, const std::vector<Job>& jobs) const {
  fs::create_directories(root_ / "specs");
  fs::create_directories(root_ / "settle");
  const fs::path version = root_ / "specs" / (spec_hash(resolved_spec) + ".json");
  if (!fs::exists(version)) write_file_atomically(version, resolved_spec.dump(2) + "\n");
  write_file_atomically(spec_file(), resolved_spec.dump(2) + "\n");
  for (const Job& job : jobs) {
    const fs::path params = job_dir(job) / "params.json";
    if (fs::exists(params)) {
      if (read_json(params) != job.parameters)
        throw std::runtime_error(params.string() + " holds other parameters than job " + job.id +
                                 "; refusing to mix them (move the folder away to rerun)");
      continue;
    }
    write_file_atomically(params, job.parameters.dump(2) + "\n");
  }
}

SweepSpec ResultsTree::load() const {
  if (!fs::exists(spec_file()))
    throw std::runtime_error(root_.string() + " is not a segsweep results folder (no spec.json); "
                             "run a spec first: segsweep run SPEC");
  return parse_spec(read_json(spec_file()), spec_file().string());
}

JobStatus ResultsTree::status(const Job& job) const {
  JobStatus status;
  if (fs::exists(progress_file(job))) {
    const nlohmann::json progress = read_json(progress_file(job));
    status.simulated = progress.value("simulated", 0.0);
    status.wall_seconds = progress.value("wall_seconds", 0.0);
  }
  if (FileLock::held_elsewhere(job_lock(job))) {
    status.state = JobState::running;
    return status;
  }
  try {
    if (const auto found = recover_job_file(job_file(job))) {
      status.state = found->record.complete ? JobState::done : JobState::interrupted;
      if (status.state == JobState::done) return status;
    }
  } catch (const JobFileError& e) {
    status.state = JobState::failed;
    status.reason = e.what();
  }
  if (fs::exists(failure_file(job))) {
    status.state = JobState::failed;
    status.reason = read_json(failure_file(job)).value("reason", "");
  }
  return status;
}

void ResultsTree::write_manifest(const std::vector<Job>& jobs) const {
  nlohmann::json manifest = nlohmann::json::array();
  std::ostringstream table;
  table << "| # | job | Γ | state | id |\n|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const Job& job = jobs[k];
    const JobStatus s = status(job);
    manifest.push_back({{"index", k},
                        {"id", job.id},
                        {"label", job.label},
                        {"gamma", job.gamma},
                        {"settle_id", job.settle_id},
                        {"folder", fs::relative(job_dir(job), root_).string()},
                        {"state", to_string(s.state)}});
    table << "| " << k << " | " << job.label << " | " << job.gamma << " | " << to_string(s.state)
          << " | " << job.id << " |\n";
  }
  write_file_atomically(root_ / "manifest.json", manifest.dump(2) + "\n");
  write_file_atomically(root_ / "manifest.md", table.str());
}

}  // namespace segsweep
