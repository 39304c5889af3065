#pragma once
// One HDF5 file per job, rewritten whole at each checkpoint. A write never
// touches the current file until its successor is complete on disk, so a
// crash at any instant leaves at least one whole generation to resume from.
//
// Layout (schema 1):
//   /                    attributes segsweep_format = "job", schema_version,
//                        code_version, complete = 1 (only in the final record)
//   /parameters          JSON text, the job's resolved parameters
//   /summary             JSON text, present only when the summary is not null
//   /series/<field>      one extendible 1-D dataset per Observation field
//                        (float64; wall_contacts int32), heights in metres
//   /series/z_ave_running  the paper's running time average of z_ave,
//                        (1/n) Σ_{k<n} z_ave(t_k) over the samples so far [m]
//   /series/layers/      z_big, z_ave, z_ave_running, z_top in layers (height
//                        / mean small radius, attribute mean_small_radius [m])
//   (z_ave_running and layers/ are derived on writing and not read back;
//   files written before they existed lack them and stay readable)
//   /checkpoint          present only with a state; attributes grain_count, step,
//                        rotating, position_derivative_count, omega_derivative_count
//   /checkpoint/<array>  every array of Particles::arrays() by its name, float64
//   /checkpoint/neighbor_reference_{x,y,z}
//   /checkpoint/neighbor_skin     each particle's skin at that build (files
//                        written before it existed lack it: every skin the
//                        scene's, as they were built)
//   /checkpoint/neighbor_centre   3 values (files written before it existed
//                        lack it and resume with the centre at zero)

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "Observables.h"
#include "Simulation.h"

namespace segsweep {

struct JobRecord {
  nlohmann::json parameters;
  std::string code_version;
  int schema_version = 1;
  std::vector<Observation> series;
  double mean_small_radius = 0;  // [m], the unit of /series/layers
  std::optional<SimulationState> checkpoint;
  bool complete = false;  // the job has finished; only the final record carries it
  nlohmann::json summary;  // null until the job is analysed
};

// A job file that cannot be used: missing, truncated or not HDF5, foreign
// (not segsweep's, or another schema), or with an incomplete checkpoint.
class JobFileError : public std::runtime_error {
 public:
  JobFileError(const std::filesystem::path& file, const std::string& problem)
      : std::runtime_error(file.string() + ": " + problem), file_(file), problem_(problem) {}
  const std::filesystem::path& file() const { return file_; }
  const std::string& problem() const { return problem_; }  // without the file name

 private:
  std::filesystem::path file_;
  std::string problem_;
};

// The generations beside `file`: the one replaced by the last write, and the
// one being written.
std::filesystem::path previous_generation(const std::filesystem::path& file);
std::filesystem::path temporary_generation(const std::filesystem::path& file);

// Writes <file>.tmp, syncs it, moves <file> to <file>.prev and <file>.tmp to <file>.
void write_job_file(const std::filesystem::path& file, const JobRecord& record);
JobRecord read_job_file(const std::filesystem::path& file);

struct Recovered {
  JobRecord record;
  std::filesystem::path from;         // the generation that was read
  std::vector<std::string> problems;  // why the generations tried before it were skipped
};

// Reads <file>, else <file>.prev, else <file>.tmp. Returns nullopt when none
// exists, or when only an unreadable <file>.tmp does (a first write cut short),
// and throws JobFileError listing every problem when none is readable.
// Deletes and overwrites nothing: a damaged file stays for inspection.
std::optional<Recovered> recover_job_file(const std::filesystem::path& file);

// A settled bed, shared by the jobs that agree on every settling parameter:
// a job file with a checkpoint and no series.
void write_state_file(const std::filesystem::path& file, const SimulationState& state,
                      const nlohmann::json& parameters);
SimulationState read_state_file(const std::filesystem::path& file);

}  // namespace segsweep
