#include "SceneJson.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "SpecError.h"

namespace segsweep {

namespace {

using nlohmann::json;

template <class Enum>
using Words = std::vector<std::pair<Enum, std::string>>;

const Words<ContainerKind> container_words{{ContainerKind::cylinder, "cylinder"},
                                           {ContainerKind::periodic_box, "periodic_box"},
                                           {ContainerKind::open, "open"}};
const Words<IntegratorKind> integrator_words{{IntegratorKind::gear, "gear"}, {IntegratorKind::verlet, "verlet"}};
const Words<GearPositionCorrector> corrector_words{{GearPositionCorrector::velocity_forces, "velocity_forces"},
                                                   {GearPositionCorrector::position_forces, "position_forces"}};

template <class Enum>
std::string word_of(Enum value, const Words<Enum>& words) {
  for (const auto& [e, word] : words)
    if (e == value) return word;
  throw std::logic_error("an enum value without a JSON word");
}

template <class Enum>
Enum enum_of(const std::string& word, const Words<Enum>& words) {
  for (const auto& [e, w] : words)
    if (w == word) return e;
  throw std::logic_error("'" + word + "' passed the shape check but names no enum value");
}

template <class Enum>
std::vector<std::string> list(const Words<Enum>& words) {
  std::vector<std::string> out;
  for (const auto& [e, word] : words) out.push_back(word);
  return out;
}

// Text fields are enums; the key they sit under says which.
std::vector<std::string> allowed_words(const std::string& field) {
  if (field == "kind") return list(container_words);
  if (field == "integrator") return list(integrator_words);
  if (field == "gear_corrector") return list(corrector_words);
  return {};
}

}  // namespace

std::string integrator_word(IntegratorKind integrator) { return word_of(integrator, integrator_words); }

namespace {

json material_json(const Material& m) {
  return {{"modulus", m.modulus}, {"gamma_n", m.gamma_n}, {"gamma_s", m.gamma_s}, {"friction", m.friction}};
}

Material read_material(const json& j) {
  return {j.at("modulus").get<double>(), j.at("gamma_n").get<double>(), j.at("gamma_s").get<double>(),
          j.at("friction").get<double>()};
}

json bed_json(const Bed& bed) {
  json intruders = json::array();
  for (const Intruder& big : bed.intruders)
    intruders.push_back({{"radius", big.radius}, {"density", big.density}});
  return {{"grain_count", bed.grain_count}, {"radius_min", bed.radius_min},
          {"radius_max", bed.radius_max},   {"density", bed.density},
          {"intruders", intruders},         {"seed", bed.seed},
          {"settle_time", bed.settle_time}, {"settle_kinetic_energy", bed.settle_kinetic_energy}};
}

Bed read_bed(const json& j) {
  Bed bed;
  bed.grain_count = j.at("grain_count").get<int>();
  bed.radius_min = j.at("radius_min").get<double>();
  bed.radius_max = j.at("radius_max").get<double>();
  bed.density = j.at("density").get<double>();
  bed.intruders.clear();
  for (const json& big : j.at("intruders"))
    bed.intruders.push_back({big.at("radius").get<double>(), big.at("density").get<double>()});
  bed.seed = j.at("seed").get<std::uint64_t>();
  bed.settle_time = j.at("settle_time").get<double>();
  bed.settle_kinetic_energy = j.at("settle_kinetic_energy").get<double>();
  return bed;
}

std::string found(const json& value) { return ", not " + brief(value); }

// Integers may be written 1e3: JSON has one number type, and users write it so.
bool fits_integer(const json& value, bool non_negative) {
  if (!value.is_number()) return false;
  if (value.is_number_unsigned()) return non_negative || value.get<std::uint64_t>() <= std::uint64_t(INT32_MAX);
  const double v = value.get<double>();
  const double low = non_negative ? 0.0 : double(INT32_MIN);
  const double high = non_negative ? 18446744073709549568.0 : double(INT32_MAX);
  return std::floor(v) == v && v >= low && v <= high;
}

void check_scalar(const json& value, const json& schema, const std::string& field, const std::string& path,
                  std::vector<std::string>& problems) {
  if (schema.is_boolean() && !value.is_boolean()) {
    problems.push_back(path + ": expected true or false" + found(value));
  } else if (schema.is_number_integer()) {
    const bool non_negative = schema.is_number_unsigned();
    if (!fits_integer(value, non_negative))
      problems.push_back(path + ": expected " + (non_negative ? "a non-negative integer" : "an integer") +
                         found(value));
  } else if (schema.is_number() && !value.is_number()) {
    problems.push_back(path + ": expected a number" + found(value));
  } else if (schema.is_string()) {
    const std::vector<std::string> words = allowed_words(field);
    const bool allowed =
        value.is_string() && (words.empty() || std::count(words.begin(), words.end(), value.get<std::string>()));
    if (!allowed) {
      std::string choices;
      for (const std::string& word : words) choices += (choices.empty() ? "\"" : ", \"") + word + "\"";
      problems.push_back(path + ": expected " + (words.empty() ? "a string" : "one of " + choices) + found(value));
    }
  }
}

// Optimal string alignment: swapped neighbours count as one edit, the commonest typo.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  auto same = [&](std::size_t i, std::size_t j) {
    return std::tolower(static_cast<unsigned char>(a[i])) == std::tolower(static_cast<unsigned char>(b[j]));
  };
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same(i - 1, j - 1) ? 0 : 1)});
      if (i > 1 && j > 1 && same(i - 1, j - 2) && same(i - 2, j - 1))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

}  // namespace

