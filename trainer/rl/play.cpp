#include "scenebot/rl/play.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>

#include "scenebot/motion/formats.hpp"

namespace scenebot::rl {
namespace {

// the pelvis on terrain: a seat reached
constexpr std::size_t kSeatLabel = control::contact::label_index(control::contact::kPelvis, control::contact::kTerrain);

}  // namespace

sim::EnvOptions play_options(const EnvConfig& env, control::ActionRule rule, const Perturbation& perturbation) {
  sim::EnvOptions o = env.options();
  o.max_root_drift_m = 0;  // a drift is measured here (root error), not a reason to stop
  o.foot_contact_window_s = o.hand_contact_window_s = o.pelvis_contact_window_s =
      0;                          // nor a missed contact (contact_accuracy)
  o.start_noise.enabled = false;  // deterministic: the clip's own first frame, no kicks
  o.pushes.enabled = false;
  o.action_rule = rule;
  if (perturbation.start_noise > 0) {  // a trial: the training's start noise, scaled, seeded
    sim::StartNoise& n = o.start_noise;
    n.enabled = true;
    for (auto* range : {&n.position_m, &n.rotation_rad, &n.lin_vel_m_s, &n.ang_vel_rad_s})
      for (double& v : *range) v *= perturbation.start_noise;
    n.joint_rad *= perturbation.start_noise;
    o.randomization.seed = perturbation.seed;
  }
  return o;
}

std::array<double, 4> joint_group_errors(const PlayResult& r) {
  // kJoints: left leg 0-5, right leg 6-11, waist 12-14, left arm 15-18 + wrist 19-21, right arm 22-25 + wrist 26-28
  auto group = [](std::size_t j) -> std::size_t {
    if (j < 12) return 0;
    if (j < 15) return 1;
    return (j - 15) % 7 < 4 ? 2 : 3;
  };
  std::array<double, 4> sum{}, count{};
  for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) {
    sum[group(j)] += r.joint_error_per_joint_rad[j];
    count[group(j)] += 1;
  }
  for (std::size_t g = 0; g < 4; ++g) sum[g] /= count[g];
  return sum;
}

PlayResult play(const Clip& clip, const control::Policy& policy, const EnvConfig& env_config, int start_frame,
                const StepObserver& observer, const Perturbation& perturbation) {
  EnvConfig env = env_config;
  env.layout_version = policy.layout().version();  // an older policy plays on its own table
  // and with its own ablation switches (a policy trained without labels never sees them); the
  // config's add to them (the labels zeroed at test time)
  const control::Ablation& own = policy.ablation();
  env.ablation.local = env.ablation.local || own.local;
  env.ablation.no_labels = env.ablation.no_labels || own.no_labels;
  env.ablation.no_foot_labels = env.ablation.no_foot_labels || own.no_foot_labels;
  const int obs_dim = static_cast<int>(control::Layout(env.ablation, env.layout_version).dim());
  if (policy.obs_dim() != obs_dim) {
    throw std::invalid_argument("policy takes " + std::to_string(policy.obs_dim()) +
                                " observations, the environment gives " + std::to_string(obs_dim) +
                                " (an ablation mismatch?)");
  }
  const Controller act = [&policy](const sim::TrackingEnv& e, std::span<float> action) {
    policy.act(e.observation(), action);
  };
  return play(clip, act, policy.action_rule(), env, start_frame, observer, perturbation);
}

