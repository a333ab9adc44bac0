#include "scenebot/core/config.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>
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

// transport.security: a directory and identity, or the six files; relative paths are taken from
// the YAML file's folder.
transport::SecurityConfig security_from_yaml(const YAML::Node& node, const std::string& path,
                                             transport::SecurityConfig s) {
  if (!node.IsMap()) throw ConfigError(where(path, node) + ": field 'transport.security': expected a mapping");
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  auto file = [&](const YAML::Node& v, const std::string& field) {
    const std::filesystem::path p = scalar<std::string>(v, path, field);
    return p.empty() || p.is_absolute() ? p.string() : (base / p).lexically_normal().string();
  };
  static const std::map<std::string, std::string transport::SecurityConfig::*> kFiles{
      {"dir", &transport::SecurityConfig::directory},
      {"identity_ca", &transport::SecurityConfig::identity_ca},
      {"identity_certificate", &transport::SecurityConfig::identity_certificate},
      {"private_key", &transport::SecurityConfig::private_key},
      {"permissions_ca", &transport::SecurityConfig::permissions_ca},
      {"governance", &transport::SecurityConfig::governance},
      {"permissions", &transport::SecurityConfig::permissions}};
  for (const auto& kv : node) {
    const auto key = yaml_key(kv.first, path, "transport.security");
    const std::string field = "transport.security." + key;
    if (key == "identity") {
      s.identity = scalar<std::string>(kv.second, path, field);
    } else if (auto it = kFiles.find(key); it != kFiles.end()) {
      std::string& target = s.*(it->second);
      target = file(kv.second, field);
      if (!target.empty() && !std::filesystem::exists(target)) {
        throw ConfigError(where(path, kv.second) + ": field '" + field + "': " + target + ": no such file");
      }
    } else {
      throw ConfigError(where(path, kv.first) + ": unknown field '" + field +
                        "' (dir, identity, identity_ca, identity_certificate, private_key, permissions_ca, "
                        "governance, permissions)");
    }
  }
  return s;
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

YAML::Node yaml_section(const YAML::Node& root, const std::string& key, const std::string& path) {
  if (!root || root.IsNull()) return YAML::Node(YAML::NodeType::Null);
  if (!root.IsMap()) throw ConfigError(where(path, root) + ": expected a mapping with '" + key + "'");
  return root[key];
}

std::string yaml_key(const YAML::Node& key, const std::string& path, const std::string& mapping) {
  if (key.IsScalar()) return key.Scalar();
  if (key.IsNull()) return "";  // `? : value` or `~: value`: no key at all, an unknown field below
  throw ConfigError(where(path, key) + (mapping.empty() ? "" : ": field '" + mapping + "'") + ": a key that is not a string");
}

transport::TransportConfig transport_from_yaml(const YAML::Node& node, const std::string& path,
                                               transport::TransportConfig c) {
  if (!node || node.IsNull()) return c;
  if (!node.IsMap()) throw ConfigError(where(path, node) + ": field 'transport': expected a mapping");
  static const std::set<std::string> known{"vendor", "domain_id", "interface", "peers", "multicast",
                                           "socket_buffer_bytes", "max_participants", "announce_period_ms", "security"};
  // multicast without peers: the default loopback peer means nothing on another interface
  bool peers_given = false;
  bool multicast_given = false;
  for (const auto& kv : node) {
    const auto key = yaml_key(kv.first, path, "transport");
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
        peers_given = true;
      } else if (key == "multicast") {
        c.multicast = scalar<bool>(v, path, field);
        multicast_given = c.multicast;
      } else if (key == "socket_buffer_bytes") {
        c.socket_buffer_bytes = scalar<int>(v, path, field);
      } else if (key == "max_participants") {
        c.max_participants = scalar<int>(v, path, field);
      } else if (key == "announce_period_ms") {
        c.announce_period = std::chrono::milliseconds(scalar<int>(v, path, field));
      } else if (key == "security") {
        c.security = security_from_yaml(v, path, c.security);
      }
      // The security files are checked once the identity is known (service_transport, Participant::create).
      transport::TransportConfig rest = c;
      rest.security = {};
      if (rest.peers.empty() && node["multicast"] && node["multicast"].IsScalar() && node["multicast"].as<std::string>() == "true") {
        rest.multicast = true;  // `peers: []` before `multicast: true`
      }
      rest.validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError(where(path, v) + ": field '" + field + "': " + e.what());
    }
  }
  if (multicast_given && !peers_given && c.peers == transport::TransportConfig{}.peers) c.peers.clear();
  return c;
}

std::string TransportChoice::summary() const {
  std::string s = "dds " + std::string(transport::to_string(config.vendor)) + " (" + vendor_from + "), domain " +
                  std::to_string(config.domain_id) + " (" + domain_from + "), security ";
  if (!config.security.enabled()) return s + "off";
  return s + "on (identity " + (config.security.identity.empty() ? std::string("each service's own") : config.security.identity) +
         ", " + security_from + ")";
}

TransportChoice choose_transport(const YAML::Node& section, const std::string& path, const std::string& dds,
                                 int domain) {
  TransportChoice c;
  // the file over the defaults
  const transport::TransportConfig defaults;
  c.config = transport_from_yaml(section, path, defaults);
  if (section && section.IsMap()) {
    if (section["vendor"]) c.vendor_from = path;
    if (section["domain_id"]) c.domain_from = path;
    if (section["security"]) c.security_from = path;
  }
  // the environment over the file
  c.config = transport::TransportConfig::from_environment(c.config);
  const auto set = [](const char* name) {
    const char* v = std::getenv(name);
    return v != nullptr && *v != '\0';
  };
  if (set("SCENEBOT_DDS")) c.vendor_from = "SCENEBOT_DDS";
  if (set("SCENEBOT_DOMAIN")) c.domain_from = "SCENEBOT_DOMAIN";
  if (set("SCENEBOT_SECURITY_DIR")) c.security_from = "SCENEBOT_SECURITY_DIR";
  // the flags over everything
  if (!dds.empty()) {
    try {
      c.config.vendor = transport::parse_vendor(dds);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--dds: ") + e.what());
    }
    c.vendor_from = "--dds";
  }
  if (domain != -1) {  // -1: no flag
    if (domain < 0 || domain > 232) throw std::invalid_argument("--domain " + std::to_string(domain) + " is not a domain id in 0..232");
    c.config.domain_id = domain;
    c.domain_from = "--domain";
  }
  return c;
}

TransportChoice service_transport_choice(const std::string& config_file, const std::string& dds, int domain,
                                         const std::string& identity) {
  const YAML::Node section =
      config_file.empty() ? YAML::Node(YAML::NodeType::Null) : yaml_section(load_yaml_file(config_file), "transport", config_file);
  TransportChoice c = choose_transport(section, config_file, dds, domain);
  if (c.config.security.enabled() && c.config.security.identity.empty()) c.config.security.identity = identity;
  c.config.security.validate();  // a missing or unreadable file: an error naming it, never a participant without security
  return c;
}

transport::TransportConfig service_transport(const std::string& config_file, const std::string& dds, int domain,
                                             const std::string& identity) {
  return service_transport_choice(config_file, dds, domain, identity).config;
}

}  // namespace scenebot::config