json to_json(const Scene& s) {
  return {{"grain", material_json(s.grain)},
          {"wall", material_json(s.wall)},
          {"container",
           {{"kind", word_of(s.container.kind, container_words)},
            {"radius", s.container.radius},
            {"side", s.container.side},
            {"wall_radius", s.container.wall_radius}}},
          {"vibration", {{"amplitude", s.vibration.amplitude}, {"frequency", s.vibration.frequency}}},
          {"bed", bed_json(s.bed)},
          {"effects",
           {{"gravity", s.switches.gravity},
            {"vibration", s.switches.vibration},
            {"rotation", s.switches.rotation},
            {"grain_friction", s.switches.grain_friction},
            {"wall_friction", s.switches.wall_friction}}},
          {"gravity", s.gravity},
          {"clamp_attractive_normal", s.clamp_attractive_normal},
          {"integrator", word_of(s.integrator, integrator_words)},
          {"gear_corrector", word_of(s.gear_corrector, corrector_words)},
          {"time_step", s.time_step},
          {"skin", s.skin}};
}

Scene scene_from_json(const json& partial, const std::string& path) {
  const json defaults = to_json(Scene{});
  std::vector<std::string> problems;
  check_shape(partial, defaults, "", path, problems);
  if (!problems.empty()) throw SpecError("", std::move(problems));
  const json j = merge_over(defaults, partial);
  Scene s;
  s.grain = read_material(j.at("grain"));
  s.wall = read_material(j.at("wall"));
  const json& c = j.at("container");
  s.container = {enum_of(c.at("kind").get<std::string>(), container_words), c.at("radius").get<double>(),
                 c.at("side").get<double>(), c.at("wall_radius").get<double>()};
  s.vibration = {j.at("vibration").at("amplitude").get<double>(), j.at("vibration").at("frequency").get<double>()};
  s.bed = read_bed(j.at("bed"));
  const json& e = j.at("effects");
  s.switches = {e.at("gravity").get<bool>(), e.at("vibration").get<bool>(), e.at("rotation").get<bool>(),
                e.at("grain_friction").get<bool>(), e.at("wall_friction").get<bool>()};
  s.gravity = j.at("gravity").get<double>();
  s.clamp_attractive_normal = j.at("clamp_attractive_normal").get<bool>();
  s.integrator = enum_of(j.at("integrator").get<std::string>(), integrator_words);
  s.gear_corrector = enum_of(j.at("gear_corrector").get<std::string>(), corrector_words);
  s.time_step = j.at("time_step").get<double>();
  s.skin = j.at("skin").get<double>();
  return s;
}

void check_shape(const json& value, const json& schema, const std::string& field, const std::string& path,
                 std::vector<std::string>& problems) {
  if (schema.is_object()) {
    std::vector<std::string> keys;
    for (const auto& [key, unused] : schema.items()) keys.push_back(key);
    if (!value.is_object()) {
      std::string listed;
      for (const std::string& key : keys) listed += (listed.empty() ? "" : ", ") + key;
      problems.push_back(path + ": expected an object with keys among " + listed + found(value));
      return;
    }
    for (const auto& [key, item] : value.items()) {
      if (schema.contains(key))
        check_shape(item, schema.at(key), key, path + "/" + key, problems);
      else
        problems.push_back(unknown_key(path, key, keys));
    }
  } else if (schema.is_array()) {
    if (!value.is_array()) {
      problems.push_back(path + ": expected an array" + found(value));
      return;
    }
    for (std::size_t i = 0; i < value.size() && !schema.empty(); ++i)
      check_shape(value[i], schema.front(), field, path + "/" + std::to_string(i), problems);
  } else {
    check_scalar(value, schema, field, path, problems);
  }
}

json merge_over(const json& defaults, const json& partial) {
  if (defaults.is_object() && partial.is_object()) {
    json out = defaults;
    for (const auto& [key, item] : partial.items())
      out[key] = defaults.contains(key) ? merge_over(defaults.at(key), item) : item;
    return out;
  }
  if (defaults.is_array() && partial.is_array() && !defaults.empty()) {
    json out = json::array();
    for (const json& item : partial) out.push_back(merge_over(defaults.front(), item));
    return out;
  }
  return partial;
}

std::string brief(const json& value) {
  std::string text = value.dump();
  return text.size() > 40 ? text.substr(0, 37) + "..." : text;
}

std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const std::string& candidate : candidates) {
    const std::size_t d = edit_distance(word, candidate);
    if (d < best_distance) best = candidate, best_distance = d;
  }
  // A third of the letters wrong is still a typo; more is another word.
  return best_distance <= std::max<std::size_t>(2, word.size() / 3) ? best : "";
}

std::string unknown_key(const std::string& path, const std::string& key, const std::vector<std::string>& valid) {
  const std::string guess = nearest(key, valid);
  if (!guess.empty()) return "unknown key " + path + "/" + key + " — did you mean " + path + "/" + guess + "?";
  std::string listed;
  for (const std::string& v : valid) listed += (listed.empty() ? "" : ", ") + v;
  return "unknown key " + path + "/" + key + " — valid keys there: " + listed;
}

}  // namespace segsweep