namespace {

// play_mpc, with `adjust` (if set) called on each planned action before it is executed; with
// `lead`, that policy acts instead of the MPC (and `adjust` is not called) before `lead_until_s`.
PlayResult play_mpc_adjusted(const Clip& clip, const sim::MpcOptions& mpc, const EnvConfig& env_config, int start_frame,
                             const StepObserver& observer, const std::function<void(int, int)>& progress,
                             sim::MpcStats* stats, const Controller& adjust, const control::Policy* lead = nullptr,
                             double lead_until_s = 0) {
  // a prior or a leading policy plays on its own observation table, as play() does (TrackingMpc
  // checks the prior's sizes and action rule)
  EnvConfig env = env_config;
  if (mpc.prior) env.layout_version = mpc.prior->layout().version();
  if (lead) {
    if (lead->action_rule() != control::ActionRule::kReferenceOffset)
      throw std::invalid_argument("mpc: the leading policy must act by the reference-offset rule, as the MPC does");
    if (mpc.prior && mpc.prior->layout().version() != lead->layout().version())
      throw std::invalid_argument("mpc: the prior and the leading policy read different observation tables");
    env.layout_version = lead->layout().version();
  }
  const sim::EnvOptions o = play_options(env, control::ActionRule::kReferenceOffset);
  std::shared_ptr<const sim::TrackingReference> reference;  // the rollout copies share the first one's
  sim::TrackingMpc planner(
      [&] {
        auto e = reference ? std::make_unique<sim::TrackingEnv>(clip.scene, reference, o)
                           : std::make_unique<sim::TrackingEnv>(clip.scene, clip.motion, clip.labels, o);
        reference = e->reference();
        return e;
      },
      mpc);
  const int total = clip.motion.num_frames() - 1 - start_frame;
  int done = 0;
  const Controller act = [&](const sim::TrackingEnv& e, std::span<float> action) {
    if (lead && e.frame() < lead_until_s * e.reference()->motion.fps) {
      lead->act(e.observation(), action);
    } else {
      planner.plan(e, action);
      if (adjust) adjust(e, action);
    }
    if (progress) progress(++done, total);
  };
  PlayResult r = play(clip, act, control::ActionRule::kReferenceOffset, env, start_frame, observer);
  if (stats) *stats = planner.stats();
  return r;
}

}  // namespace

PlayResult play_mpc(const Clip& clip, const sim::MpcOptions& mpc, const EnvConfig& env, int start_frame,
                    const StepObserver& observer, const std::function<void(int, int)>& progress, sim::MpcStats* stats) {
  return play_mpc_adjusted(clip, mpc, env, start_frame, observer, progress, stats, {});
}

PlayResult record_mpc_demonstration(const Clip& clip, const sim::MpcOptions& mpc, const EnvConfig& env, double noise,
                                    std::uint64_t seed, Demonstration& out,
                                    const std::function<void(int, int)>& progress, const control::Policy* lead,
                                    double lead_until_s) {
  out = Demonstration{};
  out.clip = clip.name;
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> gauss(0.0f, static_cast<float>(noise));
  const Controller record = [&](const sim::TrackingEnv& e, std::span<float> action) {
    out.obs_dim = static_cast<int>(e.observation().size());
    out.priv_dim = static_cast<int>(e.privileged().size());
    out.layout_version = e.layout().version();
    out.obs.insert(out.obs.end(), e.observation().begin(), e.observation().end());
    out.priv.insert(out.priv.end(), e.privileged().begin(), e.privileged().end());
    out.expert.insert(out.expert.end(), action.begin(), action.end());
    if (noise > 0)
      for (float& a : action) a += gauss(rng);
    out.executed.insert(out.executed.end(), action.begin(), action.end());
  };
  PlayResult r = play_mpc_adjusted(clip, mpc, env, 0, {}, progress, nullptr, record, lead, lead_until_s);
  const std::size_t recorded = out.expert.size() / robot::g1::kNumJoints;  // the steps after the lead's
  if (recorded > r.reward_per_step.size()) throw std::logic_error("demonstration: more actions than steps");
  out.rewards.assign(r.reward_per_step.end() - static_cast<std::ptrdiff_t>(recorded), r.reward_per_step.end());
  out.dones.assign(out.rewards.size(), 0);
  if (!out.dones.empty()) out.dones.back() = r.fell ? 1 : 2;  // Batch's: 1 terminated, 2 the clip's end
  return r;
}

