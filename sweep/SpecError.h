#pragma once
// Bad input in a sweep spec or scene json. Validation goes on past the first
// problem and reports them all, so that one edit fixes a spec instead of one
// edit per run. Each problem names its JSON path and what would be valid.

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace segsweep {

class SpecError : public std::runtime_error {
 public:
  // `origin` is the file the problems were found in, or empty.
  SpecError(const std::string& origin, std::vector<std::string> problems)
      : std::runtime_error(describe(origin, problems)), problems_(std::move(problems)) {}

  const std::vector<std::string>& problems() const { return problems_; }

 private:
  static std::string describe(const std::string& origin, const std::vector<std::string>& problems) {
    std::string text = origin.empty() ? "" : origin + ": ";
    if (problems.size() == 1) return text + problems.front();
    text += std::to_string(problems.size()) + " problems:";
    for (const std::string& problem : problems) text += "\n  " + problem;
    return text;
  }

  std::vector<std::string> problems_;
};

}  // namespace segsweep
