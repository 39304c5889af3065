// The sweep spec: scene json, grid expansion, job identity and validation.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>

#include "SceneJson.h"
#include "Spec.h"
#include "Stability.h"

namespace segsweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class SpecTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("segsweep_spec_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& text, const std::string& name = "spec.json") {
    const fs::path file = dir_ / name;
    std::ofstream(file) << text;
    return file;
  }
  SweepSpec load(const json& spec) { return load_spec(write(spec.dump(2))); }
  std::vector<Job> jobs(const json& spec) { return expand(load(spec)); }

  // Every problem the spec has, or none.
  std::vector<std::string> problems(const json& spec) {
    try {
      load(spec);
    } catch (const SpecError& e) {
      return e.problems();
    }
    return {};
  }

  // One problem names every part: the JSON path and what would be valid.
  void expect_problem(const json& spec, const std::vector<std::string>& parts) {
    const std::vector<std::string> found = problems(spec);
    const bool named = std::any_of(found.begin(), found.end(), [&](const std::string& problem) {
      return std::all_of(parts.begin(), parts.end(),
                         [&](const std::string& part) { return problem.find(part) != std::string::npos; });
    });
    std::string listed;
    for (const std::string& problem : found) listed += "\n  " + problem;
    EXPECT_TRUE(named) << "expected a problem naming all of: " << json(parts).dump() << "\ngot:" << listed;
  }

  fs::path dir_;
};

json demo() {
  return {{"name", "demo"},
          {"scene", {{"bed", {{"grain_count", 200}}}}},
          {"grid", {{{"key", "frequency"}, {"values", {10, 20, 30}}}}}};
}

json with_scene(const json& scene) { return {{"name", "demo"}, {"scene", scene}}; }

json with_grid(const json& grid) { return {{"name", "demo"}, {"grid", grid}}; }

std::vector<std::string> ids(const std::vector<Job>& jobs) {
  std::vector<std::string> out;
  for (const Job& job : jobs) out.push_back(job.id);
  return out;
}

// ---- expansion ----

TEST_F(SpecTest, JobCountIsTheProductOfAxisLengthsWithLinkedAxesCountingOnce) {
  const std::vector<Job> expanded = jobs(with_grid({
      {{"key", "frequency"}, {"values", {10, 20, 30}}},
      {{"key", "seed"}, {"range", {{"start", 1}, {"stop", 4}, {"step", 1}}}},
      {{"keys", {"gamma_n", "gamma_s"}}, {"values", {{2500, 1000}, {600, 250}}}},
  }));
  EXPECT_EQ(expanded.size(), 3u * 4u * 2u);
  const std::vector<std::string> all = ids(expanded);
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()).size(), expanded.size());
}

TEST_F(SpecTest, LinkedKeysAreSetTogether) {
  const std::vector<Job> expanded =
      jobs(with_grid({{{"keys", {"gamma_n", "gamma_s"}}, {"values", {{2500, 1000}, {600, 250}}}}}));
  ASSERT_EQ(expanded.size(), 2u);
  EXPECT_EQ(expanded[1].scene.grain.gamma_n, 600);
  EXPECT_EQ(expanded[1].scene.grain.gamma_s, 250);
  EXPECT_EQ(expanded[1].label, "gamma_n=600_gamma_s=250");
}

TEST_F(SpecTest, FirstAxisVariesSlowest) {
  const std::vector<Job> expanded =
      jobs(with_grid({{{"key", "frequency"}, {"values", {10, 30}}}, {{"key", "seed"}, {"values", {1, 2}}}}));
  std::vector<std::string> labels;
  for (const Job& job : expanded) labels.push_back(job.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"frequency=10_seed=1", "frequency=10_seed=2", "frequency=30_seed=1",
                                              "frequency=30_seed=2"}));
}

