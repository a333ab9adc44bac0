// scenebot-launch FILE: starts the services a launch file names (deploy/launch/*.yaml), each as its
// own process with its output in LOG_DIR/NAME.log, restarts one that crashes (exit code != 0 or a
// signal; with a backoff, at most `max_restarts` times), prints a live status line from the
// services' heartbeats (rt/scenebot/health), and on SIGINT/SIGTERM stops them all (SIGTERM, then
// SIGKILL after 3 s).
//
//   name: sim
//   log_dir: /tmp/scenebot-sim            # optional
//   transport: {domain_id: 0}              # given to every service as SCENEBOT_DOMAIN / SCENEBOT_DDS
//   services:
//     - name: sim
//       command: [scenebot-sim, --no-lidar]  # a bare name is looked up beside scenebot-launch, then on PATH
//       restart: true                       # default true
//       max_restarts: 5                     # default 5
//       env: {OMP_NUM_THREADS: "1"}
//
// Words may use ${LAUNCH_DIR} (the launch file's folder) and ${VAR} for any environment variable;
// an unset variable is an error naming the file and line.
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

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

#include "scenebot/core/config.hpp"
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

struct ServiceSpec {
  std::string name;
  std::vector<std::string> command;
  std::map<std::string, std::string> env;
  bool restart = true;
  int max_restarts = 5;
};

struct LaunchFile {
  std::string name, log_dir;
  st::TransportConfig transport;
  std::vector<ServiceSpec> services;
};

std::string where(const std::string& path, const YAML::Node& n) {
  return n.Mark().line >= 0 ? path + ":" + std::to_string(n.Mark().line + 1) : path;
}

std::string expand(const std::string& word, const fs::path& launch_dir, const std::string& where_text) {
  std::string out;
  for (std::size_t i = 0; i < word.size();) {
    if (word.compare(i, 2, "${") != 0) {
      out += word[i++];
      continue;
    }
    const std::size_t end = word.find('}', i);
    if (end == std::string::npos) throw ConfigError(where_text + ": unterminated ${ in '" + word + "'");
    const std::string name = word.substr(i + 2, end - i - 2);
    if (name == "LAUNCH_DIR") {
      out += launch_dir.string();
    } else if (const char* v = std::getenv(name.c_str())) {
      out += v;
    } else {
      throw ConfigError(where_text + ": ${" + name + "} is not set in the environment");
    }
    i = end + 1;
  }
  return out;
}

LaunchFile load(const std::string& path) {
  const fs::path launch_dir = fs::absolute(path).parent_path();
  const YAML::Node root = scenebot::config::load_yaml_file(path);
  if (!root.IsMap()) throw ConfigError(path + ": expected a mapping with 'services'");
  LaunchFile f;
  f.name = fs::path(path).stem().string();
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "name" && key != "log_dir" && key != "transport" && key != "services") {
      throw ConfigError(where(path, kv.first) + ": unknown field '" + key + "'");
    }
  }
  try {
    if (root["name"]) f.name = root["name"].as<std::string>();
    if (root["log_dir"]) f.log_dir = root["log_dir"].as<std::string>();
  } catch (const YAML::Exception&) {
    throw ConfigError(path + ": fields 'name' and 'log_dir' are strings");
  }
  f.transport = scenebot::config::transport_from_yaml(root["transport"], path, st::TransportConfig::from_environment());
  const YAML::Node services = root["services"];
  if (!services || !services.IsSequence() || services.size() == 0) throw ConfigError(where(path, root) + ": field 'services': expected a list");
  for (std::size_t i = 0; i < services.size(); ++i) {
    const YAML::Node s = services[i];
    const std::string field = "services[" + std::to_string(i) + "]";
    if (!s.IsMap()) throw ConfigError(where(path, s) + ": field '" + field + "': expected a mapping");
    ServiceSpec spec;
    for (const auto& kv : s) {
      const std::string key = kv.first.as<std::string>();
      const std::string f2 = field + "." + key;
      try {
        if (key == "name") {
          spec.name = kv.second.as<std::string>();
        } else if (key == "command") {
          if (!kv.second.IsSequence() || kv.second.size() == 0) throw ConfigError(where(path, kv.second) + ": field '" + f2 + "': expected a list of words");
          for (const auto& w : kv.second) spec.command.push_back(expand(w.as<std::string>(), launch_dir, where(path, w)));
        } else if (key == "restart") {
          spec.restart = kv.second.as<bool>();
        } else if (key == "max_restarts") {
          spec.max_restarts = kv.second.as<int>();
        } else if (key == "env") {
          for (const auto& e : kv.second) spec.env[e.first.as<std::string>()] = expand(e.second.as<std::string>(), launch_dir, where(path, e.second));
        } else {
          throw ConfigError(where(path, kv.first) + ": unknown field '" + f2 + "'");
        }
      } catch (const YAML::Exception&) {
        throw ConfigError(where(path, kv.second) + ": field '" + f2 + "': wrong type");
      }
    }
    if (spec.name.empty() || spec.command.empty()) throw ConfigError(where(path, s) + ": field '" + field + "': needs 'name' and 'command'");
    f.services.push_back(std::move(spec));
  }
  return f;
}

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

