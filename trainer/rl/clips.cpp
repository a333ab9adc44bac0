// Training and evaluation clips: loading motions (retargeting human ones), cutting them, reading
// label tracks, and building the scenes of clips that ask for it (a reconstruction, or a generated
// sitting clip and its reconstructed seat).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/scene/reference_check.hpp"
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

/// The reference check of a loaded clip; `first`: the frame of its scene's object trajectory the
/// clip starts at.
scene::ReferenceCheck check_clip(const mjModel* g1, const Clip& clip, int first) {
  scene::SceneGeometry geometry;
  if (clip.scene != robot::g1::asset_path("g1_flat.xml")) {
    geometry = scene::read_scene_geometry(clip.scene);
    if (geometry.object && !geometry.object->pos_w.empty()) {
      auto& o = *geometry.object;
      const auto skip =
          static_cast<std::ptrdiff_t>(std::min<std::size_t>(static_cast<std::size_t>(first), o.pos_w.size() - 1));
      o.pos_w.erase(o.pos_w.begin(), o.pos_w.begin() + skip);
      o.quat_w.erase(o.quat_w.begin(), o.quat_w.begin() + skip);
    }
  }
  scene::ReferenceCheck check = scene::check_reference(g1, clip.motion, clip.labels, geometry);
  if (clip.scene != robot::g1::asset_path("g1_flat.xml")) {  // the reference's pose through its terrain
    const auto scene = sim::load_model(clip.scene);
    scene::check_collisions(scene.get(), clip.motion, clip.labels, check);
  }
  return check;
}

/// A G1 pose in the sagittal plane: the root at (x, 0, z) pitched forward by `lean`, both legs
/// alike (hip pitch, knee; the ankle keeps the sole flat), the arms swung forward by `reach`,
/// every other joint at its default.
struct SagittalPose {
  double x = 0, z = 0, lean = 0, hip = 0, knee = 0;
  double reach = 0;  ///< both shoulders' pitch from their default (< 0: the arms forward), set, not solved
};

/// The forward kinematics a sitting clip is solved on.
class SitKinematics {
 public:
  SitKinematics()
      : model_(sim::load_model(g1::asset_path("g1.xml"))),
        data_(sim::make_data(model_.get())),
        foot_(sim::require_id(model_.get(), mjOBJ_SITE, "left_foot_site")),
        pelvis_(sim::require_id(model_.get(), mjOBJ_BODY, "pelvis")) {
    for (std::size_t j = 0; j < g1::kNumJoints; ++j)
      standing_[static_cast<Eigen::Index>(j)] = g1::kJoints[j].default_rad;
  }

  motion::JointVector joints(const SagittalPose& p) const {
    motion::JointVector q = standing_;
    for (const char* shoulder : {"left_shoulder_pitch", "right_shoulder_pitch"}) q[joint_named(shoulder)] += p.reach;
    for (const char* side : {"left", "right"}) {
      const std::string s(side);
      q[joint_named(s + "_hip_pitch")] = p.hip;
      q[joint_named(s + "_knee")] = p.knee;
      q[joint_named(s + "_ankle_pitch")] = -(p.lean + p.hip + p.knee);  // pitch axes are parallel: the sole stays level
    }
    return q;
  }
  static Eigen::Quaterniond root_quat(const SagittalPose& p) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(p.lean, Eigen::Vector3d::UnitY()));  // + pitches the trunk forward
  }
  SagittalPose standing() const {
    return {0, 0, 0, standing_[joint_named("left_hip_pitch")], standing_[joint_named("left_knee")]};
  }

  struct Figures {
    Eigen::Vector3d foot;  ///< the left sole site (the right one mirrors it)
    Eigen::Vector3d com;   ///< whole-body centre of mass
  };
  Figures evaluate(const SagittalPose& p) {
    mju_zero(data_->qpos, model_->nq);
    data_->qpos[0] = p.x, data_->qpos[2] = p.z;
    const Eigen::Quaterniond r = root_quat(p);
    data_->qpos[3] = r.w(), data_->qpos[4] = r.x(), data_->qpos[5] = r.y(), data_->qpos[6] = r.z();
    const motion::JointVector q = joints(p);
    for (std::size_t j = 0; j < g1::kNumJoints; ++j)
      data_->qpos[model_->jnt_qposadr[j + 1]] = q[static_cast<Eigen::Index>(j)];
    mj_kinematics(model_.get(), data_.get());
    mj_comPos(model_.get(), data_.get());
    return {Eigen::Vector3d(data_->site_xpos + 3 * foot_), Eigen::Vector3d(data_->subtree_com + 3 * pelvis_)};
  }
  /// The first joint beyond its limit, or "".
  std::string beyond_limits(const SagittalPose& p) const {
    const motion::JointVector q = joints(p);
    for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
      const double v = q[static_cast<Eigen::Index>(j)];
      if (v < g1::kJoints[j].lower_rad || v > g1::kJoints[j].upper_rad) return std::string(g1::kJoints[j].name);
    }
    return "";
  }
  bool within_limits(const SagittalPose& p) const { return beyond_limits(p).empty(); }

 private:
  sim::ModelPtr model_;
  sim::DataPtr data_;
  int foot_, pelvis_;
  motion::JointVector standing_;
};