TEST_F(SpecTest, RangeIncludesStopDespiteRoundingError) {
  // (0.3 − 0.1)/0.1 is 1.9999999999999998 in floating point.
  const std::vector<Job> fine = jobs(
      with_grid({{{"key", "amplitude"}, {"range", {{"start", 0.1e-2}, {"stop", 0.3e-2}, {"step", 0.1e-2}}}}}));
  ASSERT_EQ(fine.size(), 3u);
  EXPECT_EQ(fine[1].scene.vibration.amplitude, 0.2e-2);
  EXPECT_EQ(fine[2].scene.vibration.amplitude, 0.3e-2);
  const std::vector<Job> coarse =
      jobs(with_grid({{{"key", "frequency"}, {"range", {{"start", 10}, {"stop", 60}, {"step", 10}}}}}));
  ASSERT_EQ(coarse.size(), 6u);
  EXPECT_EQ(coarse.back().scene.vibration.frequency, 60);
  const std::vector<Job> seeds =
      jobs(with_grid({{{"key", "seed"}, {"range", {{"start", 3}, {"stop", 5}, {"step", 1}}}}}));
  ASSERT_EQ(seeds.size(), 3u);
  EXPECT_EQ(seeds[2].scene.bed.seed, 5u);
}

TEST_F(SpecTest, GammaAxisDerivesTheFrequency) {
  json spec = with_grid({{{"key", "Gamma"}, {"values", {2, 4, 8}}, {"derive", "frequency"}}});
  spec["scene"] = {{"vibration", {{"amplitude", 1e-3}}}, {"gravity", 9.81}};
  const std::vector<Job> expanded = jobs(spec);
  ASSERT_EQ(expanded.size(), 3u);
  const double gammas[] = {2, 4, 8};
  for (std::size_t i = 0; i < 3; ++i) {
    const Vibration& v = expanded[i].scene.vibration;
    const double gamma = 4 * std::numbers::pi * std::numbers::pi * v.frequency * v.frequency * v.amplitude / 9.81;
    EXPECT_NEAR(gamma, gammas[i], 1e-12 * gammas[i]);
    EXPECT_NEAR(expanded[i].gamma, gammas[i], 1e-12 * gammas[i]);
    EXPECT_EQ(v.amplitude, 1e-3);
  }
  EXPECT_EQ(expanded[0].label.rfind("Gamma=2_frequency=", 0), 0u) << expanded[0].label;
}

TEST_F(SpecTest, GammaAxisDerivesTheAmplitudeFromAnotherAxisFrequency) {
  const std::vector<Job> expanded = jobs(with_grid({{{"key", "Gamma"}, {"values", {3}}, {"derive", "amplitude"}},
                                                    {{"key", "frequency"}, {"values", {20, 40}}}}));
  ASSERT_EQ(expanded.size(), 2u);
  for (const Job& job : expanded) {
    const Vibration& v = job.scene.vibration;
    EXPECT_NEAR(4 * std::numbers::pi * std::numbers::pi * v.frequency * v.frequency * v.amplitude / 10, 3, 3e-12);
  }
  EXPECT_EQ(expanded[1].scene.vibration.frequency, 40);
  EXPECT_NEAR(expanded[0].scene.vibration.amplitude, 4 * expanded[1].scene.vibration.amplitude, 1e-15);
}

TEST_F(SpecTest, DottedPathsReachAnyField) {
  const std::vector<Job> expanded = jobs(with_grid({{{"key", "wall.gamma_n"}, {"values", {5000}}},
                                                    {{"key", "bed.intruders.0.density"}, {"values", {4000}}},
                                                    {{"key", "container"}, {"values", {"periodic_box"}}}}));
  ASSERT_EQ(expanded.size(), 1u);
  EXPECT_EQ(expanded[0].scene.wall.gamma_n, 5000);
  EXPECT_EQ(expanded[0].scene.bed.intruders[0].density, 4000);
  EXPECT_EQ(expanded[0].scene.container.kind, ContainerKind::periodic_box);
  EXPECT_EQ(expanded[0].label, "wall.gamma_n=5000_bed.intruders.0.density=4000_container=periodic_box");
}

TEST_F(SpecTest, ParametersAreFullyResolved) {
  json spec = demo();
  spec["run"] = {{"shake_time", 2.0}};
  const Job job = jobs(spec).front();
  EXPECT_EQ(job.parameters.at("scene"), to_json(job.scene));
  EXPECT_EQ(job.parameters.at("scene").at("vibration").at("amplitude"), 2e-3);  // default kept beside the set key
  EXPECT_EQ(job.parameters.at("scene").at("bed").at("grain_count"), 200);
  EXPECT_EQ(job.parameters.at("run").at("shake_time"), 2.0);
  EXPECT_EQ(job.parameters.at("run").at("checkpoint_interval"), 0.5);
  EXPECT_EQ(job.parameters.at("analysis").at("whale_min_rank"), 0.3);
  EXPECT_EQ(job.run.shake_time, 2.0);
  EXPECT_EQ(job.analysis.window, 1.0 / 3.0);
}

