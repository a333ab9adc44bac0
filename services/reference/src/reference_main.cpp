// scenebot-reference: streams a clip (motion and label track) as ReferenceFrame_ at 50 Hz on
// rt/scenebot/reference and takes ContactCommand_ from a teleop or planner on
// rt/scenebot/contact_command (override the labels, release, or whole frames), blending every
// switch. Holds the last frame at the clip's end.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "scenebot/core/config.hpp"
#include "scenebot/rl/rollout.hpp"
#include "scenebot/retarget/motion_io.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/services/reference_streamer.hpp"
#include "scenebot/sim/motion_kinematics.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/transport/heartbeat.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace {

namespace st = scenebot::transport;
namespace msg = scenebot::msg;
std::atomic<bool> g_stop{false};
std::atomic<bool> g_start{false};
extern "C" void on_stop(int) { g_stop.store(true); }
extern "C" void on_start(int) { g_start.store(true); }

struct Options {
  std::string motion, labels, format, config, dds;
  double fps = 0, start_s = 0, end_s = 0, blend_s = 0.5;
  int domain = -1;
  bool no_anchor = false;
  bool wait_start = false;
};

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

int run(const Options& o) {
  // the clip, at 50 Hz, as the training environment builds its reference
  scenebot::rl::TrainConfig c;
  c.source = o.motion;
  scenebot::rl::ClipConfig clip_config;
  clip_config.name = std::filesystem::path(o.motion).stem().string();
  clip_config.motion = o.motion;
  clip_config.labels = o.labels;
  clip_config.fps = o.fps;
  clip_config.start_s = o.start_s;
  clip_config.end_s = o.end_s;
  c.motions.push_back(clip_config);
  const scenebot::rl::Clip clip = scenebot::rl::load_clips(c).front();
  const auto model = scenebot::sim::load_model(scenebot::robot::g1::asset_path("g1.xml"));
  std::vector<msg::ReferenceFrame> frames =
      scenebot::sim::reference_frames(clip.motion, scenebot::sim::forward_kinematics(model.get(), clip.motion), clip.labels);
  if (!o.no_anchor) scenebot::services::anchor_at_origin(frames);
  const std::size_t n = frames.size();
  const msg::ReferenceFrame first = frames.front();
  if (!o.wait_start) g_start.store(true);
  scenebot::services::ReferenceStreamer streamer(std::move(frames), clip.name, o.blend_s);

  const scenebot::config::TransportChoice choice = scenebot::config::service_transport_choice(o.config, o.dds, o.domain, "reference");
  const st::TransportConfig& transport = choice.config;
  std::printf("scenebot-reference: transport %s\n", choice.summary().c_str());  // before anything else can fail
  std::fflush(stdout);
  auto participant = st::Participant::create(transport);
  st::Heartbeat heartbeat(*participant, "reference");
  st::Publisher<msg::ReferenceFrame> out(*participant, scenebot::topics::kReference, st::Qos::sensor());
  std::mutex mutex;
  long commands = 0, refused = 0;
  st::Subscriber<msg::ContactCommand> in(*participant, scenebot::topics::kContactCommand, st::Qos::command(8),
                                         [&](const msg::ContactCommand& cmd) {
                                           std::lock_guard lock(mutex);
                                           if (streamer.command(cmd)) {
                                             ++commands;
                                           } else {
                                             ++refused;
                                             std::fprintf(stderr, "scenebot-reference: command from '%s' with unknown mode %d ignored\n",
                                                          cmd.source.c_str(), cmd.mode);
                                           }
                                         });
  std::printf("scenebot-reference: %s, %zu frames at 50 Hz (%.2f s), dds %s domain %d\n", clip.name.c_str(), n, (n - 1) / 50.0,
              std::string(st::to_string(transport.vendor)).c_str(), transport.domain_id);
  std::fflush(stdout);
  auto tick = std::chrono::steady_clock::now();
  while (!g_stop.load()) {
    msg::ReferenceFrame f;
    std::string detail;
    if (!g_start.load()) {
      f = first;
      detail = "frame 0/" + std::to_string(n - 1) + ", waiting for SIGUSR1 to start";
    } else {
      std::lock_guard lock(mutex);
      f = streamer.next();
      detail = (streamer.external_frame() ? std::string("commanded frame") : "frame " + std::to_string(streamer.index()) + "/" + std::to_string(n - 1)) +
               (streamer.finished() && !streamer.external_frame() ? " (holding the last)" : "") +
               (streamer.overriding_labels() ? ", labels overridden" : "") + ", " + std::to_string(commands) + " command(s)";
    }
    f.stamp_ns = wall_ns();
    out.publish(f);
    heartbeat.update(st::Lifecycle::kActive, detail);
    tick += std::chrono::milliseconds(20);
    std::this_thread::sleep_until(tick);
  }
  heartbeat.finish();
  std::printf("scenebot-reference: %ld command(s), %ld refused\n", commands, refused);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-reference: streams a clip as 50 Hz reference frames, steerable by contact commands"};
  Options o;
  app.add_option("motion", o.motion, "motion file (G1 CSV/npz, or a human clip: retargeted at load)")->required()->check(CLI::ExistingFile);
  app.add_option("--labels", o.labels, "contact-label track (labels.csv of scenebot reconstruct); default all zeros")->check(CLI::ExistingFile);
  app.add_option("--fps", o.fps, "frame rate of a CSV motion (default 30)");
  app.add_option("--start-s", o.start_s, "first second of the clip");
  app.add_option("--end-s", o.end_s, "last second of the clip (0: to the end)");
  app.add_option("--blend-s", o.blend_s, "blend time when the source switches")->check(CLI::Range(0.02, 5.0));
  app.add_flag("--wait-start", o.wait_start, "stream the first frame until SIGUSR1, then play (e.g. once the robot is active)");
  app.add_flag("--no-anchor", o.no_anchor, "keep the clip's own x, y and heading (default: start at the world origin facing +x)");
  app.add_option("--config", o.config, "YAML file with a `transport:` section");
  app.add_option("--dds", o.dds, "DDS vendor (env SCENEBOT_DDS)")->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--domain", o.domain, "DDS domain id (env SCENEBOT_DOMAIN)");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  std::signal(SIGUSR1, on_start);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scenebot-reference: %s\n", e.what());
    return 2;
  }
}
