#pragma once
// A sweep spec: a named base scene, run and analysis settings, and a grid of
// axes whose cartesian product is the set of jobs. A job is identified by a
// hash of its fully resolved parameters, so a re-run reuses what is done.
//
// {"name": "demo",
//  "description": "optional free text",
//  "scene": {partial scene, see SceneJson.h},
//  "run": {"shake_time": 10, "sample_interval": 1e-3, "checkpoint_interval": 0.5, "snapshot_interval": 0},
//  "analysis": {"window": 1/3, "bottom_max_rank": 0.25, ...},
//  "grid": [{"key": "frequency", "values": [10, 20]},
//           {"key": "seed", "range": {"start": 1, "stop": 5, "step": 1}},
//           {"keys": ["gamma_n", "gamma_s"], "values": [[2500, 1000], [600, 250]]},
//           {"key": "Gamma", "values": [2, 4], "derive": "frequency"}]}

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "Scene.h"
#include "SpecError.h"

namespace segsweep {

// Part of every job id: bump it when the meaning of a parameter changes, so
// that old results are not mistaken for new ones.
inline constexpr int job_schema_version = 1;

// Simulated seconds.
struct RunSettings {
  double shake_time = 10;
  double sample_interval = 1e-3;
  double checkpoint_interval = 0.5;
  double snapshot_interval = 0;  // 0: no snapshots
};

// The regime criteria of DESIGN §2, on the intruder's rank p.
struct AnalysisSettings {
  double window = 1.0 / 3.0;  // judged on this last fraction of the shaking time
  double bottom_max_rank = 0.25;
  double segregated_mean_rank = 0.75;
  double segregated_min_rank = 0.5;
  double whale_max_rank = 0.75;
  double whale_min_rank = 0.3;
};

enum class Derived { frequency, amplitude };

struct Axis {
  std::vector<std::string> keys;  // as written: aliases, dotted paths, or "Gamma"
  // Where each key lands in the scene json; for a Γ axis, the derived quantity.
  std::vector<nlohmann::json::json_pointer> targets;
  std::vector<std::vector<nlohmann::json>> points;  // one row per grid point, one value per key
  std::optional<Derived> derive;                    // set on Γ axes only
};

struct SweepSpec {
  std::string name;
  std::string description;
  nlohmann::json scene;  // the base scene, fully resolved
  RunSettings run;
  AnalysisSettings analysis;
  std::vector<Axis> grid;
};

struct Job {
  nlohmann::json parameters;  // {"scene", "run", "analysis"}, fully resolved
  std::string id;             // 16 hex digits: hash of parameters and job_schema_version
  std::string settle_id;      // the same hash of what the settled bed depends on
  std::string label;          // "frequency=30_seed=1": the swept values, readable
  std::vector<std::pair<std::string, nlohmann::json>> coordinates;  // the swept key/value pairs, axis order
  double gamma = 0;                                                 // Γ = 4π²f²A/g
  Scene scene;
  RunSettings run;
  AnalysisSettings analysis;
};

// Both throw SpecError listing every problem, of shape and of physics, found in
// the spec and in each job it expands to.
SweepSpec load_spec(const std::filesystem::path& file);
SweepSpec parse_spec(const nlohmann::json& document, const std::string& origin);

// Grid order: the first axis varies slowest.
std::vector<Job> expand(const SweepSpec& spec);

// What makes a scene unphysical or unstable to integrate, each problem naming
// its path under /scene and the valid range.
std::vector<std::string> check_scene(const Scene& scene);

}  // namespace segsweep