/// What a frame of the sitting clip asks of the pose: the sole where it stands, the root at
/// (root_x, root_z), and either the whole-body centre of mass over the sole's centre (off the
/// seat: the lean follows) or a given lean (on the seat).
struct SitGoal {
  Eigen::Vector3d foot;
  double root_x = 0, root_z = 0;
  bool on_seat = false;
  double com_x = 0;  ///< off the seat
  double lean = 0;   ///< on the seat
};

/// Newton steps (finite-difference Jacobian, lightly damped) from `p`; returns the residual's norm (m, rad).
double solve(SitKinematics& k, SagittalPose& p, const SitGoal& g) {
  auto residual = [&](const SagittalPose& s) {
    const SitKinematics::Figures f = k.evaluate(s);
    Eigen::Matrix<double, 5, 1> r;
    r << f.foot.x() - g.foot.x(), f.foot.z() - g.foot.z(), s.x - g.root_x, s.z - g.root_z,
        g.on_seat ? s.lean - g.lean : f.com.x() - g.com_x;
    return r;
  };
  auto as_vector = [](const SagittalPose& s) { return Eigen::Matrix<double, 5, 1>(s.x, s.z, s.lean, s.hip, s.knee); };
  auto as_pose = [&p](const Eigen::Matrix<double, 5, 1>& v) {
    return SagittalPose{v[0], v[1], v[2], v[3], v[4], p.reach};
  };
  for (int it = 0; it < 100; ++it) {
    const Eigen::Matrix<double, 5, 1> r = residual(p);
    Eigen::Matrix<double, 5, 5> jac;
    const Eigen::Matrix<double, 5, 1> v = as_vector(p);
    for (int i = 0; i < 5; ++i) {
      Eigen::Matrix<double, 5, 1> w = v;
      w[i] += 1e-6;
      jac.col(i) = (residual(as_pose(w)) - r) / 1e-6;
    }
    const Eigen::Matrix<double, 5, 1> step =
        (jac.transpose() * jac + 1e-6 * Eigen::Matrix<double, 5, 5>::Identity()).ldlt().solve(-jac.transpose() * r);
    double t = 1;  // backtracking: a step must reduce the residual
    while (t > 1e-3 && residual(as_pose(v + t * step)).norm() >= r.norm()) t *= 0.5;
    if (t <= 1e-3) break;
    p = as_pose(v + t * step);
    if (t * step.norm() < 1e-10) break;
  }
  return residual(p).norm();
}

}  // namespace