TEST_F(SpecTest, NoGridIsOneJobLabelledByTheSpecName) {
  const std::vector<Job> expanded = jobs({{"name", "single"}});
  ASSERT_EQ(expanded.size(), 1u);
  EXPECT_EQ(expanded[0].label, "single");
}

// ---- identity ----

TEST_F(SpecTest, IdsAreSixteenHexDigitsAndStable) {
  const std::vector<std::string> first = ids(jobs(demo())), second = ids(jobs(demo()));
  EXPECT_EQ(first, second);
  for (const std::string& id : first) {
    EXPECT_EQ(id.size(), 16u);
    EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos);
  }
}

TEST_F(SpecTest, IdsIgnoreKeyOrderInTheFile) {
  const fs::path one = write(R"({"name": "demo", "scene": {"bed": {"grain_count": 200, "seed": 4}, "gravity": 10},
                                 "grid": [{"key": "frequency", "values": [10, 20]}]})",
                             "one.json");
  const fs::path two = write(R"({"grid": [{"values": [10, 20], "key": "frequency"}],
                                 "scene": {"gravity": 10.0, "bed": {"seed": 4, "grain_count": 200}}, "name": "demo"})",
                             "two.json");
  EXPECT_EQ(ids(expand(load_spec(one))), ids(expand(load_spec(two))));
}

TEST_F(SpecTest, ChangingOneValueChangesTheId) {
  json changed = demo();
  changed["scene"]["wall"] = {{"friction", 0.3}};
  const std::vector<std::string> before = ids(jobs(demo())), after = ids(jobs(changed));
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_NE(before[i], after[i]);
}

TEST_F(SpecTest, IdsDoNotDependOnAxisOrder) {
  const json frequency = {{"key", "frequency"}, {"values", {10, 20}}},
             seed = {{"key", "seed"}, {"values", {1, 2, 3}}};
  std::vector<std::string> forward = ids(jobs(with_grid({frequency, seed}))),
                           backward = ids(jobs(with_grid({seed, frequency})));
  EXPECT_NE(forward, backward);  // another order of jobs...
  std::sort(forward.begin(), forward.end());
  std::sort(backward.begin(), backward.end());
  EXPECT_EQ(forward, backward);  // ...but the same jobs
}

TEST_F(SpecTest, SettledBedIsSharedAcrossFrequenciesButNotSeeds) {
  const std::vector<Job> expanded =
      jobs(with_grid({{{"key", "seed"}, {"values", {1, 2}}}, {{"key", "frequency"}, {"values", {10, 20, 30}}}}));
  ASSERT_EQ(expanded.size(), 6u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(expanded[i].settle_id, expanded[0].settle_id);
    EXPECT_EQ(expanded[3 + i].settle_id, expanded[3].settle_id);
  }
  EXPECT_NE(expanded[0].id, expanded[1].id);  // the jobs themselves differ
  EXPECT_NE(expanded[0].settle_id, expanded[3].settle_id);
}

// ---- scene json ----

Scene unusual_scene() {
  Scene s;
  s.grain = {2e6, 600, 250, 0.3};
  s.wall = {3e7, 9000, 3500, 0.1};
  s.container = {ContainerKind::periodic_box, 0.012, 0.02, 8e-4};
  s.vibration = {1e-3, 20};
  s.bed.grain_count = 500;
  s.bed.radius_min = 6e-4;
  s.bed.radius_max = 9e-4;
  s.bed.density = 2500;
  s.bed.intruders = {{2e-3, 3000}, {1.5e-3, 1000}};
  s.bed.seed = 0xfedcba9876543210ull;  // beyond int64: seeds use all 64 bits
  s.bed.settle_time = 0.7;
  s.bed.settle_kinetic_energy = 2e-12;
  s.switches = {false, false, false, false, false};
  s.gravity = 9.81;
  s.clamp_attractive_normal = true;
  s.integrator = IntegratorKind::verlet;
  s.gear_corrector = GearPositionCorrector::position_forces;
  s.time_step = 2e-6;
  s.skin = 3e-4;
  return s;
}

