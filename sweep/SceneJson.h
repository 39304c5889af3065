#pragma once
// A Scene as JSON, every field, SI units, keys named as in Scene.h (the
// switches are "effects"). Reading merges a partial scene over the paper's
// defaults, so a spec names only what it changes; writing is fully resolved,
// so the written form alone says what ran.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "Scene.h"

namespace segsweep {

nlohmann::json to_json(const Scene& scene);

// The JSON word for an integrator ("gear", "verlet"), as specs and messages spell it.
std::string integrator_word(IntegratorKind integrator);

// `path` is where `partial` sits in its document (e.g. "/scene"); problems name
// paths below it. Throws SpecError listing every problem of shape or type.
Scene scene_from_json(const nlohmann::json& partial, const std::string& path);

// The shape checks shared by every part of a spec. `schema` is a fully resolved
// example of what `value` stands for (defaults serve): objects must use its
// keys, arrays follow its first element, scalars its type. `field` is the key
// the value is stored under; it picks the allowed words of text fields.
void check_shape(const nlohmann::json& value, const nlohmann::json& schema, const std::string& field,
                 const std::string& path, std::vector<std::string>& problems);

// `partial` laid over `defaults`: objects merge key by key, an array replaces the
// default array, each of its elements merged over the default's first element.
nlohmann::json merge_over(const nlohmann::json& defaults, const nlohmann::json& partial);

// A value as a message shows it: its JSON text, cut short.
std::string brief(const nlohmann::json& value);

// The candidate closest to `word` by edit distance, or "" when none is close
// enough to be a plausible typo.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);

// "unknown key <path>/<key> — did you mean <path>/<nearest>?", or listing the valid keys.
std::string unknown_key(const std::string& path, const std::string& key, const std::vector<std::string>& valid);

}  // namespace segsweep
