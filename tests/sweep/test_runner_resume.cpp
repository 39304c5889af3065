// Interrupted sweeps end as if never interrupted: after kill -9 (once or
// repeatedly), after SIGTERM/SIGINT (which checkpoint and exit 130), and after
// a damaged job file, whose previous generation is used instead. Each resumed
// job is compared to the bit with an uninterrupted run of the same spec.

#include "RunnerSupport.h"

namespace segsweep::runner_test {
namespace {

class ResumeTest : public RunnerTest {
 protected:
  // Runs `spec` uninterrupted into its own results folder; the tree.
  ResultsTree reference(const fs::path& spec) {
    const Outcome o = run(spec, "reference");
    EXPECT_EQ(o.code, 0) << o.all();
    return ResultsTree(dir_ / "reference" / load_spec(spec).name);
  }

  void expect_equal_to_reference(const fs::path& spec, const ResultsTree& tree) {
    const ResultsTree ref = reference(spec);
    const std::vector<Job> jobs = jobs_of(spec);
    for (const Job& job : jobs) {
      const JobRecord got = read_job_file(tree.job_file(job));
      const JobRecord want = read_job_file(ref.job_file(job));
      EXPECT_TRUE(got.complete) << job.label;
      EXPECT_TRUE(want.complete) << job.label;
      EXPECT_TRUE(bitwise_equal(got, want)) << job.label;
    }
    // The same jobs were continued, none started afresh under another id.
    std::size_t folders = 0;
    for ([[maybe_unused]] const auto& entry : fs::directory_iterator(tree.root() / "jobs")) ++folders;
    EXPECT_EQ(folders, jobs.size());
  }

  std::size_t unfinished(const ResultsTree& tree, const std::vector<Job>& jobs) {
    std::size_t n = 0;
    for (const Job& job : jobs) {
      const auto r = recover_job_file(tree.job_file(job));
      n += !(r && r->record.complete);
    }
    return n;
  }