PlayResult play(const Clip& clip, const Controller& controller, control::ActionRule rule, const EnvConfig& env,
                int start_frame, const StepObserver& observer, const Perturbation& perturbation) {
  if (!(perturbation.start_noise >= 0) || !std::isfinite(perturbation.start_noise))
    throw std::invalid_argument("play: the start noise scale must be >= 0");
  sim::TrackingEnv e(clip.scene, clip.motion, clip.labels, play_options(env, rule, perturbation));
  e.reset(start_frame);
  PlayResult r;
  r.clip = clip.name;
  r.duration_s = (clip.motion.num_frames() - 1 - start_frame) / control::kPolicyHz;
  r.ended_by = "clip end";
  std::vector<float> action(robot::g1::kNumJoints);
  int steps = 0;
  long labelled = 0, matched = 0;
  const sim::ObjectAssist* assist = e.object_assist();
  r.has_object = assist != nullptr;
  const int grasp_start = e.reference()->grasp_first, grasp_end = e.reference()->grasp_last;
  for (const auto& l : clip.labels) r.wants_seat = r.wants_seat || l[kSeatLabel];
  bool object_ok = true;
  double object_lost_s = -1;  // the step the object fell off its trajectory
  while (true) {
    controller(e, action);
    const sim::StepResult s = e.step(action);
    ++steps;
    const mjData* d = e.robot().data();
    const mjModel* m = e.robot().model();
    const auto f = static_cast<std::size_t>(e.frame());
    // body errors: the privileged block after root velocity (3) and height error (1), 13 x 3
    const auto priv = e.privileged();
    double body = 0;
    for (std::size_t b = 0; b < 13; ++b) body += std::hypot(priv[4 + 3 * b], priv[5 + 3 * b], priv[6 + 3 * b]);
    body /= 13;
    double joint = 0;
    for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) {
      const double err =
          std::abs(d->qpos[m->jnt_qposadr[j + 1]] - clip.motion.joint_pos[f][static_cast<Eigen::Index>(j)]);
      r.joint_error_per_joint_rad[j] += err;
      joint += err;
    }
    joint /= robot::g1::kNumJoints;
    const Eigen::Vector3d root_pos(d->qpos[0], d->qpos[1], d->qpos[2]);
    const double root = (root_pos - clip.motion.root_pos_w[f]).norm();
    const Eigen::Quaterniond root_quat(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]);
    r.root_orientation_error_rad += root_quat.normalized().angularDistance(clip.motion.root_quat_w[f]);
    r.max_root_height_error_m =
        std::max(r.max_root_height_error_m, std::abs(root_pos.z() - clip.motion.root_pos_w[f].z()));
    if (!clip.labels.empty()) {
      const auto truth = e.robot().ground_truth();
      const auto& want = clip.labels[std::min(f, clip.labels.size() - 1)];
      for (std::size_t i = 0; i < control::kNumLabels; ++i) {
        if (!want[i]) continue;
        ++labelled;
        matched += truth.contacts[i] != 0;
        if (i == kSeatLabel && truth.contacts[i]) r.seat_touched = true;
      }
    }
    if (assist) {
      r.object_released = r.object_released || assist->released();
      if (assist->released() && static_cast<int>(f) <= grasp_end) {
        const double err = assist->position_error(d, static_cast<double>(f) / clip.motion.fps);
        r.object_max_error_m = std::max(r.object_max_error_m, err);
        if (object_ok && err >= 0.2) object_lost_s = (steps - 1) / control::kPolicyHz;
        object_ok = object_ok && err < 0.2;
      }
    }
    if (observer) observer(e);
    r.mean_reward += s.reward;
    r.reward_per_step.push_back(s.reward);
    r.body_error_m += body;
    r.joint_error_rad += joint;
    r.root_error_m += root;
    r.max_root_error_m = std::max(r.max_root_error_m, root);
    r.time_s.push_back(steps / control::kPolicyHz);
    r.pelvis_height_m.push_back(d->qpos[2]);
    r.reference_height_m.push_back(clip.motion.root_pos_w[f].z());
    r.body_error_per_step_m.push_back(body);
    r.root_error_per_step_m.push_back(root);
    r.joint_error_per_step_rad.push_back(joint);
    if (s.termination != sim::Termination::kNone) {
      r.ended_by = sim::termination_name(s.termination);
      if (!s.fall_rule.empty()) r.ended_by += " (" + std::string(s.fall_rule) + ")";
      r.fell = s.termination != sim::Termination::kTimeOut;
      break;
    }
  }
  r.survived_s = steps / control::kPolicyHz;
  r.mean_reward /= steps;
  r.body_error_m /= steps;
  r.joint_error_rad /= steps;
  for (double& err : r.joint_error_per_joint_rad) err /= steps;
  r.root_error_m /= steps;
  r.root_orientation_error_rad /= steps;
  r.contact_accuracy = labelled > 0 ? static_cast<double>(matched) / static_cast<double>(labelled) : std::nan("");
  r.object_held = r.object_released && object_ok && !r.fell;
  r.object_kept_s = r.survived_s;  // no object, no grasp in the labels, or the object held (until a fall)
  if (r.has_object && grasp_start >= 0 && !(r.object_released && object_ok)) {
    const double lost = r.object_released ? object_lost_s : std::max(0, grasp_start - start_frame) / control::kPolicyHz;
    r.object_kept_s = std::min(r.survived_s, lost);
  }
  return r;
}