// Every leaf of one json differs from the other's.
void expect_every_leaf_differs(const json& a, const json& b, const std::string& path) {
  if (a.is_object()) {
    for (const auto& [key, item] : b.items()) {
      ASSERT_TRUE(a.contains(key)) << path << "/" << key;
      expect_every_leaf_differs(a.at(key), item, path + "/" + key);
    }
  } else if (a.is_array() && a.size() == b.size()) {
    for (std::size_t i = 0; i < a.size(); ++i)
      expect_every_leaf_differs(a[i], b[i], path + "/" + std::to_string(i));
  } else {
    EXPECT_NE(a, b) << path << " is still the default: the round trip would not test it";
  }
}

TEST_F(SpecTest, SceneRoundTripsThroughJsonInEveryField) {
  const Scene s = unusual_scene();
  const json written = to_json(s);
  expect_every_leaf_differs(written, to_json(Scene{}), "");
  const Scene r = scene_from_json(json::parse(written.dump()), "/scene");
  EXPECT_EQ(to_json(r), written);
  EXPECT_EQ(r.grain.modulus, 2e6);
  EXPECT_EQ(r.wall.friction, 0.1);
  EXPECT_EQ(r.container.kind, ContainerKind::periodic_box);
  EXPECT_EQ(r.container.wall_radius, 8e-4);
  EXPECT_EQ(r.bed.intruders.size(), 2u);
  EXPECT_EQ(r.bed.intruders[1].density, 1000);
  EXPECT_EQ(r.bed.seed, 0xfedcba9876543210ull);
  EXPECT_FALSE(r.switches.wall_friction);
  EXPECT_TRUE(r.clamp_attractive_normal);
  EXPECT_EQ(r.integrator, IntegratorKind::verlet);
  EXPECT_EQ(r.gear_corrector, GearPositionCorrector::position_forces);
  EXPECT_EQ(r.skin, 3e-4);
}

TEST_F(SpecTest, MissingSceneKeysTakeThePaperDefaults) {
  const Scene r = scene_from_json(
      {{"vibration", {{"frequency", 40}}}, {"bed", {{"intruders", {{{"radius", 1e-3}}}}}}}, "/scene");
  EXPECT_EQ(r.vibration.frequency, 40);
  EXPECT_EQ(r.vibration.amplitude, 2e-3);
  ASSERT_EQ(r.bed.intruders.size(), 1u);
  EXPECT_EQ(r.bed.intruders[0].radius, 1e-3);
  EXPECT_EQ(r.bed.intruders[0].density, 2000);
  EXPECT_EQ(to_json(scene_from_json(json::object(), "/scene")), to_json(Scene{}));
}

// ---- files ----

TEST_F(SpecTest, MissingFileIsNamed) {
  try {
    load_spec(dir_ / "absent.json");
    FAIL() << "no error";
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.json"), std::string::npos) << e.what();
  }
}

TEST_F(SpecTest, MalformedJsonNamesFileLineAndColumn) {
  const fs::path file = write("{\"name\": \"demo\",\n  \"grid\": [}\n");
  try {
    load_spec(file);
    FAIL() << "no error";
  } catch (const SpecError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file.string()), std::string::npos) << what;
    EXPECT_NE(what.find("line 2"), std::string::npos) << what;
    EXPECT_NE(what.find("column"), std::string::npos) << what;
  }
}

TEST_F(SpecTest, CommentsAreAllowed) {
  const fs::path file =
      write("{\"name\": \"demo\", // required\n \"grid\": [{\"key\": \"seed\", \"values\": [1, 2]}]}");
  EXPECT_EQ(expand(load_spec(file)).size(), 2u);
}

// ---- validation: shape ----

