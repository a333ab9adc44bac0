// scenebot-robot: the G1 bridge (docs/ROBOT_SERVICE.md). Subscribes rt/lowstate (bad CRC dropped and
// counted), rt/secondary_imu, rt/scenebot/joint_targets, rt/scenebot/estop and the operator's
// rt/scenebot/arm; runs the SafetyController at 500 Hz and publishes its command on rt/lowcmd (sealed,
// mode_machine echoed); republishes the robot's state as rt/scenebot/joint_state and rt/scenebot/imu;
// sends a heartbeat on rt/scenebot/health (2 Hz, on every state change, and right after every e-stop or
// operator command it applied: the operator's tool reads its acknowledgement there; latched, so a tool
// started later hears the bridge's state at once).
//
// Every input is stamped with the steady clock on the vendor's receive thread and handed to the control
// loop through a bounded inbox; the controller itself never reads a clock.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "scenebot/core/config.hpp"
#include "scenebot/robot_service/safety.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "scenebot/transport/service.hpp"
#include "scenebot/transport/topics.hpp"

namespace {

namespace st = scenebot::transport;
namespace rs = scenebot::robot_service;
using Clock = std::chrono::steady_clock;
using unitree_hg::msg::IMUState;
using unitree_hg::msg::LowCmd;
using unitree_hg::msg::LowState;

constexpr auto kTickPeriod = std::chrono::microseconds(2000);  // 500 Hz, the G1's own command rate
constexpr auto kHealthPeriod = std::chrono::milliseconds(500);
constexpr auto kStopDamping = std::chrono::milliseconds(100);  // damping commands sent before exiting
constexpr auto kMaxLag = std::chrono::milliseconds(100);

struct Options {
  st::ServiceFlags service;
  bool arm = false;
  bool auto_active = false;
  double seconds = 0;
};

rs::Time steady_now() { return std::chrono::duration_cast<rs::Time>(Clock::now().time_since_epoch()); }

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

// Samples of one topic with their arrival times, filled on the vendor's thread, emptied by the loop.
// Bounded: a flood loses its oldest samples (counted), never the process's memory.
template <class T>
class Inbox {
 public:
  static constexpr std::size_t kCapacity = 256;
  struct Item {
    T sample;
    rs::Time arrived;
  };
  void push(const T& sample) {
    const rs::Time t = steady_now();
    std::lock_guard lock(mutex_);
    if (items_.size() >= kCapacity) {
      items_.erase(items_.begin());
      ++overflowed_;
    }
    items_.push_back({sample, t});
  }
  // Swaps the pending samples into `out` (cleared first; its capacity is reused).
  void drain(std::vector<Item>& out) {
    out.clear();
    std::lock_guard lock(mutex_);
    out.swap(items_);
  }
  std::uint64_t overflowed() {
    std::lock_guard lock(mutex_);
    return overflowed_;
  }

