#pragma once
// One skeleton for every service binary (scenebot-odometry, -fusion, -reference, -policy, -robot,
// -sim, -worker): the transport flags and their precedence (config::service_transport_choice), the
// participant, the heartbeat's lifecycle, SIGINT/SIGTERM, and one way to fail.
//
//   int main(int argc, char** argv) {
//     CLI::App app{"scenebot-x: ..."};
//     transport::ServiceFlags flags;
//     transport::add_service_flags(app, flags, "YAML file with a `transport:` section");
//     return transport::run_service(app, argc, argv, "x", [&] {
//       transport::Service service("x", flags);   // configuring: the transport line, the participant
//       ...                                        // publishers, subscribers
//       while (!transport::Service::stop_requested()) service.beat(waiting ? kInactive : kActive, detail);
//       return 0;                                  // the destructor beats 'finalized'
//     });
//   }
//
// Lifecycle on rt/scenebot/health (Health_.state, transport::Lifecycle): configuring (unconfigured)
// from the start, waiting (inactive) while an input is missing, active, error, then finalized when
// the service object goes (after its "stopping" beat). Exit codes: 0 after a stop, CLI11's own for
// a refused flag, 2 for an error (a bad config or file, a failed transport), with
// "scenebot-NAME: error: WHAT" on stderr.

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "scenebot/core/config.hpp"
#include "scenebot/transport/heartbeat.hpp"
#include "scenebot/transport/transport.hpp"

namespace scenebot::transport {

/// The flags every service takes.
struct ServiceFlags {
  std::string config;  ///< YAML file (its `transport:` section, and the service's own sections)
  std::string dds;     ///< --dds, empty: SCENEBOT_DDS or the file or the default
  int domain = -1;     ///< --domain, -1: SCENEBOT_DOMAIN or the file or the default
};

/// Adds --config (an existing file; `config_help` says which sections it may hold; empty: no
/// --config, the caller fills flags.config, e.g. from a positional argument), --dds and --domain.
void add_service_flags(CLI::App& app, ServiceFlags& flags, const std::string& config_help);

/// A running service's frame: its transport (printed as its first line, before anything else can
/// fail), its participant and its heartbeat.
class Service final {
 public:
  /// Work that must not fail with a participant up (the policy service's file: a bad one commands
  /// nothing); runs after the transport line, before the participant exists.
  using BeforeParticipant = std::function<void()>;

  /// Resolves the transport ("scenebot-NAME: transport ..." on stdout), runs `before`, creates the
  /// participant and beats 'configuring'. `name` is its health name and its security identity.
  Service(std::string name, const ServiceFlags& flags, const BeforeParticipant& before = {},
          std::chrono::milliseconds beat_period = std::chrono::milliseconds(500));
  /// As above with a transport chosen elsewhere (a rollout worker's comes from its training config).
  Service(std::string name, config::TransportChoice choice, const BeforeParticipant& before = {},
          std::chrono::milliseconds beat_period = std::chrono::milliseconds(500));
  ~Service();  ///< beats 'stopping', then 'finalized'
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  const std::string& name() const { return name_; }
  const config::TransportChoice& choice() const { return choice_; }
  const TransportConfig& transport() const { return choice_.config; }
  Participant& participant() { return *participant_; }
  /// A heartbeat at the period or at once on a change of state.
  void beat(Lifecycle state, const std::string& detail) { heartbeat_->update(state, detail); }
  /// A heartbeat now, whatever the period (an operator's command acknowledged).
  void beat_now(Lifecycle state, const std::string& detail) { heartbeat_->publish_now(state, detail); }
  /// Sets the last beat's detail ('stopped' by default: a service's final counts).
  void set_final_detail(std::string detail) { final_detail_ = std::move(detail); }

  /// SIGINT or SIGTERM arrived (run_service installs the handlers).
  static bool stop_requested();

 private:
  std::string name_;
  config::TransportChoice choice_;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<Heartbeat> heartbeat_;
  std::string final_detail_ = "stopped";
};

/// main()'s frame: parses argv into `app` (CLI11 prints --help and refuses bad flags itself),
/// installs the SIGINT/SIGTERM handlers, runs `body` and returns its exit code; an exception becomes
/// "scenebot-NAME: error: WHAT" on stderr and exit code 2.
int run_service(CLI::App& app, int argc, char** argv, const std::string& name, const std::function<int()>& body);

}  // namespace scenebot::transport
