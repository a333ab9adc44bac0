// Training and evaluation clips: loading motions (retargeting human ones), cutting them, reading
// label tracks, and building the scenes of clips that ask for it (a reconstruction, or a generated
// sitting clip and its reconstructed seat).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/scene.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/sim_robot.hpp"

namespace scenebot::rl {
namespace {

namespace fs = std::filesystem;
namespace g1 = robot::g1;

Eigen::Index joint_named(const std::string& name) {
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    if (g1::kJoints[j].name == name) return static_cast<Eigen::Index>(j);
  }
  throw std::logic_error("no G1 joint named " + name);
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

motion::RobotMotion cut(const motion::RobotMotion& m, double start_s, double end_s, const std::string& name) {
  const int n = m.num_frames();
  const int first = std::clamp(static_cast<int>(std::lround(start_s * m.fps)), 0, n - 1);
  const int last = end_s > 0 ? std::clamp(static_cast<int>(std::lround(end_s * m.fps)), first + 1, n) : n;
  if (last - first < 2) throw std::invalid_argument(name + ": start_s/end_s leave fewer than 2 frames");
  motion::RobotMotion out;
  out.fps = m.fps;
  out.root_pos_w.assign(m.root_pos_w.begin() + first, m.root_pos_w.begin() + last);
  out.root_quat_w.assign(m.root_quat_w.begin() + first, m.root_quat_w.begin() + last);
  out.joint_pos.assign(m.joint_pos.begin() + first, m.joint_pos.begin() + last);
  return out;
}

}  // namespace

motion::RobotMotion generate_sit_motion(double seat_height_m) {
  if (!(seat_height_m >= 0.3 && seat_height_m <= 0.6)) {
    throw std::invalid_argument("generate_sit_motion: seat height " + std::to_string(seat_height_m) + " m is outside 0.3..0.6 m");
  }
  const auto model = sim::load_model(g1::asset_path("g1.xml"));
  const sim::DataPtr owned = sim::make_data(model.get());
  mjData* data = owned.get();
  const int left = mj_name2id(model.get(), mjOBJ_SITE, "left_foot_site");
  const int right = mj_name2id(model.get(), mjOBJ_SITE, "right_foot_site");
  if (left < 0 || right < 0) throw std::runtime_error("generate_sit_motion: the G1 model has no foot sites");
  motion::JointVector standing;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) standing[static_cast<Eigen::Index>(j)] = g1::kJoints[j].default_rad;
  auto pose = [&](double flexion) {  // hips flex, knees bend as much, the shins stay vertical
    motion::JointVector q = standing;
    for (const char* side : {"left", "right"}) {
      const std::string s(side);
      const Eigen::Index hip = joint_named(s + "_hip_pitch"), knee = joint_named(s + "_knee"),
                         ankle = joint_named(s + "_ankle_pitch");
      q[hip] = standing[hip] - flexion;
      q[knee] = standing[knee] + flexion;
      q[ankle] = -(q[hip] + q[knee]);
    }
    return q;
  };
  // the pelvis origin relative to the mean sole point, the root upright at the origin
  auto root_over_feet = [&](const motion::JointVector& q) {
    mju_zero(data->qpos, model->nq);
    data->qpos[3] = 1;
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) data->qpos[model->jnt_qposadr[j + 1]] = q[static_cast<Eigen::Index>(j)];
    mj_kinematics(model.get(), data);
    const Eigen::Vector3d feet = 0.5 * (Eigen::Vector3d(data->site_xpos + 3 * left) + Eigen::Vector3d(data->site_xpos + 3 * right));
    return Eigen::Vector3d(-feet);
  };
  // the flexion whose seat point (10 cm under the pelvis origin, the reconstruction's) is at the height
  double lo = 0.2, hi = 1.7;
  for (int k = 0; k < 50; ++k) {
    const double mid = 0.5 * (lo + hi);
    (root_over_feet(pose(mid)).z() - 0.10 > seat_height_m ? lo : hi) = mid;
  }
  const double seated = 0.5 * (lo + hi);
  const double seat_z = root_over_feet(pose(seated)).z() - 0.10;
  if (std::abs(seat_z - seat_height_m) > 0.01) {
    char what[128];
    std::snprintf(what, sizeof what, "generate_sit_motion: a %.2f m seat is out of the G1's reach (%.2f m at the deepest)",
                  seat_height_m, seat_z);
    throw std::invalid_argument(what);
  }
  const Eigen::Vector3d feet_w(0, 0, 0);  // soles at the origin, on the floor
  motion::RobotMotion m;
  m.fps = 50;
  const double phases[] = {1.0, 1.5, 2.0, 1.5, 1.0};  // stand, down, seated, up, stand
  const int frames = static_cast<int>(std::lround((phases[0] + phases[1] + phases[2] + phases[3] + phases[4]) * m.fps)) + 1;
  for (int f = 0; f < frames; ++f) {
    const double t = f / m.fps;
    double s = 0;
    if (t < phases[0]) s = 0;
    else if (t < phases[0] + phases[1]) s = smoothstep((t - phases[0]) / phases[1]);
    else if (t < phases[0] + phases[1] + phases[2]) s = 1;
    else if (t < phases[0] + phases[1] + phases[2] + phases[3]) s = 1 - smoothstep((t - phases[0] - phases[1] - phases[2]) / phases[3]);
    const motion::JointVector q = pose(s * seated);
    m.joint_pos.push_back(q);
    m.root_pos_w.push_back(feet_w + root_over_feet(q));
    m.root_quat_w.push_back(Eigen::Quaterniond::Identity());
  }
  m.validate("generated sit motion");
  return m;
}

