// The sweep runner end to end, through the `segsweep` CLI as a user runs it:
// a run finishes and records every job, a rerun reuses them, the folder is
// locked against a second run, settled beds are shared by seed, Slurm arrays
// run one job each, a changed spec adds jobs without touching old ones, and
// bad specs and status are reported clearly.

#include <set>

#include "RunnerSupport.h"

namespace segsweep::runner_test {
namespace {

std::size_t line_count(const std::string& text) { return std::size_t(std::count(text.begin(), text.end(), '\n')); }

json read_json_file(const fs::path& file) { return json::parse(read_text(file)); }

// 1. -----------------------------------------------------------------------

TEST_F(RunnerTest, RunFinishesEveryJobAndARerunReusesThemUntouched) {
  const fs::path spec = write_spec(tiny_spec("reuse", 0.05, {frequencies({20, 30}), seeds({1})}));
  const Outcome first = run(spec, "r");
  ASSERT_EQ(first.code, 0) << first.all();

  const ResultsTree tree(results("r", "reuse"));
  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(jobs.size(), 2u);
  for (const Job& job : jobs) {
    const JobRecord record = read_job_file(tree.job_file(job));
    EXPECT_TRUE(record.complete) << job.label << " has no completion mark";
    ASSERT_TRUE(record.checkpoint) << job.label;
    EXPECT_EQ(record.checkpoint->step, std::llround(job.run.shake_time / job.scene.time_step)) << job.label;
    EXPECT_EQ(record.series.size(), 51u) << job.label << ": one sample at t = 0 and one per millisecond";
    EXPECT_EQ(record.parameters, job.parameters) << job.label;
  }

  const json manifest = read_json_file(tree.root() / "manifest.json");
  ASSERT_TRUE(manifest.is_array());
  ASSERT_EQ(manifest.size(), jobs.size());
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    EXPECT_EQ(manifest[k].at("index"), k);
    EXPECT_EQ(manifest[k].at("id"), jobs[k].id);
    EXPECT_EQ(manifest[k].at("label"), jobs[k].label);
    EXPECT_EQ(manifest[k].at("state"), "done") << jobs[k].label;
    EXPECT_TRUE(fs::is_directory(tree.root() / manifest[k].at("folder").get<std::string>()));
  }
  EXPECT_TRUE(fs::exists(tree.root() / "manifest.md"));
  ASSERT_TRUE(fs::exists(tree.root() / "summary.csv"));
  ASSERT_TRUE(fs::exists(tree.root() / "summary.md"));
  EXPECT_EQ(line_count(read_text(tree.root() / "summary.csv")), 1 + jobs.size()) << "a header and one row per point";
  EXPECT_TRUE(contains(read_text(tree.root() / "summary.md"), "frequency=30_seed=1"));