  std::unique_ptr<Child> start_run(const fs::path& spec) {
    return start({"run", spec.string(), "--results", (dir_ / "r").string()});
  }
};

// 2. -----------------------------------------------------------------------

TEST_F(ResumeTest, KilledRunResumesBitwiseEqualToAnUninterruptedRun) {
  const fs::path spec = write_spec(tiny_spec("crash", 0.2, {frequencies({20, 30}), seeds({1})}));
  const ResultsTree tree(results("r", "crash"));
  const std::vector<Job> jobs = jobs_of(spec);

  auto child = start_run(spec);
  ASSERT_TRUE(wait_for_checkpoint(*child, tree, jobs)) << "no checkpoint before the end:\n" << child->err();
  child->signal(SIGKILL);
  EXPECT_EQ(child->wait(), 128 + SIGKILL);
  ASSERT_GT(unfinished(tree, jobs), 0u) << "precondition: the kill landed before the end";

  const Outcome resumed = cli({"resume", tree.root().string()});
  ASSERT_EQ(resumed.code, 0) << resumed.all();
  // From the newest generation, or from the one before if the kill landed
  // while it was being replaced (job.h5.prev, job.h5.tmp): resumed, not
  // started afresh.
  EXPECT_TRUE(contains(resumed.err, "resumed from job.h5")) << resumed.err;
  expect_equal_to_reference(spec, tree);
  const json manifest = json::parse(read_text(tree.root() / "manifest.json"));
  for (const json& entry : manifest) EXPECT_EQ(entry.at("state"), "done") << entry.dump();
}

TEST_F(ResumeTest, JobKilledTwiceStillEndsBitwiseEqual) {
  const fs::path spec = write_spec(tiny_spec("twice", 0.2, {frequencies({30}), seeds({1})}));
  const ResultsTree tree(results("r", "twice"));
  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(jobs.size(), 1u);

  std::int64_t reached = 0;
  for (int cycle = 0; cycle < 2; ++cycle) {
    auto child = cycle == 0 ? start_run(spec) : start({"resume", tree.root().string()});
    ASSERT_TRUE(wait_for_checkpoint(*child, tree, jobs, reached))
        << "cycle " << cycle << ": no checkpoint beyond step " << reached << ":\n" << child->err();
    child->signal(SIGKILL);
    EXPECT_EQ(child->wait(), 128 + SIGKILL);
    const auto found = recover_job_file(tree.job_file(jobs[0]));
    ASSERT_TRUE(found && found->record.checkpoint);
    ASSERT_FALSE(found->record.complete) << "precondition: kill " << cycle << " landed before the end";
    EXPECT_GT(found->record.checkpoint->step, reached) << "cycle " << cycle << " made no progress";
    reached = found->record.checkpoint->step;
  }
  const Outcome resumed = cli({"resume", tree.root().string()});
  ASSERT_EQ(resumed.code, 0) << resumed.all();
  expect_equal_to_reference(spec, tree);
}

// 3. -----------------------------------------------------------------------

class StopSignalTest : public ResumeTest, public ::testing::WithParamInterface<int> {};

TEST_P(StopSignalTest, RunCheckpointsExitsWith130AndResumeCompletesBitwise) {
  const fs::path spec = write_spec(tiny_spec("stop", 0.2, {frequencies({20, 30}), seeds({1})}));
  const ResultsTree tree(results("r", "stop"));
  const std::vector<Job> jobs = jobs_of(spec);

  auto child = start_run(spec);
  const auto k = wait_for_checkpoint(*child, tree, jobs);
  ASSERT_TRUE(k) << "no checkpoint before the end:\n" << child->err();
  const std::int64_t seen = checkpoint_step(peek(tree.job_file(jobs[*k])));
  child->signal(GetParam());
  const int code = child->wait();
  ASSERT_TRUE(child->exited_normally()) << "killed by the signal instead of stopping";
  EXPECT_EQ(code, 130) << child->err();
  EXPECT_TRUE(contains(child->err(), "segsweep resume " + tree.root().string())) << child->err();

  const JobRecord stopped = read_job_file(tree.job_file(jobs[*k]));
  ASSERT_TRUE(stopped.checkpoint);
  EXPECT_GE(stopped.checkpoint->step, seen);
  EXPECT_FALSE(stopped.complete) << "precondition: the signal came before the end";
  for (const Job& job : jobs)
    EXPECT_FALSE(fs::exists(temporary_generation(tree.job_file(job)))) << "a half-written generation was left";
  const Outcome status = cli({"status", tree.root().string()});
  EXPECT_TRUE(contains(status.out, "interrupted")) << status.out;

  const Outcome resumed = cli({"resume", tree.root().string()});
  ASSERT_EQ(resumed.code, 0) << resumed.all();
  expect_equal_to_reference(spec, tree);
}

INSTANTIATE_TEST_SUITE_P(Signals, StopSignalTest, ::testing::Values(SIGTERM, SIGINT),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::string(info.param == SIGTERM ? "SIGTERM" : "SIGINT");
                         });

// What a Slurm time limit does: SIGTERM, then the task is run again.
TEST_F(ResumeTest, RunJobStopsOnSigtermAndItsRerunCompletesBitwise) {
  const fs::path spec = write_spec(tiny_spec("task", 0.2, {frequencies({20, 30}), seeds({1})}));
  const ResultsTree tree(results("r", "task"));
  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(cli({"plan", spec.string(), "--results", (dir_ / "r").string()}).code, 0);
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    auto child = start({"run-job", tree.root().string(), "--index", std::to_string(k)});
    ASSERT_TRUE(wait_for_checkpoint(*child, tree, {jobs[k]})) << child->err();
    const std::int64_t seen = checkpoint_step(peek(tree.job_file(jobs[k])));
    child->signal(SIGTERM);
    const int code = child->wait();
    ASSERT_TRUE(child->exited_normally());
    EXPECT_EQ(code, 130) << child->err();
    const JobRecord stopped = read_job_file(tree.job_file(jobs[k]));
    EXPECT_GE(checkpoint_step(stopped), seen);
    EXPECT_FALSE(stopped.complete);
    const Outcome again = cli({"run-job", tree.root().string(), "--index", std::to_string(k)});
    EXPECT_EQ(again.code, 0) << again.all();
  }
  expect_equal_to_reference(spec, tree);
}

// 4. -----------------------------------------------------------------------

// Stops a one-job run cleanly once it has two generations: job.h5 and job.h5.prev.
class DamageTest : public ResumeTest {
 protected:
  void SetUp() override {
    ResumeTest::SetUp();
    spec_ = write_spec(tiny_spec("damage", 0.2, {frequencies({30}), seeds({1})}));
    tree_.emplace(results("r", "damage"));
    job_ = jobs_of(spec_).at(0);
    file_ = tree_->job_file(job_);
    prev_ = previous_generation(file_);
    auto child = start_run(spec_);
    ASSERT_TRUE(wait_until(*child, [&] { return fs::exists(prev_) && checkpoint_step(peek(file_)) > 0; }))
        << child->err();
    child->signal(SIGTERM);
    ASSERT_EQ(child->wait(), 130) << child->err();
    const JobRecord current = read_job_file(file_), previous = read_job_file(prev_);
    ASSERT_FALSE(current.complete) << "precondition: stopped before the end";
    ASSERT_TRUE(current.checkpoint && previous.checkpoint);
    ASSERT_LT(previous.checkpoint->step, current.checkpoint->step);
    prev_step_ = previous.checkpoint->step;
  }

