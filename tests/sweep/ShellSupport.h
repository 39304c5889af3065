#pragma once
// Running a command line from a test and reading what it printed.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace segsweep::testing_support {

struct Output {
  int status = -1;
  std::string text;  // stdout and stderr
};

inline Output run(const std::string& command) {
  Output out;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return out;
  std::array<char, 4096> buffer;
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) out.text.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  out.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

// Single quotes for the shell (GCC 12 warns falsely on "'" + s + "'").
inline std::string quoted(const std::filesystem::path& p) {
  std::string text(1, '\'');
  text.append(p.string()).push_back('\'');
  return text;
}

}  // namespace segsweep::testing_support
