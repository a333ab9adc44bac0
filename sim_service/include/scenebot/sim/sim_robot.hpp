#pragma once
// The simulated G1 as it appears on the robot's own wire: a MuJoCo scene with our G1 in it, driven by
// Unitree LowCmd_ messages and reporting LowState_ / IMUState_ like the robot does. No DDS in here:
// the service (sim_main.cpp) moves these messages; tests and trainers can use the class directly.
//
//   SimRobot robot(SimRobot::resolve_scene("scenes/stairs"), {.band = {.enabled = true}});
//   robot.apply(cmd);          // a sealed LowCmd; dropped (and counted) on a bad CRC or a non-finite value
//   robot.step();              // 0.005 s: per-motor PD at every physics step, as the motor drivers do
//   auto state = robot.low_state();   // sealed LowState
//
// Not copyable (owns mjModel/mjData); movable.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include <mujoco/mujoco.h>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"

namespace scenebot::sim {

/// A spring-damper on the pelvis that holds the robot up while a controller starts, like the "elastic
/// band" of Unitree's MuJoCo bridge (there: 200 N/m on the torso towards a point 3 m up, which lifts the
/// robot off the floor, and no hold on orientation). Ours acts on the pelvis free joint:
///   f_w   = kp (anchor - p) - kd v,          anchor = p_start + (0, 0, m_robot |g| / kp + lift_m)
///   tau_b = kp_rot log(q^-1 q_start) - kd_rot w_b
/// The anchor is raised by the static sag m·g/kp, so the robot hangs at its start height and a stand-up
/// ramp starts from the pose it expects. The orientation hold is ours: with a translational band alone
/// and the joints limp, our G1 tips over the pelvis and hangs head down within 1 s (measured). The
/// damping terms go into the free joint's dof damping, which MuJoCo's Euler integrator treats
/// implicitly: stable for any kd, whatever the tiny effective inertia of a limp pelvis.
struct ElasticBand {
  bool enabled = false;
  double kp_n_per_m = 10000.0;
  double kd_n_s_per_m = 1000.0;
  double kp_rot_nm_per_rad = 1000.0;
  double kd_rot_nm_s_per_rad = 100.0;
  double lift_m = 0.0;           ///< extra height of the anchor above the sag-compensated start
  double release_after_s = 0.0;  ///< sim time at which it lets go by itself; 0 = only release_band()
};

/// IMU errors: a constant bias per axis (uniform in +-bias, drawn once from `seed`) plus white noise
/// per sample (Gaussian, standard deviation `noise`). Zero: the sensors read the truth.
struct ImuNoise {
  double gyro_noise_rad_s = 0.0;
  double gyro_bias_rad_s = 0.0;
  double accel_noise_m_s2 = 0.0;
  double accel_bias_m_s2 = 0.0;
  std::uint64_t seed = 1;
  /// Values of a consumer-grade MEMS IMU (BMI088-like) sampled at 200 Hz.
  static ImuNoise typical() { return {0.0035, 0.005, 0.02, 0.05, 1}; }
};

struct SimRobotOptions {
  ElasticBand band{};
  ImuNoise imu{};
  /// Where the robot starts: x, y (m) and heading (rad) of the pelvis on the scene's floor, in the
  /// default standing pose (the "default" keyframe moved there). None: the keyframe's own place.
  std::optional<std::array<double, 3>> start_pose;
};

/// Why a LowCmd was not applied.
enum class CommandVerdict : std::uint8_t {
  kApplied,
  kBadCrc,    ///< crc does not match the contents (the robot drops these)
  kBadValue,  ///< a non-finite q/dq/tau/kp/kd, or a negative kp/kd, on an enabled motor 0..28
};

/// Counters of LowCmds seen by apply().
struct CommandCounts {
  std::uint64_t received = 0;
  std::uint64_t applied = 0;
  std::uint64_t bad_crc = 0;
  std::uint64_t bad_value = 0;
};

class SimRobot final {
 public:
  /// Physics step of the controller interface (DESIGN.md): a scene with another timestep is refused.
  static constexpr double kTimestep_s = 0.005;

  /// A folder holding scene.xml, or an .xml file. Throws std::runtime_error naming the path when
  /// neither exists. Does not load anything.
  static std::string resolve_scene(const std::string& path);

  /// Loads the scene (a folder or an .xml, see resolve_scene) and checks that it holds our G1: a free
  /// joint on "pelvis" first, then the 29 hinges in Unitree motor order, the first 29 actuators motors
  /// on them (gear 1), the IMU sensors imu_{pelvis,torso}_{quat,gyro,acc}, timestep 0.005 s. Starts
  /// at the keyframe "default" when the scene has one. Throws std::runtime_error naming the file and
  /// what is wrong (MuJoCo's parse error, the first mismatching joint, ...).
  explicit SimRobot(const std::string& scene, SimRobotOptions options = {});
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;
  SimRobot(SimRobot&&) noexcept = default;
  SimRobot& operator=(SimRobot&&) noexcept = default;
  ~SimRobot() = default;

