#include "Spec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>

#include "SceneJson.h"
#include "Stability.h"

namespace segsweep {

namespace {

using nlohmann::json;
using Problems = std::vector<std::string>;

// More jobs than this is a typo in a range, not a sweep anyone can run.
constexpr std::size_t max_jobs = 100000;
// Room estimates: a settled bed at random close packing, which no real bed
// beats; the drop height for the impact speed at a looser, freshly poured 0.6.
constexpr double random_close_packing = 0.64;
constexpr double poured_packing = 0.6;
constexpr double max_bed_height_in_widths = 100;
// insert_bed lays the intruders on the floor side by side, 2.1 R apart.
constexpr double intruder_footprint = 2.1;

const std::vector<std::pair<std::string, std::string>> aliases{{"frequency", "vibration.frequency"},
                                                               {"amplitude", "vibration.amplitude"},
                                                               {"gamma_n", "grain.gamma_n"},
                                                               {"gamma_s", "grain.gamma_s"},
                                                               {"modulus", "grain.modulus"},
                                                               {"friction", "grain.friction"},
                                                               {"intruder_radius", "bed.intruders.0.radius"},
                                                               {"container", "container.kind"},
                                                               {"wall_friction", "effects.wall_friction"},
                                                               {"seed", "bed.seed"},
                                                               {"grains", "bed.grain_count"}};
const std::string gamma_key = "Gamma";

std::string show(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

std::string joined(const std::vector<std::string>& words, const std::string& separator) {
  std::string out;
  for (const std::string& word : words) out += (out.empty() ? "" : separator) + word;
  return out;
}

void reject_unknown_keys(const json& object, const std::vector<std::string>& valid, const std::string& path,
                         Problems& problems) {
  for (const auto& [key, unused] : object.items())
    if (std::find(valid.begin(), valid.end(), key) == valid.end())
      problems.push_back(unknown_key(path, key, valid));
}

// ---- run and analysis settings ----

json run_json(const RunSettings& r) {
  return {{"shake_time", r.shake_time},
          {"sample_interval", r.sample_interval},
          {"checkpoint_interval", r.checkpoint_interval},
          {"snapshot_interval", r.snapshot_interval}};
}

RunSettings read_run(const json& j) {
  return {j.at("shake_time").get<double>(), j.at("sample_interval").get<double>(),
          j.at("checkpoint_interval").get<double>(), j.at("snapshot_interval").get<double>()};
}

json analysis_json(const AnalysisSettings& a) {
  return {{"window", a.window},
          {"bottom_max_rank", a.bottom_max_rank},
          {"segregated_mean_rank", a.segregated_mean_rank},
          {"segregated_min_rank", a.segregated_min_rank},
          {"whale_max_rank", a.whale_max_rank},
          {"whale_min_rank", a.whale_min_rank}};
}

AnalysisSettings read_analysis(const json& j) {
  return {j.at("window").get<double>(),
          j.at("bottom_max_rank").get<double>(),
          j.at("segregated_mean_rank").get<double>(),
          j.at("segregated_min_rank").get<double>(),
          j.at("whale_max_rank").get<double>(),
          j.at("whale_min_rank").get<double>()};
}

// One part of the spec merged over its defaults, or the defaults when its shape
// is wrong (the problems are recorded; later checks then see sane values).
json resolved_part(const json& document, const std::string& key, const json& defaults, Problems& problems) {
  const json partial = document.value(key, json::object());
  const std::size_t before = problems.size();
  check_shape(partial, defaults, key, "/" + key, problems);
  return problems.size() == before ? merge_over(defaults, partial) : defaults;
}

void check_settings(const RunSettings& r, const AnalysisSettings& a, Problems& problems) {
  if (!(r.shake_time > 0))
    problems.push_back("/run/shake_time = " + show(r.shake_time) + " s: expected a positive duration");
  if (!(r.sample_interval > 0))
    problems.push_back("/run/sample_interval = " + show(r.sample_interval) + " s: expected a positive interval");
  if (r.checkpoint_interval < r.sample_interval)
    problems.push_back("/run/checkpoint_interval = " + show(r.checkpoint_interval) +
                       " s is shorter than /run/sample_interval = " + show(r.sample_interval) +
                       " s: expected checkpoint_interval ≥ sample_interval");
  if (r.snapshot_interval < 0)
    problems.push_back("/run/snapshot_interval = " + show(r.snapshot_interval) +
                       " s: expected 0 (no snapshots) or a positive interval");
  if (!(a.window > 0 && a.window <= 1))
    problems.push_back("/analysis/window = " + show(a.window) +
                       ": expected the analysed fraction of the shaking time, in (0, 1]");
  const std::pair<const char*, double> ranks[] = {{"bottom_max_rank", a.bottom_max_rank},
                                                  {"segregated_mean_rank", a.segregated_mean_rank},
                                                  {"segregated_min_rank", a.segregated_min_rank},
                                                  {"whale_max_rank", a.whale_max_rank},
                                                  {"whale_min_rank", a.whale_min_rank}};
  for (const auto& [key, rank] : ranks)
    if (!(rank >= 0 && rank <= 1))
      problems.push_back("/analysis/" + std::string(key) + " = " + show(rank) +
                         ": expected a rank threshold in [0, 1]");
}

// Sampling and snapshots happen between steps, so they cannot be finer than one.
void check_timing(const RunSettings& r, const Scene& scene, Problems& problems) {
  if (!(scene.time_step > 0)) return;
  if (r.sample_interval < scene.time_step)
    problems.push_back("/run/sample_interval = " + show(r.sample_interval) +
                       " s is shorter than /scene/time_step = " + show(scene.time_step) +
                       " s: expected sample_interval ≥ time_step");
  if (r.snapshot_interval > 0 && r.snapshot_interval < scene.time_step)
    problems.push_back("/run/snapshot_interval = " + show(r.snapshot_interval) +
                       " s is shorter than /scene/time_step = " + show(scene.time_step) +
                       " s: expected 0 (no snapshots) or snapshot_interval ≥ time_step");
}

// ---- the scene's physics ----

void require_positive(double value, const std::string& path, const std::string& unit, Problems& problems) {
  if (!(value > 0)) problems.push_back(path + " = " + show(value) + unit + ": expected a positive value");
}

void require_non_negative(double value, const std::string& path, const std::string& unit, const std::string& why,
                          Problems& problems) {
  if (!(value >= 0)) problems.push_back(path + " = " + show(value) + unit + ": expected a value ≥ 0" + why);
}

void check_material(const Material& m, const std::string& path, Problems& problems) {
  require_positive(m.modulus, path + "/modulus", " Pa", problems);
  const std::string damping = " (negative damping feeds energy into every contact)";
  require_non_negative(m.gamma_n, path + "/gamma_n", " 1/s", damping, problems);
  require_non_negative(m.gamma_s, path + "/gamma_s", " 1/s", damping, problems);
  require_non_negative(m.friction, path + "/friction", "", " (a Coulomb coefficient μ)", problems);
}

void check_values(const Scene& s, Problems& problems) {
  check_material(s.grain, "/scene/grain", problems);
  check_material(s.wall, "/scene/wall", problems);
  require_positive(s.container.radius, "/scene/container/radius", " m", problems);
  require_positive(s.container.side, "/scene/container/side", " m", problems);
  require_positive(s.container.wall_radius, "/scene/container/wall_radius", " m", problems);
  require_non_negative(s.vibration.amplitude, "/scene/vibration/amplitude", " m", "", problems);
  require_non_negative(s.vibration.frequency, "/scene/vibration/frequency", " Hz", "", problems);
  const Bed& bed = s.bed;
  require_positive(bed.grain_count, "/scene/bed/grain_count", "", problems);
  require_positive(bed.radius_min, "/scene/bed/radius_min", " m", problems);
  require_positive(bed.radius_max, "/scene/bed/radius_max", " m", problems);
  if (bed.radius_min > bed.radius_max)
    problems.push_back("/scene/bed/radius_min = " + show(bed.radius_min) +
                       " m exceeds /scene/bed/radius_max = " + show(bed.radius_max) +
                       " m: the radius range is inverted (expected radius_min ≤ radius_max)");
  require_positive(bed.density, "/scene/bed/density", " kg/m³", problems);
  for (std::size_t i = 0; i < bed.intruders.size(); ++i) {
    const std::string path = "/scene/bed/intruders/" + std::to_string(i);
    require_positive(bed.intruders[i].radius, path + "/radius", " m", problems);
    require_positive(bed.intruders[i].density, path + "/density", " kg/m³", problems);
  }
  require_positive(bed.settle_time, "/scene/bed/settle_time", " s", problems);
  require_non_negative(bed.settle_kinetic_energy, "/scene/bed/settle_kinetic_energy", " J", "", problems);
  require_non_negative(s.gravity, "/scene/gravity", " m/s²", " (it points along −z)", problems);
  require_positive(s.time_step, "/scene/time_step", " s", problems);
  require_positive(s.skin, "/scene/skin", " m", problems);
}

double sphere_volume(double radius) { return 4.0 / 3.0 * std::numbers::pi * radius * radius * radius; }

// Small grains have radii uniform in [radius_min, radius_max].
double bed_volume(const Bed& bed) {
  const double a = bed.radius_min, b = bed.radius_max;
  const double mean_cube = a == b ? a * a * a : (b * b * b * b - a * a * a * a) / (4 * (b - a));
  double volume = bed.grain_count * 4.0 / 3.0 * std::numbers::pi * mean_cube;
  for (const Intruder& big : bed.intruders) volume += sphere_volume(big.radius);
  return volume;
}

// An open container has no walls, but insert_bed pours it through the cylinder's section.
struct Section {
  double width, area;
};

Section section_of(const Container& c) {
  if (c.kind == ContainerKind::periodic_box) return {c.side, c.side * c.side};
  return {2 * c.radius, std::numbers::pi * c.radius * c.radius};
}

void check_room(const Scene& s, Problems& problems) {
  const Section section = section_of(s.container);
  if (s.container.kind == ContainerKind::periodic_box) {
    const double cell = 2 * s.bed.radius_max + s.skin;
    if (std::floor(s.container.side / cell) < 3)
      problems.push_back("/scene/container/side = " + show(s.container.side) +
                         " m is too narrow for the periodic neighbour search: expected at least " +
                         "3·(2·radius_max + skin) = " + show(3 * cell) + " m");
  } else if (s.bed.radius_max > s.container.radius) {
    problems.push_back("/scene/container/radius = " + show(s.container.radius) +
                       " m cannot hold a grain of /scene/bed/radius_max = " + show(s.bed.radius_max) + " m");
  }
  double row = 0;
  for (const Intruder& big : s.bed.intruders) row += intruder_footprint * big.radius;
  if (row > section.width)
    problems.push_back("/scene/bed/intruders: side by side on the floor they need " + show(row) +
                       " m (2.1·R each); the container is " + show(section.width) + " m wide");
  const double height = bed_volume(s.bed) / (random_close_packing * section.area);
  if (height > max_bed_height_in_widths * section.width)
    problems.push_back("/scene/bed/grain_count = " + std::to_string(s.bed.grain_count) + " grains would settle " +
                       show(height) + " m high even at random close packing, more than 100 container widths (" +
                       show(max_bed_height_in_widths * section.width) +
                       " m): expected fewer grains or a wider container");
}

// Shown rounded down, so that the printed bound is itself a valid time step.
double round_down(double value) {
  const double scale = std::pow(10.0, std::floor(std::log10(value)) - 1);
  return std::floor(value / scale * (1 + 1e-12)) * scale;
}

void check_time_step(const Scene& s, Problems& problems) {
  const double drop_height = bed_volume(s.bed) / (poured_packing * section_of(s.container).area);
  const double speed = expected_impact_speed(s, drop_height);
  const double stable = contact_time_step(s, speed);
  if (s.time_step > stable) {
    char speed_text[32];
    std::snprintf(speed_text, sizeof speed_text, "%.2g", speed);
    problems.push_back("/scene/time_step = " + show(s.time_step) + " s exceeds the largest stable step " +
                       show(round_down(stable)) + " s for this scene (shortest contact at impact speed " +
                       speed_text + " m/s)");
  }
  const double damped = damping_time_step(s);
  if (s.time_step > damped) {
    const std::pair<const char*, double> rates[] = {{"/scene/grain/gamma_n", s.grain.gamma_n},
                                                    {"/scene/grain/gamma_s", s.grain.gamma_s},
                                                    {"/scene/wall/gamma_n", s.wall.gamma_n},
                                                    {"/scene/wall/gamma_s", s.wall.gamma_s}};
    const auto& [path, rate] = *std::max_element(std::begin(rates), std::end(rates),
                                                 [](const auto& a, const auto& b) { return a.second < b.second; });
    problems.push_back(std::string(path) + " = " + show(rate) + " 1/s with /scene/time_step = " + show(s.time_step) +
                       " s damps " + show(rate * s.time_step) + " of a velocity per step, above the explicit limit " +
                       show(max_damping_per_step(s.integrator)) + " of " + integrator_word(s.integrator) +
                       ": expected dt <= " + show(round_down(damped)) +
                       " s or less damping");
  }
}

// ---- grid axes ----

// Every dotted path into the scene, for suggestions.
void dotted_paths(const json& node, const std::string& prefix, std::vector<std::string>& out) {
  if (node.is_object())
    for (const auto& [key, item] : node.items()) {
      out.push_back(prefix + key);
      dotted_paths(item, prefix + key + ".", out);
    }
  else if (node.is_array())
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(prefix + std::to_string(i));
      dotted_paths(node[i], prefix + std::to_string(i) + ".", out);
    }
}

struct Target {
  json::json_pointer pointer;
  json schema;        // what a value set there must look like
  std::string field;  // the key it sits under
};

std::optional<Target> resolve_key(const std::string& key, const json& scene) {
  std::string dotted = key;
  for (const auto& [alias, path] : aliases)
    if (alias == key) dotted = path;
  json::json_pointer pointer;
  const json* node = &scene;
  json schema = to_json(Scene{});
  std::string field;
  std::size_t start = 0;
  while (start <= dotted.size()) {
    const std::size_t end = std::min(dotted.find('.', start), dotted.size());
    field = dotted.substr(start, end - start);
    if (node->is_object() && node->contains(field)) {
      node = &node->at(field);
      schema = schema.at(field);
    } else if (node->is_array() && !field.empty() && field.size() < 10 &&
               field.find_first_not_of("0123456789") == std::string::npos && std::stoul(field) < node->size()) {
      node = &node->at(std::stoul(field));
      schema = json(schema.front());
    } else {
      return std::nullopt;
    }
    pointer /= field;
    start = end + 1;
  }
  return Target{pointer, schema, field};
}

std::string unknown_axis_key(const std::string& key, const std::string& path, const json& scene) {
  std::vector<std::string> candidates{gamma_key};
  for (const auto& [alias, unused] : aliases) candidates.push_back(alias);
  dotted_paths(scene, "", candidates);
  const std::string guess = nearest(key, candidates);
  if (!guess.empty()) return path + ": unknown scene key \"" + key + "\" — did you mean \"" + guess + "\"?";
  std::vector<std::string> alias_names;
  for (const auto& [alias, unused] : aliases) alias_names.push_back(alias);
  return path + ": unknown scene key \"" + key + "\" — expected Gamma, an alias (" + joined(alias_names, ", ") +
         ") or a dotted path into the scene such as wall.gamma_n or bed.intruders.0.density";
}

std::vector<std::string> axis_keys(const json& item, const std::string& path, Problems& problems) {
  const bool one = item.contains("key"), linked = item.contains("keys");
  if (one && linked) {
    problems.push_back(path + ": expected \"key\" or \"keys\", not both");
    return {};
  }
  if (!one && !linked) {
    problems.push_back("missing " + path + "/key: the scene value this axis sets, e.g. \"frequency\" " +
                       "(or \"keys\" for values set together)");
    return {};
  }
  if (one) {
    if (item.at("key").is_string()) return {item.at("key").get<std::string>()};
    problems.push_back(path + "/key: expected a key name such as \"frequency\", not " + brief(item.at("key")));
    return {};
  }
  const json& keys = item.at("keys");
  const bool names = keys.is_array() && !keys.empty() &&
                     std::all_of(keys.begin(), keys.end(), [](const json& k) { return k.is_string(); });
  if (names) return keys.get<std::vector<std::string>>();
  problems.push_back(path + "/keys: expected a non-empty array of names such as [\"gamma_n\", \"gamma_s\"], not " +
                     brief(keys));
  return {};
}

std::optional<Derived> gamma_derive(const json& item, const std::string& path, Problems& problems) {
  const std::string hint =
      ": expected \"frequency\" or \"amplitude\" — exactly one, computed from "
      "Γ = 4π²f²A/g while the other comes from the scene or another axis";
  if (!item.contains("derive")) {
    problems.push_back("missing " + path + "/derive" + hint);
    return std::nullopt;
  }
  const json& derive = item.at("derive");
  if (derive == "frequency") return Derived::frequency;
  if (derive == "amplitude") return Derived::amplitude;
  problems.push_back(path + "/derive = " + brief(derive) + hint);
  return std::nullopt;
}

// Inclusive of stop even when (stop − start)/step lands a rounding error short.
std::vector<json> range_points(const json& range, const std::string& path, Problems& problems) {
  const std::vector<std::string> parts{"start", "stop", "step"};
  if (!range.is_object()) {
    problems.push_back(path + ": expected {\"start\": ..., \"stop\": ..., \"step\": ...}, not " + brief(range));
    return {};
  }
  const std::size_t before = problems.size();
  reject_unknown_keys(range, parts, path, problems);
  for (const std::string& part : parts)
    if (!range.contains(part))
      problems.push_back("missing " + path + "/" + part + ": expected a number");
    else if (!range.at(part).is_number())
      problems.push_back(path + "/" + part + ": expected a number, not " + brief(range.at(part)));
  if (problems.size() > before) return {};
  const double start = range.at("start").get<double>(), stop = range.at("stop").get<double>();
  const double step = range.at("step").get<double>();
  if (!(step > 0) || stop < start) {
    problems.push_back(path + ": expected step > 0 and stop ≥ start, not " + brief(range));
    return {};
  }
  const double steps = std::floor((stop - start) / step + 1e-9);
  if (steps >= max_jobs) {
    problems.push_back(path + ": " + show(steps + 1) + " values; expected at most " + std::to_string(max_jobs));
    return {};
  }
  const bool integral = range.at("start").is_number_integer() && range.at("step").is_number_integer();
  std::vector<json> points;
  for (long i = 0; i <= long(steps); ++i) {
    if (integral) {
      points.push_back(range.at("start").get<long>() + i * range.at("step").get<long>());
      continue;
    }
    // 15 digits drop the last-bit noise of start + i·step (0.1 + 2·0.1).
    char text[32];
    std::snprintf(text, sizeof text, "%.15g", start + i * step);
    const double value = i == 0 ? start : std::strtod(text, nullptr);
    points.push_back(std::abs(value - stop) <= 1e-9 * step ? stop : value);
  }
  return points;
}

std::vector<std::vector<json>> axis_points(const json& item, std::size_t width, const std::string& path,
                                           Problems& problems) {
  const bool listed = item.contains("values"), ranged = item.contains("range");
  if (listed == ranged) {
    problems.push_back(listed ? path + ": expected \"values\" or \"range\", not both"
                              : "missing " + path + "/values: a list such as [10, 20, 30] (or a \"range\")");
    return {};
  }
  std::vector<std::vector<json>> points;
  if (ranged) {
    if (width != 1) {
      problems.push_back(path + "/range: a range sets one key; give linked keys as \"values\"");
      return {};
    }
    for (json& value : range_points(item.at("range"), path + "/range", problems)) points.push_back({value});
    return points;
  }
  const json& values = item.at("values");
  if (!values.is_array() || values.empty()) {
    problems.push_back(path + "/values: expected a non-empty array of values, not " + brief(values));
    return {};
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (width == 1) {
      points.push_back({values[i]});
    } else if (values[i].is_array() && values[i].size() == width) {
      points.push_back(values[i].get<std::vector<json>>());
    } else {
      problems.push_back(path + "/values/" + std::to_string(i) + ": expected an array of " +
                         std::to_string(width) + " values, one per key of " + path + "/keys, not " +
                         brief(values[i]));
    }
  }
  return points;
}

// Where the problem of key k of grid point i is reported.
std::string point_path(const json& item, const std::string& path, std::size_t i, std::size_t k,
                       std::size_t width) {
  if (item.contains("range")) return path + "/range";
  return path + "/values/" + std::to_string(i) + (width > 1 ? "/" + std::to_string(k) : "");
}

std::optional<Axis> parse_axis(const json& item, const std::string& path, const json& scene, Problems& problems) {
  if (!item.is_object()) {
    problems.push_back(path + ": expected an axis such as {\"key\": \"frequency\", \"values\": [10, 20]}, not " +
                       brief(item));
    return std::nullopt;
  }
  const std::size_t before = problems.size();
  reject_unknown_keys(item, {"key", "keys", "values", "range", "derive"}, path, problems);
  Axis axis;
  axis.keys = axis_keys(item, path, problems);
  const bool gamma = std::count(axis.keys.begin(), axis.keys.end(), gamma_key) > 0;
  std::vector<Target> targets;
  if (gamma && axis.keys.size() > 1) {
    problems.push_back(path + "/keys: Gamma sets its derived quantity and cannot be linked with other keys");
  } else if (gamma) {
    axis.derive = gamma_derive(item, path, problems);
    if (axis.derive)
      targets.push_back(*resolve_key(axis.derive == Derived::frequency ? "frequency" : "amplitude", scene));
  } else {
    if (item.contains("derive"))
      problems.push_back(path + "/derive: only a Gamma axis derives a quantity (\"key\": \"Gamma\")");
    for (std::size_t k = 0; k < axis.keys.size(); ++k) {
      const std::optional<Target> target = resolve_key(axis.keys[k], scene);
      if (target)
        targets.push_back(*target);
      else
        problems.push_back(unknown_axis_key(
            axis.keys[k], path + (item.contains("keys") ? "/keys/" + std::to_string(k) : "/key"), scene));
    }
  }
  axis.points = axis_points(item, std::max<std::size_t>(1, axis.keys.size()), path, problems);
  if (problems.size() > before) return std::nullopt;
  for (std::size_t i = 0; i < axis.points.size(); ++i)
    for (std::size_t k = 0; k < axis.points[i].size(); ++k) {
      const std::string where = point_path(item, path, i, k, axis.keys.size());
      const json& value = axis.points[i][k];
      if (!gamma)
        check_shape(value, targets[k].schema, targets[k].field, where, problems);
      else if (!value.is_number() || !(value.get<double>() > 0))
        problems.push_back(where + ": expected a positive number Γ = 4π²f²A/g, not " + brief(value));
    }
  for (const Target& target : targets) axis.targets.push_back(target.pointer);
  if (problems.size() > before) return std::nullopt;
  return axis;
}

// One axis per scene value: two would fight over it, and a value inside a
// subtree another axis replaces would be lost.
void check_overlaps(const std::vector<Axis>& grid, Problems& problems) {
  auto covers = [](const std::string& outer, const std::string& inner) {
    return inner.compare(0, outer.size(), outer) == 0 &&
           (inner.size() == outer.size() || inner[outer.size()] == '/');
  };
  for (std::size_t a = 0; a < grid.size(); ++a)
    for (std::size_t k = 0; k < grid[a].targets.size(); ++k)
      for (std::size_t b = 0; b <= a; ++b)
        for (std::size_t l = 0; l < (b == a ? k : grid[b].targets.size()); ++l) {
          const std::string mine = grid[a].targets[k].to_string(), theirs = grid[b].targets[l].to_string();
          if (covers(mine, theirs) || covers(theirs, mine))
            problems.push_back("/grid/" + std::to_string(a) + ": " + grid[a].keys[k] + " sets /scene" + mine +
                               ", which /grid/" + std::to_string(b) + " (" + grid[b].keys[l] +
                               ") already sets: expected one axis per scene value");
        }
}

// ---- jobs ----

std::string hash_id(const json& resolved) {
  const std::string text = resolved.dump() + "#schema" + std::to_string(job_schema_version);
  std::uint64_t hash = 14695981039346656037ull;  // FNV-1a 64
  for (unsigned char c : text) hash = (hash ^ c) * 1099511628211ull;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return hex;
}

std::string label_value(const json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_float()) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", value.get<double>());
    return text;
  }
  return value.dump();
}