motion::RobotMotion generate_sit_motion(double seat_height_m) {
  if (!(seat_height_m >= 0.3 && seat_height_m <= 0.45)) {
    throw std::invalid_argument("generate_sit_motion: seat height " + std::to_string(seat_height_m) +
                                " m is outside 0.3..0.45 m");
  }
  // Off the seat (going down, getting up) the soles stay where they stand and the whole-body
  // centre of mass stays over them (kHeelward behind the sole centre at the seat) while the root
  // eases from standing to over the seat: 10 cm above it (the reconstruction's seat point) and
  // kBehind behind the sole centre; the trunk leans forward as far as that takes and the arms
  // reach forward, as people do. Seated, the body's weight moves onto the seat: the feet slide
  // kFeetForward forward, the trunk straightens, the arms come down; then all of it in reverse.
  constexpr double kBehind = 0.19, kHeelward = 0.05, kReach = -1.0, kSeatedLean = 0.0, kFeetForward = 0.10;
  SitKinematics k;
  SagittalPose stand = k.standing();
  stand.z = -k.evaluate(stand).foot.z();  // soles on the floor (the site is the sole's centre)
  const SitKinematics::Figures f0 = k.evaluate(stand);
  const Eigen::Vector3d foot = f0.foot;
  const double seated_z = seat_height_m + 0.10;
  const double fps = 50;
  const int down_frames = static_cast<int>(std::lround(1.5 * fps)),
            lean_frames = static_cast<int>(std::lround(0.5 * fps));
  const auto fail = [&](const char* what, double at, double err, const SagittalPose& q) {
    char text[240];
    const std::string joint = k.beyond_limits(q);
    std::snprintf(text, sizeof text,
                  "generate_sit_motion: a %.2f m seat is out of the G1's reach: %s (at %.0f%%: residual %.1f mm%s%s)",
                  seat_height_m, what, 100 * at, 1000 * err, joint.empty() ? "" : ", beyond the limit of ",
                  joint.c_str());
    throw std::invalid_argument(text);
  };
  // going down: progress s from 0 (standing, the centre of mass over the soles) to 1 (over the seat)
  std::vector<SagittalPose> down;
  SagittalPose p = stand;
  const double start_x = [&] {  // standing with the centre of mass over the soles
    SagittalPose q = stand;
    for (int it = 0; it < 20; ++it) q.x -= k.evaluate(q).com.x() - foot.x();
    return q.x;
  }();
  for (int i = 0; i <= down_frames; ++i) {
    const double s = smoothstep(static_cast<double>(i) / down_frames);
    p.reach = kReach * s;
    const SitGoal g{.foot = foot,
                    .root_x = start_x + (foot.x() - kBehind - start_x) * s,
                    .root_z = stand.z + (seated_z - stand.z) * s,
                    .com_x = foot.x() - kHeelward * s};
    const double err = solve(k, p, g);
    if (err > 1e-3 || !k.within_limits(p))
      fail("the centre of mass cannot stay over the feet on the way down", s, err, p);
    down.push_back(p);
  }
  stand = down.front();
  // seated: the feet slide forward, the trunk straightens as far as the ankles allow (a low seat
  // inclines the shins more); before getting up, the feet are drawn back under the seat
  const auto seated_goal = [&](double lean, double feet_forward) {
    return SitGoal{.foot = foot + Eigen::Vector3d(feet_forward, 0, 0),
                   .root_x = down.back().x,
                   .root_z = seated_z,
                   .on_seat = true,
                   .lean = lean};
  };
  double upright = kSeatedLean;
  for (; upright < down.back().lean; upright += 0.02) {
    SagittalPose q = down.back();
    q.reach = 0;
    if (solve(k, q, seated_goal(upright, kFeetForward)) < 1e-3 && k.within_limits(q)) break;
  }
  upright = std::min(upright, down.back().lean);
  std::vector<SagittalPose> settle;
  p = down.back();
  for (int i = 1; i <= lean_frames; ++i) {
    const double s = smoothstep(static_cast<double>(i) / lean_frames);
    p.reach = kReach * (1 - s);  // the arms come down
    const double err = solve(k, p, seated_goal(down.back().lean + (upright - down.back().lean) * s, kFeetForward * s));
    if (err > 1e-3 || !k.within_limits(p)) fail("the trunk cannot straighten on the seat", s, err, p);
    settle.push_back(p);
  }
  std::vector<SagittalPose> poses;
  const auto hold = [&](const SagittalPose& q, double seconds) {
    for (int i = 0; i < static_cast<int>(std::lround(seconds * fps)); ++i) poses.push_back(q);
  };
  hold(stand, 1.0);                                               // 1 s standing
  poses.insert(poses.end(), down.begin() + 1, down.end());        // 1.5 s down
  poses.insert(poses.end(), settle.begin(), settle.end());        // 0.5 s straightening on the seat
  hold(settle.back(), 1.0);                                       // 1 s seated
  poses.insert(poses.end(), settle.rbegin() + 1, settle.rend());  // 0.5 s leaning forward again
  poses.push_back(down.back());
  poses.insert(poses.end(), down.rbegin() + 1, down.rend());  // 1.5 s up
  hold(stand, 1.0);                                           // 1 s standing
  poses.push_back(stand);
  motion::RobotMotion m;
  m.fps = fps;
  for (const SagittalPose& q : poses) {
    m.root_pos_w.emplace_back(q.x, 0, q.z);
    m.root_quat_w.push_back(SitKinematics::root_quat(q));
    m.joint_pos.push_back(k.joints(q));
  }
  m.validate("generated sit motion");
  return m;
}

std::vector<Clip> load_clips(const TrainConfig& config, const std::string& scene_dir) {
  return load_clips(config, config.motions, "motions", scene_dir);
}

