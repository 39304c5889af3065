#pragma once
// Runs one job to its end or to a stop request: settled bed (shared by its
// settle id, computed once), shaking with samples at every sample interval,
// atomic checkpoints at every checkpoint interval, the completion mark last.
// A job resumed from its checkpoint ends bitwise equal to one never stopped.

#include <atomic>
#include <functional>
#include <string>

#include "ResultsTree.h"
#include "Spec.h"

namespace segsweep {

enum class JobOutcome { done, interrupted, failed, busy };

struct JobProgress {
  std::string label;
  double simulated = 0, shake_time = 0;  // [s]
  double particle_steps_per_second = 0;
  double simulated_per_second = 0;  // simulated seconds per wall-clock second, lately
  std::string phase;  // "settling", "shaking"
};

struct JobReport {
  JobOutcome outcome = JobOutcome::done;
  std::string message;  // resume point, failure reason
};

class JobRunner {
 public:
  JobRunner(const ResultsTree& tree, int threads, const std::atomic<bool>& stop,
            std::function<void(const JobProgress&)> on_progress)
      : tree_(tree), threads_(threads), stop_(stop), on_progress_(std::move(on_progress)) {}

  JobReport run(const Job& job) const;

 private:
  JobReport shake(const Job& job) const;

  const ResultsTree& tree_;
  int threads_;
  const std::atomic<bool>& stop_;
  std::function<void(const JobProgress&)> on_progress_;
};

// The version written into every job file.
std::string code_version();

}  // namespace segsweep