TEST_F(SpecTest, UnknownKeySuggestsTheNearest) {
  expect_problem(with_scene({{"vibraton", {{"frequency", 20}}}}),
                 {"unknown key /scene/vibraton — did you mean /scene/vibration?"});
  expect_problem(with_scene({{"bed", {{"radius_mni", 1e-3}}}}),
                 {"/scene/bed/radius_mni", "/scene/bed/radius_min?"});
  expect_problem({{"name", "demo"}, {"grd", json::array()}}, {"unknown key /grd", "did you mean /grid?"});
  expect_problem({{"name", "demo"}, {"run", {{"shaketime", 1}}}}, {"/run/shaketime", "/run/shake_time?"});
  expect_problem(with_grid({{{"key", "seed"}, {"value", {1}}}}), {"/grid/0/value", "/grid/0/values?"});
  expect_problem(with_scene({{"zzzzzz", 1}}), {"/scene/zzzzzz", "valid keys there: bed, clamp_attractive_normal"});
}

TEST_F(SpecTest, WrongTypeIsNamed) {
  expect_problem(with_scene({{"bed", {{"radius_min", "0.5 mm"}}}}),
                 {"/scene/bed/radius_min", "expected a number"});
  expect_problem(with_scene({{"bed", {{"grain_count", 10.5}}}}),
                 {"/scene/bed/grain_count", "expected an integer"});
  expect_problem(with_scene({{"bed", {{"seed", -1}}}}), {"/scene/bed/seed", "non-negative integer"});
  expect_problem(with_scene({{"effects", {{"rotation", 1}}}}), {"/scene/effects/rotation", "true or false"});
  expect_problem(with_scene({{"grain", 3}}), {"/scene/grain", "expected an object"});
  expect_problem(with_grid({{{"key", "frequency"}, {"values", {10, "fast"}}}}),
                 {"/grid/0/values/1", "expected a number"});
}

TEST_F(SpecTest, IntegersMayBeWrittenInExponentForm) {
  EXPECT_EQ(jobs(with_scene({{"bed", {{"grain_count", 3e2}}}})).front().scene.bed.grain_count, 300);
}

TEST_F(SpecTest, EnumValuesListTheAllowedSet) {
  expect_problem(with_scene({{"container", {{"kind", "box"}}}}),
                 {"/scene/container/kind", "one of \"cylinder\", \"periodic_box\", \"open\""});
  expect_problem(with_scene({{"gear_corrector", "c0"}}), {"/scene/gear_corrector", "\"velocity_forces\""});
  expect_problem(with_grid({{{"key", "integrator"}, {"values", {"gear", "rk4"}}}}),
                 {"/grid/0/values/1", "one of \"gear\", \"verlet\""});
}

TEST_F(SpecTest, MissingNameIsReported) {
  expect_problem({{"grid", json::array()}}, {"missing /name", "letters, digits"});
  expect_problem({{"name", "my demo"}}, {"/name", "letters, digits"});
  expect_problem({{"name", ".."}}, {"/name"});
}

TEST_F(SpecTest, AxisNeedsKeyAndValues) {
  expect_problem(with_grid({{{"values", {1, 2}}}}), {"missing /grid/0/key", "\"frequency\""});
  expect_problem(with_grid({{{"key", "seed"}}}), {"missing /grid/0/values", "range"});
  expect_problem(with_grid({{{"key", "seed"}, {"values", json::array()}}}), {"/grid/0/values", "non-empty array"});
  expect_problem(with_grid({{{"keys", {"gamma_n", "gamma_s"}}, {"values", {{1, 2}, {3}}}}}),
                 {"/grid/0/values/1", "array of 2 values"});
  expect_problem(with_grid({{{"key", "seed"}, {"range", {{"start", 1}, {"stop", 3}, {"step", 0}}}}}),
                 {"/grid/0/range", "step > 0"});
}

TEST_F(SpecTest, UnknownAxisKeySuggestsAnAlias) {
  expect_problem(with_grid({{{"key", "frecuency"}, {"values", {10}}}}),
                 {"/grid/0/key", "did you mean \"frequency\"?"});
  expect_problem(with_grid({{{"key", "bed.intruders.3.radius"}, {"values", {1e-3}}}}),
                 {"/grid/0/key", "\"bed.intruders.3.radius\""});
  expect_problem(with_grid({{{"keys", {"gamma_n", "qqq.zzz.www"}}, {"values", {{1, 2}}}}}),
                 {"/grid/0/keys/1", "dotted path"});
}