  static void garble(const fs::path& file) {
    const auto size = fs::file_size(file);
    std::string junk;
    while (junk.size() < size) junk += "not an HDF5 file, just garbage. ";
    junk.resize(size);
    write_text(file, junk);
  }

  fs::path spec_, file_, prev_;
  std::optional<ResultsTree> tree_;
  Job job_;
  std::int64_t prev_step_ = 0;
};

TEST_F(DamageTest, TruncatedJobFileResumesFromPreviousGenerationBitwise) {
  fs::resize_file(file_, fs::file_size(file_) / 2);
  const std::string kept = read_text(prev_);

  const Outcome status = cli({"status", tree_->root().string()});
  EXPECT_TRUE(contains(status.out, "1 interrupted, 0 failed")) << "the previous generation still serves:\n"
                                                               << status.out;
  EXPECT_EQ(read_text(prev_), kept) << "status changed job.h5.prev";

  const Outcome resumed = cli({"resume", tree_->root().string()});
  ASSERT_EQ(resumed.code, 0) << resumed.all();
  const std::string from = "resumed from job.h5.prev at t = " + std::to_string(double(prev_step_) * job_.scene.time_step);
  EXPECT_TRUE(contains(resumed.err, from)) << "expected \"" << from << "\" in:\n" << resumed.err;
  EXPECT_TRUE(contains(resumed.err, "skipped " + file_.string())) << resumed.err;
  expect_equal_to_reference(spec_, *tree_);
  EXPECT_TRUE(read_job_file(prev_).checkpoint) << "job.h5.prev is a good generation again";
}

TEST_F(DamageTest, GarbageJobFileResumesFromPreviousGenerationBitwise) {
  garble(file_);
  const Outcome resumed = cli({"resume", tree_->root().string()});
  ASSERT_EQ(resumed.code, 0) << resumed.all();
  const std::string from = "resumed from job.h5.prev at t = " + std::to_string(double(prev_step_) * job_.scene.time_step);
  EXPECT_TRUE(contains(resumed.err, from)) << "expected \"" << from << "\" in:\n" << resumed.err;
  expect_equal_to_reference(spec_, *tree_);
}

// A job begun by another version goes on, and says so: the engine's last bits
// may differ between versions, so the whole is not what either alone gives.
TEST_F(DamageTest, JobStartedByAnotherVersionSaysSoWhenResumed) {
  JobRecord record = read_job_file(file_);
  const std::string ours = record.code_version;
  record.code_version = "0.0.1";
  write_job_file(file_, record);
  const Outcome resumed = cli({"resume", tree_->root().string()});
  ASSERT_EQ(resumed.code, 0) << resumed.all();
  EXPECT_TRUE(contains(resumed.err, "started by segsweep 0.0.1, continued by " + ours)) << resumed.err;
  EXPECT_TRUE(read_job_file(file_).complete);
}

TEST_F(DamageTest, BothGenerationsGarbageIsReportedFailedAndNothingIsDeleted) {
  garble(file_);
  garble(prev_);
  const FileSnapshot current = snapshot(file_), previous = snapshot(prev_);

  const Outcome status = cli({"status", tree_->root().string()});
  EXPECT_EQ(status.code, 0) << status.all();
  EXPECT_TRUE(contains(status.out, "0 done, 0 running, 0 interrupted, 1 failed, 0 pending")) << status.out;
  EXPECT_TRUE(contains(status.out, "reason: ")) << status.out;
  EXPECT_TRUE(contains(status.out, file_.string())) << "the reason names the file:\n" << status.out;
  EXPECT_TRUE(contains(status.out, prev_.string())) << "and its previous generation:\n" << status.out;

  const Outcome resumed = cli({"resume", tree_->root().string()});
  EXPECT_EQ(resumed.code, 3) << resumed.all();
  EXPECT_TRUE(contains(resumed.err, file_.string())) << resumed.err;
  EXPECT_TRUE(snapshot(file_) == current) << "job.h5 was deleted or changed";
  EXPECT_TRUE(snapshot(prev_) == previous) << "job.h5.prev was deleted or changed";

  const Outcome again = cli({"status", tree_->root().string()});
  EXPECT_TRUE(contains(again.out, "1 failed")) << again.out;
  EXPECT_TRUE(contains(again.out, file_.string())) << again.out;
}

}  // namespace
}  // namespace segsweep::runner_test
