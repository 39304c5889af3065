#pragma once
// The accuracy-cost study behind `segsweep accuracy`: for each integrator and
// time step, how far the engine strays from a high-accuracy reference and what
// a simulated second costs.
//
// Cases:
//  - binary collisions (grain-grain, grain-intruder, grain-wall at a few speeds):
//    restitution (at the first zero of the total normal force) and contact time
//    against an independent RK4 integration of the 1-D normal law, converged to
//    1e-7 (the idea of tests/engine/CollisionTest.cpp);
//  - an elastic dense bed (γ_n = γ_s = 0 everywhere, friction off, settled with the
//    paper's damping first, then given random velocities): drift of the total
//    energy (kinetic + gravitational + Hertz elastic 2/5·Y·ξ^{5/2}) per simulated
//    second, relative to the initial kinetic energy;
//  - a short shaken paper scene, every run starting from the same settled
//    positions and velocities with fresh integrator derivatives: RMS error of
//    z_ave, z_top and z_big (in mean grain radii) and relative error of the mean
//    contacts per particle and of the mean largest overlap, against a run of the
//    same scene at the reference step (Gear).
// Every run is timed with steady_clock around advance() only.
//
// Spec (SI units; every key optional, defaults below):
// {"scene": {partial scene over the paper defaults, see SceneJson.h},
//  "integrators": ["gear", "verlet"],
//  "time_steps": [1e-6, 2.5e-6, 5e-6, 1e-5, 2e-5, 4e-5],
//  "paper_time_step": 5e-6,
//  "collisions": {"pairs": [{"name": "grain-grain", "radius_a": 7.5e-4, "radius_b": 7.5e-4, "wall": false}, ...],
//                 "speeds": [0.1, 0.5], "reference_steps_per_contact": 100000},
//  "elastic_box": {"grains": 300, "container_radius": 0.006, "settle_time": 0.3, "run_time": 0.05,
//                  "speed": 0.05, "sample_interval": 1e-3},
//  "shaken": {"grains": 1000, "settle_time": 0.4, "settle_time_step": 5e-6, "shake_time": 0.2,
//             "reference_time_step": 5e-7, "sample_interval": 1e-3, "short_time": 0.05, "chaos_floor": true},
//  "tradeoffs": {"threads": [1, 2], "skins": [1e-4, 2.5e-4, 5e-4], "shake_time": 0.05},
//  "tolerance": {"height": 0.1, "restitution": 0.01}}

#include <filesystem>
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "Scene.h"

namespace segsweep::accuracy {

struct CollisionPair {
  std::string name;
  double radius_a = 7.5e-4;
  double radius_b = 7.5e-4;  // ignored against the wall
  bool wall = false;
};

struct ElasticBoxSettings {
  bool enabled = true;
  int grains = 300;
  double container_radius = 0.006;
  double settle_time = 0.3;
  double run_time = 0.05;
  double speed = 0.05;  // rms speed given to every grain after settling [m/s]
  double sample_interval = 1e-3;
};

struct ShakenSettings {
  bool enabled = true;
  int grains = 1000;
  double settle_time = 0.4;
  double settle_time_step = 5e-6;
  double shake_time = 0.2;
  double reference_time_step = 5e-7;
  double sample_interval = 1e-3;
  // Errors are also taken over the first short_time only: before the bed's chaos
  // parts any two runs, so that they measure the integration error.
  double short_time = 0.05;
  bool chaos_floor = true;  // also run the reference with one grain moved by 1 nm
};

struct TradeoffSettings {
  std::vector<int> threads{1, 2};
  std::vector<double> skins{1e-4, 2.5e-4, 5e-4};
  double shake_time = 0.05;
};

struct StudySpec {
  Scene scene;  // the paper scene, with the spec's changes
  std::vector<IntegratorKind> integrators{IntegratorKind::gear, IntegratorKind::verlet};
  std::vector<double> time_steps{1e-6, 2.5e-6, 5e-6, 1e-5, 2e-5, 4e-5};
  double paper_time_step = 5e-6;
  std::vector<CollisionPair> pairs{{"grain-grain", 7.5e-4, 7.5e-4, false},
                                   {"grain-intruder", 7.5e-4, 2.5e-3, false},
                                   {"grain-wall", 7.5e-4, 7.5e-4, true}};
  std::vector<double> speeds{0.1, 0.5};
  int reference_steps_per_contact = 100000;
  ElasticBoxSettings elastic;
  ShakenSettings shaken;
  TradeoffSettings tradeoffs;
  double height_tolerance = 0.1;       // RMS error of z_ave and z_big [mean grain radii]
  double restitution_tolerance = 0.01; // relative error of every collision's restitution
};

StudySpec parse_study(const nlohmann::json& document, const std::string& origin);
StudySpec load_study(const std::filesystem::path& file);

// One case × integrator × time step. Metrics absent for a case are left out.
struct Row {
  std::string kind;  // collision, elastic_box, shaken
  std::string name;  // e.g. grain-wall v=0.5
  std::string integrator;
  double time_step = 0;
  std::map<std::string, double> metrics;
  double cost_per_simulated_second = 0;  // wall-clock seconds per simulated second
  bool stable = true;
  bool validator_accepts = true;  // check_scene's time-step bound for the paper scene
  std::string note;               // why unstable
};

struct ThreadsRow {
  int threads;
  double cost_per_simulated_second;
  double speedup;
};

struct SkinRow {
  double skin;
  double cost_per_simulated_second;
  double steps_per_build;
  double max_z_ave_difference;  // against the run at the scene's default skin [m]
};

struct StudyResult {
  std::vector<Row> rows;
  std::vector<ThreadsRow> threads;
  std::vector<SkinRow> skins;
  double mean_radius = 0;
  double paper_stable_time_step = 0;  // check_scene's bound for the shaken paper scene
  std::string started, machine;
  double wall_seconds = 0;
};

// `threads`: OpenMP threads of the main runs (trade-off rows choose their own).
StudyResult run_study(const StudySpec& spec, int threads, std::ostream& progress);

// accuracy.csv, accuracy.md, tradeoffs.csv.
void write_study(const StudySpec& spec, const StudyResult& result, const std::filesystem::path& dir,
                 const std::string& command);

// The largest time step of `integrator` that meets the tolerances, if any; with
// `validated`, only among the steps check_scene accepts for the paper scene
// (the steps a sweep can actually use).
std::optional<double> recommended_time_step(const StudySpec& spec, const StudyResult& result,
                                            const std::string& integrator, bool validated = true);

}  // namespace segsweep::accuracy
