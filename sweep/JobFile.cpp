#include "JobFile.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <system_error>

#include "AtomicFile.h"
#include "Hdf5.h"

namespace segsweep {

namespace {

namespace fs = std::filesystem;
using hdf5::Extent;
using hdf5::Node;

// The marker tells a segsweep job file from any other HDF5 file.
constexpr const char* format_attribute = "segsweep_format";
constexpr const char* format_value = "job";
constexpr int schema_version = 1;

// A corrupt count must not make the reader allocate without bound; no
// integrator keeps more than a handful of derivative sets.
constexpr std::int64_t max_derivative_sets = 16;

// ---- consistency of a state ---------------------------------------------

// Why a particle set cannot be a simulation state, if it cannot.
std::optional<std::string> inconsistency(const Particles& particles) {
  const std::size_t n = particles.size();
  if (particles.grain_count > n)
    return "grain_count " + std::to_string(particles.grain_count) + " exceeds the " + std::to_string(n) + " particles";
  for (const auto& [name, values] : particles.arrays())
    if (values->size() != n)
      return name + " has " + std::to_string(values->size()) + " values for " + std::to_string(n) + " particles";
  return std::nullopt;
}

// ---- series --------------------------------------------------------------

template <class T>
std::vector<T> column_of(const std::vector<Observation>& series, T Observation::*field) {
  std::vector<T> column;
  column.reserve(series.size());
  for (const Observation& o : series) column.push_back(o.*field);
  return column;
}

template <class T>
void write_column(const Node& group, const std::string& name, const std::vector<Observation>& series,
                  T Observation::*field) {
  group.write_array(name, column_of(series, field), Extent::extendible);
}

template <class T>
void read_column(const Node& group, const std::string& name, std::vector<Observation>& series,
                 T Observation::*field) {
  const std::vector<T> column = group.read_array<T>(name);
  if (column.size() != series.size())
    throw hdf5::Error(group.where().file, group.inside(name).object + " has " + std::to_string(column.size()) +
                                              " samples, /series/time has " + std::to_string(series.size()));
  for (std::size_t i = 0; i < column.size(); ++i) series[i].*field = column[i];
}

// One visitor names the fields for both directions, so reader and writer
// cannot disagree on them.
template <class Visit>
void for_each_field(Visit&& visit) {
  visit("time", &Observation::time);
  visit("z_big", &Observation::z_big);
  visit("z_ave", &Observation::z_ave);
  visit("z_top", &Observation::z_top);
  visit("rank", &Observation::rank);
  visit("kinetic_energy", &Observation::kinetic_energy);
  visit("max_overlap", &Observation::max_overlap);
  visit("wall_contacts", &Observation::wall_contacts);
}

// Summed in sample order, so a resumed record derives the same bits.
std::vector<double> running_mean(const std::vector<double>& values) {
  std::vector<double> mean(values.size());
  double sum = 0;
  for (std::size_t k = 0; k < values.size(); ++k) mean[k] = (sum += values[k]) / double(k + 1);
  return mean;
}

void write_layers(const Node& series_group, const std::vector<Observation>& series, double radius,
                  const std::vector<double>& z_ave_running) {
  const Node group = series_group.create_group("layers");
  group.write_real_attribute("mean_small_radius", radius);
  auto write_in_layers = [&](const char* name, std::vector<double> heights) {
    for (double& h : heights) h /= radius;
    group.write_array(name, heights, Extent::extendible);
  };
  write_in_layers("z_big", column_of(series, &Observation::z_big));
  write_in_layers("z_ave", column_of(series, &Observation::z_ave));
  write_in_layers("z_ave_running", z_ave_running);
  write_in_layers("z_top", column_of(series, &Observation::z_top));
}

void write_series(const Node& root, const std::vector<Observation>& series, double mean_small_radius) {
  const Node group = root.create_group("series");
  for_each_field([&](const char* name, auto field) { write_column(group, name, series, field); });
  const std::vector<double> z_ave_running = running_mean(column_of(series, &Observation::z_ave));
  group.write_array("z_ave_running", z_ave_running, Extent::extendible);
  write_layers(group, series, mean_small_radius, z_ave_running);
}

std::vector<Observation> read_series(const Node& root) {
  const Node group = root.open_group("series");
  std::vector<Observation> series(group.read_array<double>("time").size());
  for_each_field([&](const char* name, auto field) { read_column(group, name, series, field); });
  return series;
}

// ---- checkpoint ----------------------------------------------------------

void write_vec3(const Node& group, const std::string& name, const Vec3Array& a) {
  group.write_array(name + "_x", a.x, Extent::fixed);
  group.write_array(name + "_y", a.y, Extent::fixed);
  group.write_array(name + "_z", a.z, Extent::fixed);
}

Vec3Array read_vec3(const Node& group, const std::string& name) {
  using Axis = AlignedArray<double>;
  return {group.read_array<double, Axis>(name + "_x"), group.read_array<double, Axis>(name + "_y"),
          group.read_array<double, Axis>(name + "_z")};
}

void write_checkpoint(const Node& root, const SimulationState& state) {
  const Particles& p = state.particles;
  const Node group = root.create_group("checkpoint");
  group.write_attribute("grain_count", std::int64_t(p.grain_count));
  group.write_attribute("step", state.step);
  // Which derivative sets exist is part of the state: the reader rebuilds the
  // same list of arrays from these before reading them by name.
  group.write_attribute("rotating", p.rotating());
  group.write_attribute("position_derivative_count", std::int64_t(p.position_derivatives.size()));
  group.write_attribute("omega_derivative_count", std::int64_t(p.omega_derivatives.size()));
  for (const auto& [name, values] : p.arrays()) group.write_array(name, *values, Extent::fixed);
  write_vec3(group, "neighbor_reference", state.neighbor_reference);
  if (!state.neighbor_skin.empty()) group.write_array("neighbor_skin", state.neighbor_skin, Extent::fixed);
  group.write_array("neighbor_centre", std::vector<double>(state.neighbor_centre.begin(), state.neighbor_centre.end()),
                    Extent::fixed);
}

std::size_t derivative_count(const Node& group, const std::string& name) {
  const std::int64_t count = group.read_int_attribute(name);
  if (count < 0 || count > max_derivative_sets)
    throw hdf5::Error(group.where().file, "attribute " + group.inside(name).object + " = " + std::to_string(count) +
                                              " is out of range");
  return std::size_t(count);
}

SimulationState read_checkpoint(const Node& root) {
  const Node group = root.open_group("checkpoint");
  SimulationState state;
  Particles& p = state.particles;
  p.grain_count = std::size_t(group.read_int_attribute("grain_count"));
  state.step = group.read_int_attribute("step");
  p.position_derivatives.resize(derivative_count(group, "position_derivative_count"));
  p.omega_derivatives.resize(derivative_count(group, "omega_derivative_count"));
  // arrays() lists omega only for a rotating set: a placeholder size puts it
  // in the list, and reading replaces it.
  if (group.read_int_attribute("rotating") != 0) p.omega.resize(1);
  for (auto& [name, values] : p.arrays()) *values = group.read_array<double, AlignedArray<double>>(name);
  state.neighbor_reference = read_vec3(group, "neighbor_reference");
  if (group.has("neighbor_skin")) {
    state.neighbor_skin = group.read_array<double, AlignedArray<double>>("neighbor_skin");
    if (state.neighbor_skin.size() != state.neighbor_reference.size())
      throw hdf5::Error(group.where().file, group.inside("neighbor_skin").object + " holds " +
                                                std::to_string(state.neighbor_skin.size()) + " values, expected " +
                                                std::to_string(state.neighbor_reference.size()) + " (one per particle)");
  }
  if (group.has("neighbor_centre")) {
    const std::vector<double> centre = group.read_array<double>("neighbor_centre");
    if (centre.size() != 3)
      throw hdf5::Error(group.where().file, group.inside("neighbor_centre").object + " holds " +
                                                std::to_string(centre.size()) + " values, expected 3");
    std::copy(centre.begin(), centre.end(), state.neighbor_centre.begin());
  }
  if (auto problem = inconsistency(p)) throw hdf5::Error(group.where().file, *problem);
  return state;
}

// ---- whole record --------------------------------------------------------

void write_contents(const Node& root, const JobRecord& record) {
  root.write_string_attribute(format_attribute, format_value);
  root.write_attribute("schema_version", record.schema_version);
  root.write_string_attribute("code_version", record.code_version);
  if (record.complete) root.write_attribute("complete", 1);
  root.write_string("parameters", record.parameters.dump());
  if (!record.summary.is_null()) root.write_string("summary", record.summary.dump());
  write_series(root, record.series, record.mean_small_radius);
  if (record.checkpoint) write_checkpoint(root, *record.checkpoint);
}

void write_hdf5(const fs::path& file, const JobRecord& record) {
  hdf5::File handle = hdf5::create_file(file);
  write_contents(Node::root(handle, file), record);
  handle.close({file, "/"});
}

nlohmann::json read_json(const Node& root, const std::string& name) {
  nlohmann::json value = nlohmann::json::parse(root.read_string(name), nullptr, false);
  if (value.is_discarded()) throw hdf5::Error(root.where().file, root.inside(name).object + " is not valid JSON");
  return value;
}

void require_segsweep(const Node& root, const fs::path& file) {
  if (!root.has_attribute(format_attribute) || root.read_string_attribute(format_attribute) != format_value)
    throw JobFileError(file, std::string("foreign: not a segsweep job file (no ") + format_attribute + " = \"" +
                                 format_value + "\" attribute on /)");
  const std::int64_t schema = root.has_attribute("schema_version") ? root.read_int_attribute("schema_version") : -1;
  if (schema != schema_version)
    throw JobFileError(file, "foreign: segsweep job file of schema version " + std::to_string(schema) +
                                 ", this segsweep reads version " + std::to_string(schema_version));
}

JobRecord read_contents(const Node& root, const fs::path& file) {
  require_segsweep(root, file);
  JobRecord record;
  record.schema_version = schema_version;
  record.code_version = root.read_string_attribute("code_version");
  record.complete = root.has_attribute("complete") && root.read_int_attribute("complete") == 1;
  record.parameters = read_json(root, "parameters");
  if (root.has("summary")) record.summary = read_json(root, "summary");
  record.series = read_series(root);
  if (root.has("checkpoint")) {
    try {
      record.checkpoint = read_checkpoint(root);
    } catch (const hdf5::Error& e) {
      throw JobFileError(file, "incomplete checkpoint: " + e.detail());
    }
  }
  return record;
}

hdf5::File open_for_reading(const fs::path& file) {
  hdf5::silence_errors();
  const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0)
    throw JobFileError(file, "truncated, corrupt or not an HDF5 file (HDF5: " + hdf5::innermost_error() + ")");
  return hdf5::File(id, {file, "/"}, "opening");
}

// ---- durability ----------------------------------------------------------


fs::path directory_of(const fs::path& file) { return file.has_parent_path() ? file.parent_path() : fs::path("."); }

}  // namespace