double gamma_of(const Scene& s) {
  const double omega = 2 * std::numbers::pi * s.vibration.frequency;
  return omega * omega * s.vibration.amplitude / s.gravity;
}

// f = sqrt(Γg/(4π²A)) or A = Γg/(4π²f²); nullopt where the other quantity or g vanishes.
std::optional<double> derive_from_gamma(double gamma, Derived derive, const json& scene) {
  const double g = scene.at("gravity").get<double>();
  const double other =
      scene.at("vibration").at(derive == Derived::frequency ? "amplitude" : "frequency").get<double>();
  if (!(g > 0 && other > 0)) return std::nullopt;
  const double four_pi_squared = 4 * std::numbers::pi * std::numbers::pi;
  return derive == Derived::frequency ? std::sqrt(gamma * g / (four_pi_squared * other))
                                      : gamma * g / (four_pi_squared * other * other);
}

// The scene without what shaking alone changes: the settled bed depends on the rest.
json settle_relevant(json scene) {
  scene.at("vibration").erase("amplitude");
  scene.at("vibration").erase("frequency");
  scene.at("effects").erase("vibration");
  return scene;
}

Job make_job(const SweepSpec& spec, const std::vector<std::size_t>& index, Problems& problems) {
  json scene = spec.scene;
  for (std::size_t a = 0; a < spec.grid.size(); ++a)
    if (!spec.grid[a].derive)
      for (std::size_t k = 0; k < spec.grid[a].keys.size(); ++k)
        scene[spec.grid[a].targets[k]] = spec.grid[a].points[index[a]][k];
  Job job;
  // Γ axes last: the quantity they do not derive may come from any other axis.
  std::vector<std::vector<std::pair<std::string, json>>> swept(spec.grid.size());
  for (std::size_t a = 0; a < spec.grid.size(); ++a) {
    const Axis& axis = spec.grid[a];
    for (std::size_t k = 0; k < axis.keys.size() && !axis.derive; ++k)
      swept[a].emplace_back(axis.keys[k], axis.points[index[a]][k]);
    if (!axis.derive) continue;
    const double gamma = axis.points[index[a]][0].get<double>();
    const std::string derived = *axis.derive == Derived::frequency ? "frequency" : "amplitude";
    const std::optional<double> value = derive_from_gamma(gamma, *axis.derive, scene);
    if (!value) {
      problems.push_back("/grid/" + std::to_string(a) + ": Γ = " + show(gamma) + " cannot give the " + derived +
                         " where gravity or the " + (derived == "frequency" ? "amplitude" : "frequency") +
                         " is 0: expected both positive");
      continue;
    }
    scene[axis.targets[0]] = *value;
    swept[a] = {{gamma_key, axis.points[index[a]][0]}, {derived, *value}};
  }
  std::vector<std::string> pairs;
  for (const auto& axis_pairs : swept)
    for (const auto& [key, value] : axis_pairs) {
      job.coordinates.emplace_back(key, value);
      pairs.push_back(key + "=" + label_value(value));
    }
  job.label = pairs.empty() ? spec.name : joined(pairs, "_");
  job.scene = scene_from_json(scene, "/scene");
  job.run = spec.run;
  job.analysis = spec.analysis;
  // Through the typed scene and back: 10 and 10.0 then hash alike.
  job.parameters = {
      {"scene", to_json(job.scene)}, {"run", run_json(job.run)}, {"analysis", analysis_json(job.analysis)}};
  job.id = hash_id(job.parameters);
  job.settle_id = hash_id(settle_relevant(job.parameters.at("scene")));
  job.gamma = gamma_of(job.scene);
  return job;
}

