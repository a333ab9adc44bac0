#include "scenebot/deploy/launch_file.hpp"

#include <cstdlib>
#include <filesystem>

#include "scenebot/core/config.hpp"

namespace scenebot::deploy {
namespace {

namespace fs = std::filesystem;
using config::ConfigError;

std::string where(const std::string& path, const YAML::Node& n) {
  return n.Mark().line >= 0 ? path + ":" + std::to_string(n.Mark().line + 1) : path;
}

std::string expand(const std::string& word, const fs::path& launch_dir, const std::string& where_text) {
  std::string out;
  for (std::size_t i = 0; i < word.size();) {
    if (word.compare(i, 2, "${") != 0) {
      out += word[i++];
      continue;
    }
    // the matching '}': a default may hold ${...} itself
    std::size_t end = i + 2;
    for (int depth = 1; end < word.size(); ++end) {
      if (word.compare(end, 2, "${") == 0) {
        ++depth;
        ++end;
      } else if (word[end] == '}' && --depth == 0) {
        break;
      }
    }
    if (end >= word.size()) throw ConfigError(where_text + ": unterminated ${ in '" + word + "'");
    const std::string inner = word.substr(i + 2, end - i - 2);
    // ${VAR:-default}: the default (expanded in turn) where VAR is unset or empty
    const std::size_t dash = inner.find(":-");
    const std::string name = inner.substr(0, dash);
    const char* v = std::getenv(name.c_str());
    if (name == "LAUNCH_DIR") {
      out += launch_dir.string();
    } else if (v != nullptr && (*v != '\0' || dash == std::string::npos)) {
      out += v;
    } else if (dash != std::string::npos) {
      out += expand(inner.substr(dash + 2), launch_dir, where_text);
    } else {
      throw ConfigError(where_text + ": ${" + name + "} is not set in the environment");
    }
    i = end + 1;
  }
  return out;
}

}  // namespace

LaunchFile load_launch_file(const std::string& path, const std::string& dds, int domain) {
  const fs::path launch_dir = fs::absolute(path).parent_path();
  const YAML::Node root = config::load_yaml_file(path);
  if (!root.IsMap()) throw ConfigError(where(path, root) + ": expected a mapping with 'services'");
  LaunchFile f;
  f.name = fs::path(path).stem().string();
  for (const auto& kv : root) {
    const std::string key = config::yaml_key(kv.first, path, "");
    if (key != "name" && key != "log_dir" && key != "transport" && key != "services") {
      throw ConfigError(where(path, kv.first) + ": unknown field '" + key + "'");
    }
  }
  try {
    if (root["name"]) f.name = root["name"].as<std::string>();
    if (root["log_dir"]) f.log_dir = root["log_dir"].as<std::string>();
  } catch (const YAML::Exception&) {
    throw ConfigError(path + ": fields 'name' and 'log_dir' are strings");
  }
  const config::TransportChoice transport = config::choose_transport(config::yaml_section(root, "transport", path), path, dds, domain);
  f.transport = transport.config;
  f.transport_summary = transport.summary();
  const YAML::Node services = root["services"];
  if (!services || !services.IsSequence() || services.size() == 0) throw ConfigError(where(path, root) + ": field 'services': expected a list");
  for (std::size_t i = 0; i < services.size(); ++i) {
    const YAML::Node s = services[i];
    const std::string field = "services[" + std::to_string(i) + "]";
    if (!s.IsMap()) throw ConfigError(where(path, s) + ": field '" + field + "': expected a mapping");
    ServiceSpec spec;
    for (const auto& kv : s) {
      const std::string key = config::yaml_key(kv.first, path, field);
      const std::string f2 = field + "." + key;
      try {
        if (key == "name") {
          spec.name = kv.second.as<std::string>();
        } else if (key == "command") {
          if (!kv.second.IsSequence() || kv.second.size() == 0) throw ConfigError(where(path, kv.second) + ": field '" + f2 + "': expected a list of words");
          for (const auto& w : kv.second) spec.command.push_back(expand(w.as<std::string>(), launch_dir, where(path, w)));
        } else if (key == "restart") {
          spec.restart = kv.second.as<bool>();
        } else if (key == "max_restarts") {
          spec.max_restarts = kv.second.as<int>();
        } else if (key == "env") {
          for (const auto& e : kv.second) spec.env[e.first.as<std::string>()] = expand(e.second.as<std::string>(), launch_dir, where(path, e.second));
        } else {
          throw ConfigError(where(path, kv.first) + ": unknown field '" + f2 + "'");
        }
      } catch (const YAML::Exception&) {
        throw ConfigError(where(path, kv.second) + ": field '" + f2 + "': wrong type");
      }
    }
    if (spec.name.empty() || spec.command.empty()) throw ConfigError(where(path, s) + ": field '" + field + "': needs 'name' and 'command'");
    f.services.push_back(std::move(spec));
  }
  return f;
}

}  // namespace scenebot::deploy