StepObserver LinkTrace::observer() {
  return [this](const sim::TrackingEnv& env) { record(env); };
}

void LinkTrace::record(const sim::TrackingEnv& env) {
  namespace contact = control::contact;
  const mjModel* m = env.robot().model();
  const mjData* d = env.robot().data();
  const auto& ref = *env.reference();
  const auto f = static_cast<std::size_t>(env.frame());
  if (start_frame_ < 0) {  // the first row is one step past the start; the links found once
    start_frame_ = env.frame() - 1;
    for (int l = 0; l < contact::kNumLinks; ++l) {
      const std::string name(contact::body_name(static_cast<contact::Link>(l)));
      const auto i = static_cast<std::size_t>(l);
      robot_body_[i] = mj_name2id(m, mjOBJ_BODY, name.c_str());
      const auto it = std::ranges::find(ref.bodies.body_names, name);
      if (robot_body_[i] < 0 || it == ref.bodies.body_names.end())
        throw std::invalid_argument(env.robot().scene_path() + ": no body '" + name +
                                    "' in the robot or its reference");
      reference_body_[i] = static_cast<std::size_t>(it - ref.bodies.body_names.begin());
    }
  }
  Row row;
  row.frame = env.frame();
  row.time_s = (env.frame() - start_frame_) / control::kPolicyHz;
  for (std::size_t l = 0; l < robot_body_.size(); ++l) {
    const Eigen::Vector3d& want = ref.bodies.pos_w[f][reference_body_[l]];
    for (std::size_t k = 0; k < 3; ++k) {
      row.robot_w[l][k] = d->xpos[3 * robot_body_[l] + static_cast<int>(k)];
      row.reference_w[l][k] = want[static_cast<Eigen::Index>(k)];
    }
  }
  if (!ref.labels.empty()) row.labels = ref.labels[std::min(f, ref.labels.size() - 1)];
  const auto truth = env.robot().ground_truth();
  for (std::size_t i = 0; i < control::kNumLabels; ++i) {
    row.contacts[i] = truth.contacts[i] != 0;
    row.contact_force_n[i] = truth.contact_force_n[i];
  }
  rows_.push_back(row);
}

