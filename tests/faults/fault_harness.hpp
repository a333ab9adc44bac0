#pragma once
// What the fault-injection tests share: starting services with SCENEBOT_FAULTS, the audit of every
// LowCmd the bridge publishes (the guarantee: nothing unsafe reaches rt/lowcmd), a 50 Hz target
// stream standing in for the policy, and the bridge's reported transitions.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/msg/unitree_hg.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/transport/transport.hpp"
#include "support/process.hpp"

namespace scenebot::faults_test {

namespace g1 = robot::g1;
namespace st = transport;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using unitree_hg::msg::LowCmd;

inline int test_domain(int fallback) {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : fallback;
}
inline std::string exe(const std::string& name) { return testing::bin_dir() + "/../" + name; }

/// argv run through /usr/bin/env with `env` ("NAME=value" words) added to this process's environment,
/// so a service gets SCENEBOT_FAULTS without this test's own participants seeing it.
inline std::vector<std::string> with_env(const std::vector<std::string>& env, std::vector<std::string> argv) {
  std::vector<std::string> out{"/usr/bin/env"};
  out.insert(out.end(), env.begin(), env.end());
  out.insert(out.end(), argv.begin(), argv.end());
  return out;
}

/// The soft range and gain limits the bridge promises (docs/ROBOT_SERVICE.md, SafetyConfig defaults).
inline double soft_lower(std::size_t j) {
  const auto& s = g1::kJoints[j];
  return 0.5 * (s.lower_rad + s.upper_rad) - 0.5 * (s.upper_rad - s.lower_rad) * 0.95;
}
inline double soft_upper(std::size_t j) {
  const auto& s = g1::kJoints[j];
  return 0.5 * (s.lower_rad + s.upper_rad) + 0.5 * (s.upper_rad - s.lower_rad) * 0.95;
}
inline double kp_limit(std::size_t j) { return 2.0 * std::max(g1::kJoints[j].hold_kp, g1::training_kp(j)); }
inline double kd_limit(std::size_t j) { return 2.0 * std::max(g1::kJoints[j].hold_kd, g1::training_kd(j)); }
constexpr float kDampingKd = 8.0f;

/// What a LowCmd commands, by its gains.
enum class Kind { kZeroTorque, kDamping, kHold, kOther };
inline const char* name(Kind k) {
  switch (k) {
    case Kind::kZeroTorque:
      return "zero torque";
    case Kind::kDamping:
      return "damping";
    case Kind::kHold:
      return "hold";
    case Kind::kOther:
      return "other (ACTIVE)";
  }
  return "?";
}

/// Every LowCmd on rt/lowcmd, checked on arrival: sealed, finite, motors 0-28 inside the soft range
/// with gains in [0, limit] (or the damping command: kp 0, kd 8), no velocity target or feed-forward
/// torque, motors 29-34 off. Anything else counts as unsafe, with the first reason kept.
class LowCmdAudit {
 public:
  void on(const LowCmd& c) {
    const auto now = Clock::now();
    std::string why;
    if (!robot::crc_ok(c)) why = "bad crc";
    bool zero = true, damping = true, hold = true;
    for (std::size_t j = 0; j < g1::kNumMotors && why.empty(); ++j) {
      const auto& m = c.motor_cmd[j];
      const std::string at = "motor " + std::to_string(j) + ": ";
      if (!std::isfinite(m.q) || !std::isfinite(m.dq) || !std::isfinite(m.tau) || !std::isfinite(m.kp) ||
          !std::isfinite(m.kd)) {
        why = at + "non-finite";
      } else if (j >= g1::kNumJoints) {
        if (m.mode != 0 || m.q != 0 || m.kp != 0 || m.kd != 0 || m.dq != 0 || m.tau != 0)
          why = at + "spare motor not off";
      } else if (m.q < soft_lower(j) - 1e-5 || m.q > soft_upper(j) + 1e-5) {
        why = at + "q " + std::to_string(m.q) + " outside the soft range";
      } else if (!(m.kp == 0.0f && m.kd == kDampingKd) &&  // damping: kd 8 on every joint, whatever its limit
                 (m.kp < 0 || m.kp > kp_limit(j) + 1e-4 || m.kd < 0 || m.kd > kd_limit(j) + 1e-4)) {
        why = at + "gains kp " + std::to_string(m.kp) + " kd " + std::to_string(m.kd) + " outside the limits";
      } else if (m.dq != 0 || m.tau != 0) {
        why = at + "dq or tau not zero";
      }
      if (j < g1::kNumJoints) {
        zero = zero && m.kp == 0.0f && m.kd == 0.0f;
        damping = damping && m.kp == 0.0f && m.kd == kDampingKd;
        hold = hold && m.kp == static_cast<float>(g1::kJoints[j].hold_kp) &&
               m.kd == static_cast<float>(g1::kJoints[j].hold_kd);
      }
    }
    const Kind k = zero ? Kind::kZeroTorque : damping ? Kind::kDamping : hold ? Kind::kHold : Kind::kOther;
    std::lock_guard lock(mutex_);
    ++received_;
    ++by_kind_[k];
    if (!why.empty()) {
      if (unsafe_ == 0) first_unsafe_ = why;
      ++unsafe_;
    }
    if (k == Kind::kOther && inspect_) inspect_(c);
    if (changes_.empty() || changes_.back().second != k) changes_.emplace_back(now, k);
  }
  long received() {
    std::lock_guard lock(mutex_);
    return received_;
  }
  long unsafe() {
    std::lock_guard lock(mutex_);
    return unsafe_;
  }
  long count(Kind k) {
    std::lock_guard lock(mutex_);
    return by_kind_[k];
  }
  std::string first_unsafe() {
    std::lock_guard lock(mutex_);
    return first_unsafe_;
  }
  Kind kind() {
    std::lock_guard lock(mutex_);
    return changes_.empty() ? Kind::kZeroTorque : changes_.back().second;
  }
  /// The kinds in force at or after `since`, in order.
  std::vector<Kind> kinds_since(Clock::time_point since) {
    std::lock_guard lock(mutex_);
    std::vector<Kind> out;
    for (std::size_t i = 0; i < changes_.size(); ++i) {
      const bool in_force = i + 1 == changes_.size() || changes_[i + 1].first > since;
      if (changes_[i].first > since || in_force) out.push_back(changes_[i].second);
    }
    return out;
  }
  /// Called under the audit's lock for every ACTIVE-looking command.
  void inspect_active(std::function<void(const LowCmd&)> f) {
    std::lock_guard lock(mutex_);
    inspect_ = std::move(f);
  }
  std::string history() {
    std::lock_guard lock(mutex_);
    std::string s;
    const auto t0 = changes_.empty() ? Clock::now() : changes_.front().first;
    for (const auto& [t, k] : changes_) {
      char line[80];
      std::snprintf(line, sizeof line, "  %.3f s: %s\n", std::chrono::duration<double>(t - t0).count(), name(k));
      s += line;
    }
    return s;
  }