  const auto before = snapshot_tree(tree.root() / "jobs");
  const Outcome again = run(spec, "r");
  EXPECT_EQ(again.code, 0) << again.all();
  EXPECT_TRUE(contains(again.err, "2 already done, 0 to run")) << again.err;
  const auto after = snapshot_tree(tree.root() / "jobs");
  for (const auto& [file, snap] : before) {
    ASSERT_TRUE(after.count(file)) << file << " disappeared";
    EXPECT_EQ(after.at(file).inode, snap.inode) << file << " was replaced";
    EXPECT_EQ(after.at(file).mtime_ns, snap.mtime_ns) << file << " was rewritten";
    EXPECT_TRUE(after.at(file).bytes == snap.bytes) << file << " changed";
  }
  EXPECT_EQ(after.size(), before.size()) << "the rerun added files to jobs/";
}

// 5. -----------------------------------------------------------------------

TEST_F(RunnerTest, SecondRunAndRunJobAreRefusedWhileARunHoldsTheFolder) {
  const fs::path spec = write_spec(tiny_spec("busy", 0.2, {frequencies({20, 30}), seeds({1})}));
  const ResultsTree tree(results("r", "busy"));
  const std::vector<Job> jobs = jobs_of(spec);
  auto first = start({"run", spec.string(), "--results", (dir_ / "r").string()});
  ASSERT_TRUE(wait_for_checkpoint(*first, tree, jobs)) << "the run ended before a checkpoint:\n" << first->err();
  // Stopped, it holds the folder and cannot finish while the others try.
  ASSERT_TRUE(first->pause());
  const auto before = snapshot_tree(tree.root() / "jobs");

  const Outcome second = run(spec, "r");
  EXPECT_NE(second.code, 0);
  EXPECT_TRUE(contains(second.err, "is in use")) << second.err;
  EXPECT_TRUE(contains(second.err, tree.root().string())) << "the message names the folder:\n" << second.err;

  const Outcome one = cli({"run-job", tree.root().string(), "--index", "1"});
  EXPECT_NE(one.code, 0);
  EXPECT_TRUE(contains(one.err, "is in use")) << one.err;

  const auto during = snapshot_tree(tree.root() / "jobs");
  EXPECT_TRUE(during == before) << "a refused command touched the job folders";

  first->resume();
  EXPECT_EQ(first->wait(), 0) << first->err();
  for (const Job& job : jobs) EXPECT_TRUE(read_job_file(tree.job_file(job)).complete) << job.label;
}

TEST_F(RunnerTest, RunIsRefusedWhileRunJobHoldsTheFolderButOtherJobsMayRunBeside) {
  const fs::path spec = write_spec(tiny_spec("array", 0.2, {frequencies({20, 30}), seeds({1})}));
  const ResultsTree tree(results("r", "array"));
  const std::vector<Job> jobs = jobs_of(spec);
  const Outcome plan = cli({"plan", spec.string(), "--results", (dir_ / "r").string()});
  ASSERT_EQ(plan.code, 0) << plan.all();

  auto task0 = start({"run-job", tree.root().string(), "--index", "0", "--threads", "1"});
  ASSERT_TRUE(wait_for_checkpoint(*task0, tree, {jobs[0]})) << task0->err();
  ASSERT_TRUE(task0->pause());

  const Outcome whole = run(spec, "r");
  EXPECT_NE(whole.code, 0);
  EXPECT_TRUE(contains(whole.err, "is in use")) << whole.err;

  const Outcome same = cli({"run-job", tree.root().string(), "--index", "0"});
  EXPECT_NE(same.code, 0) << "two processes on one job";
  EXPECT_TRUE(contains(same.err, "another segsweep process is running this job")) << same.err;

  // Array tasks share the folder: another job runs meanwhile.
  const Outcome other = cli({"run-job", tree.root().string(), "--index", "1", "--threads", "1"});
  EXPECT_EQ(other.code, 0) << other.all();
  EXPECT_TRUE(read_job_file(tree.job_file(jobs[1])).complete);

  task0->resume();
  EXPECT_EQ(task0->wait(), 0) << task0->err();
  EXPECT_TRUE(read_job_file(tree.job_file(jobs[0])).complete);
}

// The realistic accident: another version of the spec, same name, started
// while the first still runs. Refused, it must leave the folder as it was, or
// a later `resume` of the folder would continue the spec that never ran.
TEST_F(RunnerTest, RefusedRunOfAnotherSpecVersionLeavesTheFolderAsItWas) {
  const fs::path running = write_spec(tiny_spec("guarded", 0.2, {frequencies({20, 30}), seeds({1})}), "v1.json");
  const fs::path other = write_spec(tiny_spec("guarded", 0.2, {frequencies({40}), seeds({1})}), "v2.json");
  const ResultsTree tree(results("r", "guarded"));
  const std::vector<Job> jobs = jobs_of(running);
  auto first = start({"run", running.string(), "--results", (dir_ / "r").string()});
  ASSERT_TRUE(wait_for_checkpoint(*first, tree, jobs)) << first->err();
  ASSERT_TRUE(first->pause());
  const std::string spec_before = read_text(tree.spec_file());
  const auto before = snapshot_tree(tree.root());

  const Outcome refused = run(other, "r");
  EXPECT_NE(refused.code, 0);
  EXPECT_TRUE(contains(refused.err, "is in use")) << refused.err;
  EXPECT_EQ(read_text(tree.spec_file()), spec_before) << "the refused run replaced spec.json";
  EXPECT_FALSE(fs::exists(tree.job_dir(jobs_of(other).at(0)))) << "the refused run added its job folder";
  const auto after = snapshot_tree(tree.root());
  for (const auto& [file, snap] : after)
    EXPECT_TRUE(before.count(file) && before.at(file) == snap) << file << " was added or changed by the refused run";

  first->resume();
  EXPECT_EQ(first->wait(), 0) << first->err();
  // What the folder now says it holds is what ran.
  const Outcome status = cli({"status", tree.root().string()});
  EXPECT_TRUE(contains(status.out, "2 done, 0 running, 0 interrupted, 0 failed, 0 pending")) << status.out;
}

// A run's exit code 0 means every job is finished: scripts and Slurm
// dependencies rely on it. While a run starts a job, `segsweep status` (and
// `plan`, through the manifest) probe that job's lock by taking it for a
// moment; here the test holds it the way such a probe does.
TEST_F(RunnerTest, RunNeverReportsSuccessWithAJobLeftUndone) {
  const fs::path spec = write_spec(tiny_spec("probed", 0.05, {frequencies({20, 30}), seeds({1})}));
  const ResultsTree tree(results("r", "probed"));
  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(cli({"plan", spec.string(), "--results", (dir_ / "r").string()}).code, 0);
  auto probe = std::make_unique<FileLock>(tree.job_lock(jobs[0]), FileLock::Mode::exclusive, false);
  ASSERT_TRUE(probe->locked());
  auto child = start({"run", spec.string(), "--results", (dir_ / "r").string()});
  // Let go once the other job is done, so a run that waits for the lock can finish.
  ASSERT_TRUE(wait_until(*child, [&] {
    const auto r = peek(tree.job_file(jobs[1]));
    return r && r->complete;
  })) << child->err();
  probe.reset();
  const int code = child->wait();
  const auto job0 = recover_job_file(tree.job_file(jobs[0]));
  const bool done = job0 && job0->record.complete;
  EXPECT_TRUE(code != 0 || done) << "exit code 0, yet " << jobs[0].label << " was not run:\n" << child->err();
}

// 6. -----------------------------------------------------------------------

std::vector<std::string> settle_files(const fs::path& root) {
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(root / "settle"))
    if (entry.path().extension() != ".lock") out.push_back(entry.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST_F(RunnerTest, OneSeedSettlesOneBedForAllItsFrequencies) {
  const fs::path spec = write_spec(tiny_spec("oneseed", 0.05, {frequencies({20, 30, 40}), seeds({1})}));
  const Outcome o = run(spec, "r");
  ASSERT_EQ(o.code, 0) << o.all();
  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(jobs.size(), 3u);
  const std::vector<std::string> files = settle_files(results("r", "oneseed"));
  ASSERT_EQ(files.size(), 1u) << ::testing::PrintToString(files);
  EXPECT_EQ(files[0], jobs[0].settle_id + ".h5");
}

TEST_F(RunnerTest, EachSeedSettlesOneBedAndItsJobsStartFromIt) {
  const fs::path spec = write_spec(tiny_spec("twoseeds", 0.05, {frequencies({20, 30, 40}), seeds({1, 2})}));
  const Outcome o = run(spec, "r");
  ASSERT_EQ(o.code, 0) << o.all();
  const ResultsTree tree(results("r", "twoseeds"));
  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(jobs.size(), 6u);
  std::set<std::string> expected;
  for (const Job& job : jobs) expected.insert(job.settle_id + ".h5");
  const std::vector<std::string> files = settle_files(tree.root());
  EXPECT_EQ(files.size(), 2u) << ::testing::PrintToString(files);
  EXPECT_EQ(std::set<std::string>(files.begin(), files.end()), expected);

  // The first sample is taken at shaking time 0 on the settled bed itself.
  std::map<int, std::vector<Observation>> first_by_seed;
  for (const Job& job : jobs) {
    const JobRecord record = read_job_file(tree.job_file(job));
    ASSERT_FALSE(record.series.empty());
    EXPECT_EQ(record.series[0].time, 0.0);
    first_by_seed[int(job.scene.bed.seed)].push_back(record.series[0]);
  }
  ASSERT_EQ(first_by_seed.size(), 2u);
  for (const auto& [seed, firsts] : first_by_seed) {
    ASSERT_EQ(firsts.size(), 3u);
    for (std::size_t k = 1; k < firsts.size(); ++k) {
      EXPECT_TRUE(same_bits(firsts[k].z_big, firsts[0].z_big)) << "seed " << seed << ", frequency #" << k;
      EXPECT_TRUE(same_bits(firsts[k].z_ave, firsts[0].z_ave)) << "seed " << seed << ", frequency #" << k;
      EXPECT_TRUE(same_bits(firsts[k].z_top, firsts[0].z_top)) << "seed " << seed << ", frequency #" << k;
    }
  }
  EXPECT_FALSE(same_bits(first_by_seed[1][0].z_ave, first_by_seed[2][0].z_ave))
      << "two seeds settled to the same bed";
}

// 7. -----------------------------------------------------------------------

TEST_F(RunnerTest, SlurmPlanWritesAnArrayAndRunJobRunsExactlyTheIndexedJob) {
  const fs::path spec = write_spec(tiny_spec("slurm", 0.05, {frequencies({20, 30, 40}), seeds({1})}));
  const ResultsTree tree(results("r", "slurm"));
  const std::vector<Job> jobs = jobs_of(spec);
  ASSERT_EQ(jobs.size(), 3u);

  const Outcome plan = cli({"plan", spec.string(), "--results", (dir_ / "r").string(), "--slurm", "--threads", "1"});
  ASSERT_EQ(plan.code, 0) << plan.all();
  for (std::size_t k = 0; k < jobs.size(); ++k)
    EXPECT_TRUE(contains(plan.out, jobs[k].id)) << "plan lists job " << k << ":\n" << plan.out;
  const fs::path script = tree.root() / "slurm.sbatch";
  ASSERT_TRUE(fs::exists(script));
  const std::string text = read_text(script);
  EXPECT_TRUE(contains(text, "#SBATCH --array=0-2\n")) << text;
  EXPECT_TRUE(contains(text, " run-job " + fs::absolute(tree.root()).string())) << text;
  EXPECT_TRUE(contains(text, "--index \"$SLURM_ARRAY_TASK_ID\"")) << text;
  EXPECT_TRUE(contains(text, fs::canonical(SEGSWEEP_BINARY).string())) << "the script runs this binary:\n" << text;
  EXPECT_NE(fs::status(script).permissions() & fs::perms::owner_exec, fs::perms::none);

  const Outcome one = cli({"run-job", tree.root().string(), "--index", "1", "--threads", "1"});
  ASSERT_EQ(one.code, 0) << one.all();
  EXPECT_TRUE(read_job_file(tree.job_file(jobs[1])).complete);
  for (std::size_t k : {0u, 2u}) {
    EXPECT_FALSE(fs::exists(tree.job_file(jobs[k]))) << "job " << k << " ran too";
    const auto r = recover_job_file(tree.job_file(jobs[k]));
    EXPECT_FALSE(r.has_value());
  }

  const Outcome out_of_range = cli({"run-job", tree.root().string(), "--index", "3"});
  EXPECT_NE(out_of_range.code, 0);
  EXPECT_TRUE(contains(out_of_range.err, "--index 3 is out of range")) << out_of_range.err;
  EXPECT_TRUE(contains(out_of_range.err, "0..2")) << out_of_range.err;
  for (std::size_t k : {0u, 2u}) EXPECT_FALSE(fs::exists(tree.job_file(jobs[k])));

  // The script itself, as one array task runs it.
  const std::string command = "SLURM_ARRAY_TASK_ID=2 bash " + script.string() + " > " +
                              (dir_ / "task2.log").string() + " 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << read_text(dir_ / "task2.log");
  EXPECT_TRUE(read_job_file(tree.job_file(jobs[2])).complete);
  EXPECT_FALSE(fs::exists(tree.job_file(jobs[0])));
}

// 8. -----------------------------------------------------------------------

TEST_F(RunnerTest, ChangedSpecUnderTheSameNameAddsJobsAndKeepsTheOldOnes) {
  const fs::path first_spec = write_spec(tiny_spec("evolving", 0.05, {frequencies({20, 30}), seeds({1})}), "v1.json");
  const fs::path second_spec = write_spec(tiny_spec("evolving", 0.05, {frequencies({30, 40}), seeds({1})}), "v2.json");
  const ResultsTree tree(results("r", "evolving"));
  const Outcome first = run(first_spec, "r");
  ASSERT_EQ(first.code, 0) << first.all();
  const auto before = snapshot_tree(tree.root() / "jobs");
  ASSERT_FALSE(before.empty());

  const Outcome second = run(second_spec, "r");
  ASSERT_EQ(second.code, 0) << second.all();
  EXPECT_TRUE(contains(second.err, "1 already done, 1 to run")) << "frequency 30 is shared:\n" << second.err;

  const auto after = snapshot_tree(tree.root() / "jobs");
  for (const auto& [file, snap] : before) {
    ASSERT_TRUE(after.count(file)) << file << " of the first spec disappeared";
    EXPECT_TRUE(after.at(file) == snap) << file << " of the first spec was rewritten";
  }
  for (const Job& job : jobs_of(first_spec)) EXPECT_TRUE(read_job_file(tree.job_file(job)).complete) << job.label;
  for (const Job& job : jobs_of(second_spec)) EXPECT_TRUE(read_job_file(tree.job_file(job)).complete) << job.label;

  std::set<std::vector<double>> grids;
  for (const auto& entry : fs::directory_iterator(tree.root() / "specs"))
    grids.insert(read_json_file(entry.path()).at("grid").at(0).at("values").get<std::vector<double>>());
  EXPECT_EQ(grids, (std::set<std::vector<double>>{{20, 30}, {30, 40}})) << "specs/ keeps both versions";
  EXPECT_EQ(read_json_file(tree.spec_file()).at("grid").at(0).at("values").get<std::vector<double>>(),
            (std::vector<double>{30, 40}));
}

// A spec that gains a seed axis keeps its finished job: the job is its id (the
// same resolved parameters), whatever label its folder was made under.
TEST_F(RunnerTest, AddingASeedAxisReusesTheFinishedJob) {
  const fs::path one_seed = write_spec(tiny_spec("seeded", 0.05, {frequencies({30})}), "v1.json");
  const fs::path two_seeds = write_spec(tiny_spec("seeded", 0.05, {frequencies({30}), seeds({1, 2})}), "v2.json");
  const ResultsTree tree(results("r", "seeded"));
  ASSERT_EQ(run(one_seed, "r").code, 0);
  const Job first = jobs_of(one_seed).at(0);
  const fs::path folder = tree.job_dir(first);
  const auto before = snapshot_tree(folder);

  const Outcome second = run(two_seeds, "r");
  ASSERT_EQ(second.code, 0) << second.all();
  EXPECT_TRUE(contains(second.err, "1 already done, 1 to run")) << second.err;
  const std::vector<Job> jobs = jobs_of(two_seeds);
  ASSERT_EQ(jobs.size(), 2u);
  const Job& same = jobs[0].id == first.id ? jobs[0] : jobs[1];
  ASSERT_EQ(same.id, first.id) << "seed 1 is the default seed: the same resolved parameters";
  EXPECT_NE(same.label, first.label);
  EXPECT_EQ(tree.job_dir(same), folder);
  EXPECT_TRUE(snapshot_tree(folder) == before) << "the finished job was rewritten";
  EXPECT_EQ(std::distance(fs::directory_iterator(tree.root() / "jobs"), fs::directory_iterator{}), 2);
}

// 9. -----------------------------------------------------------------------

TEST_F(RunnerTest, ValidateNamesTheJsonPathOfAnUnknownKey) {
  json broken = tiny_spec("broken", 0.05, {frequencies({20})});
  broken["scene"]["vibraton"] = broken["scene"]["vibration"];
  broken["scene"].erase("vibration");
  const fs::path spec = write_spec(broken);
  const Outcome o = cli({"validate", spec.string()});
  EXPECT_EQ(o.code, 2) << o.all();
  EXPECT_TRUE(contains(o.all(), "/scene/vibraton")) << o.all();
  EXPECT_TRUE(contains(o.all(), "did you mean")) << o.all();
  EXPECT_TRUE(contains(o.all(), "/scene/vibration")) << o.all();

  const Outcome r = run(spec, "r");
  EXPECT_EQ(r.code, 2) << r.all();
  EXPECT_TRUE(contains(r.all(), "/scene/vibraton")) << r.all();
  EXPECT_FALSE(fs::exists(dir_ / "r")) << "an invalid spec made a results folder";

  const Outcome good = cli({"validate", write_spec(tiny_spec("fine", 0.05, {frequencies({20, 30})})).string()});
  EXPECT_EQ(good.code, 0) << good.all();
  EXPECT_TRUE(contains(good.out, "valid; 2 jobs, 1 settled bed(s)")) << good.out;
}

// 10. ----------------------------------------------------------------------

TEST_F(RunnerTest, StatusCountsEveryJobDoneAfterACompleteRun) {
  const fs::path spec = write_spec(tiny_spec("status", 0.05, {frequencies({20, 30, 40}), seeds({1})}));
  const ResultsTree tree(results("r", "status"));
  const Outcome planned = cli({"plan", spec.string(), "--results", (dir_ / "r").string()});
  ASSERT_EQ(planned.code, 0) << planned.all();
  const Outcome pending = cli({"status", tree.root().string()});
  EXPECT_EQ(pending.code, 0) << pending.all();
  EXPECT_TRUE(contains(pending.out, "0 done, 0 running, 0 interrupted, 0 failed, 3 pending")) << pending.out;

  const Outcome o = run(spec, "r");
  ASSERT_EQ(o.code, 0) << o.all();
  const Outcome status = cli({"status", tree.root().string()});
  EXPECT_EQ(status.code, 0) << status.all();
  EXPECT_TRUE(contains(status.out, "3 done, 0 running, 0 interrupted, 0 failed, 0 pending")) << status.out;
  for (const Job& job : jobs_of(spec)) EXPECT_TRUE(contains(status.out, job.label)) << status.out;
}

}  // namespace
}  // namespace segsweep::runner_test
