// Job files: a checkpoint restores the state to the bit, the atomic protocol
// always leaves a whole generation, and every unusable file gets a clear error.

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <unistd.h>
#include <vector>

#include "Hdf5.h"
#include "JobFile.h"

namespace segsweep {
namespace {

namespace fs = std::filesystem;

class JobFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("segsweep_jobfile_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  fs::path job() const { return dir_ / "job.h5"; }
};

void fill_random(Vec3Array& a, std::size_t n, std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> value(-scale, scale);
  a.resize(n);
  for (auto* component : {&a.x, &a.y, &a.z})
    for (double& v : *component) v = value(rng);
}

// A few grains and an intruder with Gear-like derivative sets of random
// values, which no decimal round trip would reproduce exactly.
SimulationState gear_state(bool rotating) {
  std::mt19937_64 rng(42);
  Particles p;
  for (int i = 0; i < 4; ++i) p.add(5e-4 + 1e-4 * i, 2000, 1e-3 * i, -2e-3 * i, 1e-3 + 0.1 / 3 * i);
  p.add(2.5e-3, 2000, 0, 0, 2.5e-3);
  p.grain_count = 4;
  const std::size_t n = p.size();
  fill_random(p.velocity, n, rng, 0.3);
  p.position_derivatives.resize(3);  // acceleration, jerk, snap
  for (auto& d : p.position_derivatives) fill_random(d, n, rng, 1e3);
  if (rotating) {
    fill_random(p.omega, n, rng, 50);
    p.omega_derivatives.resize(4);
    for (auto& d : p.omega_derivatives) fill_random(d, n, rng, 1e5);
  }
  SimulationState state{p, 123456789012, {}, {}};
  fill_random(state.neighbor_reference, n, rng, 1e-2);
  for (std::size_t i = 0; i < n; ++i) state.neighbor_skin.push_back(2.5e-4 * (1 + double(i)));
  std::uniform_real_distribution<double> centre(-1e-4, 1e-4);
  for (double& c : state.neighbor_centre) c = centre(rng);
  return state;
}

bool bitwise_equal(const Particles& a, const Particles& b) {
  const auto arrays_a = a.arrays(), arrays_b = b.arrays();
  if (arrays_a.size() != arrays_b.size()) return false;
  for (std::size_t k = 0; k < arrays_a.size(); ++k) {
    const auto& x = *arrays_a[k].second;
    const auto& y = *arrays_b[k].second;
    if (arrays_a[k].first != arrays_b[k].first || x.size() != y.size()) return false;
    if (!x.empty() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) != 0) return false;
  }
  return a.grain_count == b.grain_count;
}

std::vector<Observation> some_series() {
  std::vector<Observation> series;
  for (int i = 0; i < 5; ++i)
    series.push_back({1e-3 * i, 2.5e-3 + i / 7.0, 4e-3 / 3, 8e-3 + i, 0.1 * i, 1e-7 / (i + 1), 0.01 * i, 17 + i});
  return series;
}

JobRecord some_record(int generation) {
  JobRecord record;
  record.parameters = {{"frequency", 40.0 + generation}, {"scene", "paper"}, {"seed", 7}};
  record.code_version = "0.1.0-test";
  record.series = some_series();
  record.checkpoint = gear_state(true);
  record.checkpoint->step = generation;
  return record;
}

std::string message_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const JobFileError& e) {
    return e.what();
  }
  return "(no JobFileError)";
}

void truncate_to_half(const fs::path& file) { fs::resize_file(file, fs::file_size(file) / 2); }

TEST_F(JobFileTest, RotatingGearStateRestoresBitwise) {
  JobRecord record = some_record(0);
  write_job_file(job(), record);
  const JobRecord back = read_job_file(job());
  ASSERT_TRUE(back.checkpoint);
  EXPECT_EQ(back.checkpoint->particles, record.checkpoint->particles);
  EXPECT_TRUE(bitwise_equal(back.checkpoint->particles, record.checkpoint->particles));
  EXPECT_EQ(back.checkpoint->step, record.checkpoint->step);
  EXPECT_EQ(back.checkpoint->neighbor_reference, record.checkpoint->neighbor_reference);
  EXPECT_EQ(back.checkpoint->neighbor_skin, record.checkpoint->neighbor_skin);
  EXPECT_EQ(back.checkpoint->neighbor_centre, record.checkpoint->neighbor_centre);
  EXPECT_EQ(back.checkpoint->particles.position_derivatives.size(), 3u);
  EXPECT_EQ(back.checkpoint->particles.omega_derivatives.size(), 4u);
}

