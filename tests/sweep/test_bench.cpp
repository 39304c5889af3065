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

// How the cost per particle-step grows with the bed: each bed's rounds
// against the first bed's at the same thread count, within the round.
TEST(BenchTest, BedsCompareTheirCostPerParticleStepWithinEachRound) {
  const auto out = run(std::string(SEGSWEEP_BINARY) +
                       " bench --grains 100,300 --steps 200 --settle-time 0.02 --threads 1,2 --repeats 3 --json");
  ASSERT_EQ(out.status, 0) << out.text;
  const auto report = nlohmann::json::parse(out.text);
  ASSERT_EQ(report["beds"].size(), 2u);
  EXPECT_EQ(report["beds"][0]["grains"], 100);
  EXPECT_EQ(report["beds"][1]["particles"], 301);
  const auto& runs = report["runs"];
  ASSERT_EQ(runs.size(), 4u);  // bed by bed, each at every thread count
  for (std::size_t c = 0; c < runs.size(); ++c) {
    EXPECT_EQ(runs[c]["grains"], c < 2 ? 100 : 300);
    EXPECT_EQ(runs[c]["threads"], c % 2 ? 2 : 1);
    std::vector<double> ratios, speedups;
    for (int r = 0; r < 3; ++r) {
      const double rate = runs[c]["rounds"][r]["particle_steps_per_second"];
      const double first_bed = runs[c % 2]["rounds"][r]["particle_steps_per_second"];
      const double first_count = runs[c - c % 2]["rounds"][r]["particle_steps_per_second"];
      EXPECT_EQ(runs[c]["rounds"][r]["cost_ratio"].get<double>(), first_bed / rate);
      EXPECT_EQ(runs[c]["rounds"][r]["speedup"].get<double>(), rate / first_count);
      ratios.push_back(first_bed / rate), speedups.push_back(rate / first_count);
    }
    EXPECT_EQ(runs[c]["cost_ratio"].get<double>(), median(ratios));
    EXPECT_EQ(runs[c]["speedup"].get<double>(), median(speedups));
    if (c < 2) {
      EXPECT_EQ(runs[c]["cost_ratio"].get<double>(), 1.0);
    }
  }
}

// `--jobs 2`: two one-thread copies of the bed at once, as a sweep runs two
// jobs side by side; their particle-steps in all, against one job alone.
TEST(BenchTest, JobsAtOnceReportTheirParticleStepsInAll) {
  const auto out = run(std::string(SEGSWEEP_BINARY) +
                       " bench --grains 100 --steps 300 --settle-time 0.02 --threads 1,2 --jobs 2 --json");
  ASSERT_EQ(out.status, 0) << out.text;
  const auto report = nlohmann::json::parse(out.text);
  const auto& runs = report["runs"];
  ASSERT_EQ(runs.size(), 3u);  // the thread counts, then the jobs at once
  EXPECT_EQ(runs[0]["jobs"], 1);
  EXPECT_EQ(runs[1]["jobs"], 1);
  EXPECT_EQ(runs[2]["jobs"], 2);
  EXPECT_EQ(runs[2]["threads"], 1);
  const double particle_steps = 101.0 * 300;
  EXPECT_DOUBLE_EQ(runs[0]["particle_steps_per_second"].get<double>(), particle_steps / runs[0]["seconds"].get<double>());
  EXPECT_DOUBLE_EQ(runs[2]["particle_steps_per_second"].get<double>(),
                   2 * particle_steps / runs[2]["seconds"].get<double>());
  EXPECT_DOUBLE_EQ(runs[2]["speedup"].get<double>(), runs[2]["particle_steps_per_second"].get<double>() /
                                                         runs[0]["particle_steps_per_second"].get<double>());
  // Every copy shakes the same bed the same way.
  EXPECT_EQ(runs[2]["steps_per_neighbor_build"], runs[0]["steps_per_neighbor_build"]);
}

// `--sample-steps K`: each copy advances K steps at a time, as a job between
// its samples; it goes on from where it stopped, so it makes all the steps
// and rebuilds its lists where it would in one go.
TEST(BenchTest, SampledAdvancesMakeTheStepsOfOneGo) {
  auto bench = [](const std::string& sampling) {
    const auto out = run(std::string(SEGSWEEP_BINARY) +
                         " bench --grains 150 --steps 302 --settle-time 0.02 --threads 1,2 --jobs 2" + sampling +
                         " --json");
    EXPECT_EQ(out.status, 0) << out.text;
    return nlohmann::json::parse(out.text);
  };
  const auto whole = bench(""), sampled = bench(" --sample-steps 7");
  EXPECT_EQ(whole["sample_steps"], 302);
  EXPECT_EQ(sampled["sample_steps"], 7);
  ASSERT_EQ(sampled["runs"].size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    const double builds = 302 / sampled["runs"][c]["steps_per_neighbor_build"].get<double>();
    EXPECT_GT(builds, 1) << c;  // the lists were rebuilt along the way
    EXPECT_EQ(sampled["runs"][c]["steps_per_neighbor_build"], whole["runs"][c]["steps_per_neighbor_build"]) << c;
  }
}

TEST(BenchTest, RefusesZeroRepeats) {
  const auto out = run(std::string(SEGSWEEP_BINARY) + " bench --repeats 0");
  EXPECT_NE(out.status, 0);
  EXPECT_NE(out.text.find("--repeats"), std::string::npos) << out.text;
}

}  // namespace
