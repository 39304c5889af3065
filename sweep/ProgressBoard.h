#pragma once
// Progress of a sweep on stderr: the whole sweep and each running job, with
// ETAs. Redrawn in place on a terminal; plain lines, less often, otherwise.

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "JobRunner.h"

namespace segsweep {

class ProgressBoard {
 public:
  // `work` is the simulated shaking time still to do over the jobs to run.
  ProgressBoard(std::size_t jobs, std::size_t finished, double work);
  ~ProgressBoard();

  void update(int worker, const JobProgress& progress);
  void finish(int worker, const std::string& label, const JobReport& report, double simulated_now);

 private:
  void draw(bool final);
  std::string eta(double seconds) const;

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false, terminal_;
  std::size_t jobs_, finished_;
  double work_, done_work_ = 0;
  std::map<int, JobProgress> running_;
  std::map<int, double> counted_;  // simulated time already added to done_work_ per worker
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  int drawn_lines_ = 0;
  std::thread painter_;
};

}  // namespace segsweep
