// `segsweep bench --repeats`: what a user reads off a noisy machine is the
// median of alternating rounds, each round's speedup taken within it.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ShellSupport.h"

#ifndef SEGSWEEP_BINARY
#error "SEGSWEEP_BINARY must name the segsweep executable"
#endif

namespace {

using segsweep::testing_support::run;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

TEST(BenchTest, RepeatsReportTheMediansOfTheirRounds) {
  const auto out = run(std::string(SEGSWEEP_BINARY) +
                       " bench --grains 200 --steps 300 --settle-time 0.02 --threads 1,2 --repeats 3 --json");
  ASSERT_EQ(out.status, 0) << out.text;
  const auto report = nlohmann::json::parse(out.text);
  EXPECT_EQ(report["repeats"], 3);
  ASSERT_EQ(report["runs"].size(), 2u);
  for (const auto& run : report["runs"]) {
    ASSERT_EQ(run["rounds"].size(), 3u) << run.dump();
    std::vector<double> rates, speedups;
    for (const auto& round : run["rounds"]) {
      rates.push_back(round["particle_steps_per_second"]);
      speedups.push_back(round["speedup"]);
    }
    EXPECT_EQ(run["particle_steps_per_second"].get<double>(), median(rates));
    EXPECT_EQ(run["speedup"].get<double>(), median(speedups));
  }
  // Each round's speedup is against the first thread count in that round.
  for (const auto& round : report["runs"][0]["rounds"]) EXPECT_EQ(round["speedup"].get<double>(), 1.0);
}

TEST(BenchTest, RefusesZeroRepeats) {
  const auto out = run(std::string(SEGSWEEP_BINARY) + " bench --repeats 0");
  EXPECT_NE(out.status, 0);
  EXPECT_NE(out.text.find("--repeats"), std::string::npos) << out.text;
}

}  // namespace
