#include "scenebot/rl/config.hpp"

#include "yaml_fields.hpp"

namespace scenebot::rl {
namespace yaml {

EnvConfig read_env(const YAML::Node& node, const std::string& path) {
  Fields f(node, path, "env");
  EnvConfig e;
  std::string rule(control::action_rule_name(e.action_rule));
  f.get<bool>("randomization", e.randomization)
      .get<bool>("start_noise", e.start_noise)
      .get<bool>("pushes", e.pushes)
      .get<std::string>(
          "action_rule", rule, [](const std::string& r) { return control::parse_action_rule(r).has_value(); },
          "expected 'default_offset' or 'reference_offset'")
      .get<bool>("local", e.ablation.local)
      .get<bool>("no_labels", e.ablation.no_labels)
      .get<bool>("no_foot_labels", e.ablation.no_foot_labels)
      .get<int>(
          "layout_version", e.layout_version,
          [](const int& v) { return v >= control::Layout::kOldestVersion && v <= control::Layout::kVersion; },
          "must be " + std::to_string(control::Layout::kOldestVersion) + " to " +
              std::to_string(control::Layout::kVersion))
      .get<double>("fall_height_error_m", e.fall_height_error_m, positive, "must be > 0")
      .get<double>("fall_tilt", e.fall_tilt, positive, "must be > 0")
      .get<double>("max_root_drift_m", e.max_root_drift_m, non_negative, "must be >= 0 (0: off)")
      .get<double>("foot_contact_window_s", e.foot_contact_window_s, non_negative, "must be >= 0 (0: off)")
      .get<double>("hand_contact_window_s", e.hand_contact_window_s, non_negative, "must be >= 0 (0: off)")
      .get<double>("pelvis_contact_window_s", e.pelvis_contact_window_s, non_negative, "must be >= 0 (0: off)");
  f.nested({"root_assist"});
  f.finish();
  e.action_rule = *control::parse_action_rule(rule);
  const YAML::Node assist = node ? node["root_assist"] : YAML::Node();
  Fields a(assist, path, "env.root_assist");
  RootAssistSchedule& r = e.root_assist;
  a.get<double>("scale", r.scale, non_negative, "must be >= 0 (1: holds the robot up)")
      .get<int>(
          "from_iteration", r.from_iteration, [](const int& v) { return v >= 0; }, "must be >= 0")
      .get<int>(
          "until_iteration", r.until_iteration, [](const int& v) { return v >= 0; }, "must be >= 0");
  a.finish();
  if (r.scale > 0 && r.until_iteration <= r.from_iteration) {
    throw ConfigError(a.where(assist) + ": field 'env.root_assist.until_iteration': must exceed from_iteration");
  }
  return e;
}

ClipConfig read_clip(Fields& f, const YAML::Node& node, const fs::path& base, const std::string& prefix) {
  ClipConfig clip;
  std::string dir;
  std::vector<double> move;
  f.get<std::string>("dir", dir)
      .get<std::string>("name", clip.name)
      .get<std::string>("motion", clip.motion)
      .get<std::string>("scene", clip.scene)
      .get<std::string>("labels", clip.labels)
      .get<double>("fps", clip.fps, non_negative, "must be >= 0")
      .get<double>("start_s", clip.start_s, non_negative, "must be >= 0")
      .get<double>("end_s", clip.end_s, non_negative, "must be >= 0")
      .get<double>("weight", clip.weight, positive, "must be > 0")
      .get<bool>("reconstruct", clip.reconstruct)
      .get<bool>("mirror", clip.mirror)
      .get<std::string>("teacher", clip.teacher)
      .get<std::vector<double>>(
          "move", move, [](const std::vector<double>& v) { return v.size() == 2; }, "expected [x, y] in metres")
      .get<double>("turn_deg", clip.turn_deg)
      .get<std::string>(
          "generate", clip.generate, [](const std::string& g) { return g == "sit"; }, "expected 'sit'")
      .get<double>(
          "seat_height_m", clip.seat_height_m, [](const double& h) { return h >= 0.3 && h <= 0.45; },
          "must be in 0.3..0.45 m (a higher seat point is more than 0.45 m over the soles: no seat to the "
          "reconstruction)");
  f.finish();
  const std::string where = f.where(node);
  if (move.size() == 2) clip.move_m = {move[0], move[1]};
  clip.teacher = resolve(clip.teacher, base, where, prefix + ".teacher");
  if (!clip.teacher.empty() && !fs::is_regular_file(clip.teacher))
    throw ConfigError(where + ": field '" + prefix + ".teacher': no such policy file " + clip.teacher);
  if (!clip.generate.empty()) {  // no motion file: load_clips generates it and builds its scene
    if (!clip.motion.empty() || !dir.empty()) {
      throw ConfigError(where + ": field '" + prefix + ".generate': a generated clip takes no motion or dir");
    }
    if (clip.name.empty()) clip.name = "generated_" + clip.generate;
    clip.scene = "flat";
    return clip;
  }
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
  if (!fs::is_regular_file(clip.motion))
    throw ConfigError(where + ": field '" + prefix + ".motion': no such file " + clip.motion);
  if (clip.scene.empty()) clip.scene = "flat";
  if (!clip.labels.empty() && !fs::is_regular_file(clip.labels)) {
    throw ConfigError(where + ": field '" + prefix + ".labels': no such file " + clip.labels);
  }
  if (clip.end_s > 0 && clip.end_s <= clip.start_s)
    throw ConfigError(where + ": field '" + prefix + ".end_s': must exceed start_s");
  if (clip.mirror && clip.scene != "flat" && !clip.reconstruct) {
    throw ConfigError(where + ": field '" + prefix +
                      ".mirror': a clip with a given scene cannot be mirrored (the scene is not); flat-ground, "
                      "reconstructed and generated clips can");
  }
  if (clip.moved() && clip.scene != "flat" && !clip.reconstruct) {
    throw ConfigError(where + ": field '" + prefix + (clip.turn_deg != 0 ? ".turn_deg" : ".move") +
                      "': a clip with a given scene cannot be moved (the scene would have to move too); flat-ground, "
                      "reconstructed and generated clips can");
  }
  if (clip.name.empty()) clip.name = fs::path(clip.motion).stem().string();
  return clip;
}

}  // namespace yaml

using namespace yaml;

double RootAssistSchedule::at(int iteration) const {
  if (scale <= 0 || iteration >= until_iteration) return 0;
  if (iteration <= from_iteration) return scale;
  return scale * (until_iteration - iteration) / static_cast<double>(until_iteration - from_iteration);
}

sim::EnvOptions EnvConfig::options() const {
  sim::EnvOptions o;
  o.ablation = ablation;
  o.layout_version = layout_version;
  o.fall_height_error_m = fall_height_error_m;
  o.fall_tilt = fall_tilt;
  o.max_root_drift_m = max_root_drift_m;
  o.foot_contact_window_s = foot_contact_window_s;
  o.hand_contact_window_s = hand_contact_window_s;
  o.pelvis_contact_window_s = pelvis_contact_window_s;
  o.randomization.enabled = randomization;
  o.start_noise.enabled = start_noise;
  o.pushes.enabled = pushes;
  o.action_rule = action_rule;
  return o;
}

void switch_on(control::Ablation& ablation, const std::string& name) {
  if (name == "local")
    ablation.local = true;
  else if (name == "no-label")
    ablation.no_labels = true;
  else if (name == "no-foot-label")
    ablation.no_foot_labels = true;
  else
    throw std::invalid_argument("no ablation named '" + name + "' (local, no-label, no-foot-label)");
}

TrainConfig load_train_config(const std::string& path) {
  const YAML::Node root = config::load_yaml_file(path);
  TrainConfig c;
  c.source = path;
  const fs::path base = fs::absolute(path).parent_path();
  Fields top(root, path, "");
  int seed = 1;
  top.get<int>(
         "seed", seed, [](const int& v) { return v >= 0; }, "must be >= 0")
      .get<int>("iterations", c.iterations, positive_int, "must be >= 1")
      .get<std::string>("output", c.output)
      .get<std::string>("init_from", c.init_from)
      .get<std::string>("init_actor_from", c.init_actor_from)
      .get<int>("checkpoint_every", c.checkpoint_every, positive_int, "must be >= 1")
      .get<int>(
          "eval_every", c.eval_every, [](const int& v) { return v >= 0; }, "must be >= 0 (0: never)")
      .get<int>("envs", c.envs, positive_int, "must be >= 1")
      .get<int>(
          "threads", c.threads, [](const int& v) { return v >= 1 && v <= 256; }, "must be 1..256")
      .get<int>(
          "steps_per_env", c.steps_per_env, [](const int& v) { return v >= 2; }, "must be >= 2")
      .get<int>(
          "workers", c.workers, [](const int& v) { return v >= 0; }, "must be >= 0")
      .get<double>("worker_timeout_s", c.worker_timeout_s, positive, "must be > 0")
      .get<int>(
          "distill_iterations", c.distill_iterations, [](const int& v) { return v >= 0; }, "must be >= 0")
      .get<int>("demonstration_epochs", c.demonstration_epochs, positive_int, "must be >= 1")
      .get<double>(
          "demonstration_weight", c.demonstration_weight, [](const double& v) { return v >= 0; }, "must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  if (c.eval_every % c.checkpoint_every != 0) {
    throw ConfigError(top.where(root["eval_every"]) + ": field 'eval_every': must be a multiple of checkpoint_every (" +
                      std::to_string(c.checkpoint_every) + ")");
  }
  c.output = resolve(c.output, base, path, "output");
  c.init_from = resolve(c.init_from, base, path, "init_from");
  if (!c.init_from.empty() && !fs::is_regular_file(c.init_from)) {
    throw ConfigError(top.where(root["init_from"]) + ": field 'init_from': no such file " + c.init_from);
  }
  c.init_actor_from = resolve(c.init_actor_from, base, path, "init_actor_from");
  if (!c.init_actor_from.empty() && !fs::is_regular_file(c.init_actor_from)) {
    throw ConfigError(top.where(root["init_actor_from"]) + ": field 'init_actor_from': no such file " +
                      c.init_actor_from);
  }
  if (!c.init_actor_from.empty() && c.init_from.empty()) {
    throw ConfigError(top.where(root["init_actor_from"]) +
                      ": field 'init_actor_from': needs init_from (the checkpoint whose critic it goes with)");
  }
  // one file or a list of them (an anchor and a teacher's runs, say), kept as one batch
  const bool listed = root["demonstrations"] && root["demonstrations"].IsSequence();
  if (listed) {
    top.get<std::vector<std::string>>(
        "demonstrations", c.demonstrations, [](const std::vector<std::string>& v) { return !v.empty(); },
        "expected at least one file");
  } else {
    std::string one;
    top.get<std::string>("demonstrations", one);
    if (!one.empty()) c.demonstrations = {one};
  }
  for (std::size_t i = 0; i < c.demonstrations.size(); ++i) {
    const std::string field = listed ? "demonstrations[" + std::to_string(i) + "]" : std::string("demonstrations");
    std::string& file = c.demonstrations[i];
    file = resolve(file, base, path, field);
    if (!fs::is_regular_file(file))
      throw ConfigError(top.where(root["demonstrations"]) + ": field '" + field + "': no such file " + file);
  }
  if (c.demonstration_weight > 0 && c.demonstrations.empty()) {
    throw ConfigError(top.where(root["demonstration_weight"]) +
                      ": field 'demonstration_weight': needs a 'demonstrations' file to keep");
  }
  top.nested({"transport", "ppo", "env", "motions", "validation"});  // read below
  {
    Fields f(root["ppo"], path, "ppo");
    PpoConfig& p = c.ppo;
    f.get<std::vector<int>>(
         "hidden", p.hidden,
         [](const std::vector<int>& v) {
           return !v.empty() && std::all_of(v.begin(), v.end(), [](int x) { return x > 0 && x <= 4096; });
         },
         "expected 1..4096 units per layer")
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
  c.env = read_env(root["env"], path);
  const config::TransportChoice transport = config::choose_transport(root["transport"], path, "", -1);  // env over file
  c.transport = transport.config;
  c.transport_summary = transport.summary();
  const YAML::Node motions = root["motions"];
  if (!motions || !motions.IsSequence() || motions.size() == 0) {
    throw ConfigError(top.where(motions ? motions : root) + ": field 'motions': expected a list of clips");
  }
  for (std::size_t i = 0; i < motions.size(); ++i) {
    const std::string prefix = "motions[" + std::to_string(i) + "]";
    Fields f(motions[i], path, prefix);
    c.motions.push_back(read_clip(f, motions[i], base, prefix));
  }
  if (const YAML::Node validation = root["validation"]) {
    if (!validation.IsSequence())
      throw ConfigError(top.where(validation) + ": field 'validation': expected a list of clips");
    for (std::size_t i = 0; i < validation.size(); ++i) {
      const std::string prefix = "validation[" + std::to_string(i) + "]";
      Fields f(validation[i], path, prefix);
      c.validation.push_back(read_clip(f, validation[i], base, prefix));
    }
  }
  top.finish();
  if (c.distill_iterations > 0) {  // DAgger: every clip the student plays has an expert to label it
    for (std::size_t i = 0; i < c.motions.size(); ++i) {
      if (c.motions[i].teacher.empty()) {
        throw ConfigError(path + ": field 'motions[" + std::to_string(i) +
                          "].teacher': missing (distill_iterations > 0: every training clip needs its expert)");
      }
    }
    if (c.workers > 0) {
      throw ConfigError(top.where(root["workers"]) +
                        ": field 'workers': distillation rolls out in the learner (workers: 0)");
    }
  }
  return c;
}

}  // namespace scenebot::rl
