// scenebot-policy: the exported policy (Eigen, no libtorch) at 50 Hz on the robot's wire. Each
// joint-state sample from the bridge (200-500 Hz) that comes 20 ms or more after the last step
// triggers one: the newest root state (fusion) and reference frame (the reference streamer), the
// observation from the simulator's own table and code, the actor, joint targets out. Input-to-
// publish latency is measured per step (receive callback entry to publish return) and reported in
// the heartbeat and at exit. It refuses to start on a policy of another observation layout, and
// publishes nothing while the root state or the reference is missing or older than 100 ms.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include "scenebot/core/latency_histogram.hpp"
#include "scenebot/core/rate_grid.hpp"
#include "scenebot/services/policy_runner.hpp"
#include "scenebot/transport/service.hpp"
#include "scenebot/transport/topics.hpp"

namespace {

namespace st = scenebot::transport;
namespace msg = scenebot::msg;
using Clock = std::chrono::steady_clock;

struct Options {
  st::ServiceFlags service;
  std::string policy;
  double rate_hz = 50.0;
  double stale_ms = 100.0;
};

struct Latest {
  std::mutex mutex;
  std::optional<msg::RootState> root;
  Clock::time_point root_at{};
  std::optional<msg::ReferenceFrame> reference;
  Clock::time_point reference_at{};
};

int run(const Options& o) {
  // the policy is loaded before any participant exists: a bad file commands no motion (nothing is published)
  std::optional<scenebot::services::PolicyRunner> loaded;
  st::Service service("policy", o.service, [&] { loaded.emplace(scenebot::control::Policy::load(o.policy)); });
  scenebot::services::PolicyRunner& runner = *loaded;
  st::Participant& participant = service.participant();
  const st::TransportConfig& transport = service.transport();
  st::Publisher<msg::JointTargets> targets(participant, scenebot::topics::kJointTargets, st::Qos::sensor());
  Latest latest;
  st::Subscriber<msg::RootState> root(participant, scenebot::topics::kRootState, st::Qos::sensor(),
                                      [&](const msg::RootState& r) {
                                        std::lock_guard lock(latest.mutex);
                                        latest.root = r;
                                        latest.root_at = Clock::now();
                                      });
  st::Subscriber<msg::ReferenceFrame> reference(participant, scenebot::topics::kReference, st::Qos::sensor(),
                                                [&](const msg::ReferenceFrame& r) {
                                                  std::lock_guard lock(latest.mutex);
                                                  latest.reference = r;
                                                  latest.reference_at = Clock::now();
                                                });
  scenebot::core::RateGrid<Clock> grid(
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz)));
  const auto stale = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.stale_ms / 1000));
  std::mutex step_mutex;
  // fixed-size histograms (the service runs for days): all steps; this second's; the last whole
  // second's, which the heartbeat shows
  scenebot::core::LatencyHistogram latency_us, recent_us, last_second_us;
  int heartbeats_since_clear = 0;
  std::atomic<long> steps{0}, skipped{0};
  std::string waiting = "waiting for root state and reference";
  msg::JointTargets out;
  st::Subscriber<msg::JointState> joints(
      participant, scenebot::topics::kJointState, st::Qos::sensor(), [&](const msg::JointState& js) {
        const auto t_in = Clock::now();
        std::lock_guard step_lock(step_mutex);
        if (!grid.due(t_in)) return;
        msg::RootState r;
        msg::ReferenceFrame ref;
        {
          std::lock_guard lock(latest.mutex);
          if (!latest.root || !latest.reference || t_in - latest.root_at > stale ||
              t_in - latest.reference_at > stale) {
            waiting = !latest.root || t_in - latest.root_at > stale ? "no fresh root state" : "no fresh reference";
            ++skipped;
            return;
          }
          r = *latest.root;
          ref = *latest.reference;
        }
        grid.stepped(t_in);
        out.stamp_ns = js.stamp_ns;  // the state it answers
        out.seq = static_cast<std::uint64_t>(steps.load() + 1);
        if (!runner.step(scenebot::services::robot_state(js, r), ref, out)) {
          waiting = "non-finite observation or action: nothing sent";
          ++skipped;
          return;
        }
        targets.publish(out);
        const double us = std::chrono::duration<double, std::micro>(Clock::now() - t_in).count();
        latency_us.add(us);
        recent_us.add(us);
        ++steps;
        waiting.clear();
      });
  std::printf("scenebot-policy: %s (%d inputs, layout v%d), dds %s domain %d, %.0f Hz\n", o.policy.c_str(),
              runner.policy().obs_dim(), runner.policy().layout().version(),
              std::string(st::to_string(transport.vendor)).c_str(), transport.domain_id, o.rate_hz);
  std::fflush(stdout);
  while (!st::Service::stop_requested()) {
    std::string detail;
    double p99 = 0;
    {
      std::lock_guard lock(step_mutex);
      if (++heartbeats_since_clear == 20) {  // 20 x 50 ms
        last_second_us = recent_us;
        recent_us.clear();
        heartbeats_since_clear = 0;
      }
      p99 = last_second_us.percentile(0.99);
      detail = waiting.empty() ? "steps " + std::to_string(steps.load()) + ", input-to-publish p99 " +
                                     std::to_string(static_cast<int>(p99)) + " us"
                               : waiting;
    }
    service.beat(waiting.empty() ? st::Lifecycle::kActive : st::Lifecycle::kInactive, detail);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::lock_guard lock(step_mutex);
  std::printf("scenebot-policy: %ld steps, %ld skipped; input-to-publish p50 %.0f us, p99 %.0f us\n", steps.load(),
              skipped.load(), latency_us.percentile(0.5), latency_us.percentile(0.99));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-policy: the trained policy on the robot's wire (50 Hz joint targets)"};
  Options o;
  app.add_option("policy", o.policy, "policy file (.safetensors from scenebot train)")->required();
  st::add_service_flags(app, o.service, "YAML file with a `transport:` section");
  app.add_option("--rate", o.rate_hz, "control rate, Hz")->check(CLI::Range(1.0, 500.0));
  app.add_option("--stale-ms", o.stale_ms, "inputs older than this stop the targets")->check(CLI::Range(1.0, 10000.0));
  return st::run_service(app, argc, argv, "policy", [&] { return run(o); });
}