std::vector<Job> expand_into(const SweepSpec& spec, Problems& problems) {
  std::size_t count = 1;
  for (const Axis& axis : spec.grid) {
    count *= axis.points.size();
    if (count > max_jobs) {
      problems.push_back("/grid: more than " + std::to_string(max_jobs) + " jobs: expected a smaller grid");
      return {};
    }
  }
  std::vector<Job> jobs;
  std::vector<std::size_t> index(spec.grid.size());
  for (std::size_t n = 0; n < count; ++n) {
    std::size_t rest = n;
    for (std::size_t a = spec.grid.size(); a-- > 0;) {
      index[a] = rest % spec.grid[a].points.size();
      rest /= spec.grid[a].points.size();
    }
    jobs.push_back(make_job(spec, index, problems));
  }
  return jobs;
}

// A problem shared by every job is reported once; others name their jobs.
void check_jobs(const std::vector<Job>& jobs, Problems& problems) {
  std::vector<std::pair<std::string, std::vector<std::string>>> found;
  for (const Job& job : jobs) {
    Problems own = check_scene(job.scene);
    check_timing(job.run, job.scene, own);
    for (const std::string& problem : own) {
      auto same = std::find_if(found.begin(), found.end(), [&](const auto& f) { return f.first == problem; });
      if (same == found.end()) same = found.insert(found.end(), {problem, {}});
      same->second.push_back(job.label);
    }
  }
  for (const auto& [problem, labels] : found) {
    if (labels.size() == jobs.size()) {
      problems.push_back(problem);
      continue;
    }
    const std::size_t shown = std::min<std::size_t>(labels.size(), 3);
    std::string where = joined({labels.begin(), labels.begin() + shown}, ", ");
    if (labels.size() > shown) where += " and " + std::to_string(labels.size() - shown) + " more";
    problems.push_back(problem + " (in job" + (labels.size() > 1 ? "s " : " ") + where + ")");
  }
  std::vector<std::pair<std::string, std::string>> seen;  // id, label
  for (const Job& job : jobs) {
    auto same = std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == job.id; });
    if (same != seen.end())
      problems.push_back("/grid: jobs " + same->second + " and " + job.label +
                         " resolve to the same parameters: expected each value once per axis");
    else
      seen.emplace_back(job.id, job.label);
  }
}

