// scenebot-launch FILE: starts the services a launch file names (deploy/launch/*.yaml, format in
// deploy/include/scenebot/deploy/launch_file.hpp), each as its own process with its output in
// LOG_DIR/NAME.log, restarts one that crashes (exit code != 0 or a signal; with a backoff, at most
// `max_restarts` times), prints a live status line from the services' heartbeats
// (rt/scenebot/health), and on SIGINT/SIGTERM stops them all (SIGTERM, then SIGKILL after 3 s).
// Transport: --dds / --domain, then SCENEBOT_DDS / SCENEBOT_DOMAIN / SCENEBOT_SECURITY_DIR, then the
// file's `transport:`, then the defaults (config::choose_transport); the result goes to every service
// in its environment, which a service's own --dds / --domain in the file would override (warned).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "scenebot/core/child_process.hpp"
#include "scenebot/core/config.hpp"
#include "scenebot/deploy/launch_file.hpp"
#include "scenebot/transport/heartbeat.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace {

namespace fs = std::filesystem;
namespace st = scenebot::transport;
using Clock = std::chrono::steady_clock;
using scenebot::config::ConfigError;

std::atomic<bool> g_stop{false};
extern "C" void on_stop(int) { g_stop.store(true); }

using scenebot::deploy::LaunchFile;
using scenebot::deploy::ServiceSpec;

std::string resolve_program(const std::string& word, const fs::path& self_dir) {
  if (word.find('/') != std::string::npos) return word;
  const fs::path beside = self_dir / word;
  if (fs::exists(beside)) return beside.string();
  return word;  // execvp searches PATH
}

struct Running {
  ServiceSpec spec;
  pid_t pid = -1;
  int restarts = 0;
  int last_status = 0;
  Clock::time_point started{}, restart_at{};
  bool given_up = false;
};

// Starts the service as its own process group (a stop signal reaches its children too), its output
// appended to its log; a launcher that dies without stopping it (SIGKILL, a crash) stops it too: no
// unsupervised service. Its environment carries the launcher's transport.
pid_t spawn(const ServiceSpec& s, const fs::path& self_dir, const fs::path& log, const st::TransportConfig& t) {
  scenebot::core::ChildProcess child;
  child.command = s.command;
  child.command[0] = resolve_program(child.command[0], self_dir);
  child.output = log.string();
  child.own_process_group = true;
  child.stop_with_parent = true;
  child.env["SCENEBOT_DOMAIN"] = std::to_string(t.domain_id);
  child.env["SCENEBOT_DDS"] = std::string(st::to_string(t.vendor));
  // the network (a laptop on the robot's Ethernet: transport.interface, peers, multicast)
  child.env["SCENEBOT_INTERFACE"] = t.interface_address;
  std::string peers;
  for (const auto& p : t.peers) peers += (peers.empty() ? "" : ",") + p;
  child.env["SCENEBOT_PEERS"] = peers.empty() ? std::nullopt : std::optional(peers);
  child.env["SCENEBOT_MULTICAST"] = t.multicast ? "1" : "0";
  // DDS-Security (docs/SECURITY.md): one directory for all, each service its own identity in it (its
  // default, or the service's env), never a launcher-wide SCENEBOT_SECURITY_IDENTITY.
  child.env["SCENEBOT_SECURITY_IDENTITY"] = std::nullopt;
  if (!t.security.directory.empty()) child.env["SCENEBOT_SECURITY_DIR"] = t.security.directory;
  for (const auto& [k, v] : s.env) child.env[k] = v;
  return scenebot::core::start(child);
}

std::string describe(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + ::strsignal(WTERMSIG(status));
  return "?";
}

// A service whose command line or env in the file names its own transport leaves the launcher's.
void warn_own_transport(const ServiceSpec& s, const st::TransportConfig& t) {
  for (const auto& w : s.command) {
    if (w == "--domain" || w == "--dds" || w.rfind("--domain=", 0) == 0 || w.rfind("--dds=", 0) == 0) {
      std::printf(
          "scenebot-launch: warning: %s has its own %s in the launch file: it wins over the launcher's dds %s domain "
          "%d\n",
          s.name.c_str(), w.c_str(), std::string(st::to_string(t.vendor)).c_str(), t.domain_id);
    }
  }
  for (const char* v : {"SCENEBOT_DOMAIN", "SCENEBOT_DDS", "SCENEBOT_SECURITY_DIR"}) {
    if (s.env.count(v)) {
      std::printf("scenebot-launch: warning: %s sets %s=%s in the launch file: it wins over the launcher's\n",
                  s.name.c_str(), v, s.env.at(v).c_str());
    }
  }
}