fs::path previous_generation(const fs::path& file) { return fs::path(file) += ".prev"; }
fs::path temporary_generation(const fs::path& file) { return fs::path(file) += ".tmp"; }

void write_job_file(const fs::path& file, const JobRecord& record) {
  // A state the reader would reject must not push a good generation aside.
  if (record.checkpoint)
    if (auto problem = inconsistency(record.checkpoint->particles))
      throw std::invalid_argument("refusing to write " + file.string() + ": checkpoint " + *problem);
  const fs::path temporary = temporary_generation(file);
  write_hdf5(temporary, record);
  sync_to_disk(temporary, O_RDONLY);
  if (fs::exists(file)) fs::rename(file, previous_generation(file));
  fs::rename(temporary, file);
  sync_to_disk(directory_of(file), O_RDONLY | O_DIRECTORY);
}

JobRecord read_job_file(const fs::path& file) {
  if (!fs::exists(file)) throw JobFileError(file, "missing");
  try {
    const hdf5::File handle = open_for_reading(file);
    return read_contents(Node::root(handle, file), file);
  } catch (const hdf5::Error& e) {
    throw JobFileError(file, e.detail());
  }
}

std::optional<Recovered> recover_job_file(const fs::path& file) {
  const std::array candidates{file, previous_generation(file), temporary_generation(file)};
  if (std::none_of(candidates.begin(), candidates.end(), [](const fs::path& c) { return fs::exists(c); }))
    return std::nullopt;
  std::vector<std::string> problems;
  for (const fs::path& candidate : candidates) {
    // Only the job file itself is expected; a missing .prev or .tmp is normal.
    if (candidate != file && !fs::exists(candidate)) continue;
    try {
      return Recovered{read_job_file(candidate), candidate, problems};
    } catch (const JobFileError& e) {
      problems.push_back(e.what());
    }
  }
  // A lone temporary that does not read is the first write, cut short: no
  // generation was ever complete, so there is nothing to recover (the next
  // write replaces it).
  if (!fs::exists(file) && !fs::exists(previous_generation(file))) return std::nullopt;
  std::string all;
  for (const std::string& problem : problems) all += (all.empty() ? "" : "; ") + problem;
  throw JobFileError(file, "no readable generation (" + all + ")");
}

void write_state_file(const fs::path& file, const SimulationState& state, const nlohmann::json& parameters) {
  JobRecord record;
  record.parameters = parameters;
  record.checkpoint = state;
  write_job_file(file, record);
}

SimulationState read_state_file(const fs::path& file) {
  JobRecord record = read_job_file(file);
  if (!record.checkpoint) throw JobFileError(file, "holds no simulation state (no /checkpoint group)");
  return std::move(*record.checkpoint);
}

}  // namespace segsweep
