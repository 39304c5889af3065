// Regime classification (DESIGN §2) on synthetic rank series, edges included.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "Regime.h"

namespace segsweep {
namespace {

// 3 s sampled every 10 ms: the default window is the last second.
std::vector<Observation> series(const std::function<double(double)>& rank, double z_ave = 0.01) {
  std::vector<Observation> out;
  for (int k = 0; k <= 300; ++k) {
    Observation o;
    o.time = 0.01 * k;
    o.rank = rank(o.time);
    o.z_ave = z_ave, o.z_top = 0.02, o.z_big = o.rank * 0.02;
    out.push_back(o);
  }
  return out;
}

const AnalysisSettings defaults{};

TEST(Regime, Resting_intruder_is_bottom_just_below_the_threshold) {
  EXPECT_EQ(judge(series([](double) { return 0.2499; }), defaults).regime, Regime::bottom);
  EXPECT_NE(judge(series([](double) { return 0.25; }), defaults).regime, Regime::bottom);
}

TEST(Regime, Riding_on_top_is_segregated_down_to_both_edges) {
  EXPECT_EQ(judge(series([](double) { return 0.9; }), defaults).regime, Regime::segregated);
  // the mean's edge
  EXPECT_EQ(judge(series([](double) { return 0.75; }), defaults).regime, Regime::segregated);
  EXPECT_EQ(judge(series([](double) { return 0.7499; }), defaults).regime, Regime::intermediate);
  // the minimum's edge: one sample at 0.5 is allowed, one at 0.49 is not
  auto dip = [](double depth) {
    return series([depth](double t) { return std::abs(t - 2.5) < 0.005 ? depth : 0.95; });
  };
  EXPECT_EQ(judge(dip(0.5), defaults).regime, Regime::segregated);
  EXPECT_NE(judge(dip(0.49), defaults).regime, Regime::segregated);
}

TEST(Regime, Rising_and_diving_is_whale) {
  auto dives = series([](double t) { return 0.5 + 0.45 * std::sin(2 * M_PI * t); });  // 0.05 … 0.95
  EXPECT_EQ(judge(dives, defaults).regime, Regime::whale);
  // reaching only 0.74 is not the top
  EXPECT_EQ(judge(series([](double t) { return 0.5 + 0.24 * std::sin(2 * M_PI * t); }), defaults).regime,
            Regime::intermediate);
}

TEST(Regime, Diffusive_middle_is_intermediate) {
  EXPECT_EQ(judge(series([](double t) { return 0.45 + 0.1 * std::sin(7 * t); }), defaults).regime,
            Regime::intermediate);
}

TEST(Regime, Only_the_window_counts) {
  // up at the start, down in the last third: bottom, and the rise time is the first passage
  const Verdict v = judge(series([](double t) { return t < 1.0 ? 0.9 : 0.1; }), defaults);
  EXPECT_EQ(v.regime, Regime::bottom);
  ASSERT_TRUE(v.rise_time.has_value());
  EXPECT_DOUBLE_EQ(*v.rise_time, 0.0);
  AnalysisSettings whole = defaults;
  whole.window = 1.0;
  EXPECT_EQ(judge(series([](double t) { return t < 1.0 ? 0.9 : 0.1; }), whole).regime, Regime::whale);
}

TEST(Regime, Rise_time_is_the_first_sample_at_the_top) {
  const Verdict v = judge(series([](double t) { return std::min(1.0, t / 2.0); }), defaults);
  ASSERT_TRUE(v.rise_time.has_value());
  EXPECT_NEAR(*v.rise_time, 1.5, 0.0101);
  EXPECT_FALSE(judge(series([](double) { return 0.1; }), defaults).rise_time.has_value());
}

TEST(Regime, A_trend_in_the_window_is_not_steady) {
  // rising by 0.3 across the last second
  EXPECT_TRUE(judge(series([](double t) { return 0.3 * t; }), defaults).not_steady);
  EXPECT_FALSE(judge(series([](double t) { return 0.5 + 0.05 * std::sin(20 * t); }), defaults).not_steady);
}

TEST(Regime, Swelling_is_window_mean_over_the_settled_height) {
  auto s = series([](double) { return 0.5; });
  for (Observation& o : s) o.z_ave = o.time == 0 ? 0.01 : 0.015;
  EXPECT_NEAR(judge(s, defaults).swelling, 1.5, 1e-12);
}

TEST(Regime, Thresholds_come_from_the_analysis_settings) {
  AnalysisSettings strict = defaults;
  strict.bottom_max_rank = 0.1;
  EXPECT_EQ(judge(series([](double) { return 0.2; }), defaults).regime, Regime::bottom);
  EXPECT_EQ(judge(series([](double) { return 0.2; }), strict).regime, Regime::intermediate);
}

}  // namespace
}  // namespace segsweep

// The summary table counts regimes over seeds, one row per parameter point.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "JobFile.h"
#include "Summary.h"

namespace segsweep {
namespace {

std::vector<std::vector<std::string>> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream cells_in(line);
    for (std::string cell; std::getline(cells_in, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(Summary, Counts_regimes_over_seeds_per_parameter_point) {
  const auto dir = std::filesystem::temp_directory_path() / ("segsweep_summary_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const nlohmann::json document = {
      {"name", "aggregate"},
      {"scene", {{"bed", {{"grain_count", 50}}}, {"container", {{"radius", 0.005}}}}},
      {"run", {{"shake_time", 3.0}}},
      {"grid", {{{"key", "frequency"}, {"values", {20, 30}}}, {{"key", "seed"}, {"values", {1, 2, 3}}}}}};
  const std::vector<Job> jobs = expand(parse_spec(document, "test"));
  ASSERT_EQ(jobs.size(), 6u);
  const ResultsTree tree(dir / "aggregate");
  tree.prepare(document, jobs);
  for (const Job& job : jobs) {
    const bool shaken_hard = job.scene.vibration.frequency == 30;
    const bool third_seed = job.scene.bed.seed == 3;
    JobRecord record;
    record.parameters = job.parameters;
    record.complete = true;
    record.series = series([&](double t) {
      if (!shaken_hard) return 0.1;
      return third_seed ? 0.5 + 0.45 * std::sin(2 * M_PI * t) : 0.9;
    });
    write_job_file(tree.job_file(job), record);
  }
  std::ostringstream printed;
  print_summary(tree, jobs, printed);
  const auto rows = read_csv(dir / "aggregate" / "summary.csv");
  ASSERT_EQ(rows.size(), 3u);  // header and two points
  const auto& header = rows[0];
  auto column = [&](const std::string& name) {
    return std::size_t(std::find(header.begin(), header.end(), name) - header.begin());
  };
  for (const auto& row : {rows[1], rows[2]}) {
    const bool hard = row[column("f [Hz]")] == "30";
    EXPECT_EQ(row[column("seeds")], "3/3");
    EXPECT_EQ(row[column("bottom")], hard ? "0" : "3");
    EXPECT_EQ(row[column("segregated")], hard ? "2" : "0");
    EXPECT_EQ(row[column("whale")], hard ? "1" : "0");
  }
  // sorted by Γ: the 20 Hz point first
  EXPECT_EQ(rows[1][column("f [Hz]")], "20");
  EXPECT_EQ(read_csv(dir / "aggregate" / "summary_jobs.csv").size(), 7u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace segsweep
