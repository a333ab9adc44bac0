#include "eval_dds.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "scenebot/core/child_process.hpp"
#include "scenebot/motion/reference_file.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/object_assist.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace scenebot::cli {
namespace {

namespace fs = std::filesystem;
namespace st = transport;
using Clock = std::chrono::steady_clock;
// the pelvis on terrain: a seat reached
constexpr std::size_t kSeatLabel = control::contact::label_index(control::contact::kPelvis, control::contact::kTerrain);

std::string self_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : exe.parent_path().string();
}

// One launched service set, stopped (SIGINT to the launcher, which stops its services in order)
// when it goes out of scope.
class Launch {
 public:
  Launch(const std::string& launch_file, const std::string& log, const std::string& dds, int domain) {
    scenebot::core::ChildProcess child;
    child.command = {self_dir() + "/scenebot-launch", launch_file};
    child.env = {{"SCENEBOT_DDS", dds}, {"SCENEBOT_DOMAIN", std::to_string(domain)}};
    child.output = log;
    child.truncate_output = true;
    pid_ = scenebot::core::start(child);
  }
  ~Launch() {
    kill(pid_, SIGINT);
    for (int i = 0; i < 200; ++i) {  // the launcher gives each service 3 s
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  bool running() const { return waitpid(pid_, nullptr, WNOHANG) == 0; }

 private:
  pid_t pid_ = -1;
};

// What the evaluation hears on the wire.
struct Listener {
  std::mutex mutex;
  std::map<std::string, msg::Health> health;
  std::optional<unitree_hg::msg::LowState> low_state;
  std::optional<msg::ReferenceFrame> reference;
  std::vector<std::pair<msg::GroundTruth, std::pair<std::uint32_t, unitree_hg::msg::LowState>>>
      samples;  // truth, (frame, state)
  bool recording = false;
  long last_frame = -1;

  void on_truth(const msg::GroundTruth& t) {
    std::lock_guard lock(mutex);
    if (!recording || !reference || !low_state) return;
    if (static_cast<long>(reference->frame_index) == last_frame) return;  // one sample per reference frame
    last_frame = reference->frame_index;
    samples.push_back({t, {reference->frame_index, *low_state}});
  }
};

rl::PlayResult run_sequence(const rl::EvalClip& c, const std::string& policy_path, const rl::EnvConfig& env,
                            const DdsEvalOptions& o, int domain, const std::string& dir) {
  fs::create_directories(dir);
  const auto& clip = c.clip;
  const auto model = sim::load_model(robot::g1::asset_path("g1.xml"));
  // the reference the service streams, computed here: the service links no kinematics
  motion::ReferenceClip reference;
  reference.clip = clip.name;
  reference.source.fps = control::kPolicyHz;
  reference.frames = sim::reference_frames(clip.motion, sim::forward_kinematics(model.get(), clip.motion), clip.labels);
  const std::string reference_csv = (fs::path(dir) / "reference.csv").string();
  motion::write_reference_file(reference, reference_csv);
  const Eigen::Vector3d p0 = clip.motion.root_pos_w.front();
  const Eigen::Vector3d heading = clip.motion.root_quat_w.front() * Eigen::Vector3d::UnitX();
  const double yaw0 = std::atan2(heading.y(), heading.x());
  char pose[96];
  std::snprintf(pose, sizeof pose, "%.6f,%.6f,%.6f", p0.x(), p0.y(), yaw0);
  const std::string launch_file = (fs::path(dir) / "launch.yaml").string();
  {
    std::ofstream l(launch_file);
    l << "# written by scenebot eval --via-dds for " << clip.name
      << "\nname: eval\nlog_dir: " << fs::absolute(dir).string() << "/logs\nservices:\n"
      << "  - {name: sim, restart: false, command: [scenebot-sim, --scene, '" << clip.scene
      << "', --band, --start-pose, '" << pose << "']}\n"
      << "  - {name: robot, restart: false, command: [scenebot-robot, --arm, --auto-active]}\n"
      << "  - {name: odometry, restart: false, command: [scenebot-odometry, --config, '" << SCENEBOT_SOURCE_DIR
      << "/services/odometry/config/odometry_sim.yaml']}\n"
      << "  - {name: fusion, restart: false, command: [scenebot-fusion]}\n"
      << "  - {name: reference, restart: false, command: [scenebot-reference, '" << reference_csv
      << "', --wait-start]}\n"
      << "  - {name: policy, restart: false, command: [scenebot-policy, '" << fs::absolute(policy_path).string()
      << "']}\n";
  }

  st::TransportConfig tc = st::TransportConfig::from_environment();
  tc.vendor = st::parse_vendor(o.dds);
  tc.domain_id = domain;
  auto participant = st::Participant::create(tc);
  Listener listener;
  st::Subscriber<msg::Health> health(*participant, topics::kHealth, st::Qos::sensor(), [&](const msg::Health& h) {
    std::lock_guard lock(listener.mutex);
    listener.health[h.service] = h;
  });
  st::Subscriber<unitree_hg::msg::LowState> low(*participant, topics::kLowState, st::Qos::sensor(),
                                                [&](const unitree_hg::msg::LowState& s) {
                                                  std::lock_guard lock(listener.mutex);
                                                  listener.low_state = s;
                                                });
  st::Subscriber<msg::ReferenceFrame> ref(*participant, topics::kReference, st::Qos::sensor(),
                                          [&](const msg::ReferenceFrame& f) {
                                            std::lock_guard lock(listener.mutex);
                                            listener.reference = f;
                                          });
  st::Subscriber<msg::GroundTruth> truth(*participant, topics::kGroundTruth, st::Qos::sensor(),
                                         [&](const msg::GroundTruth& t) { listener.on_truth(t); });
  st::Publisher<msg::ContactCommand> command(*participant, topics::kContactCommand, st::Qos::command(8));

  Launch launch(launch_file, (fs::path(dir) / "launch.log").string(), o.dds, domain);
  // wait for the bridge to go ACTIVE on the policy's targets, then release the band and start the clip
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.start_timeout_s);
  pid_t sim_pid = 0, reference_pid = 0;
  while (true) {
    {
      std::lock_guard lock(listener.mutex);
      const auto r = listener.health.find("robot");
      if (r != listener.health.end() && r->second.detail.rfind("ACTIVE", 0) == 0 && listener.health.count("sim") &&
          listener.health.count("reference")) {
        sim_pid = static_cast<pid_t>(listener.health["sim"].pid);
        reference_pid = static_cast<pid_t>(listener.health["reference"].pid);
        break;
      }
    }
    if (Clock::now() > deadline || !launch.running()) {
      throw std::runtime_error(clip.name + ": the deployment services did not reach ACTIVE within " +
                               std::to_string(static_cast<int>(o.start_timeout_s)) + " s (logs in " + dir + "/logs)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));  // past the first policy steps, still on the band
  if (env.ablation.no_labels) {  // the test-time ablation as an operator would do it: labels overridden with zeros
    msg::ContactCommand zero{};
    zero.source = "scenebot eval";
    zero.mode = 0;
    command.publish(zero);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  {
    std::lock_guard lock(listener.mutex);
    listener.recording = true;
  }
  kill(sim_pid, SIGUSR1);
  kill(reference_pid, SIGUSR1);

  // record to the clip's end or a fall
  const int n = clip.motion.num_frames();
  rl::PlayResult r;
  r.clip = clip.name;
  r.duration_s = (n - 1) / control::kPolicyHz;
  r.ended_by = "clip end";
  const auto stop_at = Clock::now() + std::chrono::duration<double>(r.duration_s + 20);
  std::size_t seen = 0;
  sim::ObjectTrajectory object;
  const fs::path object_csv = fs::path(clip.scene).parent_path() / "object_trajectory.csv";
  r.has_object = fs::is_regular_file(object_csv);
  if (r.has_object) object = sim::ObjectTrajectory::read_csv(object_csv.string());
  int grasp_begin = -1, grasp_end = -1;
  for (int f = 0; f < static_cast<int>(clip.labels.size()); ++f) {
    const auto& l = clip.labels[static_cast<std::size_t>(f)];
    if (l[1] && l[3]) {
      if (grasp_begin < 0) grasp_begin = f;
      grasp_end = f;
    }
    r.wants_seat = r.wants_seat || l[8];
  }
  r.object_released = r.has_object;  // no magic force on the deployment path
  bool object_ok = true;
  long labelled = 0, matched = 0;
  int steps = 0, last = 0;
  while (Clock::now() < stop_at && !r.fell) {
    std::vector<std::pair<msg::GroundTruth, std::pair<std::uint32_t, unitree_hg::msg::LowState>>> fresh;
    {
      std::lock_guard lock(listener.mutex);
      fresh.assign(listener.samples.begin() + static_cast<long>(seen), listener.samples.end());
      seen = listener.samples.size();
    }
    for (const auto& [t, at] : fresh) {
      const int f = std::min(static_cast<int>(at.first), n - 1);
      const auto& s = at.second;
      last = f;
      ++steps;
      const Eigen::Vector3d p(t.root_pos_w[0], t.root_pos_w[1], t.root_pos_w[2]);
      const Eigen::Quaterniond q(t.root_quat_wxyz[0], t.root_quat_wxyz[1], t.root_quat_wxyz[2], t.root_quat_wxyz[3]);
      const Eigen::Vector3d& ref_p = clip.motion.root_pos_w[static_cast<std::size_t>(f)];
      const Eigen::Quaterniond& ref_q = clip.motion.root_quat_w[static_cast<std::size_t>(f)];
      const double root = (p - ref_p).norm();
      r.root_error_m += root;
      r.max_root_error_m = std::max(r.max_root_error_m, root);
      r.root_orientation_error_rad += q.normalized().angularDistance(ref_q);
      r.max_root_height_error_m = std::max(r.max_root_height_error_m, std::abs(p.z() - ref_p.z()));
      double joint = 0;
      for (std::size_t j = 0; j < robot::g1::kNumJoints; ++j) {
        joint += std::abs(s.motor_state[j].q -
                          clip.motion.joint_pos[static_cast<std::size_t>(f)][static_cast<Eigen::Index>(j)]);
      }
      r.joint_error_rad += joint / robot::g1::kNumJoints;
      r.time_s.push_back(steps / control::kPolicyHz);
      r.root_error_per_step_m.push_back(root);
      r.joint_error_per_step_rad.push_back(joint / robot::g1::kNumJoints);
      if (!clip.labels.empty()) {
        const auto& want = clip.labels[static_cast<std::size_t>(f)];
        for (std::size_t i = 0; i < control::kNumLabels; ++i) {
          if (!want[i]) continue;
          ++labelled;
          matched += t.contacts[i] != 0;
          if (i == kSeatLabel && t.contacts[i]) r.seat_touched = true;
        }
      }
      if (r.has_object && f >= grasp_begin && f <= grasp_end && grasp_begin >= 0) {
        const auto k =
            static_cast<std::size_t>(std::clamp(static_cast<int>(std::lround(f / control::kPolicyHz * object.fps)), 0,
                                                static_cast<int>(object.pos_w.size()) - 1));
        const double err =
            (Eigen::Vector3d(t.object_pos_w[0], t.object_pos_w[1], t.object_pos_w[2]) - object.pos_w[k]).norm();
        r.object_max_error_m = std::max(r.object_max_error_m, err);
        object_ok = object_ok && err < 0.2;
      }
      // the training environment's fall rule on the root (height and tilt)
      const Eigen::Vector3d g_robot = q.conjugate() * Eigen::Vector3d(0, 0, -1),
                            g_ref = ref_q.conjugate() * Eigen::Vector3d(0, 0, -1);
      if (std::abs(p.z() - ref_p.z()) > env.fall_height_error_m || (g_robot - g_ref).norm() > env.fall_tilt) {
        r.fell = true;
        r.ended_by = "fall";
        break;
      }
      if (f >= n - 1) break;
    }
    if (last >= n - 1) break;
    if (!launch.running()) {
      r.fell = true;
      r.ended_by = "services stopped";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!r.fell && last < n - 1) {
    r.fell = true;
    r.ended_by = "no progress (reference at frame " + std::to_string(last) + ")";
  }
  r.survived_s = last / control::kPolicyHz;
  const double k = std::max(steps, 1);
  r.root_error_m /= k;
  r.root_orientation_error_rad /= k;
  r.joint_error_rad /= k;
  r.contact_accuracy = labelled > 0 ? static_cast<double>(matched) / static_cast<double>(labelled) : std::nan("");
  r.object_held = r.has_object && object_ok && !r.fell;
  return r;
}

}  // namespace

rl::MethodResult evaluate_via_dds(const std::string& method, const std::string& policy_path,
                                  const std::vector<rl::EvalClip>& clips, const rl::EnvConfig& env,
                                  const DdsEvalOptions& options,
                                  const std::function<void(const rl::SequenceResult&)>& progress) {
  rl::MethodResult m;
  m.method = method;
  int index = 0;
  for (const rl::EvalClip& c : clips) {
    rl::SequenceResult r;
    r.name = c.clip.name;
    r.category = c.category;
    const std::string dir = (fs::path(options.work_dir) / (std::to_string(index++) + "_" + c.clip.name)).string();
    r.play = run_sequence(c, policy_path, env, options, options.domain, dir);
    r.success = rl::success(c.category, r.play);
    if (progress) progress(r);
    m.add(std::move(r));
  }
  return m;
}

}  // namespace scenebot::cli