// Beside the sampled heights in metres the file holds the paper's running time
// average of z_ave and the heights in layers, so a reader needs no formula of its own.
TEST_F(JobFileTest, SeriesHoldsRunningAverageAndHeightsInLayers) {
  JobRecord record = some_record(0);
  record.mean_small_radius = 7.5e-4;
  write_job_file(job(), record);
  hdf5::File file(H5Fopen(job().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), {job(), "/"}, "opening");
  const hdf5::Node series = hdf5::Node::root(file, job()).open_group("series");
  const hdf5::Node layers = series.open_group("layers");
  const std::vector<double> running = series.read_array<double>("z_ave_running");
  const std::vector<double> running_layers = layers.read_array<double>("z_ave_running");
  const std::vector<double> z_big = layers.read_array<double>("z_big");
  const std::vector<double> z_top = layers.read_array<double>("z_top");
  ASSERT_EQ(running.size(), record.series.size());
  ASSERT_EQ(z_big.size(), record.series.size());
  double sum = 0;
  for (std::size_t k = 0; k < record.series.size(); ++k) {
    const Observation& o = record.series[k];
    sum += o.z_ave;
    EXPECT_NEAR(running[k], sum / double(k + 1), 1e-15 * sum);
    EXPECT_NEAR(running_layers[k], running[k] / 7.5e-4, 1e-12);
    EXPECT_NEAR(z_big[k], o.z_big / 7.5e-4, 1e-12);
    EXPECT_NEAR(z_top[k], o.z_top / 7.5e-4, 1e-12);
  }
}

TEST_F(JobFileTest, StateWithoutRotationKeepsNoOmega) {
  JobRecord record = some_record(0);
  record.checkpoint = gear_state(false);
  record.checkpoint->particles.position_derivatives.resize(1);  // Verlet keeps acceleration only
  write_job_file(job(), record);
  const Particles back = read_job_file(job()).checkpoint->particles;
  EXPECT_EQ(back, record.checkpoint->particles);
  EXPECT_FALSE(back.rotating());
  EXPECT_TRUE(back.omega_derivatives.empty());
  EXPECT_EQ(back.position_derivatives.size(), 1u);
}

TEST_F(JobFileTest, SeriesParametersAndVersionRoundTrip) {
  const JobRecord record = some_record(0);
  write_job_file(job(), record);
  const JobRecord back = read_job_file(job());
  EXPECT_EQ(back.parameters, record.parameters);
  EXPECT_EQ(back.code_version, record.code_version);
  EXPECT_EQ(back.schema_version, 1);
  ASSERT_EQ(back.series.size(), record.series.size());
  for (std::size_t i = 0; i < record.series.size(); ++i) {
    const Observation &a = back.series[i], &b = record.series[i];
    EXPECT_EQ(std::memcmp(&a.time, &b.time, sizeof a.time), 0);
    EXPECT_EQ(a.z_big, b.z_big);
    EXPECT_EQ(a.z_ave, b.z_ave);
    EXPECT_EQ(a.z_top, b.z_top);
    EXPECT_EQ(a.rank, b.rank);
    EXPECT_EQ(a.kinetic_energy, b.kinetic_energy);
    EXPECT_EQ(a.max_overlap, b.max_overlap);
    EXPECT_EQ(a.wall_contacts, b.wall_contacts);
  }
}

TEST_F(JobFileTest, RecordWithoutStateOrSummaryRoundTrips) {
  JobRecord record;
  record.parameters = {{"seed", 1}};
  write_job_file(job(), record);
  const JobRecord back = read_job_file(job());
  EXPECT_FALSE(back.checkpoint);
  EXPECT_TRUE(back.series.empty());
  EXPECT_TRUE(back.summary.is_null());
  EXPECT_TRUE(back.code_version.empty());
}

TEST_F(JobFileTest, CompletionMarkAndSummaryRoundTrip) {
  JobRecord record = some_record(0);
  write_job_file(job(), record);
  EXPECT_FALSE(read_job_file(job()).complete);
  record.complete = true;
  record.summary = {{"regime", "whale"}, {"rise_time", 1.25}};
  write_job_file(job(), record);
  const JobRecord back = read_job_file(job());
  EXPECT_TRUE(back.complete);
  EXPECT_EQ(back.summary, record.summary);
}

TEST_F(JobFileTest, SecondWriteKeepsFirstGenerationAsPrevious) {
  write_job_file(job(), some_record(1));
  write_job_file(job(), some_record(2));
  EXPECT_EQ(read_job_file(job()).checkpoint->step, 2);
  EXPECT_EQ(read_job_file(previous_generation(job())).checkpoint->step, 1);
  EXPECT_FALSE(fs::exists(temporary_generation(job())));
}

