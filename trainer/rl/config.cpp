#include "scenebot/rl/config.hpp"

#include <cmath>
#include <filesystem>
#include <algorithm>
#include <functional>
#include <initializer_list>

#include "scenebot/core/config.hpp"
#include "scenebot/core/data.hpp"

namespace scenebot::rl {
namespace {

namespace fs = std::filesystem;
using config::ConfigError;

/// Reads one mapping's fields by name; unknown keys and bad values are errors naming file:line.
class Fields {
 public:
  Fields(const YAML::Node& node, std::string path, std::string prefix) : node_(node), path_(std::move(path)), prefix_(std::move(prefix)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) throw ConfigError(where(node_) + ": field '" + prefix_ + "': expected a mapping");
  }
  template <class T>
  Fields& get(const std::string& key, T& out, std::function<bool(const T&)> ok = {}, const std::string& rule = "") {
    known_.push_back(key);
    if (!node_ || node_.IsNull() || !node_[key]) return *this;
    const YAML::Node v = node_[key];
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
      const std::string key = kv.first.as<std::string>();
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
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_same_v<T, std::string>) return "a string";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else return "a list of integers";
  }
  YAML::Node node_;
  std::string path_, prefix_;
  std::vector<std::string> known_;
};

const auto positive_int = [](const int& v) { return v > 0; };
const auto positive = [](const double& v) { return v > 0; };
const auto non_negative = [](const double& v) { return v >= 0; };
const auto unit = [](const double& v) { return v > 0 && v <= 1; };

std::string resolve(const std::string& value, const fs::path& base, const std::string& where, const std::string& field) {
  if (value.empty() || value == "flat") return value;
  if (value.rfind("data:", 0) == 0) {
    const auto dir = data::shared_data_dir();
    if (!dir) throw ConfigError(where + ": field '" + field + "': '" + value + "' is in the shared data folder, which is absent (set SCENEBOT_DATA)");
    return (fs::path(*dir) / value.substr(5)).string();
  }
  const fs::path p(value);
  return (p.is_absolute() ? p : base / p).lexically_normal().string();
}

}  // namespace