int run(const std::string& file, const std::string& dds, int domain, const std::string& log_dir_arg, double seconds,
        fs::path self_dir) {
  const LaunchFile f = scenebot::deploy::load_launch_file(file, dds, domain);
  std::printf("scenebot-launch: transport %s\n", f.transport_summary.c_str());
  for (const auto& s : f.services) warn_own_transport(s, f.transport);
  std::fflush(stdout);
  const fs::path log_dir = !log_dir_arg.empty() ? fs::path(log_dir_arg)
                           : !f.log_dir.empty() ? fs::path(f.log_dir)
                                                : fs::temp_directory_path() / ("scenebot-" + f.name);
  fs::create_directories(log_dir);
  st::TransportConfig own = f.transport;  // the launcher's own participant: the "launch" identity
  if (own.security.enabled() && own.security.identity.empty()) own.security.identity = "launch";
  auto participant = st::Participant::create(own);
  std::mutex mutex;
  std::map<std::string, scenebot::msg::Health> health;
  st::Subscriber<scenebot::msg::Health> sub(*participant, scenebot::topics::kHealth, st::Qos::command(16),
                                            [&](const scenebot::msg::Health& h) {
                                              std::lock_guard lock(mutex);
                                              health[h.service] = h;
                                            });
  std::vector<Running> services;
  for (const auto& s : f.services) {
    Running r;
    r.spec = s;
    r.pid = spawn(s, self_dir, log_dir / (s.name + ".log"), f.transport);
    r.started = Clock::now();
    std::printf("scenebot-launch: started %s (pid %d): %s\n", s.name.c_str(), r.pid, s.command[0].c_str());
    services.push_back(std::move(r));
  }
  std::printf("scenebot-launch: %s, %zu service(s), dds %s domain %d, logs in %s\n", f.name.c_str(), services.size(),
              std::string(st::to_string(f.transport.vendor)).c_str(), f.transport.domain_id, log_dir.c_str());
  std::fflush(stdout);
  const bool tty = ::isatty(STDOUT_FILENO) == 1;
  const auto t0 = Clock::now();
  auto last_line = Clock::now();
  while (!g_stop.load() && (seconds <= 0 || Clock::now() - t0 < std::chrono::duration<double>(seconds))) {
    for (auto& r : services) {
      if (r.pid > 0) {
        int status = 0;
        if (::waitpid(r.pid, &status, WNOHANG) == r.pid) {
          r.last_status = status;
          const bool crashed = !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
          std::printf("%sscenebot-launch: %s (pid %d) ended: %s\n", tty ? "\n" : "", r.spec.name.c_str(), r.pid,
                      describe(status).c_str());
          r.pid = -1;
          if (crashed && r.spec.restart && r.restarts < r.spec.max_restarts) {
            // back off: 0.5 s, 1 s, 2 s, ... (a service that crashes at once does not spin)
            r.restart_at = Clock::now() + std::chrono::milliseconds(500 << std::min(r.restarts, 5));
          } else if (crashed) {
            r.given_up = true;
            std::printf("scenebot-launch: %s not restarted (%d restart(s) used)\n", r.spec.name.c_str(), r.restarts);
          }
          std::fflush(stdout);
        }
      } else if (!r.given_up && r.restart_at != Clock::time_point{} && Clock::now() >= r.restart_at) {
        r.pid = spawn(r.spec, self_dir, log_dir / (r.spec.name + ".log"), f.transport);
        ++r.restarts;
        r.restart_at = {};
        r.started = Clock::now();
        std::printf("scenebot-launch: restarted %s (pid %d, restart %d)\n", r.spec.name.c_str(), r.pid, r.restarts);
        std::fflush(stdout);
      }
    }
    if (Clock::now() - last_line > std::chrono::seconds(tty ? 0 : 5) + std::chrono::milliseconds(200)) {
      last_line = Clock::now();
      std::string line;
      std::lock_guard lock(mutex);
      for (const auto& r : services) {
        std::string state = r.pid > 0 ? "up" : r.given_up ? "FAILED" : "restarting";
        const auto it = health.find(r.spec.name);
        if (r.pid > 0 && it != health.end() && it->second.pid == static_cast<std::uint32_t>(r.pid)) {
          state = scenebot::transport::to_string(static_cast<scenebot::transport::Lifecycle>(it->second.state));
          if (!it->second.detail.empty()) state += " (" + it->second.detail.substr(0, 40) + ")";
        }
        line += (line.empty() ? "" : " | ") + r.spec.name + ": " + state;
      }
      std::printf(tty ? "\r%s\033[K" : "%s\n", line.c_str());
      std::fflush(stdout);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("%sscenebot-launch: stopping\n", tty ? "\n" : "");
  for (auto& r : services) {
    if (r.pid > 0) ::kill(-r.pid, SIGTERM);
  }
  const auto deadline = Clock::now() + std::chrono::seconds(3);
  int crashed = 0;
  for (auto& r : services) {
    while (r.pid > 0) {
      int status = 0;
      if (::waitpid(r.pid, &status, WNOHANG) == r.pid) {
        r.pid = -1;
        r.last_status = status;
      } else if (Clock::now() > deadline) {
        ::kill(-r.pid, SIGKILL);
        ::waitpid(r.pid, &status, 0);
        r.pid = -1;
        r.last_status = status;
        std::printf("scenebot-launch: %s killed after 3 s\n", r.spec.name.c_str());
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    crashed += r.given_up;
    std::printf("scenebot-launch: %s: %s, %d restart(s)\n", r.spec.name.c_str(), describe(r.last_status).c_str(),
                r.restarts);
  }
  return crashed ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-launch: start, watch and restart SceneBot's services from a launch file"};
  std::string file, log_dir, dds;
  int domain = -1;
  double seconds = 0;
  app.add_option("file", file, "launch file (deploy/launch/*.yaml)")->required()->check(CLI::ExistingFile);
  app.add_option("--log-dir", log_dir,
                 "folder for the services' output (default: the file's log_dir, else /tmp/scenebot-NAME)");
  app.add_option("--dds", dds, "DDS vendor of every service (wins over $SCENEBOT_DDS and the file's transport.vendor)")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--domain", domain,
                 "DDS domain of every service (wins over $SCENEBOT_DOMAIN and the file's transport.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--seconds", seconds, "stop after this long (0: until SIGINT/SIGTERM)")->check(CLI::Range(0.0, 1e7));
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  std::signal(SIGCHLD, SIG_DFL);
  try {
    return run(file, dds, domain, log_dir, seconds, fs::canonical("/proc/self/exe").parent_path());
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "scenebot-launch: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // a bad SCENEBOT_* variable
    std::fprintf(stderr, "scenebot-launch: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scenebot-launch: %s\n", e.what());
    return 1;
  }
}