TEST_F(JobFileTest, TruncatedFileIsNamedAndRecoveryFallsBackToPrevious) {
  write_job_file(job(), some_record(1));
  write_job_file(job(), some_record(2));
  truncate_to_half(job());
  const auto truncated_size = fs::file_size(job());
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find(job().string()), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;

  const auto recovered = recover_job_file(job());
  ASSERT_TRUE(recovered);
  EXPECT_EQ(recovered->from, previous_generation(job()));
  EXPECT_EQ(recovered->record.checkpoint->step, 1);
  ASSERT_EQ(recovered->problems.size(), 1u);
  EXPECT_NE(recovered->problems[0].find(job().string()), std::string::npos);
  // Nothing deleted or overwritten: the damaged file stays for inspection.
  EXPECT_EQ(fs::file_size(job()), truncated_size);
  EXPECT_TRUE(fs::exists(previous_generation(job())));
}

TEST_F(JobFileTest, CrashBetweenRenamesResumesFromPrevious) {
  write_job_file(job(), some_record(1));
  write_job_file(job(), some_record(2));
  fs::rename(job(), temporary_generation(job()));  // .prev moved aside, .tmp not yet in place
  const auto recovered = recover_job_file(job());
  ASSERT_TRUE(recovered);
  EXPECT_EQ(recovered->from, previous_generation(job()));
  ASSERT_EQ(recovered->problems.size(), 1u);
  EXPECT_NE(recovered->problems[0].find("missing"), std::string::npos);
  EXPECT_TRUE(fs::exists(previous_generation(job())));
  EXPECT_TRUE(fs::exists(temporary_generation(job())));
}

TEST_F(JobFileTest, WholeTemporaryIsTheLastResort) {
  write_job_file(job(), some_record(1));
  fs::copy_file(job(), temporary_generation(job()));
  std::ofstream(job(), std::ios::trunc) << "not a job";
  const auto recovered = recover_job_file(job());
  ASSERT_TRUE(recovered);
  EXPECT_EQ(recovered->from, temporary_generation(job()));
  EXPECT_EQ(recovered->problems.size(), 1u);
}

TEST_F(JobFileTest, NoReadableGenerationThrowsListingEachProblem) {
  write_job_file(job(), some_record(1));
  write_job_file(job(), some_record(2));
  truncate_to_half(job());
  truncate_to_half(previous_generation(job()));
  std::ofstream(temporary_generation(job())) << "half-written";
  const std::string message = message_of([&] { recover_job_file(job()); });
  EXPECT_NE(message.find(previous_generation(job()).string()), std::string::npos) << message;
  EXPECT_NE(message.find(temporary_generation(job()).string()), std::string::npos) << message;
  for (const fs::path& f : {job(), previous_generation(job()), temporary_generation(job())})
    EXPECT_TRUE(fs::exists(f)) << f;
}

// A run killed during its first checkpoint leaves only a partial temporary:
// there was never a generation, so the job starts afresh; the file stays.
TEST_F(JobFileTest, LoneHalfWrittenTemporaryIsNoGeneration) {
  std::ofstream(temporary_generation(job())) << "half-written";
  EXPECT_FALSE(recover_job_file(job()));
  EXPECT_TRUE(fs::exists(temporary_generation(job())));
}

TEST_F(JobFileTest, MissingFile) {
  EXPECT_FALSE(recover_job_file(job()));
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find(job().string() + ": missing"), std::string::npos) << message;
}

TEST_F(JobFileTest, GarbageBytesAreNotHdf5) {
  std::ofstream(job(), std::ios::binary) << std::string(4096, '\x5a');
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find(job().string()), std::string::npos) << message;
  EXPECT_NE(message.find("not an HDF5 file"), std::string::npos) << message;
  EXPECT_THROW(recover_job_file(job()), JobFileError);
  EXPECT_TRUE(fs::exists(job()));
}

TEST_F(JobFileTest, PlainHdf5FileIsForeign) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fcreate(job().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t size = 3;
  const double values[3] = {1, 2, 3};
  const hid_t space = H5Screate_simple(1, &size, nullptr);
  const hid_t dataset = H5Dcreate2(file, "data", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values);
  H5Dclose(dataset), H5Sclose(space), H5Fclose(file);
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find(job().string()), std::string::npos) << message;
  EXPECT_NE(message.find("not a segsweep job file"), std::string::npos) << message;
}

TEST_F(JobFileTest, OtherSchemaIsForeign) {
  JobRecord record = some_record(0);
  record.schema_version = 2;
  write_job_file(job(), record);
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find("schema version 2"), std::string::npos) << message;
}

