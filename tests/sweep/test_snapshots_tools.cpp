// The plotting tools on real output: tools/plot.py on a tiny sweep run by the
// segsweep CLI itself, tools/render_snapshots.py on frames written by the
// library. Both run with Debian's /usr/bin/python3 (numpy, matplotlib, h5py).

#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "ShellSupport.h"
#include "Settling.h"
#include "Simulation.h"
#include "Snapshots.h"

namespace segsweep {
namespace {

namespace fs = std::filesystem;

// One OpenMP thread: these beds are tiny, and on a shared 2-core machine a
// second thread's barriers cost far more than it brings.
struct OneThread : ::testing::Environment {
  void SetUp() override { omp_set_num_threads(1); }
};
::testing::Environment* const one_thread = ::testing::AddGlobalTestEnvironment(new OneThread);

const fs::path python = "/usr/bin/python3";
const fs::path source_dir = SEGSWEEP_SOURCE_DIR;
const fs::path cli = SEGSWEEP_CLI;

using testing_support::Output;
using testing_support::quoted;
using testing_support::run;

// The first python3 on PATH may be another interpreter without numpy.
std::string tool(const char* script) {
  return "env -u PYTHONPATH -u PYTHONHOME MPLBACKEND=Agg " + quoted(python) + " " +
         quoted(source_dir / "tools" / script);
}

struct PngSize {
  std::uint32_t width = 0, height = 0;
};

// Width and height from the IHDR chunk: big-endian at bytes 16-19 and 20-23.
std::optional<PngSize> png_size(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::array<unsigned char, 24> head{};
  if (!in.read(reinterpret_cast<char*>(head.data()), head.size())) return std::nullopt;
  const std::array<unsigned char, 8> signature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!std::equal(signature.begin(), signature.end(), head.begin())) return std::nullopt;
  if (std::string(head.begin() + 12, head.begin() + 16) != "IHDR") return std::nullopt;
  auto be = [&](int at) {
    return std::uint32_t(head[at]) << 24 | std::uint32_t(head[at + 1]) << 16 | std::uint32_t(head[at + 2]) << 8 |
           std::uint32_t(head[at + 3]);
  };
  return PngSize{be(16), be(20)};
}

void expect_png(const fs::path& file, std::uint32_t width, std::uint32_t height) {
  ASSERT_TRUE(fs::exists(file)) << file;
  EXPECT_GT(fs::file_size(file), 5000u) << file;
  const auto size = png_size(file);
  ASSERT_TRUE(size) << file << " is not a PNG";
  EXPECT_EQ(size->width, width) << file;
  EXPECT_EQ(size->height, height) << file;
}

// A tiny sweep: 60 grains in a 4 mm cylinder, a 1.5 mm intruder, two
// frequencies, 0.1 s of shaking. Run once for the suite.
class PlotToolTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = fs::temp_directory_path() / ("segsweep_plot_tools_" + std::to_string(::getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_);
    spec_ = base_ / "plottest.json";
    std::ofstream(spec_) << R"({
  "name": "plottest",
  "scene": {
    "bed": {"grain_count": 60, "settle_time": 0.05, "intruders": [{"radius": 0.0015}]},
    "container": {"kind": "cylinder", "radius": 0.004},
    "vibration": {"amplitude": 0.002}
  },
  "run": {"shake_time": 0.1, "sample_interval": 0.001, "checkpoint_interval": 0.05},
  "grid": [{"key": "frequency", "values": [20, 40]}]
})";
    ran_ = run(quoted(cli) + " run " + quoted(spec_) + " --results " + quoted(base_ / "results") +
               " --jobs 2 --threads 1");
  }
  static void TearDownTestSuite() {
    if (!::testing::UnitTest::GetInstance()->Failed()) fs::remove_all(base_);
  }
  void SetUp() override {
    if (!fs::exists(python)) GTEST_SKIP() << python << " is absent";
    ASSERT_EQ(ran_.status, 0) << "segsweep run failed:\n" << ran_.text;
  }

  static fs::path results() { return base_ / "results" / "plottest"; }

  static inline fs::path base_, spec_;
  static inline Output ran_;
};

TEST_F(PlotToolTest, WritesTimeSeriesRankAndRegimeMapOfARealSweep) {
  ASSERT_TRUE(fs::exists(results() / "summary.csv"));
  const Output out = run(tool("plot.py") + " " + quoted(results()));
  ASSERT_EQ(out.status, 0) << out.text;
  const fs::path plots = results() / "plots";
  for (const char* name : {"timeseries.png", "rank.png", "regime_map.png"})
    EXPECT_NE(out.text.find((plots / name).string()), std::string::npos) << name << " not printed:\n" << out.text;
  expect_png(plots / "timeseries.png", 1200, 720);
  expect_png(plots / "rank.png", 1200, 540);
  expect_png(plots / "regime_map.png", 960, 720);
}

