// scenebot-reference: streams a clip's reference file (scenebot reference-file / reconstruct write
// them: the kinematics need MuJoCo, which this service does not link) as ReferenceFrame_ at 50 Hz on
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
#include <sstream>
#include <stdexcept>
#include <thread>

#include "scenebot/motion/reference_file.hpp"
#include "scenebot/services/reference_streamer.hpp"
#include "scenebot/transport/service.hpp"
#include "scenebot/transport/topics.hpp"

namespace {

namespace fs = std::filesystem;
namespace st = scenebot::transport;
namespace msg = scenebot::msg;
namespace mo = scenebot::motion;
std::atomic<bool> g_start{false};
extern "C" void on_start(int) { g_start.store(true); }

struct Options {
  st::ServiceFlags service;
  std::string source, labels;
  double fps = 0, start_s = 0, end_s = 0, blend_s = 0.5;
  bool no_anchor = false;
  bool wait_start = false;
};

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

// The command that writes the reference file for these options.
std::string reference_file_command(const Options& o, const std::string& out) {
  std::ostringstream c;
  c << "scenebot reference-file " << o.source;
  if (o.fps > 0) c << " --fps " << o.fps;
  if (!o.labels.empty()) c << " --labels " << o.labels;
  if (o.start_s != 0) c << " --start-s " << o.start_s;
  if (o.end_s != 0) c << " --end-s " << o.end_s;
  c << " -o " << out;
  return c.str();
}

std::string describe(const mo::ReferenceSource& s) {
  std::ostringstream d;
  d << (s.motion.empty() ? "an unnamed motion" : s.motion) << " at " << s.fps << " fps, start_s " << s.start_s
    << ", end_s " << s.end_s << ", " << (s.labels.empty() ? "no labels" : "labels " + s.labels);
  return d.str();
}

// The frames to stream: the file itself when it is a reference file; for a motion, the reference
// file beside it, which must have been computed with the options given here (a stale or
// differently cut file would stream another clip without a word).
mo::ReferenceClip load_reference(const Options& o) {
  if (mo::is_reference_file(o.source)) {
    if (o.fps != 0 || o.start_s != 0 || o.end_s != 0 || !o.labels.empty()) {
      const mo::ReferenceClip clip = mo::read_reference_file(o.source);
      throw std::invalid_argument(
          o.source + " is a reference file: --fps, --start-s, --end-s and --labels were fixed when it was written (" +
          describe(clip.source) + ")");
    }
    return mo::read_reference_file(o.source);
  }
  const std::string path = mo::reference_file_beside(o.source);
  if (!fs::exists(path)) {
    throw std::runtime_error(o.source +
                             " is a motion, and this service computes no kinematics: write its reference file with `" +
                             reference_file_command(o, path) + "`, then stream either file");
  }
  mo::ReferenceClip clip = mo::read_reference_file(path);
  mo::ReferenceSource asked;
  asked.motion = fs::path(o.source).filename().string();
  asked.fps = o.fps > 0 ? o.fps : clip.source.fps;  // no --fps: the rate the file was computed at
  asked.start_s = o.start_s;
  asked.end_s = o.end_s;
  asked.labels = o.labels.empty() ? "" : fs::path(o.labels).filename().string();
  if (!(asked == clip.source)) {
    throw std::runtime_error(path + " was computed from " + describe(clip.source) + ", not " + describe(asked) +
                             ": rewrite it with `" + reference_file_command(o, path) + "`");
  }
  return clip;
}

int run(const Options& o) {
  // the clip at 50 Hz, as the training environment builds its reference (computed offline)
  mo::ReferenceClip clip;
  st::Service service("reference", o.service, [&] { clip = load_reference(o); });
  std::vector<msg::ReferenceFrame>& frames = clip.frames;
  if (!o.no_anchor) scenebot::services::anchor_at_origin(frames);
  const std::size_t n = frames.size();
  const msg::ReferenceFrame first = frames.front();
  if (!o.wait_start) g_start.store(true);
  scenebot::services::ReferenceStreamer streamer(std::move(frames), clip.clip, o.blend_s);
  st::Participant& participant = service.participant();
  const st::TransportConfig& transport = service.transport();
  st::Publisher<msg::ReferenceFrame> out(participant, scenebot::topics::kReference, st::Qos::sensor());
  std::mutex mutex;
  long commands = 0, refused = 0;
  st::Subscriber<msg::ContactCommand> in(
      participant, scenebot::topics::kContactCommand, st::Qos::command(8), [&](const msg::ContactCommand& cmd) {
        std::lock_guard lock(mutex);
        if (streamer.command(cmd)) {
          ++commands;
        } else {
          ++refused;
          std::fprintf(stderr, "scenebot-reference: command from '%s' with unknown mode %d ignored\n",
                       cmd.source.c_str(), cmd.mode);
        }
      });
  std::printf("scenebot-reference: %s, %zu frames at 50 Hz (%.2f s), dds %s domain %d\n", clip.clip.c_str(), n,
              (n - 1) / 50.0, std::string(st::to_string(transport.vendor)).c_str(), transport.domain_id);
  std::fflush(stdout);
  auto tick = std::chrono::steady_clock::now();
  while (!st::Service::stop_requested()) {
    msg::ReferenceFrame f;
    std::string detail;
    if (!g_start.load()) {
      f = first;
      detail = "frame 0/" + std::to_string(n - 1) + ", waiting for SIGUSR1 to start";
    } else {
      std::lock_guard lock(mutex);
      f = streamer.next();
      detail = (streamer.external_frame() ? std::string("commanded frame")
                                          : "frame " + std::to_string(streamer.index()) + "/" + std::to_string(n - 1)) +
               (streamer.finished() && !streamer.external_frame() ? " (holding the last)" : "") +
               (streamer.overriding_labels() ? ", labels overridden" : "") + ", " + std::to_string(commands) +
               " command(s)";
    }
    f.stamp_ns = wall_ns();
    out.publish(f);
    service.beat(g_start.load() ? st::Lifecycle::kActive : st::Lifecycle::kInactive, detail);
    tick += std::chrono::milliseconds(20);
    std::this_thread::sleep_until(tick);
  }
  std::printf("scenebot-reference: %ld command(s), %ld refused\n", commands, refused);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "scenebot-reference: streams a clip's reference file as 50 Hz reference frames, steerable by contact commands"};
  Options o;
  app.add_option("reference", o.source,
                 "reference file (scenebot reference-file, reconstruct), or a motion with its reference file beside it "
                 "(MOTION's stem + .reference.csv)")
      ->required()
      ->check(CLI::ExistingFile);
  // with a motion these say how its reference file must have been computed (checked, not applied)
  app.add_option("--labels", o.labels, "a motion's contact-label track (labels.csv); default all zeros")
      ->check(CLI::ExistingFile);
  app.add_option("--fps", o.fps, "frame rate the motion was read at (CSV: 30)");
  app.add_option("--start-s", o.start_s, "first second of the motion's clip");
  app.add_option("--end-s", o.end_s, "last second of the motion's clip (0: to the end)");
  app.add_option("--blend-s", o.blend_s, "blend time when the source switches")->check(CLI::Range(0.02, 5.0));
  app.add_flag("--wait-start", o.wait_start,
               "stream the first frame until SIGUSR1, then play (e.g. once the robot is active)");
  app.add_flag("--no-anchor", o.no_anchor,
               "keep the clip's own x, y and heading (default: start at the world origin facing +x)");
  st::add_service_flags(app, o.service, "YAML file with a `transport:` section");
  return st::run_service(app, argc, argv, "reference", [&] {
    std::signal(SIGUSR1, on_start);
    return run(o);
  });
}