TEST_F(SpecTest, GammaAxisNeedsExactlyOneDerivedQuantity) {
  expect_problem(with_grid({{{"key", "Gamma"}, {"values", {2}}}}), {"missing /grid/0/derive", "exactly one"});
  expect_problem(with_grid({{{"key", "Gamma"}, {"values", {2}}, {"derive", {"frequency", "amplitude"}}}}),
                 {"/grid/0/derive", "exactly one"});
  expect_problem(with_grid({{{"key", "frequency"}, {"values", {2}}, {"derive", "amplitude"}}}),
                 {"/grid/0/derive", "only a Gamma axis"});
  expect_problem(with_grid({{{"key", "Gamma"}, {"values", {-2}}, {"derive", "frequency"}}}),
                 {"/grid/0/values/0", "positive number"});
}

TEST_F(SpecTest, AScaleValueIsSetByOneAxisOnly) {
  expect_problem(with_grid({{{"key", "Gamma"}, {"values", {2}}, {"derive", "frequency"}},
                            {{"key", "vibration.frequency"}, {"values", {10}}}}),
                 {"/grid/1", "/scene/vibration/frequency", "/grid/0", "one axis per scene value"});
  expect_problem(with_grid({{{"key", "seed"}, {"values", {1, 1}}}}), {"/grid", "same parameters"});
}

TEST_F(SpecTest, GammaNeedsTheOtherQuantity) {
  json spec = with_grid({{{"key", "Gamma"}, {"values", {2}}, {"derive", "frequency"}}});
  spec["scene"] = {{"vibration", {{"amplitude", 0}}}};
  expect_problem(spec, {"/grid/0", "amplitude", "expected both positive"});
}

TEST_F(SpecTest, AllProblemsAreCollected) {
  json spec = {{"scene", {{"vibraton", 1}, {"bed", {{"radius_min", "x"}}}}}, {"run", {{"shake_time", "long"}}}};
  EXPECT_GE(problems(spec).size(), 4u);  // name, vibraton, radius_min, shake_time
  // A grid not understood still leaves the base scene's physics to report.
  json physics = with_grid({{{"key", "frecuency"}, {"values", {10}}}});
  physics["scene"] = {{"bed", {{"radius_min", 2e-3}}}};
  expect_problem(physics, {"/grid/0/key"});
  expect_problem(physics, {"/scene/bed/radius_min", "inverted"});
}

// ---- validation: physics ----

TEST_F(SpecTest, NonPositiveRadiiAreRefused) {
  expect_problem(with_scene({{"bed", {{"radius_min", 0}}}}),
                 {"/scene/bed/radius_min = 0 m", "expected a positive"});
  expect_problem(with_scene({{"bed", {{"intruders", {{{"radius", -1e-3}}}}}}}),
                 {"/scene/bed/intruders/0/radius", "positive"});
  expect_problem(with_scene({{"container", {{"wall_radius", 0}}}}), {"/scene/container/wall_radius", "positive"});
}

TEST_F(SpecTest, InvertedRadiusRangeIsRefused) {
  expect_problem(with_scene({{"bed", {{"radius_min", 2e-3}, {"radius_max", 1e-3}}}}),
                 {"/scene/bed/radius_min", "/scene/bed/radius_max", "radius_min ≤ radius_max"});
}

TEST_F(SpecTest, MoreGrainsThanTheContainerHoldsAreRefused) {
  expect_problem(with_scene({{"bed", {{"grain_count", 20000000}}}}),
                 {"/scene/bed/grain_count", "100 container widths"});
  expect_problem(with_scene({{"container", {{"radius", 5e-4}}}}), {"/scene/container/radius", "radius_max"});
}

TEST_F(SpecTest, PeriodicBoxMustHoldThreeNeighbourCells) {
  expect_problem(with_scene({{"container", {{"kind", "periodic_box"}, {"side", 5e-3}}}}),
                 {"/scene/container/side", "3·(2·radius_max + skin) = 0.00675 m"});
}

TEST_F(SpecTest, IntrudersMustFitSideBySideOnTheFloor) {
  const json big = {{"radius", 2.5e-3}};
  expect_problem(with_scene({{"bed", {{"intruders", {big, big, big, big}}}}}),
                 {"/scene/bed/intruders", "2.1·R each", "0.02 m wide"});
}

TEST_F(SpecTest, UnstableTimeStepIsRefused) {
  expect_problem(with_scene({{"time_step", 1e-4}}), {"/scene/time_step = 0.0001 s exceeds the largest stable step",
                                                     "shortest contact at impact speed"});
}

