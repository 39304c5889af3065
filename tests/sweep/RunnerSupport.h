#pragma once
// Support for the end-to-end tests of the sweep runner: the `segsweep` CLI run
// as a child process on tiny specs in a fresh folder per test, polling of the
// job files it writes, and bitwise comparison of job records.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "FileLock.h"
#include "JobFile.h"
#include "ResultsTree.h"
#include "Spec.h"

#ifndef SEGSWEEP_BINARY
#error "SEGSWEEP_BINARY must name the segsweep executable"
#endif

namespace segsweep::runner_test {

namespace fs = std::filesystem;
using nlohmann::json;

inline std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

inline void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

// A safety net against hangs, never a claim about speed.
inline constexpr auto patience = std::chrono::seconds(180);

// One run of the CLI as a child process; stdout and stderr go to files.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& log_base)
      : out_(log_base.string() + ".out"), err_(log_base.string() + ".err") {
    std::vector<std::string> all{SEGSWEEP_BINARY};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string out = out_.string(), err = err_.string();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int in = ::open("/dev/null", O_RDONLY);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (in < 0 || o < 0 || e < 0) ::_exit(126);
      ::dup2(in, 0), ::dup2(o, 1), ::dup2(e, 2);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    std::string line;
    for (const std::string& a : all) line += a + " ";
    command_ = line;
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  pid_t pid() const { return pid_; }
  const std::string& command() const { return command_; }

  // Still alive (reaps it, and keeps its status, when it has ended).
  bool running() {
    if (status_) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) status_ = status;
    return !status_;
  }

  void signal(int number) const { ::kill(pid_, number); }

  // SIGSTOP, returning once it has stopped: it keeps its locks and writes nothing meanwhile.
  bool pause() {
    ::kill(pid_, SIGSTOP);
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WUNTRACED);
    if (r == pid_ && !WIFSTOPPED(status)) status_ = status;
    return r == pid_ && WIFSTOPPED(status);
  }
  void resume() const { ::kill(pid_, SIGCONT); }

  // Waits for the end; the exit code, or 128 + signal when a signal ended it.
  int wait() {
    if (!status_) {
      int status = 0;
      while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
      status_ = status;
    }
    return WIFEXITED(*status_) ? WEXITSTATUS(*status_) : 128 + WTERMSIG(*status_);
  }
  bool exited_normally() {
    wait();
    return WIFEXITED(*status_);
  }

  std::string out() const { return read_text(out_); }
  std::string err() const { return read_text(err_); }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  fs::path out_, err_;
  std::string command_;
};

struct Outcome {
  int code = -1;
  std::string out, err;
  std::string all() const { return out + err; }
};

// A tiny bed: quick to settle and shake, still the whole code path.
inline json tiny_spec(const std::string& name, double shake_time, const json& grid) {
  return {{"name", name},
          {"scene",
           {{"bed", {{"grain_count", 80}, {"settle_time", 0.05}, {"intruders", {{{"radius", 1.5e-3}}}}}},
            {"container", {{"radius", 0.004}}},
            {"vibration", {{"amplitude", 0.001}}}}},
          {"run", {{"shake_time", shake_time}, {"sample_interval", 1e-3}, {"checkpoint_interval", 0.01}}},
          {"grid", grid.is_array() ? grid : json::array({grid})}};
}

inline json frequencies(std::vector<double> f) { return {{"key", "frequency"}, {"values", f}}; }
inline json seeds(std::vector<int> s) { return {{"key", "seed"}, {"values", s}}; }

// A fresh folder per test, removed afterwards; SEGSWEEP_KEEP_TEST_DIRS=1 keeps
// the folders of failed tests for inspection.
class RunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = fs::temp_directory_path() / ("segsweep_runner_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (HasFailure() && std::getenv("SEGSWEEP_KEEP_TEST_DIRS")) {
      std::cerr << "kept " << dir_ << " for inspection\n";
      return;
    }
    fs::remove_all(dir_);
  }

  fs::path write_spec(const json& spec, const std::string& file_name = "") const {
    const fs::path file = dir_ / (file_name.empty() ? spec.at("name").get<std::string>() + ".json" : file_name);
    write_text(file, spec.dump(2));
    return file;
  }

  // Commands that simulate get one thread per job unless told otherwise: on
  // beds this small OpenMP threads cost more than they give, and much more on
  // a shared, busy machine.
  std::unique_ptr<Child> start(std::vector<std::string> args) {
    const bool simulates = !args.empty() && (args[0] == "run" || args[0] == "resume" || args[0] == "run-job");
    if (simulates && std::find(args.begin(), args.end(), "--threads") == args.end())
      args.insert(args.end(), {"--threads", "1"});
    if (!args.empty() && (args[0] == "run" || args[0] == "resume")) args.push_back("--no-plots");
    return std::make_unique<Child>(args, dir_ / ("cli" + std::to_string(++runs_)));
  }

  Outcome cli(const std::vector<std::string>& args) {
    auto child = start(args);
    Outcome o;
    o.code = child->wait();
    o.out = child->out(), o.err = child->err();
    return o;
  }

  // `segsweep run spec --results <dir>/<results>`.
  Outcome run(const fs::path& spec, const std::string& results, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"run", spec.string(), "--results", (dir_ / results).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return cli(args);
  }

  fs::path results(const std::string& base, const std::string& name) const { return dir_ / base / name; }

  fs::path dir_;
  int runs_ = 0;
};

