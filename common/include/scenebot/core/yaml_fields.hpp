#pragma once
// One reader for the fields of a YAML mapping, used by every config file (training, evaluation,
// odometry): each field read by name into its variable with an optional rule, unknown keys refused,
// and every error a ConfigError naming the file, line and field ("FILE:LINE: field 'a.b': why").

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <vector>

#include "scenebot/core/config.hpp"

namespace scenebot::config {

/// Reads one mapping's fields by name; unknown keys and bad values are errors naming file:line.
class Fields {
 public:
  Fields(const YAML::Node& node, std::string path, std::string prefix)
      : node_(node), path_(std::move(path)), prefix_(std::move(prefix)) {
    if (node_ && !node_.IsNull() && !node_.IsMap())
      throw ConfigError(where(node_) + ": field '" + prefix_ + "': expected a mapping");
  }
  template <class T>
  Fields& get(const std::string& key, T& out, std::function<bool(const T&)> ok = {}, const std::string& rule = "") {
    known_.push_back(key);
    if (!node_ || node_.IsNull() || !node_[key]) return *this;
    const YAML::Node v = node_[key];
    if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
      if (!v.IsScalar()) throw ConfigError(where(v) + ": field '" + name(key) + "': expected a scalar");
    }
    try {
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      throw ConfigError(where(v) + ": field '" + name(key) + "': expected " + kind<T>());
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(out)) throw ConfigError(where(v) + ": field '" + name(key) + "': not a finite number");
    }
    if (ok && !ok(out)) throw ConfigError(where(v) + ": field '" + name(key) + "': " + rule);
    return *this;
  }
  /// Keys read elsewhere (nested mappings).
  void nested(std::initializer_list<const char*> keys) { known_.insert(known_.end(), keys.begin(), keys.end()); }
  void finish() const {
    if (!node_ || node_.IsNull()) return;
    for (const auto& kv : node_) {
      const std::string key = config::yaml_key(kv.first, path_, prefix_);
      if (std::find(known_.begin(), known_.end(), key) == known_.end()) {
        throw ConfigError(where(kv.first) + ": unknown field '" + name(key) + "'");
      }
    }
  }
  std::string where(const YAML::Node& n) const {
    return n.Mark().line >= 0 ? path_ + ":" + std::to_string(n.Mark().line + 1) : path_;
  }
  std::string name(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

 private:
  template <class T>
  static std::string kind() {
    if constexpr (std::is_same_v<T, bool>)
      return "true or false";
    else if constexpr (std::is_same_v<T, std::string>)
      return "a string";
    else if constexpr (std::is_integral_v<T>)
      return "an integer";
    else if constexpr (std::is_floating_point_v<T>)
      return "a number";
    else if constexpr (std::is_same_v<T, std::vector<std::string>>)
      return "a list of strings";
    else
      return "a list of integers";
  }
  YAML::Node node_;
  std::string path_, prefix_;
  std::vector<std::string> known_;
};

inline const auto positive_int = [](const int& v) { return v > 0; };
inline const auto positive = [](const double& v) { return v > 0; };
inline const auto non_negative = [](const double& v) { return v >= 0; };
inline const auto unit = [](const double& v) { return v > 0 && v <= 1; };

}  // namespace scenebot::config