void LinkTrace::write_csv(const std::string& path) const {
  namespace contact = control::contact;
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write the trace");
  out << "time_s,frame";
  for (int l = 0; l < contact::kNumLinks; ++l) {
    const std::string link(contact::link_name(static_cast<contact::Link>(l)));
    for (const char* who : {"", "ref_"})
      for (const char* axis : {"x", "y", "z"}) out << ',' << link << '_' << who << axis << "_m";
  }
  for (std::size_t i = 0; i < control::kNumLabels; ++i) {
    const std::string label = std::string(contact::link_name(contact::link_of(i))) + '_' +
                              std::string(contact::scene_name(contact::scene_of(i)));
    out << ",label_" << label << ",contact_" << label << ",force_" << label << "_n";
  }
  out << '\n';
  char cell[32];
  for (const Row& r : rows_) {
    std::snprintf(cell, sizeof cell, "%.2f,%d", r.time_s, r.frame);
    out << cell;
    for (int l = 0; l < contact::kNumLinks; ++l) {
      for (const auto* p : {&r.robot_w[static_cast<std::size_t>(l)], &r.reference_w[static_cast<std::size_t>(l)]}) {
        for (double v : *p) {
          std::snprintf(cell, sizeof cell, ",%.4f", v);
          out << cell;
        }
      }
    }
    for (std::size_t i = 0; i < control::kNumLabels; ++i) {
      std::snprintf(cell, sizeof cell, ",%d,%d,%.1f", r.labels[i], r.contacts[i],
                    static_cast<double>(r.contact_force_n[i]));
      out << cell;
    }
    out << '\n';
  }
  if (!out.flush()) throw std::runtime_error(path + ": cannot write the trace");
}

namespace {

motion::NpyArray float_array(std::vector<std::size_t> shape, const std::vector<float>& values) {
  motion::NpyArray a;
  a.dtype = "<f4";
  a.shape = std::move(shape);
  a.data.assign(values.begin(), values.end());
  return a;
}

// The demonstrations' array `key` with `width` columns (0: a vector) and `rows` rows; throws naming it.
const motion::NpyArray& demo_array(const std::map<std::string, motion::NpyArray>& arrays, const std::string& path,
                                   const std::string& key, std::size_t rows, std::size_t width) {
  const auto it = arrays.find(key);
  if (it == arrays.end()) throw std::runtime_error(path + ": not a demonstrations file (no array '" + key + "')");
  const motion::NpyArray& a = it->second;
  const bool ok = !a.shape.empty() && a.shape[0] == rows && a.strings.empty() &&
                  (width == 0 ? a.shape.size() == 1 : a.shape.size() == 2 && a.shape[1] == width);
  if (!ok) {
    throw std::runtime_error(path + ": array '" + key + "' is not " + std::to_string(rows) +
                             (width ? " x " + std::to_string(width) : std::string()) + " numbers");
  }
  return a;
}

}  // namespace

void write_demonstrations(const std::vector<Demonstration>& demos, const std::string& path) {
  if (demos.empty()) throw std::runtime_error(path + ": no demonstrations to write");
  const Demonstration& first = demos.front();
  std::vector<float> obs, priv, expert, executed, rewards, dones, run;
  std::size_t steps = 0, longest = 1;
  motion::NpyArray clips;
  for (std::size_t k = 0; k < demos.size(); ++k) {
    const Demonstration& d = demos[k];
    if (d.obs_dim != first.obs_dim || d.priv_dim != first.priv_dim || d.layout_version != first.layout_version)
      throw std::runtime_error(path + ": demonstration " + std::to_string(k) + " (" + d.clip +
                               ") has another observation layout than the first");
    obs.insert(obs.end(), d.obs.begin(), d.obs.end());
    priv.insert(priv.end(), d.priv.begin(), d.priv.end());
    expert.insert(expert.end(), d.expert.begin(), d.expert.end());
    executed.insert(executed.end(), d.executed.begin(), d.executed.end());
    rewards.insert(rewards.end(), d.rewards.begin(), d.rewards.end());
    dones.insert(dones.end(), d.dones.begin(), d.dones.end());
    run.insert(run.end(), d.steps(), static_cast<float>(k));
    steps += d.steps();
    clips.strings.push_back(d.clip);
    longest = std::max(longest, d.clip.size());
  }
  const auto obs_dim = static_cast<std::size_t>(first.obs_dim), priv_dim = static_cast<std::size_t>(first.priv_dim);
  const std::size_t act = robot::g1::kNumJoints;
  std::map<std::string, motion::NpyArray> arrays;
  arrays["obs"] = float_array({steps, obs_dim}, obs);
  arrays["priv"] = float_array({steps, priv_dim}, priv);
  arrays["expert"] = float_array({steps, act}, expert);
  arrays["executed"] = float_array({steps, act}, executed);
  arrays["reward"] = float_array({steps}, rewards);
  arrays["done"] = float_array({steps}, dones);
  arrays["run"] = float_array({steps}, run);
  arrays["layout_version"] = float_array({1}, {static_cast<float>(first.layout_version)});
  clips.dtype = "<U" + std::to_string(longest);
  clips.shape = {demos.size()};
  arrays["clips"] = std::move(clips);
  try {
    motion::write_npz(arrays, path);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot write the demonstrations (" + e.what() + ")");
  }
}