TEST_F(SpecTest, TimeStepIsCheckedInEveryJobAndNamesIt) {
  // A step stable for 10 Hz shaking but not for the faster floor at 60 Hz.
  Scene slow, fast;
  slow.vibration.frequency = 10;
  fast.vibration.frequency = 60;
  auto bound = [](const Scene& s) {
    const double height = 2.03e-6 / (0.6 * std::numbers::pi * 1e-4);  // the paper's bed in its cylinder
    return stable_time_step(s, expected_impact_speed(s, height));
  };
  ASSERT_LT(bound(fast), bound(slow));
  json spec = with_grid({{{"key", "frequency"}, {"values", {10, 60}}}});
  spec["scene"] = {{"time_step", 0.5 * (bound(fast) + bound(slow))}};
  const std::vector<std::string> found = problems(spec);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NE(found[0].find("/scene/time_step"), std::string::npos) << found[0];
  EXPECT_NE(found[0].find("(in job frequency=60)"), std::string::npos) << found[0];
  EXPECT_NE(found[0].find("impact speed 0.75 m/s"), std::string::npos) << found[0];
}

TEST_F(SpecTest, PaperSceneIsValid) { EXPECT_TRUE(problems({{"name", "paper"}}).empty()); }

TEST_F(SpecTest, NegativeDampingIsRefused) {
  expect_problem(with_scene({{"grain", {{"gamma_n", -1}}}}), {"/scene/grain/gamma_n", "≥ 0", "negative damping"});
  expect_problem(with_scene({{"grain", {{"gamma_s", -1}}}}), {"/scene/grain/gamma_s", "≥ 0"});
  expect_problem(with_scene({{"wall", {{"gamma_n", -1}}}}), {"/scene/wall/gamma_n", "≥ 0"});
  expect_problem(with_scene({{"wall", {{"gamma_s", -1}}}}), {"/scene/wall/gamma_s", "≥ 0"});
}

TEST_F(SpecTest, NegativeFrictionIsRefused) {
  expect_problem(with_scene({{"grain", {{"friction", -0.1}}}}), {"/scene/grain/friction", "≥ 0", "μ"});
  expect_problem(with_grid({{{"key", "friction"}, {"values", {0.2, -0.5}}}}),
                 {"/scene/grain/friction = -0.5", "(in job friction=-0.5)"});
}

TEST_F(SpecTest, SamplingCannotBeFinerThanTheTimeStep) {
  expect_problem({{"name", "demo"}, {"run", {{"sample_interval", 1e-6}}}},
                 {"/run/sample_interval = 1e-06 s", "/scene/time_step = 5e-06 s", "sample_interval ≥ time_step"});
}

TEST_F(SpecTest, ShakeTimeMustBePositive) {
  expect_problem({{"name", "demo"}, {"run", {{"shake_time", 0}}}}, {"/run/shake_time = 0 s", "positive duration"});
}

TEST_F(SpecTest, CheckpointsCannotBeMoreFrequentThanSamples) {
  expect_problem({{"name", "demo"}, {"run", {{"checkpoint_interval", 1e-4}}}},
                 {"/run/checkpoint_interval = 0.0001 s", "checkpoint_interval ≥ sample_interval"});
}

TEST_F(SpecTest, AnalysisWindowIsAFraction) {
  expect_problem({{"name", "demo"}, {"analysis", {{"window", 0}}}}, {"/analysis/window = 0", "(0, 1]"});
  expect_problem({{"name", "demo"}, {"analysis", {{"window", 1.5}}}}, {"/analysis/window = 1.5", "(0, 1]"});
  EXPECT_TRUE(problems({{"name", "demo"}, {"analysis", {{"window", 1}}}}).empty());
}

TEST_F(SpecTest, RankThresholdsAreInTheUnitInterval) {
  expect_problem({{"name", "demo"}, {"analysis", {{"whale_min_rank", 1.2}}}},
                 {"/analysis/whale_min_rank = 1.2", "[0, 1]"});
  expect_problem({{"name", "demo"}, {"analysis", {{"bottom_max_rank", -0.1}}}},
                 {"/analysis/bottom_max_rank", "[0, 1]"});
}

}  // namespace
}  // namespace segsweep
