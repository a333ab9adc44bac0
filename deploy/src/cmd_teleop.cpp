// `scenebot teleop`: the operator's keyboard on the wire. Contact labels go to the reference
// streamer as ContactCommand_ overrides; arm, active, disarm go to the robot bridge (rt/scenebot/arm)
// and the e-stop to rt/scenebot/estop. Keys are read one at a time (raw terminal when stdin is a
// terminal; piped input works the same, for scripts and tests):
//   1..9, 0  toggle contact label 0..9 (index 2*link + scene; links l wrist, r wrist, l foot,
//            r foot, pelvis; scenes terrain, object)     c  all labels off     r  release the override
//   a  arm (ramp to the default pose and hold)    g  go active    d  disarm
//   x  e-stop (damping now)    z  clear the e-stop (re-arm with a)    q  quit
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "commands.hpp"
#include "scenebot/core/config.hpp"
#include "scenebot/msg/scenebot.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace {

namespace st = scenebot::transport;
namespace msg = scenebot::msg;

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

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
  std::string source = "teleop";
};

const char* kLabelNames[10] = {"l wrist terrain", "l wrist object", "r wrist terrain", "r wrist object", "l foot terrain",
                               "l foot object",   "r foot terrain", "r foot object",   "pelvis terrain", "pelvis object"};

int run_teleop(const TeleopArgs& a) {
  const st::TransportConfig t = scenebot::config::service_transport("", a.dds, a.domain, "teleop");
  auto participant = st::Participant::create(t);
  st::Publisher<msg::ContactCommand> contacts(*participant, scenebot::topics::kContactCommand, st::Qos::command(8));
  st::Publisher<msg::EStop> arm(*participant, scenebot::topics::kArm, st::Qos::command(8));
  st::Publisher<msg::EStop> estop(*participant, scenebot::topics::kEStop, st::Qos::command(8));
  // the reference streamer and the bridge must hear the first key
  contacts.wait_for_subscribers(1, std::chrono::seconds(3));
  std::fprintf(stderr, "scenebot teleop (dds %s domain %d): 1-0 toggle labels, c clear, r release, a arm, g active, d disarm, x e-stop, z clear e-stop, q quit\n",
               std::string(st::to_string(t.vendor)).c_str(), t.domain_id);
  RawTerminal terminal;
  std::array<std::uint8_t, 10> labels{};
  int sent = 0;
  const auto operator_word = [&](st::Publisher<msg::EStop>& pub, bool engage, const char* reason) {
    msg::EStop e;
    e.stamp_ns = wall_ns();
    e.source = a.source;
    e.engage = engage;
    e.reason = reason;
    pub.publish(e);
    ++sent;
  };
  for (int ch; (ch = std::getchar()) != EOF && ch != 'q';) {
    msg::ContactCommand cmd;
    cmd.stamp_ns = wall_ns();
    cmd.source = a.source;
    if (ch >= '0' && ch <= '9') {
      const int i = ch == '0' ? 9 : ch - '1';
      labels[static_cast<std::size_t>(i)] ^= 1;
      cmd.mode = 0;
      cmd.contact_labels = labels;
      contacts.publish(cmd);
      ++sent;
      std::fprintf(stderr, "label %d (%s) %s\n", i, kLabelNames[i], labels[static_cast<std::size_t>(i)] ? "on" : "off");
    } else if (ch == 'c') {
      labels = {};
      cmd.mode = 0;
      cmd.contact_labels = labels;
      contacts.publish(cmd);
      ++sent;
      std::fprintf(stderr, "all labels off\n");
    } else if (ch == 'r') {
      cmd.mode = 1;
      contacts.publish(cmd);
      ++sent;
      std::fprintf(stderr, "labels released to the clip's\n");
    } else if (ch == 'a' || ch == 'g' || ch == 'd') {
      operator_word(arm, false, ch == 'a' ? "arm" : ch == 'g' ? "active" : "disarm");
      std::fprintf(stderr, "%s\n", ch == 'a' ? "arm" : ch == 'g' ? "active" : "disarm");
    } else if (ch == 'x' || ch == 'z') {
      operator_word(estop, ch == 'x', ch == 'x' ? "operator e-stop" : "operator cleared");
      std::fprintf(stderr, "%s\n", ch == 'x' ? "E-STOP" : "e-stop cleared (arm again with a)");
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // reliable samples on their way
  std::fprintf(stderr, "teleop: %d command(s) sent\n", sent);
  return 0;
}

}  // namespace

namespace scenebot::cli {

void add_teleop_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TeleopArgs>();
  CLI::App* cmd = app.add_subcommand("teleop", "Keyboard teleop: contact labels to the reference, arm/e-stop to the robot bridge");
  cmd->add_option("--dds", args->dds, "DDS vendor (env SCENEBOT_DDS)")->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  cmd->add_option("--domain", args->domain, "DDS domain id (env SCENEBOT_DOMAIN)");
  cmd->add_option("--source", args->source, "name in the commands' source field");
  cmd->callback([args, &exit_code] { exit_code = run_teleop(*args); });
}

}  // namespace scenebot::cli
