#include "scenebot/core/config.hpp"

#include "scenebot/core/yaml_fields.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>

namespace scenebot::config {
namespace {

std::string where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? path + ":" + std::to_string(mark.line + 1) : path;
}

// transport.security: a directory and identity, or the six files; relative paths are taken from
// the YAML file's folder.
transport::SecurityConfig security_from_yaml(const YAML::Node& node, const std::string& path,
                                             transport::SecurityConfig s) {
  Fields f(node, path, "transport.security");
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  static const std::map<std::string, std::string transport::SecurityConfig::*> kFiles{
      {"dir", &transport::SecurityConfig::directory},
      {"identity_ca", &transport::SecurityConfig::identity_ca},
      {"identity_certificate", &transport::SecurityConfig::identity_certificate},
      {"private_key", &transport::SecurityConfig::private_key},
      {"permissions_ca", &transport::SecurityConfig::permissions_ca},
      {"governance", &transport::SecurityConfig::governance},
      {"permissions", &transport::SecurityConfig::permissions}};
  for (const auto& kv : node) {  // unknown keys first, with the list of the known ones
    const auto key = yaml_key(kv.first, path, "transport.security");
    if (key != "identity" && !kFiles.count(key)) {
      throw ConfigError(f.where(kv.first) + ": unknown field 'transport.security." + key +
                        "' (dir, identity, identity_ca, identity_certificate, private_key, permissions_ca, "
                        "governance, permissions)");
    }
  }
  f.get("identity", s.identity);
  for (const auto& [key, member] : kFiles) {
    if (!node[key]) continue;
    std::string value;
    f.get(key, value);
    const std::filesystem::path p = value;
    std::string& target = s.*member;
    target = p.empty() || p.is_absolute() ? p.string() : (base / p).lexically_normal().string();
    if (!target.empty() && !std::filesystem::exists(target)) {
      throw ConfigError(f.where(node[key]) + ": field 'transport.security." + key + "': " + target + ": no such file");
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
  throw ConfigError(where(path, key) + (mapping.empty() ? "" : ": field '" + mapping + "'") +
                    ": a key that is not a string");
}

transport::TransportConfig transport_from_yaml(const YAML::Node& node, const std::string& path,
                                               transport::TransportConfig c) {
  if (!node || node.IsNull()) return c;
  Fields f(node, path, "transport");
  // multicast without peers: the default loopback peer means nothing on another interface
  bool peers_given = false;
  bool multicast_given = false;
  // in the file's order, each field read and the whole validated: an error names the field that made it invalid
  for (const auto& kv : node) {
    const auto key = yaml_key(kv.first, path, "transport");
    const std::string field = "transport." + key;
    const YAML::Node& v = kv.second;
    try {
      if (key == "vendor") {
        std::string name;
        f.get("vendor", name);
        c.vendor = transport::parse_vendor(name);
      } else if (key == "domain_id") {
        f.get("domain_id", c.domain_id);
      } else if (key == "interface") {
        f.get("interface", c.interface_address);
      } else if (key == "peers") {
        if (!v.IsSequence()) throw ConfigError(f.where(v) + ": field '" + field + "': expected a list");
        c.peers.clear();
        for (const auto& p : v) {
          if (!p.IsScalar()) throw ConfigError(f.where(p) + ": field '" + field + "': expected a list of addresses");
          c.peers.push_back(p.Scalar());
        }
        peers_given = true;
      } else if (key == "multicast") {
        f.get("multicast", c.multicast);
        multicast_given = c.multicast;
      } else if (key == "socket_buffer_bytes") {
        f.get("socket_buffer_bytes", c.socket_buffer_bytes);
      } else if (key == "max_participants") {
        f.get("max_participants", c.max_participants);
      } else if (key == "announce_period_ms") {
        int ms = static_cast<int>(c.announce_period.count());
        f.get("announce_period_ms", ms);
        c.announce_period = std::chrono::milliseconds(ms);
      } else if (key == "security") {
        c.security = security_from_yaml(v, path, c.security);
      } else {
        throw ConfigError(f.where(kv.first) + ": unknown field '" + field + "'");
      }
      // The security files are checked once the identity is known (service_transport, Participant::create).
      transport::TransportConfig rest = c;
      rest.security = {};
      if (rest.peers.empty() && node["multicast"] && node["multicast"].IsScalar() &&
          node["multicast"].as<std::string>() == "true") {
        rest.multicast = true;  // `peers: []` before `multicast: true`
      }
      rest.validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError(f.where(v) + ": field '" + field + "': " + e.what());
    }
  }
  if (multicast_given && !peers_given && c.peers == transport::TransportConfig{}.peers) c.peers.clear();
  return c;
}

std::string TransportChoice::summary() const {
  std::string s = "dds " + std::string(transport::to_string(config.vendor)) + " (" + vendor_from + "), domain " +
                  std::to_string(config.domain_id) + " (" + domain_from + "), security ";
  if (!config.security.enabled()) return s + "off";
  return s + "on (identity " +
         (config.security.identity.empty() ? std::string("each service's own") : config.security.identity) + ", " +
         security_from + ")";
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
    if (domain < 0 || domain > 232)
      throw std::invalid_argument("--domain " + std::to_string(domain) + " is not a domain id in 0..232");
    c.config.domain_id = domain;
    c.domain_from = "--domain";
  }
  return c;
}

TransportChoice service_transport_choice(const std::string& config_file, const std::string& dds, int domain,
                                         const std::string& identity) {
  const YAML::Node section = config_file.empty() ? YAML::Node(YAML::NodeType::Null)
                                                 : yaml_section(load_yaml_file(config_file), "transport", config_file);
  TransportChoice c = choose_transport(section, config_file, dds, domain);
  if (c.config.security.enabled() && c.config.security.identity.empty()) c.config.security.identity = identity;
  c.config.security
      .validate();  // a missing or unreadable file: an error naming it, never a participant without security
  return c;
}

transport::TransportConfig service_transport(const std::string& config_file, const std::string& dds, int domain,
                                             const std::string& identity) {
  return service_transport_choice(config_file, dds, domain, identity).config;
}

}  // namespace scenebot::config
