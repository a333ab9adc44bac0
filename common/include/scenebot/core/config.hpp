#pragma once
// YAML configuration, validated at load: every error names the file, line and field.

#include <stdexcept>
#include <string>

#include <yaml-cpp/yaml.h>

#include "scenebot/transport/transport.hpp"

namespace scenebot::config {

/// A configuration file that cannot be used; what() reads "FILE:LINE: field 'x': why".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses a YAML file; throws ConfigError on a missing file or a syntax error.
YAML::Node load_yaml_file(const std::string& path);

/// Reads the `transport:` mapping (every key optional; unknown keys are errors) over `base`.
transport::TransportConfig transport_from_yaml(const YAML::Node& node, const std::string& path,
                                               transport::TransportConfig base = {});

}  // namespace scenebot::config