namespace {

// `m` turned by the clip's turn_deg about z through the origin, then shifted by its move_m.
motion::RobotMotion moved(motion::RobotMotion m, const ClipConfig& c) {
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(c.turn_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  for (int f = 0; f < m.num_frames(); ++f) {
    const auto i = static_cast<std::size_t>(f);
    m.root_pos_w[i] = turn * m.root_pos_w[i] + Eigen::Vector3d(c.move_m[0], c.move_m[1], 0.0);
    m.root_quat_w[i] = turn * m.root_quat_w[i];
  }
  return m;
}

std::string moved_name(const ClipConfig& c) {
  char text[96];
  std::snprintf(text, sizeof text, "moved by (%.2f, %.2f) m and turned %.1f deg, ", c.move_m[0], c.move_m[1],
                c.turn_deg);
  return text;
}

// One clip of the config; `mirrored`: its left/right mirror, a clip with a scene rebuilt from the
// mirrored motion (the reconstruction's rules are the same for either side). A moved clip
// (ClipConfig::move_m) that builds its scene builds it around the moved motion; load_clips moves
// a flat one.
Clip load_clip(const mjModel* model, const TrainConfig& config, ClipConfig c, const std::string& scene_dir,
               bool mirrored) {
  const std::string where = config.source + ": clip '" + c.name + "'";
  if (mirrored) c.name += "_mirror";
  std::string origin = c.motion;
  if (!c.generate.empty() || c.reconstruct) {  // build its scene (and labels) first
    if (scene_dir.empty())
      throw std::invalid_argument(where + ": builds its scene, but no folder for scenes was given");
    motion::RobotMotion robot =
        c.generate.empty()
            ? retarget::to_robot_motion(retarget::load_motion(c.motion, "", c.fps), model, control::kPolicyHz)
            : generate_sit_motion(c.seat_height_m);
    if (mirrored) robot = motion::mirror(robot);
    if (c.moved()) robot = moved(robot, c);
    char seat[64];
    std::snprintf(seat, sizeof seat, "generated (sit, %.2f m seat)", c.seat_height_m);
    origin = (c.moved() ? moved_name(c) : "") + (mirrored ? "mirrored, " : "") +
             (c.generate.empty() ? "reconstructed from " + c.motion : std::string(seat));
    const scene::SceneConfig sc{};
    const scene::Reconstruction r = scene::reconstruct(model, robot, sc);
    const fs::path dir = fs::path(scene_dir) / c.name;
    scene::export_scene(r, robot, dir.string(), sc);
    origin += " -> " + dir.string() + " (" + std::to_string(r.terrain.size()) + " terrain box(es)" +
              (r.object ? ", an object)" : ")");
    c.motion = (dir / "motion.csv").string();
    c.scene = (dir / "scene.xml").string();
    c.labels = (dir / "labels.csv").string();
    c.fps = control::kPolicyHz;
  }
  const retarget::LoadedMotion loaded = retarget::load_motion(c.motion, "", c.fps);
  const motion::RobotMotion full = retarget::to_robot_motion(loaded, model, control::kPolicyHz);
  Clip clip;
  clip.name = c.name;
  clip.origin = origin;
  clip.scene = c.scene.empty() || c.scene == "flat" ? robot::g1::asset_path("g1_flat.xml")
                                                    : sim::SimRobot::resolve_scene(c.scene);
  clip.weight = c.weight;
  clip.teacher = c.teacher;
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
      const auto k =
          static_cast<std::size_t>(std::clamp(static_cast<int>(std::lround(t * raw_fps)), 0, raw_frames - 1));
      clip.labels.push_back(raw[k]);
    }
  }
  clip.check = check_clip(model, clip, first);
  if (!clip.check.feasible()) spdlog::warn("{}: {}", where, clip.check.summary());
  return clip;
}

}  // namespace

std::vector<Clip> load_clips(const TrainConfig& config, const std::vector<ClipConfig>& configs,
                             const std::string& field, const std::string& scene_dir) {
  const auto model = sim::load_model(robot::g1::asset_path("g1.xml"));
  std::vector<Clip> clips;
  for (const ClipConfig& c : configs) {
    const std::size_t first = clips.size();
    clips.push_back(load_clip(model.get(), config, c, scene_dir, false));
    if (c.reconstruct || !c.generate.empty()) {  // moved inside; its mirror rebuilds its own scene
      if (c.mirror) clips.push_back(load_clip(model.get(), config, c, scene_dir, true));
      continue;
    }
    if (c.mirror) {  // a flat-ground clip: the motion and the labels of the swapped links, on the same floor
      Clip m = clips.back();
      m.name += "_mirror";
      m.origin = "mirrored " + m.origin;
      m.motion = motion::mirror(m.motion);
      for (auto& row : m.labels) row = control::contact::mirrored(row);
      m.check = check_clip(model.get(), m, static_cast<int>(std::lround(c.start_s * control::kPolicyHz)));
      clips.push_back(std::move(m));
    }
    if (!c.moved()) continue;
    for (std::size_t i = first; i < clips.size(); ++i) {  // the mirror taken first: the moved clip's mirror is not
      clips[i].motion = moved(clips[i].motion, c);        // the moved mirror; on flat ground the check stays the same
      clips[i].origin = moved_name(c) + clips[i].origin;
    }
  }
  if (clips.empty() && field == "motions") throw std::invalid_argument(config.source + ": field 'motions': no clips");
  return clips;
}

}  // namespace scenebot::rl
