#include "scenebot/transport/service.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>

namespace scenebot::transport {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");
extern "C" void on_stop(int) { g_stop.store(true); }

}  // namespace

void add_service_flags(CLI::App& app, ServiceFlags& flags, const std::string& config_help) {
  if (!config_help.empty()) {
    app.add_option("--config", flags.config, config_help + " (--dds/--domain override its transport)")
        ->check(CLI::ExistingFile);
  }
  app.add_option("--dds", flags.dds, "DDS vendor (env SCENEBOT_DDS; default cyclonedds)")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--domain", flags.domain, "DDS domain id (env SCENEBOT_DOMAIN; default 0)")->check(CLI::Range(0, 232));
}

Service::Service(std::string name, const ServiceFlags& flags, const BeforeParticipant& before,
                 std::chrono::milliseconds beat_period)
    : Service(name, config::service_transport_choice(flags.config, flags.dds, flags.domain, name), before,
              beat_period) {}

Service::Service(std::string name, config::TransportChoice choice, const BeforeParticipant& before,
                 std::chrono::milliseconds beat_period)
    : name_(std::move(name)), choice_(std::move(choice)) {
  // before anything else can fail
  std::printf("scenebot-%s: transport %s\n", name_.c_str(), choice_.summary().c_str());
  std::fflush(stdout);
  if (before) before();
  participant_ = Participant::create(choice_.config);
  heartbeat_ = std::make_unique<Heartbeat>(*participant_, name_, beat_period);
  heartbeat_->publish_now(Lifecycle::kUnconfigured, "configuring");
}

Service::~Service() {
  heartbeat_->publish_now(Lifecycle::kInactive, "stopping");
  heartbeat_->finish(final_detail_);
}

bool Service::stop_requested() { return g_stop.load(); }

int run_service(CLI::App& app, int argc, char** argv, const std::string& name, const std::function<int()>& body) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scenebot-%s: error: %s\n", name.c_str(), e.what());
    return 2;
  }
}

}  // namespace scenebot::transport
