// The run-time guard inside a sweep: a job that leaves physics stops with a
// reason, its status says failed, and the rest of the sweep goes on.

#include <gtest/gtest.h>

#include "RunnerSupport.h"

namespace segsweep::runner_test {
namespace {

TEST_F(RunnerTest, AJobThatLeavesPhysicsFailsWithAReasonAndTheSweepGoesOn) {
  // 30 Pa grains sink into each other under their own weight far past 0.4 R:
  // accepted by the validator (soft contacts are slow, so any dt is stable),
  // stopped by the guard at the first sample.
  const json soft = {{"keys", {"modulus", "wall.modulus"}}, {"values", {{1e7, 4e7}, {30, 120}}}};
  const fs::path spec = write_spec(tiny_spec("guard", 0.03, {soft}));
  ASSERT_EQ(cli({"validate", spec.string()}).code, 0);
  const Outcome run = this->run(spec, "r");
  EXPECT_EQ(run.code, 3) << run.all();

  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(jobs.size(), 2u);
  const ResultsTree tree(results("r", "guard"));
  const Job& stiff = jobs[0].scene.grain.modulus > 1e6 ? jobs[0] : jobs[1];
  const Job& sinking = &stiff == &jobs[0] ? jobs[1] : jobs[0];
  EXPECT_EQ(tree.status(stiff).state, JobState::done);
  const JobStatus failed = tree.status(sinking);
  EXPECT_EQ(failed.state, JobState::failed);
  EXPECT_NE(failed.reason.find("overlap"), std::string::npos) << failed.reason;
  EXPECT_NE(failed.reason.find("step"), std::string::npos) << failed.reason;
  // The remedy is the material: a time step that resolves every contact is not the cause.
  EXPECT_NE(failed.reason.find("raise the grain and wall moduli"), std::string::npos) << failed.reason;

  const Outcome status = cli({"status", tree.root().string()});
  EXPECT_NE(status.all().find("1 done"), std::string::npos) << status.all();
  EXPECT_NE(status.all().find("1 failed"), std::string::npos) << status.all();
}

}  // namespace
}  // namespace segsweep::runner_test