 private:
  std::mutex mutex_;
  std::vector<Item> items_;
  std::uint64_t overflowed_ = 0;
};

int run(const Options& o) {
  rs::SafetyConfig safety;
  const std::string& file = o.service.config;
  st::Service service("robot", o.service, [&] {
    if (!file.empty()) {
      safety = rs::safety_from_yaml(
          scenebot::config::yaml_section(scenebot::config::load_yaml_file(file), "safety", file), file);
    }
  });
  if (o.auto_active) safety.auto_active = true;
  rs::SafetyController controller(safety);

  Inbox<LowState> low_states;
  Inbox<IMUState> torso_imus;
  Inbox<scenebot::msg::JointTargets> targets;
  Inbox<scenebot::msg::EStop> estops;
  Inbox<scenebot::msg::EStop> operator_commands;
  std::atomic<std::uint64_t> bad_crc{0};

  st::Participant& participant = service.participant();
  const st::TransportConfig& transport = service.transport();
  st::Publisher<LowCmd> low_cmd(participant, scenebot::topics::kLowCmd, st::Qos::sensor());
  st::Publisher<scenebot::msg::JointState> joint_state(participant, scenebot::topics::kJointState, st::Qos::sensor());
  st::Publisher<scenebot::msg::Imu> imu(participant, scenebot::topics::kImu, st::Qos::sensor());
  // the CRC is checked here, on the receive thread, so the control loop never sees a bad one
  st::Subscriber<LowState> low_state_sub(participant, scenebot::topics::kLowState, st::Qos::sensor(),
                                         [&](const LowState& s) {
                                           if (rs::check_low_state(s) == rs::LowStateVerdict::kOk) {
                                             low_states.push(s);
                                           } else {
                                             bad_crc.fetch_add(1, std::memory_order_relaxed);
                                           }
                                         });
  st::Subscriber<IMUState> torso_sub(participant, scenebot::topics::kSecondaryImu, st::Qos::sensor(),
                                     [&](const IMUState& s) { torso_imus.push(s); });
  // best effort: matches a policy publishing either way (a late target is worthless anyway)
  st::Subscriber<scenebot::msg::JointTargets> targets_sub(
      participant, scenebot::topics::kJointTargets, st::Qos::sensor(),
      [&](const scenebot::msg::JointTargets& t) { targets.push(t); });
  // reliable, depth 8: a stop or an operator command sent once must arrive (writers use Qos::command)
  st::Subscriber<scenebot::msg::EStop> estop_sub(participant, scenebot::topics::kEStop, st::Qos::command(8),
                                                 [&](const scenebot::msg::EStop& e) { estops.push(e); });
  st::Subscriber<scenebot::msg::EStop> arm_sub(participant, scenebot::topics::kArm, st::Qos::command(8),
                                               [&](const scenebot::msg::EStop& e) { operator_commands.push(e); });

  const auto& cfg = controller.config();
  std::printf(
      "scenebot-robot: dds %s, domain %d, lowcmd at 500 Hz, watchdog %.0f ms, lowstate timeout %.0f ms, "
      "ramp %.1f s, %s%s\n",
      std::string(st::to_string(transport.vendor)).c_str(), transport.domain_id,
      std::chrono::duration<double, std::milli>(cfg.watchdog_timeout()).count(),
      std::chrono::duration<double, std::milli>(cfg.lowstate_timeout).count(),
      std::chrono::duration<double>(cfg.ramp_duration).count(), o.arm ? "arm at the first lowstate" : "not armed",
      cfg.auto_active ? ", auto-active" : "");
  std::printf("scenebot-robot: running");
  if (o.seconds > 0) std::printf(" for %g s", o.seconds);
  std::printf("\n");
  std::fflush(stdout);

  std::uint64_t lowcmds = 0;
  std::string last_command = "none";  // the newest e-stop or operator command and its result, for the operator's tool
  auto health_detail = [&] {
    const auto& c = controller.counts();
    char detail[512];
    std::snprintf(detail, sizeof detail,
                  "%s; fault %s; e-stop %s; lowstate %llu, bad crc %llu, bad value %llu; targets %llu, non-finite "
                  "%llu; lowcmd %llu; last command %s",
                  std::string(rs::to_string(controller.state())).c_str(),
                  std::string(rs::to_string(controller.fault())).c_str(),
                  controller.estop_engaged() ? "engaged" : "clear", static_cast<unsigned long long>(c.low_states),
                  static_cast<unsigned long long>(bad_crc.load()), static_cast<unsigned long long>(c.bad_low_states),
                  static_cast<unsigned long long>(c.targets), static_cast<unsigned long long>(c.non_finite_targets),
                  static_cast<unsigned long long>(lowcmds), last_command.c_str());
    return std::string(detail);
  };
  // transient local (Heartbeat): a teleop started later gets the bridge's current state at once
  auto send_health = [&] {
    service.beat_now(static_cast<st::Lifecycle>(rs::health_state(controller.state(), controller.fault())),
                     health_detail());
  };

  std::vector<Inbox<LowState>::Item> ls_items;
  std::vector<Inbox<IMUState>::Item> imu_items;
  std::vector<Inbox<scenebot::msg::JointTargets>::Item> target_items;
  std::vector<Inbox<scenebot::msg::EStop>::Item> estop_items, command_items;
  std::optional<IMUState> torso;
  std::optional<std::uint8_t> mode_machine;  // from the robot's LowState; no LowCmd before the first one
  std::uint64_t state_seq = 0;
  bool arm_pending = o.arm;
  rs::SafetyState last_state = controller.state();
  const rs::Time started = steady_now();

  // true when it sent a heartbeat
  auto report_transition = [&](rs::Time now) {
    if (controller.state() == last_state) return false;
    std::printf("scenebot-robot: %s -> %s", std::string(rs::to_string(last_state)).c_str(),
                std::string(rs::to_string(controller.state())).c_str());
    if (controller.state() == rs::SafetyState::kDamping) {
      std::printf(" (%s)", std::string(rs::to_string(controller.fault())).c_str());
    }
    std::printf(" at %.3f s\n", std::chrono::duration<double>(now - started).count());
    std::fflush(stdout);
    last_state = controller.state();
    send_health();
    return true;
  };

  // one control tick: inputs in a fixed order (stops first), the controller, the command
  auto tick = [&](rs::Time now) {
    estops.drain(estop_items);
    for (const auto& e : estop_items) {
      controller.on_estop(e.sample.engage, e.arrived);
      last_command = std::string(e.sample.engage ? "e-stop" : "e-stop clear") + " from " + e.sample.source;
    }
    bool acknowledge = !estop_items.empty();
    torso_imus.drain(imu_items);
    if (!imu_items.empty()) torso = imu_items.back().sample;
    low_states.drain(ls_items);
    for (const auto& s : ls_items) {
      if (!controller.on_low_state(s.sample, s.arrived)) continue;
      mode_machine = s.sample.mode_machine;
      const std::uint64_t stamp = wall_ns();
      joint_state.publish(rs::joint_state_from(s.sample, stamp, ++state_seq));
      imu.publish(rs::imu_from(s.sample, torso, stamp));
    }
    targets.drain(target_items);
    for (const auto& t : target_items) controller.on_targets(t.sample, t.arrived);
    operator_commands.drain(command_items);
    for (const auto& c : command_items) {
      const auto command = rs::parse_operator_command(c.sample);
      acknowledge = true;
      if (!command) {
        std::printf("scenebot-robot: ignored operator command '%s' from '%s' (expected arm, active or disarm)\n",
                    c.sample.reason.c_str(), c.sample.source.c_str());
        last_command = "'" + c.sample.reason.substr(0, 32) + "' from " + c.sample.source + ": ignored";
        continue;
      }
      const auto result = controller.on_operator(*command, c.arrived);
      last_command =
          std::string(rs::to_string(*command)) + " from " + c.sample.source + ": " + std::string(rs::to_string(result));
      std::printf("scenebot-robot: operator '%s' from '%s': %s\n", std::string(rs::to_string(*command)).c_str(),
                  c.sample.source.c_str(), std::string(rs::to_string(result)).c_str());
    }
    if (arm_pending && controller.state() == rs::SafetyState::kZeroTorque && mode_machine) {
      const auto result = controller.on_operator(rs::OperatorCommand::kArm, now);
      if (result == rs::CommandResult::kAccepted) {
        arm_pending = false;
      }
    }
    const rs::JointCommand& command = controller.tick(now);
    if (mode_machine) {
      low_cmd.publish(rs::make_low_cmd(command, *mode_machine));
      ++lowcmds;
    }
    // the acknowledgement: a heartbeat after every e-stop or operator command, changed state or not
    if (!report_transition(now) && acknowledge) send_health();
  };

  const auto wall0 = Clock::now();
  const auto end = o.seconds > 0
                       ? wall0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds))
                       : Clock::time_point::max();
  auto next_tick = wall0;
  auto next_health = wall0;
  std::uint64_t overruns = 0;
  while (!st::Service::stop_requested() && Clock::now() < end) {
    tick(steady_now());
    if (Clock::now() >= next_health) {
      send_health();
      next_health += kHealthPeriod;
    }
    next_tick += kTickPeriod;
    const auto now = Clock::now();
    if (now > next_tick + kMaxLag) {
      ++overruns;
      next_tick = now;
    }
    std::this_thread::sleep_until(next_tick);
  }
  // leave the robot damped, not holding its last command
  arm_pending = false;
  controller.on_operator(rs::OperatorCommand::kDisarm, steady_now());
  const auto stop_end = Clock::now() + kStopDamping;
  while (Clock::now() < stop_end) {
    tick(steady_now());
    std::this_thread::sleep_for(kTickPeriod);
  }
  service.set_final_detail(health_detail());
  const auto& c = controller.counts();
  std::printf("scenebot-robot: final state %s (fault %s), lowcmd published %llu, real-time overruns %llu\n",
              std::string(rs::to_string(controller.state())).c_str(),
              std::string(rs::to_string(controller.fault())).c_str(), static_cast<unsigned long long>(lowcmds),
              static_cast<unsigned long long>(overruns));
  std::printf(
      "scenebot-robot: lowstate accepted %llu, bad crc %llu, bad value %llu; targets %llu, non-finite %llu, "
      "clamped q %llu, clamped gains %llu; e-stops %llu, faults %llu, refused commands %llu; inbox overflows %llu\n",
      static_cast<unsigned long long>(c.low_states), static_cast<unsigned long long>(bad_crc.load()),
      static_cast<unsigned long long>(c.bad_low_states), static_cast<unsigned long long>(c.targets),
      static_cast<unsigned long long>(c.non_finite_targets), static_cast<unsigned long long>(c.clamped_q),
      static_cast<unsigned long long>(c.clamped_gains), static_cast<unsigned long long>(c.estops),
      static_cast<unsigned long long>(c.faults), static_cast<unsigned long long>(c.refused_commands),
      static_cast<unsigned long long>(low_states.overflowed() + targets.overflowed() + estops.overflowed() +
                                      operator_commands.overflowed() + torso_imus.overflowed()));
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-robot: the G1 bridge (safety state machine) between rt/scenebot/joint_targets and rt/lowcmd"};
  Options o;
  st::add_service_flags(app, o.service,
                        "YAML file with optional `transport:` and `safety:` sections (--auto-active overrides)");
  app.add_flag("--arm", o.arm, "arm once at start: ZERO_TORQUE -> RAMP -> HOLD as soon as a LowState arrives");
  app.add_flag("--auto-active", o.auto_active,
               "every arm also arms 'active': HOLD -> ACTIVE as soon as fresh targets arrive (tests)");
  app.add_option("--seconds", o.seconds, "wall-clock run time, 0 = until SIGINT/SIGTERM")->check(CLI::Range(0.0, 1e7));
  return st::run_service(app, argc, argv, "robot", [&] { return run(o); });
}
