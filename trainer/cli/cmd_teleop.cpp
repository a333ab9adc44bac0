// `scenebot teleop`: the operator's keyboard on the wire. Contact labels go to the reference
// streamer as ContactCommand_ overrides; arm, active, disarm go to the robot bridge (rt/scenebot/arm)
// and the e-stop to rt/scenebot/estop. It shows the bridge live from its heartbeat (matched on this
// domain or not, its state, fault and e-stop latch), and an e-stop, e-stop clear or arm the bridge has
// not confirmed within 200 ms is re-sent and shown NOT CONFIRMED (scenebot/deploy/teleop.hpp).
// Keys are read one at a time (raw terminal when stdin is a terminal; piped input works the same, for
// scripts and tests: then it waits up to 3 s for a bridge before the first key):
//   1..9, 0  toggle contact label 0..9 (index 2*link + scene; links l wrist, r wrist, l foot,
//            r foot, pelvis; scenes terrain, object)     c  all labels off     r  release the override
//   a  arm (ramp to the default pose and hold)    g  go active    d  disarm
//   x  e-stop (damping now)    z  clear the e-stop (re-arm with a)    q  quit
// Exit code 0, or 3 when an e-stop, clear or arm ended without the bridge's confirmation.
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "commands.hpp"
#include "scenebot/core/config.hpp"
#include "scenebot/deploy/teleop.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct RawTerminal {
  RawTerminal() : active(::isatty(STDIN_FILENO) == 1) {
    if (!active) return;
    ::tcgetattr(STDIN_FILENO, &saved);
    termios raw = saved;
    raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
    ::tcsetattr(STDIN_FILENO, TCSANOW, &raw);
  }
  ~RawTerminal() {
    if (active) ::tcsetattr(STDIN_FILENO, TCSANOW, &saved);
  }
  bool active;
  termios saved{};
};

struct TeleopArgs {
  std::string dds;
  int domain = -1;
  std::string config;
  std::string source = "teleop";
};

void say(const std::string& line) { std::fprintf(stderr, "teleop: %s\n", line.c_str()); }

int run_teleop(const TeleopArgs& a) {
  const scenebot::config::TransportChoice t =
      scenebot::config::service_transport_choice(a.config, a.dds, a.domain, "teleop");
  std::fprintf(stderr, "scenebot teleop: transport %s\n", t.summary().c_str());
  scenebot::deploy::TeleopSession session(t, a.source, say);
  std::fprintf(stderr,
               "scenebot teleop (dds %s domain %d): 1-0 toggle labels, c clear, r release, a arm, g active, d disarm, "
               "x e-stop, z clear e-stop, q quit\n",
               std::string(scenebot::transport::to_string(t.config.vendor)).c_str(), t.config.domain_id);
  RawTerminal terminal;
  if (!terminal.active) {
    // a script's keys are read at once: give discovery its chance first (an e-stop is re-sent anyway)
    const auto deadline = Clock::now() + std::chrono::seconds(3);
    while (!session.bridge().matched && Clock::now() < deadline) {
      session.poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  for (bool running = true; running;) {
    session.poll();
    pollfd p{STDIN_FILENO, POLLIN, 0};
    if (::poll(&p, 1, 5) <= 0) continue;
    char ch = 0;
    const ssize_t n = ::read(STDIN_FILENO, &ch, 1);
    running = n == 1 && session.key(ch);
  }
  // what is still unconfirmed gets its re-sends for up to 1 s more
  const auto deadline = Clock::now() + std::chrono::seconds(1);
  while (session.tracker().any_pending() && Clock::now() < deadline) {
    session.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const bool pending = session.tracker().any_pending();
  const int unconfirmed = session.tracker().unconfirmed() + (pending ? 1 : 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // reliable samples on their way
  std::fprintf(stderr, "teleop: %d command(s) sent%s\n", session.sent(),
               unconfirmed > 0 ? ", NOT CONFIRMED by a robot bridge: an e-stop, clear or arm" : "");
  return unconfirmed > 0 ? 3 : 0;
}

}  // namespace

namespace scenebot::cli {

void add_teleop_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TeleopArgs>();
  CLI::App* cmd = app.add_subcommand(
      "teleop",
      "Keyboard teleop: contact labels to the reference, arm/e-stop to the robot bridge, the bridge's state live");
  cmd->add_option("--dds", args->dds, "DDS vendor (wins over env SCENEBOT_DDS and --config)")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  cmd->add_option("--domain", args->domain, "DDS domain id (wins over env SCENEBOT_DOMAIN and --config)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--config", args->config, "YAML file with a `transport:` section")->check(CLI::ExistingFile);
  cmd->add_option("--source", args->source, "name in the commands' source field (each command adds #N)");
  cmd->callback([args, &exit_code] { exit_code = run_teleop(*args); });
}

}  // namespace scenebot::cli
