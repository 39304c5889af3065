#pragma once
// Advisory locks on files (flock): held by an open descriptor, released when it
// closes, also when the holder dies, so a killed run never leaves a stale lock.

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <thread>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace segsweep {

class FileLock {
 public:
  enum class Mode { shared, exclusive };

  // Waits for the lock when `wait`; otherwise locked() tells whether it was had.
  FileLock(const std::filesystem::path& file, Mode mode, bool wait) {
    descriptor_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (descriptor_ < 0)
      throw std::runtime_error(file.string() + ": cannot open lock file: " + std::strerror(errno));
    const int operation = (mode == Mode::shared ? LOCK_SH : LOCK_EX) | (wait ? 0 : LOCK_NB);
    while (::flock(descriptor_, operation) != 0) {
      if (errno == EINTR && wait) continue;
      if (errno == EWOULDBLOCK || errno == EINTR) return;
      throw std::runtime_error(file.string() + ": cannot lock: " + std::strerror(errno));
    }
    locked_ = true;
  }
  FileLock(FileLock&& other) noexcept : descriptor_(other.descriptor_), locked_(other.locked_) {
    other.descriptor_ = -1, other.locked_ = false;
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock() {
    if (descriptor_ >= 0) ::close(descriptor_);
  }

  bool locked() const { return locked_; }

  // Retries for a while: another process may hold the lock for an instant only,
  // e.g. `status` probing whether a job runs.
  static FileLock within(const std::filesystem::path& file, Mode mode, std::chrono::milliseconds patience) {
    const auto until = std::chrono::steady_clock::now() + patience;
    while (true) {
      FileLock lock(file, mode, false);
      if (lock.locked() || std::chrono::steady_clock::now() >= until) return lock;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  // True when some process holds `file` exclusively (or shared, for an exclusive probe).
  static bool held_elsewhere(const std::filesystem::path& file, Mode probe = Mode::exclusive) {
    if (!std::filesystem::exists(file)) return false;
    return !FileLock(file, probe, false).locked();
  }

 private:
  int descriptor_ = -1;
  bool locked_ = false;
};

}  // namespace segsweep