void read_name(const json& document, SweepSpec& spec, Problems& problems) {
  const std::string valid = "expected letters, digits and _ . - (it names the results folder)";
  if (!document.contains("name")) {
    problems.push_back("missing /name: " + valid);
    return;
  }
  const json& name = document.at("name");
  const bool ok = name.is_string() && !name.get<std::string>().empty() && name != "." && name != ".." &&
                  name.get<std::string>().find_first_not_of(
                      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                      "0123456789_.-") == std::string::npos;
  if (ok)
    spec.name = name.get<std::string>();
  else
    problems.push_back("/name = " + brief(name) + ": " + valid);
}

Problems unique(const Problems& problems) {
  Problems out;
  for (const std::string& problem : problems)
    if (std::find(out.begin(), out.end(), problem) == out.end()) out.push_back(problem);
  return out;
}

}  // namespace

std::vector<std::string> check_scene(const Scene& scene) {
  Problems problems;
  check_values(scene, problems);
  // Room and stability estimates divide by these values: only sane ones.
  if (problems.empty()) check_room(scene, problems);
  if (problems.empty()) check_time_step(scene, problems);
  return problems;
}

SweepSpec parse_spec(const json& document, const std::string& origin) {
  if (!document.is_object())
    throw SpecError(origin,
                    {"expected a JSON object with keys name, scene, run, analysis, grid, not " + brief(document)});
  Problems problems;
  reject_unknown_keys(document, {"name", "description", "scene", "run", "analysis", "grid"}, "", problems);
  SweepSpec spec;
  read_name(document, spec, problems);
  if (document.contains("description")) {
    if (document.at("description").is_string())
      spec.description = document.at("description").get<std::string>();
    else
      problems.push_back("/description: expected a string, not " + brief(document.at("description")));
  }
  const std::size_t before_scene = problems.size();
  spec.scene = to_json(scene_from_json(resolved_part(document, "scene", to_json(Scene{}), problems), "/scene"));
  const bool scene_understood = problems.size() == before_scene;
  spec.run = read_run(resolved_part(document, "run", run_json({}), problems));
  spec.analysis = read_analysis(resolved_part(document, "analysis", analysis_json({}), problems));
  const json grid = document.value("grid", json::array());
  if (!grid.is_array()) problems.push_back("/grid: expected an array of axes, not " + brief(grid));
  for (std::size_t a = 0; a < grid.size() && grid.is_array(); ++a)
    if (std::optional<Axis> axis = parse_axis(grid[a], "/grid/" + std::to_string(a), spec.scene, problems))
      spec.grid.push_back(std::move(*axis));
  check_overlaps(spec.grid, problems);
  check_settings(spec.run, spec.analysis, problems);
  // Jobs are only meaningful for a spec whose every axis was understood;
  // otherwise the base scene's physics is still worth reporting now.
  if (problems.empty()) {
    check_jobs(expand_into(spec, problems), problems);
  } else if (scene_understood) {
    const Problems physics = check_scene(scene_from_json(spec.scene, "/scene"));
    problems.insert(problems.end(), physics.begin(), physics.end());
  }
  if (!problems.empty()) throw SpecError(origin, unique(problems));
  return spec;
}

SweepSpec load_spec(const std::filesystem::path& file) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(file, error))
    throw SpecError(
        file.string(),
        {std::filesystem::exists(file, error) ? "not a regular file: expected a JSON spec" : "no such spec file"});
  std::ifstream in(file);
  if (!in) throw SpecError(file.string(), {"cannot open the spec file for reading"});
  json document;
  try {
    // Comments are allowed: specs are documents people annotate.
    document = json::parse(in, nullptr, true, true);
  } catch (const json::parse_error& e) {
    const std::string what = e.what();
    throw SpecError(file.string(), {"not valid JSON: " + what.substr(what.find(']') + 2)});
  }
  return parse_spec(document, file.string());
}

std::vector<Job> expand(const SweepSpec& spec) {
  Problems problems;
  std::vector<Job> jobs = expand_into(spec, problems);
  if (!problems.empty()) throw SpecError(spec.name, problems);
  return jobs;
}

}  // namespace segsweep