std::vector<Clip> load_clips(const TrainConfig& config, const std::string& scene_dir) {
  return load_clips(config, config.motions, "motions", scene_dir);
}

std::vector<Clip> load_clips(const TrainConfig& config, const std::vector<ClipConfig>& configs, const std::string& field,
                             const std::string& scene_dir) {
  const auto model = sim::load_model(robot::g1::asset_path("g1.xml"));
  std::vector<Clip> clips;
  for (ClipConfig c : configs) {
    const std::string where = config.source + ": clip '" + c.name + "'";
    std::string origin = c.motion;
    if (!c.generate.empty() || c.reconstruct) {  // build its scene (and labels) first
      if (scene_dir.empty()) throw std::invalid_argument(where + ": builds its scene, but no folder for scenes was given");
      const motion::RobotMotion robot =
          c.generate.empty() ? retarget::to_robot_motion(retarget::load_motion(c.motion, "", c.fps), model.get(), control::kPolicyHz)
                             : generate_sit_motion(c.seat_height_m);
      char seat[64];
      std::snprintf(seat, sizeof seat, "generated (sit, %.2f m seat)", c.seat_height_m);
      origin = c.generate.empty() ? "reconstructed from " + c.motion : std::string(seat);
      const scene::SceneConfig sc{};
      const scene::Reconstruction r = scene::reconstruct(model.get(), robot, sc);
      const fs::path dir = fs::path(scene_dir) / c.name;
      scene::export_scene(r, robot, dir.string(), sc);
      origin += " -> " + dir.string() + " (" + std::to_string(r.terrain.size()) + " terrain box(es)" + (r.object ? ", an object)" : ")");
      c.motion = (dir / "motion.csv").string();
      c.scene = (dir / "scene.xml").string();
      c.labels = (dir / "labels.csv").string();
      c.fps = control::kPolicyHz;
    }
    const retarget::LoadedMotion loaded = retarget::load_motion(c.motion, "", c.fps);
    const motion::RobotMotion full = retarget::to_robot_motion(loaded, model.get(), control::kPolicyHz);
    Clip clip;
    clip.name = c.name;
    clip.origin = origin;
    clip.scene = c.scene.empty() || c.scene == "flat" ? robot::g1::asset_path("g1_flat.xml") : sim::SimRobot::resolve_scene(c.scene);
    clip.weight = c.weight;
    clip.motion = cut(full, c.start_s, c.end_s, where);
    const int first = static_cast<int>(std::lround(c.start_s * control::kPolicyHz));
    if (!c.labels.empty()) {
      const LabelTrack raw = motion::read_labels_csv(c.labels);
      const double raw_fps = loaded.robot ? loaded.robot->fps : loaded.human ? loaded.human->fps : control::kPolicyHz;
      const int raw_frames = loaded.robot ? loaded.robot->num_frames() : static_cast<int>(raw.size());
      if (static_cast<int>(raw.size()) != raw_frames) {
        throw std::runtime_error(c.labels + ": " + std::to_string(raw.size()) + " label rows for a motion of " +
                                 std::to_string(raw_frames) + " frames (" + c.motion + ")");
      }
      for (int f = 0; f < clip.motion.num_frames(); ++f) {  // nearest source frame at 50 Hz
        const double t = (first + f) / control::kPolicyHz;
        const auto k = static_cast<std::size_t>(std::clamp(static_cast<int>(std::lround(t * raw_fps)), 0, raw_frames - 1));
        clip.labels.push_back(raw[k]);
      }
    }
    clips.push_back(std::move(clip));
    if (c.mirror) {  // its left/right mirror too: the motion and the labels of the swapped links
      Clip m = clips.back();
      m.name += "_mirror";
      m.origin = "mirrored " + m.origin;
      m.motion = motion::mirror(m.motion);
      for (auto& row : m.labels) row = control::contact::mirrored(row);
      clips.push_back(std::move(m));
    }
  }
  if (clips.empty() && field == "motions") throw std::invalid_argument(config.source + ": field 'motions': no clips");
  return clips;
}

}  // namespace scenebot::rl
