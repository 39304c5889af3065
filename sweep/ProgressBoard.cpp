#include "ProgressBoard.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

namespace segsweep {

ProgressBoard::ProgressBoard(std::size_t jobs, std::size_t finished, double work)
    : terminal_(::isatty(STDERR_FILENO)), jobs_(jobs), finished_(finished), work_(work) {
  painter_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto period = terminal_ ? std::chrono::seconds(1) : std::chrono::seconds(20);
    while (!wake_.wait_for(lock, period, [this] { return stopping_; })) draw(false);
  });
}

ProgressBoard::~ProgressBoard() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  painter_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  draw(true);
}

void ProgressBoard::update(int worker, const JobProgress& progress) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_work_ += progress.simulated - counted_[worker];
  counted_[worker] = progress.simulated;
  running_[worker] = progress;
}

void ProgressBoard::finish(int worker, const std::string& label, const JobReport& report,
                           double simulated_now) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_work_ += simulated_now - counted_[worker];
  counted_.erase(worker);
  running_.erase(worker);
  if (report.outcome == JobOutcome::done) ++finished_;
  const char* word = report.outcome == JobOutcome::done          ? "done"
                     : report.outcome == JobOutcome::interrupted ? "interrupted"
                     : report.outcome == JobOutcome::busy        ? "skipped"
                                                                 : "FAILED";
  if (terminal_ && drawn_lines_ > 0) std::cerr << "\x1b[" << drawn_lines_ << "F\x1b[J";
  drawn_lines_ = 0;
  std::cerr << "  " << word << ": " << label << (report.message.empty() ? "" : " (" + report.message + ")")
            << "\n";
}

std::string ProgressBoard::eta(double seconds) const {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char text[32];
  if (seconds < 120) std::snprintf(text, sizeof text, "%.0fs", seconds);
  else if (seconds < 7200) std::snprintf(text, sizeof text, "%.0fm", seconds / 60);
  else std::snprintf(text, sizeof text, "%.1fh", seconds / 3600);
  return text;
}

void ProgressBoard::draw(bool final) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = done_work_ / std::max(elapsed, 1e-9);  // simulated seconds per second
  std::ostringstream out;
  out << "sweep: " << finished_ << "/" << jobs_ << " jobs done, "
      << std::lround(100 * (work_ > 0 ? done_work_ / work_ : 1.0)) << "% of the shaking, ETA "
      << (final ? "0s" : eta((work_ - done_work_) / rate)) << "\n";
  int lines = 1;
  for (const auto& [worker, job] : running_) {
    char line[256];
    const double speed = job.simulated_per_second;  // simulated seconds per wall second
    std::snprintf(line, sizeof line, "  %-40s %-8s %5.1f%%  t=%.2f/%.2f s  %.2e particle-steps/s  ETA %s\n",
                  job.label.c_str(), job.phase.c_str(), 100 * job.simulated / std::max(job.shake_time, 1e-12),
                  job.simulated, job.shake_time, job.particle_steps_per_second,
                  speed > 0 ? eta((job.shake_time - job.simulated) / speed).c_str() : "?");
    out << line;
    ++lines;
  }
  if (terminal_ && drawn_lines_ > 0) std::cerr << "\x1b[" << drawn_lines_ << "F\x1b[J";
  std::cerr << out.str() << std::flush;
  drawn_lines_ = terminal_ && !final ? lines : 0;
}

}  // namespace segsweep
