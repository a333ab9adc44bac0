#include "scenebot/deploy/launch_file.hpp"

#include <cstdlib>
#include <filesystem>

#include "scenebot/core/yaml_fields.hpp"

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
  config::Fields top(root, path, "");
  top.get("name", f.name).get("log_dir", f.log_dir);
  top.nested({"transport", "services"});
  top.finish();
  const config::TransportChoice transport =
      config::choose_transport(config::yaml_section(root, "transport", path), path, dds, domain);
  f.transport = transport.config;
  f.transport_summary = transport.summary();
  const YAML::Node services = root["services"];
  if (!services || !services.IsSequence() || services.size() == 0)
    throw ConfigError(where(path, root) + ": field 'services': expected a list");
  for (std::size_t i = 0; i < services.size(); ++i) {
    const YAML::Node s = services[i];
    const std::string field = "services[" + std::to_string(i) + "]";
    if (!s.IsMap()) throw ConfigError(where(path, s) + ": field '" + field + "': expected a mapping");
    ServiceSpec spec;
    config::Fields fields(s, path, field);
    fields.get("name", spec.name)
        .get("restart", spec.restart)
        .get<int>(
            "max_restarts", spec.max_restarts, [](const int& n) { return n >= 0; }, "must be >= 0");
    fields.nested({"command", "env"});
    fields.finish();
    const YAML::Node command = s["command"];
    if (command && (!command.IsSequence() || command.size() == 0))
      throw ConfigError(where(path, command) + ": field '" + field + ".command': expected a list of words");
    for (const auto& w : command) {
      if (!w.IsScalar())
        throw ConfigError(where(path, w) + ": field '" + field + ".command': expected a list of words");
      spec.command.push_back(expand(w.as<std::string>(), launch_dir, where(path, w)));
    }
    const YAML::Node env = s["env"];
    if (env && !env.IsNull() && !env.IsMap())
      throw ConfigError(where(path, env) + ": field '" + field + ".env': expected a mapping");
    for (const auto& e : env) {
      const std::string name = config::yaml_key(e.first, path, field + ".env");
      if (!e.second.IsScalar())
        throw ConfigError(where(path, e.second) + ": field '" + field + ".env." + name + "': expected a string");
      spec.env[name] = expand(e.second.as<std::string>(), launch_dir, where(path, e.second));
    }
    if (spec.name.empty() || spec.command.empty())
      throw ConfigError(where(path, s) + ": field '" + field + "': needs 'name' and 'command'");
    f.services.push_back(std::move(spec));
  }
  return f;
}

}  // namespace scenebot::deploy
