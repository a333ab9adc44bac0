#include "scenebot/core/config.hpp"

#include <filesystem>
#include <set>

namespace scenebot::config {
namespace {

std::string where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? path + ":" + std::to_string(mark.line + 1) : path;
}

template <class T>
T scalar(const YAML::Node& node, const std::string& path, const std::string& field) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(where(path, node) + ": field '" + field + "': expected " +
                      (std::is_same_v<T, std::string> ? "a string" : "a number"));
  }
}

}  // namespace

YAML::Node load_yaml_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw ConfigError(path + ": no such file");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

transport::TransportConfig transport_from_yaml(const YAML::Node& node, const std::string& path,
                                               transport::TransportConfig c) {
  if (!node || node.IsNull()) return c;
  if (!node.IsMap()) throw ConfigError(where(path, node) + ": field 'transport': expected a mapping");
  static const std::set<std::string> known{"vendor", "domain_id", "interface", "peers", "socket_buffer_bytes",
                                           "max_participants", "announce_period_ms"};
  for (const auto& kv : node) {
    const auto key = kv.first.as<std::string>();
    const std::string field = "transport." + key;
    if (!known.count(key)) throw ConfigError(where(path, kv.first) + ": unknown field '" + field + "'");
    const YAML::Node& v = kv.second;
    try {
      if (key == "vendor") {
        c.vendor = transport::parse_vendor(scalar<std::string>(v, path, field));
      } else if (key == "domain_id") {
        c.domain_id = scalar<int>(v, path, field);
      } else if (key == "interface") {
        c.interface_address = scalar<std::string>(v, path, field);
      } else if (key == "peers") {
        if (!v.IsSequence()) throw ConfigError(where(path, v) + ": field '" + field + "': expected a list");
        c.peers.clear();
        for (const auto& p : v) c.peers.push_back(scalar<std::string>(p, path, field));
      } else if (key == "socket_buffer_bytes") {
        c.socket_buffer_bytes = scalar<int>(v, path, field);
      } else if (key == "max_participants") {
        c.max_participants = scalar<int>(v, path, field);
      } else if (key == "announce_period_ms") {
        c.announce_period = std::chrono::milliseconds(scalar<int>(v, path, field));
      }
      c.validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError(where(path, v) + ": field '" + field + "': " + e.what());
    }
  }
  return c;
}

transport::TransportConfig service_transport(const std::string& config_file, const std::string& dds, int domain) {
  transport::TransportConfig t = transport::TransportConfig::from_environment();
  if (!config_file.empty()) t = transport_from_yaml(load_yaml_file(config_file)["transport"], config_file, t);
  if (!dds.empty()) t.vendor = transport::parse_vendor(dds);
  if (domain >= 0) t.domain_id = domain;
  return t;
}

}  // namespace scenebot::config