inline std::vector<Job> jobs_of(const fs::path& spec) { return expand(load_spec(spec)); }

// The job file as it stands, if it exists and reads (never the .tmp being written).
inline std::optional<JobRecord> peek(const fs::path& job_file) {
  if (!fs::exists(job_file)) return std::nullopt;
  try {
    return read_job_file(job_file);
  } catch (const std::exception&) {
    return std::nullopt;  // renamed away between the check and the open
  }
}

inline std::int64_t checkpoint_step(const std::optional<JobRecord>& r) {
  return r && r->checkpoint ? r->checkpoint->step : -1;
}

// Polls the file system until `ready` or the child ends; false if it ended first.
inline bool wait_until(Child& child, const std::function<bool()>& ready) {
  const auto deadline = std::chrono::steady_clock::now() + patience;
  while (std::chrono::steady_clock::now() < deadline) {
    if (ready()) return true;
    if (!child.running()) return ready();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

// Which generation a path holds now: a rename puts another inode there.
using Generation = std::pair<ino_t, std::int64_t>;  // inode, mtime [ns]
inline Generation generation_of(const fs::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return {0, 0};
  return {st.st_ino, std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

// Waits until some job has an unfinished checkpoint beyond `after`; its index.
// A file is read again only when a new generation has been renamed into place.
inline std::optional<std::size_t> wait_for_checkpoint(Child& child, const ResultsTree& tree,
                                                      const std::vector<Job>& jobs, std::int64_t after = 0) {
  std::optional<std::size_t> found;
  std::vector<Generation> seen(jobs.size(), Generation{0, 0});
  wait_until(child, [&] {
    for (std::size_t k = 0; k < jobs.size(); ++k) {
      const Generation now = generation_of(tree.job_file(jobs[k]));
      if (now.first == 0 || now == seen[k]) continue;
      const auto r = peek(tree.job_file(jobs[k]));
      if (!r) continue;
      seen[k] = now;
      if (!r->complete && checkpoint_step(r) > after) {
        found = k;
        return true;
      }
    }
    return false;
  });
  return found;
}

inline bool same_bits(const AlignedArray<double>& a, const AlignedArray<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Final state and whole series, to the bit.
inline ::testing::AssertionResult bitwise_equal(const JobRecord& got, const JobRecord& want) {
  if (!got.checkpoint || !want.checkpoint) return ::testing::AssertionFailure() << "a record has no checkpoint";
  const SimulationState &a = *got.checkpoint, &b = *want.checkpoint;
  if (a.step != b.step) return ::testing::AssertionFailure() << "step " << a.step << " vs " << b.step;
  if (a.particles.grain_count != b.particles.grain_count) return ::testing::AssertionFailure() << "grain_count";
  const auto arrays_a = a.particles.arrays(), arrays_b = b.particles.arrays();
  if (arrays_a.size() != arrays_b.size()) return ::testing::AssertionFailure() << "different particle arrays";
  for (std::size_t k = 0; k < arrays_a.size(); ++k)
    if (arrays_a[k].first != arrays_b[k].first || !same_bits(*arrays_a[k].second, *arrays_b[k].second))
      return ::testing::AssertionFailure() << "particle array " << arrays_a[k].first << " differs";
  for (auto c : {&Vec3Array::x, &Vec3Array::y, &Vec3Array::z})
    if (!same_bits(a.neighbor_reference.*c, b.neighbor_reference.*c))
      return ::testing::AssertionFailure() << "neighbor_reference differs";
  if (a.neighbor_centre != b.neighbor_centre) return ::testing::AssertionFailure() << "neighbor_centre differs";
  if (got.series.size() != want.series.size())
    return ::testing::AssertionFailure() << "series of " << got.series.size() << " vs " << want.series.size()
                                         << " samples";
  for (std::size_t i = 0; i < got.series.size(); ++i) {
    const Observation &x = got.series[i], &y = want.series[i];
    const bool same = same_bits(x.time, y.time) && same_bits(x.z_big, y.z_big) && same_bits(x.z_ave, y.z_ave) &&
                      same_bits(x.z_top, y.z_top) && same_bits(x.rank, y.rank) &&
                      same_bits(x.kinetic_energy, y.kinetic_energy) && same_bits(x.max_overlap, y.max_overlap) &&
                      x.wall_contacts == y.wall_contacts;
    if (!same) return ::testing::AssertionFailure() << "series sample " << i << " differs";
  }
  if (got.parameters != want.parameters) return ::testing::AssertionFailure() << "parameters differ";
  return ::testing::AssertionSuccess();
}

// Identity and content of a file, to tell whether it was rewritten.
struct FileSnapshot {
  bool exists = false;
  ino_t inode = 0;
  std::int64_t mtime_ns = 0;
  std::string bytes;
  bool operator==(const FileSnapshot&) const = default;
};

inline FileSnapshot snapshot(const fs::path& file) {
  FileSnapshot s;
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return s;
  s.exists = true;
  s.inode = st.st_ino;
  s.mtime_ns = std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  s.bytes = read_text(file);
  return s;
}

// Every regular file under `root`, by relative path.
inline std::map<std::string, FileSnapshot> snapshot_tree(const fs::path& root) {
  std::map<std::string, FileSnapshot> out;
  for (const auto& entry : fs::recursive_directory_iterator(root))
    if (entry.is_regular_file()) out[fs::relative(entry.path(), root).string()] = snapshot(entry.path());
  return out;
}

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace segsweep::runner_test
