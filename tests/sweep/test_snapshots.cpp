// Snapshots: a frame holds the state at its step, a rewritten frame is the
// same file to the byte (also after a resume), the XDMF index lists exactly
// the frames present, and real readers (meshio's XDMF time-series reader;
// ParaView's when installed) load it.

#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "ShellSupport.h"
#include "Hdf5.h"
#include "JobFile.h"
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

// A 50-grain bed in a 4 mm cylinder with a 1.5 mm intruder, shaken at 30 Hz.
Scene small_scene() {
  Scene scene;
  scene.bed.grain_count = 50;
  scene.bed.intruders = {Intruder{1.5e-3, 2000}};
  scene.container.radius = 4e-3;
  scene.vibration.frequency = 30;
  return scene;
}

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

using testing_support::Output;
using testing_support::quoted;
using testing_support::run;

class SnapshotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("segsweep_snapshots_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);  // kept for inspection otherwise
  }

  // Frames at steps 0, 200 and 400 of the small scene; returns the particles at each.
  std::vector<std::pair<std::int64_t, Particles>> write_three_frames(const fs::path& job) {
    const Scene scene = small_scene();
    Simulation sim(scene, insert_bed(scene));
    std::vector<std::pair<std::int64_t, Particles>> states;
    for (int k = 0; k < 3; ++k) {
      if (k > 0) sim.advance(200);
      write_snapshot(job, sim);
      states.emplace_back(sim.step(), sim.particles());
    }
    return states;
  }

  fs::path dir_;
};

TEST_F(SnapshotTest, FileNamesCarryTheZeroPaddedStep) {
  EXPECT_EQ(snapshot_file(dir_, 1234).filename(), "frame_000000001234.h5");
  EXPECT_EQ(snapshot_file(dir_, 0).parent_path(), dir_ / "snapshots");
  EXPECT_EQ(snapshot_index_file(dir_), dir_ / "snapshots" / "snapshots.xdmf");
}

TEST_F(SnapshotTest, FrameHoldsTheStateAtItsStep) {
  const Scene scene = small_scene();
  Simulation sim(scene, insert_bed(scene));
  sim.advance(300);
  write_snapshot(dir_, sim);
  const SnapshotFrame frame = read_snapshot(snapshot_file(dir_, 300));
  const Particles& p = sim.particles();
  ASSERT_EQ(frame.size(), p.size());
  EXPECT_EQ(frame.size(), 51u);
  EXPECT_EQ(frame.step, 300);
  EXPECT_EQ(frame.time, sim.time());
  EXPECT_EQ(frame.grain_count, 50u);
  EXPECT_EQ(frame.floor_z, sim.wall().z);
  EXPECT_NE(frame.floor_z, 0.0);  // vibrating: the floor has moved
  EXPECT_EQ(frame.position, p.position);
  EXPECT_EQ(frame.velocity, p.velocity);
  EXPECT_EQ(frame.radius, std::vector<double>(p.radius.begin(), p.radius.end()));
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(frame.height[i], p.position.z[i] - sim.wall().z) << i;
    EXPECT_EQ(frame.intruder[i], i >= 50 ? 1 : 0) << i;
    EXPECT_EQ(frame.id[i], int(i));
  }
  EXPECT_FALSE(fs::exists(fs::path(snapshot_file(dir_, 300)) += ".tmp"));
}

TEST_F(SnapshotTest, RewrittenFrameIsBitwiseIdentical) {
  const Scene scene = small_scene();
  Simulation sim(scene, insert_bed(scene));
  sim.advance(100);
  write_snapshot(dir_, sim);
  const std::string first = read_bytes(snapshot_file(dir_, 100));
  // HDF5 would stamp object headers with the time in seconds: cross a second.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_snapshot(dir_, sim);
  EXPECT_EQ(read_bytes(snapshot_file(dir_, 100)), first);
  EXPECT_GT(first.size(), 51u * 8 * 10);
}

TEST_F(SnapshotTest, FrameRewrittenAfterAResumeIsBitwiseIdentical) {
  const Scene scene = small_scene();
  Simulation straight(scene, insert_bed(scene));
  straight.advance(150);
  const SimulationState checkpoint = straight.state();
  straight.advance(250);
  write_snapshot(dir_ / "straight", straight);

  // The state goes through a real job file, as a resume reads it.
  JobRecord record;
  record.checkpoint = checkpoint;
  write_job_file(dir_ / "job.h5", record);
  Simulation resumed(scene, *read_job_file(dir_ / "job.h5").checkpoint);
  resumed.advance(250);
  write_snapshot(dir_ / "resumed", resumed);
  ASSERT_EQ(resumed.step(), 400);
  EXPECT_EQ(read_bytes(snapshot_file(dir_ / "resumed", 400)), read_bytes(snapshot_file(dir_ / "straight", 400)));
}

