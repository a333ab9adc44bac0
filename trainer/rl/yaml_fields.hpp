#pragma once
// The trainer's config files (training config, evaluation suite): the clip and env readers, on
// config::Fields (scenebot/core/yaml_fields.hpp). Private to trainer/rl.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "scenebot/core/config.hpp"
#include "scenebot/core/data.hpp"
#include "scenebot/core/yaml_fields.hpp"
#include "scenebot/rl/config.hpp"

namespace scenebot::rl::yaml {

namespace fs = std::filesystem;
using config::ConfigError;
using config::Fields;
using config::non_negative;
using config::positive;
using config::positive_int;
using config::unit;

inline std::string resolve(const std::string& value, const fs::path& base, const std::string& where,
                           const std::string& field) {
  if (value.empty() || value == "flat") return value;
  if (value.rfind("data:", 0) == 0) {
    const auto dir = data::shared_data_dir();
    if (!dir)
      throw ConfigError(where + ": field '" + field + "': '" + value +
                        "' is in the shared data folder, which is absent (set SCENEBOT_DATA)");
    return (fs::path(*dir) / value.substr(5)).string();
  }
  const fs::path p(value);
  return (p.is_absolute() ? p : base / p).lexically_normal().string();
}

/// Reads the clip fields (name, motion, scene, labels, fps, start_s, end_s, weight, dir) of one
/// entry of a `motions:`-like list, then finishes `f` (other keys are errors). Paths are resolved
/// against `base`; files must exist.
ClipConfig read_clip(Fields& f, const YAML::Node& node, const std::filesystem::path& base, const std::string& prefix);

/// The `env:` mapping.
EnvConfig read_env(const YAML::Node& node, const std::string& path);

}  // namespace scenebot::rl::yaml
