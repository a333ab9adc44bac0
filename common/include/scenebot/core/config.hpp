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

/// The `key` section of a file's top-level mapping (a null node if the file or the key is empty);
/// throws ConfigError "FILE:LINE: expected a mapping with 'key'" if the top level is not a mapping
/// (yaml-cpp's operator[] would throw its own BadSubscript there).
YAML::Node yaml_section(const YAML::Node& root, const std::string& key, const std::string& path);

/// A mapping's key as a string; throws ConfigError "FILE:LINE: field 'mapping': a key that is not a
/// string" for a sequence or mapping used as a key (yaml-cpp's as<std::string> would throw BadConversion).
/// `mapping` names the mapping the key is in (empty: the top level).
std::string yaml_key(const YAML::Node& key, const std::string& path, const std::string& mapping);

/// Reads the `transport:` mapping (every key optional; unknown keys are errors) over `base`.
/// `security:` takes `dir` and `identity`, or the six files (SecurityConfig's field names); relative
/// paths are from the YAML file's folder.
transport::TransportConfig transport_from_yaml(const YAML::Node& node, const std::string& path,
                                               transport::TransportConfig base = {});

/// A transport and where its vendor, domain and security came from, for the line every binary
/// prints at start ("dds cyclonedds (default), domain 41 (SCENEBOT_DOMAIN), security off").
struct TransportChoice {
  transport::TransportConfig config;
  std::string vendor_from = "default";    ///< "--dds", "SCENEBOT_DDS", the file's path, or "default"
  std::string domain_from = "default";    ///< "--domain", "SCENEBOT_DOMAIN", the file's path, or "default"
  std::string security_from = "default";  ///< "SCENEBOT_SECURITY_DIR", the file's path, or "default" (off)
  /// "dds V (FROM), domain N (FROM), security off|on (identity I, FROM)".
  std::string summary() const;
};

/// The one precedence rule for transport settings, in every binary: the command-line flags (`dds`
/// when not empty, `domain` when >= 0), then the environment (SCENEBOT_DDS, SCENEBOT_DOMAIN,
/// SCENEBOT_SECURITY_DIR, SCENEBOT_SECURITY_IDENTITY), then `section` (the `transport:` mapping of
/// the config or launch file `path`; null: none), then the defaults. Throws ConfigError for a bad
/// file, std::invalid_argument for a bad variable or flag (naming it). The security files are not
/// checked here (the identity may still be unknown: service_transport checks them).
TransportChoice choose_transport(const YAML::Node& section, const std::string& path, const std::string& dds,
                                 int domain);

/// A service's transport by choose_transport's rule from `config_file`'s `transport:` section (if a
/// file is given) and the --dds / --domain flags. With DDS-Security on and no identity named, the
/// service's own `identity` (its folder in the security directory, e.g. "policy") is used. Throws
/// std::invalid_argument naming a missing or unreadable security file.
TransportChoice service_transport_choice(const std::string& config_file, const std::string& dds, int domain,
                                         const std::string& identity = "");
/// service_transport_choice(...).config.
transport::TransportConfig service_transport(const std::string& config_file, const std::string& dds, int domain,
                                             const std::string& identity = "");

}  // namespace scenebot::config