TrainConfig load_train_config(const std::string& path) {
  const YAML::Node root = config::load_yaml_file(path);
  TrainConfig c;
  c.source = path;
  const fs::path base = fs::absolute(path).parent_path();
  Fields top(root, path, "");
  int seed = 1;
  top.get<int>("seed", seed, [](const int& v) { return v >= 0; }, "must be >= 0")
      .get<int>("iterations", c.iterations, positive_int, "must be >= 1")
      .get<std::string>("output", c.output)
      .get<int>("checkpoint_every", c.checkpoint_every, positive_int, "must be >= 1")
      .get<int>("envs", c.envs, positive_int, "must be >= 1")
      .get<int>("threads", c.threads, [](const int& v) { return v >= 1 && v <= 256; }, "must be 1..256")
      .get<int>("steps_per_env", c.steps_per_env, [](const int& v) { return v >= 2; }, "must be >= 2")
      .get<int>("workers", c.workers, [](const int& v) { return v >= 0; }, "must be >= 0")
      .get<double>("worker_timeout_s", c.worker_timeout_s, positive, "must be > 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.output = resolve(c.output, base, path, "output");
  top.nested({"transport", "ppo", "env", "motions"});  // read below
  {
    Fields f(root["ppo"], path, "ppo");
    PpoConfig& p = c.ppo;
    f.get<std::vector<int>>("hidden", p.hidden, [](const std::vector<int>& v) {
       return !v.empty() && std::all_of(v.begin(), v.end(), [](int x) { return x > 0 && x <= 4096; });
     }, "expected 1..4096 units per layer")
        .get<double>("learning_rate", p.learning_rate, positive, "must be > 0")
        .get<double>("desired_kl", p.desired_kl, non_negative, "must be >= 0")
        .get<double>("clip", p.clip, unit, "must be in (0, 1]")
        .get<double>("entropy", p.entropy, non_negative, "must be >= 0")
        .get<double>("gamma", p.gamma, unit, "must be in (0, 1]")
        .get<double>("lambda", p.lambda, unit, "must be in (0, 1]")
        .get<int>("epochs", p.epochs, positive_int, "must be >= 1")
        .get<int>("minibatches", p.minibatches, positive_int, "must be >= 1")
        .get<double>("value_coef", p.value_coef, non_negative, "must be >= 0")
        .get<double>("max_grad_norm", p.max_grad_norm, positive, "must be > 0")
        .get<double>("init_noise_std", p.init_noise_std, positive, "must be > 0")
        .get<double>("reward_scale", p.reward_scale, positive, "must be > 0")
        .get<int>("torch_threads", p.torch_threads, positive_int, "must be >= 1");
    f.finish();
  }
  {
    Fields f(root["env"], path, "env");
    EnvConfig& e = c.env;
    f.get<bool>("randomization", e.randomization)
        .get<bool>("local", e.ablation.local)
        .get<bool>("no_labels", e.ablation.no_labels)
        .get<bool>("no_foot_labels", e.ablation.no_foot_labels)
        .get<double>("fall_height_error_m", e.fall_height_error_m, positive, "must be > 0")
        .get<double>("fall_tilt", e.fall_tilt, positive, "must be > 0");
    f.finish();
  }
  c.transport = config::transport_from_yaml(root["transport"], path, transport::TransportConfig::from_environment());
  const YAML::Node motions = root["motions"];
  if (!motions || !motions.IsSequence() || motions.size() == 0) {
    throw ConfigError(top.where(motions ? motions : root) + ": field 'motions': expected a list of clips");
  }
  for (std::size_t i = 0; i < motions.size(); ++i) {
    const std::string prefix = "motions[" + std::to_string(i) + "]";
    Fields f(motions[i], path, prefix);
    ClipConfig clip;
    std::string dir;
    f.get<std::string>("dir", dir)
        .get<std::string>("name", clip.name)
        .get<std::string>("motion", clip.motion)
        .get<std::string>("scene", clip.scene)
        .get<std::string>("labels", clip.labels)
        .get<double>("fps", clip.fps, non_negative, "must be >= 0")
        .get<double>("start_s", clip.start_s, non_negative, "must be >= 0")
        .get<double>("end_s", clip.end_s, non_negative, "must be >= 0")
        .get<double>("weight", clip.weight, positive, "must be > 0");
    f.finish();
    const std::string where = f.where(motions[i]);
    if (!dir.empty()) {  // a reconstruction folder: scene.xml, motion.csv, labels.csv
      const std::string d = resolve(dir, base, where, prefix + ".dir");
      if (clip.motion.empty()) clip.motion = (fs::path(d) / "motion.csv").string();
      if (clip.scene.empty()) clip.scene = (fs::path(d) / "scene.xml").string();
      if (clip.labels.empty()) clip.labels = (fs::path(d) / "labels.csv").string();
      if (clip.fps == 0) clip.fps = control::kPolicyHz;
      if (clip.name.empty()) clip.name = fs::path(d).filename().string();
    } else {
      clip.motion = resolve(clip.motion, base, where, prefix + ".motion");
      clip.scene = resolve(clip.scene, base, where, prefix + ".scene");
      clip.labels = resolve(clip.labels, base, where, prefix + ".labels");
    }
    if (clip.motion.empty()) throw ConfigError(where + ": field '" + prefix + ".motion': missing (or give 'dir')");
    if (!fs::is_regular_file(clip.motion)) throw ConfigError(where + ": field '" + prefix + ".motion': no such file " + clip.motion);
    if (clip.scene.empty()) clip.scene = "flat";
    if (!clip.labels.empty() && !fs::is_regular_file(clip.labels)) {
      throw ConfigError(where + ": field '" + prefix + ".labels': no such file " + clip.labels);
    }
    if (clip.end_s > 0 && clip.end_s <= clip.start_s) throw ConfigError(where + ": field '" + prefix + ".end_s': must exceed start_s");
    if (clip.name.empty()) clip.name = fs::path(clip.motion).stem().string();
    c.motions.push_back(std::move(clip));
  }
  top.finish();
  return c;
}

}  // namespace scenebot::rl