pid_t spawn(const ServiceSpec& s, const fs::path& self_dir, const fs::path& log, const st::TransportConfig& t) {
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(s.name + ": fork failed: " + std::strerror(errno));
  if (pid > 0) return pid;
  // child: own process group (a stop signal reaches its children too), output to the log
  ::setpgid(0, 0);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
  }
  ::setenv("SCENEBOT_DOMAIN", std::to_string(t.domain_id).c_str(), 1);
  ::setenv("SCENEBOT_DDS", std::string(st::to_string(t.vendor)).c_str(), 1);
  for (const auto& [k, v] : s.env) ::setenv(k.c_str(), v.c_str(), 1);
  std::vector<std::string> words = s.command;
  words[0] = resolve_program(words[0], self_dir);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  ::execvp(argv[0], argv.data());
  std::fprintf(stderr, "scenebot-launch: cannot run %s: %s\n", argv[0], std::strerror(errno));
  ::_exit(127);
}

std::string describe(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + ::strsignal(WTERMSIG(status));
  return "?";
}

int run(const std::string& file, const std::string& log_dir_arg, double seconds, fs::path self_dir) {
  const LaunchFile f = load(file);
  const fs::path log_dir = !log_dir_arg.empty() ? fs::path(log_dir_arg) : !f.log_dir.empty() ? fs::path(f.log_dir) : fs::temp_directory_path() / ("scenebot-" + f.name);
  fs::create_directories(log_dir);
  auto participant = st::Participant::create(f.transport);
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
          std::printf("%sscenebot-launch: %s (pid %d) ended: %s\n", tty ? "\n" : "", r.spec.name.c_str(), r.pid, describe(status).c_str());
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
          static const char* kStates[] = {"unconfigured", "inactive", "active", "error", "finalized"};
          state = it->second.state < 5 ? kStates[it->second.state] : "?";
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
    std::printf("scenebot-launch: %s: %s, %d restart(s)\n", r.spec.name.c_str(), describe(r.last_status).c_str(), r.restarts);
  }
  return crashed ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-launch: start, watch and restart SceneBot's services from a launch file"};
  std::string file, log_dir;
  double seconds = 0;
  app.add_option("file", file, "launch file (deploy/launch/*.yaml)")->required()->check(CLI::ExistingFile);
  app.add_option("--log-dir", log_dir, "folder for the services' output (default: the file's log_dir, else /tmp/scenebot-NAME)");
  app.add_option("--seconds", seconds, "stop after this long (0: until SIGINT/SIGTERM)")->check(CLI::Range(0.0, 1e7));
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  std::signal(SIGCHLD, SIG_DFL);
  try {
    return run(file, log_dir, seconds, fs::canonical("/proc/self/exe").parent_path());
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "scenebot-launch: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scenebot-launch: %s\n", e.what());
    return 1;
  }
}