// A 1-D dataset `name` of `type` holding `values`, in `group`.
template <class T>
void add_dataset(hid_t group, const char* name, hid_t type, const std::vector<T>& values) {
  const hsize_t size = values.size();
  const hid_t space = H5Screate_simple(1, &size, nullptr);
  const hid_t dataset = H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Dclose(dataset), H5Sclose(space);
}

// Edits an existing job file in place, as a damaged or hand-made file would be.
void edit_checkpoint(const fs::path& path, const std::function<void(hid_t)>& edit) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t group = H5Gopen2(file, "checkpoint", H5P_DEFAULT);
  edit(group);
  H5Gclose(group), H5Fclose(file);
}

TEST_F(JobFileTest, MissingArrayIsAnIncompleteCheckpoint) {
  write_job_file(job(), some_record(0));
  edit_checkpoint(job(), [](hid_t group) { H5Ldelete(group, "omega_d4_z", H5P_DEFAULT); });
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find("incomplete checkpoint"), std::string::npos) << message;
  EXPECT_NE(message.find("/checkpoint/omega_d4_z"), std::string::npos) << message;
}

// A checkpoint written before skins were saved was built with the base skin
// for all, which an empty neighbor_skin restores; one skin short is refused.
TEST_F(JobFileTest, NeighbourSkinsAreOptionalButWhole) {
  write_job_file(job(), some_record(0));
  edit_checkpoint(job(), [](hid_t group) { H5Ldelete(group, "neighbor_skin", H5P_DEFAULT); });
  const JobRecord before = read_job_file(job());
  ASSERT_TRUE(before.checkpoint);
  EXPECT_TRUE(before.checkpoint->neighbor_skin.empty());

  edit_checkpoint(job(), [](hid_t group) {
    add_dataset(group, "neighbor_skin", H5T_NATIVE_DOUBLE, std::vector<double>(4, 2.5e-4));  // of 5 particles
  });
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find("/checkpoint/neighbor_skin"), std::string::npos) << message;
  EXPECT_NE(message.find("expected 5 (one per particle)"), std::string::npos) << message;
}

TEST_F(JobFileTest, SinglePrecisionArrayIsRefused) {
  write_job_file(job(), some_record(0));
  edit_checkpoint(job(), [](hid_t group) {
    H5Ldelete(group, "position_x", H5P_DEFAULT);
    add_dataset(group, "position_x", H5T_NATIVE_FLOAT, std::vector<float>(5));
  });
  const std::string message = message_of([&] { read_job_file(job()); });
  EXPECT_NE(message.find("/checkpoint/position_x"), std::string::npos) << message;
  EXPECT_NE(message.find("another number type"), std::string::npos) << message;
}

TEST_F(JobFileTest, InconsistentStateIsNotWrittenOverAGoodGeneration) {
  write_job_file(job(), some_record(1));
  JobRecord bad = some_record(2);
  bad.checkpoint->particles.velocity.x.pop_back();
  EXPECT_THROW(write_job_file(job(), bad), std::invalid_argument);
  EXPECT_EQ(read_job_file(job()).checkpoint->step, 1);
  EXPECT_FALSE(fs::exists(previous_generation(job())));
}

TEST_F(JobFileTest, StateFileRoundTrip) {
  const SimulationState state = gear_state(true);
  const fs::path bed = dir_ / "settled.h5";
  write_state_file(bed, state, {{"grains", 4}});
  const SimulationState back = read_state_file(bed);
  EXPECT_EQ(back.particles, state.particles);
  EXPECT_EQ(back.step, state.step);
  EXPECT_EQ(back.neighbor_reference, state.neighbor_reference);
  EXPECT_EQ(back.neighbor_skin, state.neighbor_skin);
  EXPECT_EQ(back.neighbor_centre, state.neighbor_centre);
  EXPECT_EQ(read_job_file(bed).parameters, (nlohmann::json{{"grains", 4}}));

  JobRecord stateless;
  write_job_file(job(), stateless);
  const std::string message = message_of([&] { read_state_file(job()); });
  EXPECT_NE(message.find("no simulation state"), std::string::npos) << message;
}

TEST_F(JobFileTest, H5pyReadsTheSeries) {
  const char* python = "/usr/bin/python3";
  if (!fs::exists(python)) GTEST_SKIP() << python << " not installed";
  write_job_file(job(), some_record(0));
  const fs::path out = dir_ / "h5py.out";
  const std::string command = std::string(python) + " -c \"import h5py; f=h5py.File('" + job().string() +
                              "', 'r'); print(f['series/time'].shape, f['checkpoint/radius'].dtype)\" > " +
                              out.string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << std::ifstream(out).rdbuf();
  std::stringstream printed;
  printed << std::ifstream(out).rdbuf();
  EXPECT_EQ(printed.str(), "(5,) float64\n");
}

}  // namespace
}  // namespace segsweep
