#pragma once
// A launch file of scenebot-launch (deploy/launch/*.yaml), read and validated at load:
//
//   name: sim
//   log_dir: /tmp/scenebot-sim            # optional
//   transport: {domain_id: 0}              # given to every service as SCENEBOT_DOMAIN / SCENEBOT_DDS;
//                                          # $SCENEBOT_DOMAIN etc. win over it, --domain / --dds over both
//   services:
//     - name: sim
//       command: [scenebot-sim, --no-lidar]  # a bare name is looked up beside scenebot-launch, then on PATH
//       restart: true                       # default true
//       max_restarts: 5                     # default 5
//       env: {OMP_NUM_THREADS: "1"}
//
// Words may use ${LAUNCH_DIR} (the launch file's folder) and ${VAR} for any environment variable;
// an unset variable is an error naming the file and line. ${VAR:-DEFAULT}: DEFAULT (which may use
// ${...} itself) where VAR is unset or empty.

#include <map>
#include <string>
#include <vector>

#include "scenebot/transport/transport.hpp"

namespace scenebot::deploy {

struct ServiceSpec {
  std::string name;
  std::vector<std::string> command;  ///< program and arguments, variables expanded
  std::map<std::string, std::string> env;
  bool restart = true;
  int max_restarts = 5;
};

struct LaunchFile {
  std::string name;     ///< the file's `name`, else its stem
  std::string log_dir;  ///< empty: the launcher's default
  transport::TransportConfig transport;  ///< flags, then the environment, then the file, then the defaults
  std::string transport_summary;         ///< config::TransportChoice::summary(): each setting and its origin
  std::vector<ServiceSpec> services;  ///< at least one
};

/// Reads a launch file; throws config::ConfigError "FILE:LINE: field 'x': why" on anything wrong
/// (a missing file, a YAML syntax error, an unknown key, a wrong type, an unset variable).
/// `dds` (not empty) and `domain` (not -1) are scenebot-launch's --dds / --domain: the transport is
/// config::choose_transport's (flags, then SCENEBOT_DDS / SCENEBOT_DOMAIN / SCENEBOT_SECURITY_DIR,
/// then the file's `transport:`, then the defaults); a bad flag or variable throws
/// std::invalid_argument naming it.
LaunchFile load_launch_file(const std::string& path, const std::string& dds = "", int domain = -1);

}  // namespace scenebot::deploy