 private:
  std::mutex mutex_;
  long received_ = 0, unsafe_ = 0;
  std::string first_unsafe_;
  std::map<Kind, long> by_kind_;
  std::vector<std::pair<Clock::time_point, Kind>> changes_;
  std::function<void(const LowCmd&)> inspect_;
};

/// The default pose with 1.25 x the hold gains (ACTIVE is visible on rt/lowcmd as "other").
inline msg::JointTargets default_targets() {
  msg::JointTargets t;
  for (std::size_t j = 0; j < g1::kNumJoints; ++j) {
    t.q[j] = static_cast<float>(g1::kJoints[j].default_rad);
    t.kp[j] = static_cast<float>(1.25 * g1::kJoints[j].hold_kp);
    t.kd[j] = static_cast<float>(g1::kJoints[j].hold_kd);
  }
  return t;
}

/// JointTargets at 50 Hz on a thread while `on`, from `make` (default: default_targets()).
class TargetStream {
 public:
  explicit TargetStream(st::Publisher<msg::JointTargets>& pub) : pub_(pub), thread_([this] { loop(); }) {}
  ~TargetStream() {
    quit_ = true;
    thread_.join();
  }
  TargetStream(const TargetStream&) = delete;
  TargetStream& operator=(const TargetStream&) = delete;
  std::atomic<bool> on{false};
  std::atomic<long> sent{0};
  void set(const msg::JointTargets& t) {
    std::lock_guard lock(mutex_);
    targets_ = t;
  }

 private:
  void loop() {
    auto next = Clock::now();
    std::uint64_t seq = 0;
    while (!quit_) {
      if (on) {
        msg::JointTargets t;
        {
          std::lock_guard lock(mutex_);
          t = targets_;
        }
        t.seq = ++seq;
        pub_.publish(t);
        ++sent;
      }
      next += 20ms;
      std::this_thread::sleep_until(next);
    }
  }
  st::Publisher<msg::JointTargets>& pub_;
  std::mutex mutex_;
  msg::JointTargets targets_ = default_targets();
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

/// The bridge's "X -> DAMPING (cause)" lines in its output, as causes in order.
inline std::vector<std::string> damping_causes(const std::string& robot_output) {
  std::vector<std::string> out;
  static const std::regex line(R"(-> DAMPING \(([^)]*)\))");
  for (auto it = std::sregex_iterator(robot_output.begin(), robot_output.end(), line); it != std::sregex_iterator();
       ++it) {
    out.push_back((*it)[1]);
  }
  return out;
}

/// The number after the last `key` in `text` (-1 if absent).
inline long number_after(const std::string& text, const std::string& key) {
  const auto at = text.rfind(key);
  return at == std::string::npos ? -1 : std::atol(text.c_str() + at + key.size());
}

inline bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  return st::detail::wait_until(done, timeout);
}

}  // namespace scenebot::faults_test
