#pragma once
/// \file scene.hpp
/// Scene files (TOML): parsing, validation, `--set section.key=value` overrides, and writing the
/// resolved scene back as TOML. Every error is a core::InputError that names the key, the value
/// and the allowed range (or, for a malformed file, the line and column).
#include <string>
#include <vector>

#include "granmix/core/scene.hpp"

namespace granmix::io {

/// One documented scene key (used for validation, did-you-mean and `granmix scene keys`).
struct KeyInfo {
  std::string section;
  std::string key;
  std::string type;     ///< "float", "integer", "bool", "string", "float array", "float or matrix"
  std::string meaning;  ///< with the default and the allowed range
};

/// All keys a scene may contain.
const std::vector<KeyInfo>& scene_keys();

/// Parse TOML text (`source` names it in messages), apply overrides ("section.key=value", the
/// value in TOML syntax; a bare word is taken as a string), fill defaults and validate.
core::Scene parse_scene(const std::string& toml_text, const std::string& source,
                        const std::vector<std::string>& overrides = {});
/// Read and parse a scene file. A missing file is an InputError.
core::Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
/// A scene from overrides alone (every key that has no default must be among them).
core::Scene scene_from_overrides(const std::vector<std::string>& overrides);

/// The resolved scene as TOML text; parse_scene(scene_to_toml(s)) reproduces s exactly
/// (floating-point values are written with round-trip precision).
std::string scene_to_toml(const core::Scene& scene);

/// `v` as a TOML basic string, quotes included (JsonObject::quote(): TOML shares JSON's escapes),
/// so that any file name round-trips through a scene or a --set.
std::string toml_quote(const std::string& v);

/// Levenshtein distance (for did-you-mean suggestions).
std::size_t edit_distance(const std::string& a, const std::string& b);

}  // namespace granmix::io