std::vector<Demonstration> read_demonstrations(const std::string& path) {
  std::map<std::string, motion::NpyArray> arrays;
  try {
    arrays = motion::read_npz(path);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not a demonstrations file (" + e.what() + ")");
  }
  const auto clips = arrays.find("clips");
  if (clips == arrays.end() || clips->second.strings.empty())
    throw std::runtime_error(path + ": not a demonstrations file (no 'clips' names)");
  const auto matrix = [&](const std::string& key) -> const motion::NpyArray& {
    const auto it = arrays.find(key);
    if (it == arrays.end() || it->second.shape.size() != 2)
      throw std::runtime_error(path + ": not a demonstrations file (no '" + key + "' matrix)");
    return it->second;
  };
  const motion::NpyArray& obs = matrix("obs");
  const std::size_t steps = obs.shape[0], obs_dim = obs.shape[1];
  const motion::NpyArray& priv = demo_array(arrays, path, "priv", steps, matrix("priv").shape[1]);
  const std::size_t priv_dim = priv.shape[1];
  const auto& expert = demo_array(arrays, path, "expert", steps, robot::g1::kNumJoints);
  const auto& executed = demo_array(arrays, path, "executed", steps, robot::g1::kNumJoints);
  const auto& reward = demo_array(arrays, path, "reward", steps, 0);
  const auto& done = demo_array(arrays, path, "done", steps, 0);
  const auto& run = demo_array(arrays, path, "run", steps, 0);
  const auto& layout = demo_array(arrays, path, "layout_version", 1, 0);
  std::vector<Demonstration> out(clips->second.strings.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].clip = clips->second.strings[k];
    out[k].obs_dim = static_cast<int>(obs_dim);
    out[k].priv_dim = static_cast<int>(priv_dim);
    out[k].layout_version = static_cast<int>(layout.data[0]);
  }
  const auto append = [](std::vector<float>& to, const motion::NpyArray& a, std::size_t row, std::size_t width) {
    to.insert(to.end(), a.data.begin() + static_cast<std::ptrdiff_t>(row * width),
              a.data.begin() + static_cast<std::ptrdiff_t>((row + 1) * width));
  };
  for (std::size_t t = 0; t < steps; ++t) {
    const double k = run.data[t];
    if (!(k >= 0 && k < static_cast<double>(out.size())) || done.data[t] < 0 || done.data[t] > 2)
      throw std::runtime_error(path + ": step " + std::to_string(t) + ": run " + std::to_string(k) + " or done " +
                               std::to_string(done.data[t]) + " out of range");
    Demonstration& d = out[static_cast<std::size_t>(k)];
    append(d.obs, obs, t, obs_dim);
    append(d.priv, priv, t, priv_dim);
    append(d.expert, expert, t, robot::g1::kNumJoints);
    append(d.executed, executed, t, robot::g1::kNumJoints);
    d.rewards.push_back(static_cast<float>(reward.data[t]));
    d.dones.push_back(static_cast<std::uint8_t>(done.data[t]));
  }
  return out;
}

}  // namespace scenebot::rl
