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

/// A service's transport: the environment (SCENEBOT_DDS, SCENEBOT_DOMAIN), then the `transport:`
/// section of `config_file` (if given), then the --dds (if not empty) and --domain (if >= 0) flags.
transport::TransportConfig service_transport(const std::string& config_file, const std::string& dds, int domain);

}  // namespace scenebot::config