  /// Checks a LowCmd as the robot does (CRC first, then the values of enabled motors 0..28) and, if
  /// good, makes its motor targets the ones step() drives until the next good command. A dropped
  /// command leaves the previous one in force. Motors with mode != 1 get zero torque.
  CommandVerdict apply(const unitree_hg::msg::LowCmd& cmd);
  /// The check apply() does, without applying or counting.
  static CommandVerdict check(const unitree_hg::msg::LowCmd& cmd);

  /// One physics step of kTimestep_s. Per enabled motor, at this step's state:
  ///   tau = clamp(tau_ff + kp (q* - q) + kd (dq* - dq), ±effort limit of g1.hpp)
  /// plus the elastic band while it is engaged.
  void step();

  /// The robot's report of the current state, sealed: mode_machine 5, tick = sim time in ms,
  /// motor q / dq / ddq / tau_est (the torque applied in the last step), pelvis IMU (quaternion
  /// wxyz, gyroscope and accelerometer in the IMU frame from the MJCF sensors, rpy).
  unitree_hg::msg::LowState low_state() const;
  /// The torso IMU (rt/secondary_imu), same conventions as LowState's imu_state.
  unitree_hg::msg::IMUState torso_imu() const;
  /// True root state (pelvis free joint: position and linear velocity in the world frame, angular
  /// velocity in the pelvis frame); key-link contacts (DESIGN.md's label order) and their summed
  /// normal forces during the last step, with terrain (bodies welded to the world) or an object (any
  /// other non-robot body); the pose of the body named "object" (zero when the scene has none).
  scenebot::msg::GroundTruth ground_truth() const;

  /// Lets go of the robot for good (no-op when the band is off or already released).
  void release_band();
  bool band_engaged() const { return band_engaged_; }

  double time_s() const { return data_->time; }
  const CommandCounts& command_counts() const { return counts_; }
  /// MuJoCo's count of unstable-simulation resets (bad qacc), cumulative.
  int instability_resets() const { return data_->warning[mjWARN_BADQACC].number; }
  const std::string& scene_path() const { return scene_path_; }
  const mjModel* model() const { return model_.get(); }
  /// Mutable model for domain randomization (friction, masses, centres of mass); call refresh() after.
  mjModel* mutable_model() { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  /// Mutable access for tests and tools (e.g. to set a start pose; call refresh() after).
  mjData* mutable_data() { return data_.get(); }
  /// After the state was set by hand: mj_forward and the key-link contacts of ground_truth().
  void refresh();
  /// Takes `other`'s whole simulation state (MuJoCo data, motor targets, band, contacts, IMU
  /// errors; not the counts) without allocating: a planner's rollouts start from the plant's state.
  /// Both must have loaded the same scene unrandomized; throws std::invalid_argument when their
  /// models differ in size.
  void copy_state_from(const SimRobot& other);

 private:
  struct MotorTarget {
    bool enabled = false;
    double q = 0, dq = 0, tau = 0, kp = 0, kd = 0;
  };
  struct ImuSensors {
    int quat = -1, gyro = -1, acc = -1;  // sensordata addresses
  };

  void check_model();
  /// Throws std::runtime_error once MuJoCo ran out of constraint rows or contacts (njmax, nconmax).
  void check_capacity() const;
  void apply_band();
  void update_contacts();
  unitree_hg::msg::IMUState read_imu(const ImuSensors& imu) const;

  std::string scene_path_;
  SimRobotOptions options_;
  ModelPtr model_;
  DataPtr data_;
  std::array<int, robot::g1::kNumJoints> qpos_adr_{};
  std::array<int, robot::g1::kNumJoints> dof_adr_{};
  std::array<MotorTarget, robot::g1::kNumJoints> targets_{};
  std::array<std::uint8_t, robot::g1::kNumJoints> motor_mode_{};
  ImuSensors pelvis_imu_, torso_imu_;
  // IMU errors: [0] pelvis, [1] torso; gyro bias then accel bias
  std::array<std::array<double, 6>, 2> imu_bias_{};
  mutable std::mt19937_64 imu_rng_;
  int pelvis_body_ = -1;
  int object_body_ = -1;
  std::array<int, 5> key_link_body_{};  // contact-label link order: l wrist, r wrist, l foot, r foot, pelvis
  bool band_engaged_ = false;
  std::array<double, 3> band_anchor_w_{};
  std::array<double, 4> band_anchor_quat_{};
  std::array<double, 6> free_dof_damping_{};  // the scene's own, restored on release
  std::array<std::uint8_t, 10> contacts_{};   // of the last step (or the start state)
  std::array<float, 10> contact_force_n_{};
  CommandCounts counts_;
};

}  // namespace scenebot::sim