TEST_F(PlotToolTest, OutWritesElsewhere) {
  const fs::path elsewhere = base_ / "elsewhere";
  const Output out = run(tool("plot.py") + " " + quoted(results()) + " --out " + quoted(elsewhere));
  ASSERT_EQ(out.status, 0) << out.text;
  expect_png(elsewhere / "timeseries.png", 1200, 720);
  expect_png(elsewhere / "regime_map.png", 960, 720);
}

TEST_F(PlotToolTest, FailsClearlyWithoutFinishedJobs) {
  // `plan` prepares the folder and its job folders but runs nothing.
  const fs::path planned = base_ / "planned";
  const Output plan = run(quoted(cli) + " plan " + quoted(spec_) + " --results " + quoted(planned));
  ASSERT_EQ(plan.status, 0) << plan.text;
  const Output out = run(tool("plot.py") + " " + quoted(planned / "plottest"));
  EXPECT_EQ(out.status, 1) << out.text;
  EXPECT_NE(out.text.find("no finished jobs"), std::string::npos) << out.text;
  EXPECT_FALSE(fs::exists(planned / "plottest" / "plots" / "timeseries.png"));

  const Output absent = run(tool("plot.py") + " " + quoted(base_ / "absent"));
  EXPECT_EQ(absent.status, 1) << absent.text;
  EXPECT_NE(absent.text.find("no such folder"), std::string::npos) << absent.text;
}

class RenderToolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(python)) GTEST_SKIP() << python << " is absent";
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    job_ = fs::temp_directory_path() / ("segsweep_render_" + std::to_string(::getpid()) + "_" + info->name()) /
           "frequency=30__0123456789abcdef";
    fs::remove_all(job_.parent_path());
    Scene scene;
    scene.bed.grain_count = 50;
    scene.bed.intruders = {Intruder{1.5e-3, 2000}};
    scene.container.radius = 4e-3;
    Simulation sim(scene, insert_bed(scene));
    for (int k = 0; k < 3; ++k) {
      if (k > 0) sim.advance(400);
      write_snapshot(job_, sim);
    }
    write_snapshot_index(job_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(job_.parent_path());
  }
  fs::path job_;
};

TEST_F(RenderToolTest, DrawsEveryFrameAndAMovie) {
  const Output out = run(tool("render_snapshots.py") + " " + quoted(job_) + " --movie");
  ASSERT_EQ(out.status, 0) << out.text;
  for (int step : {0, 400, 800}) {
    char name[40];
    std::snprintf(name, sizeof name, "frame_%012d.png", step);
    expect_png(job_ / "render" / name, 600, 800);
  }
  const fs::path mp4 = job_ / "render" / "movie.mp4", gif = job_ / "render" / "movie.gif";
  ASSERT_TRUE(fs::exists(mp4) || fs::exists(gif)) << out.text;
  const fs::path movie = fs::exists(mp4) ? mp4 : gif;
  EXPECT_GT(fs::file_size(movie), 1000u);
  EXPECT_NE(out.text.find(movie.string()), std::string::npos) << out.text;
}

TEST_F(RenderToolTest, EveryAndOutPickFramesAndFolder) {
  const fs::path out_dir = job_.parent_path() / "pictures";
  // The snapshots folder itself is accepted as well as the job folder.
  const Output out = run(tool("render_snapshots.py") + " " + quoted(snapshot_folder(job_)) + " --every 2 --out " +
                         quoted(out_dir));
  ASSERT_EQ(out.status, 0) << out.text;
  std::size_t pngs = 0;
  for (const auto& entry : fs::directory_iterator(out_dir)) pngs += entry.path().extension() == ".png";
  EXPECT_EQ(pngs, 2u);  // steps 0 and 800
  expect_png(out_dir / "frame_000000000800.png", 600, 800);
  EXPECT_FALSE(fs::exists(out_dir / "movie.gif"));
}

TEST_F(RenderToolTest, FailsClearlyWithoutSnapshots) {
  const fs::path empty = job_.parent_path() / "empty";
  fs::create_directories(empty);
  const Output out = run(tool("render_snapshots.py") + " " + quoted(empty));
  EXPECT_EQ(out.status, 1) << out.text;
  EXPECT_NE(out.text.find("no snapshots"), std::string::npos) << out.text;
}

}  // namespace
}  // namespace segsweep