TEST_F(SnapshotTest, IndexListsTheFramesInStepOrder) {
  const auto states = write_three_frames(dir_);
  const SnapshotIndex index = write_snapshot_index(dir_);
  EXPECT_EQ(index.file, snapshot_index_file(dir_));
  EXPECT_EQ(index.frames, 3u);
  EXPECT_TRUE(index.skipped.empty());
  const std::string xml = read_bytes(index.file);
  EXPECT_EQ(xml.rfind("<?xml", 0), 0u);
  EXPECT_NE(xml.find("<Xdmf Version=\"3.0\">"), std::string::npos);
  EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
  const std::regex grid_name("<Grid Name=\"(frame_\\d{12})\" GridType=\"Uniform\">");
  std::vector<std::string> names;
  for (std::sregex_iterator it(xml.begin(), xml.end(), grid_name), end; it != end; ++it) names.push_back((*it)[1]);
  EXPECT_EQ(names, (std::vector<std::string>{"frame_000000000000", "frame_000000000200", "frame_000000000400"}));
  const std::regex topology("TopologyType=\"Polyvertex\" NumberOfElements=\"(\\d+)\"");
  int grids = 0;
  for (std::sregex_iterator it(xml.begin(), xml.end(), topology), end; it != end; ++it, ++grids)
    EXPECT_EQ((*it)[1], "51");
  EXPECT_EQ(grids, 3);
  for (const char* attribute : {"radius", "velocity", "height", "intruder", "id"})
    EXPECT_NE(xml.find(std::string("<Attribute Name=\"") + attribute + "\""), std::string::npos) << attribute;
  EXPECT_FALSE(fs::exists(fs::path(index.file) += ".tmp"));
}

TEST_F(SnapshotTest, IndexIgnoresTemporaryFilesAndReportsUnreadableFrames) {
  write_three_frames(dir_);
  // A write cut short leaves only a .tmp; a frame damaged by hand stays, unlisted.
  fs::copy_file(snapshot_file(dir_, 200), fs::path(snapshot_file(dir_, 600)) += ".tmp");
  { std::ofstream(snapshot_file(dir_, 800)) << "not hdf5"; }
  { std::ofstream(snapshot_folder(dir_) / "notes.txt") << "hello"; }
  const SnapshotIndex index = write_snapshot_index(dir_);
  EXPECT_EQ(index.frames, 3u);
  ASSERT_EQ(index.skipped.size(), 1u);
  EXPECT_NE(index.skipped[0].find("frame_000000000800.h5"), std::string::npos) << index.skipped[0];
  EXPECT_TRUE(fs::exists(snapshot_file(dir_, 800)));
  const std::string xml = read_bytes(index.file);
  EXPECT_EQ(xml.find("frame_000000000600"), std::string::npos);
  EXPECT_EQ(xml.find("frame_000000000800"), std::string::npos);
  EXPECT_EQ(xml.find("notes"), std::string::npos);

  // Regenerated as frames come and go.
  fs::remove(snapshot_file(dir_, 0));
  EXPECT_EQ(write_snapshot_index(dir_).frames, 2u);
  EXPECT_EQ(read_bytes(index.file).find("frame_000000000000"), std::string::npos);
}

TEST_F(SnapshotTest, IndexWithoutFramesHasAnEmptyCollection) {
  const SnapshotIndex index = write_snapshot_index(dir_);
  EXPECT_EQ(index.frames, 0u);
  EXPECT_NE(read_bytes(index.file).find("CollectionType=\"Temporal\""), std::string::npos);
}

TEST_F(SnapshotTest, ReadingAForeignFileSaysWhatIsWrong) {
  { std::ofstream(dir_ / "garbage.h5") << "garbage"; }
  JobRecord record;
  write_job_file(dir_ / "job.h5", record);
  for (const auto& [file, expected] :
       {std::pair<fs::path, std::string>{dir_ / "garbage.h5", "not an HDF5 file"},
        {dir_ / "job.h5", "not a segsweep snapshot"},
        {dir_ / "absent.h5", "missing"}}) {
    try {
      read_snapshot(file);
      ADD_FAILURE() << file << " was accepted";
    } catch (const hdf5::Error& e) {
      EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

// meshio's XDMF TimeSeriesReader (Debian python3-meshio) parses the index and
// reads every frame's time, points and attributes from the HDF5 files; the
// helper compares them with h5py's view of the frame files.
TEST_F(SnapshotTest, MeshioReadsTheTimeSeries) {
  if (!fs::exists(python)) GTEST_SKIP() << python << " is absent";
  const auto states = write_three_frames(dir_);
  write_snapshot_index(dir_);
  std::ostringstream command;
  command << quoted(python) << " " << quoted(source_dir / "tests/tools/check_snapshots.py") << " "
          << quoted(snapshot_index_file(dir_)) << " --frames 3 --particles 51 --intruders 1 --times";
  for (const auto& [step, particles] : states) command << " " << double(step) * small_scene().time_step;
  const Output out = run(command.str());
  EXPECT_EQ(out.status, 0) << out.text;
  EXPECT_NE(out.text.find("meshio read 3 frames"), std::string::npos) << out.text;
}

// ParaView's own XDMF 3 reader, when ParaView is installed (Debian `paraview`).
TEST_F(SnapshotTest, ParaViewReadsTheTimeSeries) {
  const fs::path pvbatch = "/usr/bin/pvbatch";
  if (!fs::exists(pvbatch)) GTEST_SKIP() << pvbatch << " is absent (Debian package paraview)";
  write_three_frames(dir_);
  write_snapshot_index(dir_);
  const Output out = run("env -u PYTHONPATH -u PYTHONHOME " + quoted(pvbatch) + " --force-offscreen-rendering " +
                         quoted(source_dir / "tests/tools/check_snapshots_paraview.py") + " " +
                         quoted(snapshot_index_file(dir_)) + " 3 51");
  EXPECT_EQ(out.status, 0) << out.text;
  EXPECT_NE(out.text.find("paraview read 3 frames"), std::string::npos) << out.text;
}

}  // namespace
}  // namespace segsweep
