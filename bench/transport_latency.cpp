// scenebot-bench-transport: round-trip latency of a LowState_-sized sample through SceneBot's
// transport, for every vendor pair, beside Cyclone's own ddsperf measured in the same run.
//
//   ping side (this process)                      pong side (this binary, spawned with --pong)
//   Publisher<LowState>  "bench/ping"  ───────►  Subscriber<LowState> callback: publish it back
//   Subscriber<LowState> "bench/pong"  ◄───────  Publisher<LowState>
//
// One sample is outstanding at a time. The round trip is timed with steady_clock from just before
// publish() to the start of the ping side's receive callback (where ddsperf takes its timestamp
// too); the time until the waiting thread has woken up is reported separately ("wake p50").
// ddsperf prints half round trips; the table shows them doubled.
//
// Like-for-like baselines in the same run: for each same-vendor pair, right after it, the vendor's own
// ping-pong of the same LowState_ (scenebot-bench-bare-cyclonedds / -fastdds: idlc's C type with
// dds_write/dds_take in a listener, fastddsgen's class with a bare DataWriter/DataReader; no SceneBot
// code), same QoS, configuration, ping mode, counts and timing points; and one hop in one process,
// ours and bare (transport_local_hop.cpp: no socket, no thread hand-off, so what differs is our code).
// See bench/README.md.
#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "scenebot/msg/all_types.hpp"
#include "scenebot/transport/transport.hpp"
#include "report.hpp"
#include "transport_local_hop.hpp"

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using scenebot::transport::Participant;
using scenebot::transport::Publisher;
using scenebot::transport::Qos;
using scenebot::transport::Subscriber;
using scenebot::transport::Vendor;
using unitree_hg::msg::LowState;

constexpr const char* kPingTopic = "bench/ping";
constexpr const char* kPongTopic = "bench/pong";
constexpr const char* kReadyTopic = "bench/ready";

struct Options {
  // measurement
  int samples = 2000;
  int warmup = 200;
  double rate_hz = 0.0;  // 0: back to back (next ping as soon as the echo is in)
  int echo_timeout_ms = 100;
  double match_timeout_s = 10.0;
  double pair_seconds = 10.0;
  double max_seconds = 60.0;
  int max_consecutive_losses = 50;
  int domain_base = 150;
  std::string qos = "sensor";
  std::string ping_mode = "thread";
  bool listener_mode = false;  // ping_mode == "listener"
  std::vector<std::string> pairs;
  // ddsperf baseline
  bool no_ddsperf = false;
  // bare baselines (scenebot-bench-bare-<vendor>, beside this binary)
  bool no_bare = false;
  bool no_local = false;       // the in-process hop (transport_local_hop.cpp)
  int local_iterations = 20000;
  std::string bare_dir;  // empty: this binary's folder
  std::string ddsperf = "ddsperf";
  int ddsperf_seconds = 6;
  int ddsperf_size = 0;  // 0: the size of LowState's Cyclone C struct
  // output
  std::string json;
  // internal: the echo side
  bool pong = false;
  std::string vendor = "cyclonedds";
  int domain = 0;
  double lifetime_s = 30.0;
};

Qos bench_qos(const Options& o) { return o.qos == "command" ? Qos::command(1) : Qos::sensor(); }

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// --- child processes ----------------------------------------------------------------------------

// A spawned process that is always reaped: on destruction its stdin pipe is closed (the pong side
// exits on EOF), then it gets a grace period, SIGTERM, and finally SIGKILL.
class Child {
 public:
  Child() = default;
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() { stop(2000ms); }

  /// Spawns `argv` (searched in PATH when `search_path`). Returns an error text, empty on success.
  std::string spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env, bool search_path,
                    bool pipe_stdin, bool pipe_stdout, bool silence_stdout) {
    int in_pipe[2] = {-1, -1}, out_pipe[2] = {-1, -1};
    if (pipe_stdin && pipe2(in_pipe, O_CLOEXEC) != 0) return std::string("pipe: ") + std::strerror(errno);
    if (pipe_stdout && pipe2(out_pipe, O_CLOEXEC) != 0) {
      close_fd(in_pipe[0]);
      close_fd(in_pipe[1]);
      return std::string("pipe: ") + std::strerror(errno);
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (pipe_stdin) posix_spawn_file_actions_adddup2(&actions, in_pipe[0], STDIN_FILENO);
    if (pipe_stdout) {
      posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
    } else if (silence_stdout) {
      posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    }
    std::vector<char*> cargv, cenv;
    for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    for (const auto& e : env) cenv.push_back(const_cast<char*>(e.c_str()));
    cenv.push_back(nullptr);
    pid_t pid = -1;
    const int rc = search_path ? posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, cargv.data(), cenv.data())
                               : posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, cargv.data(), cenv.data());
    posix_spawn_file_actions_destroy(&actions);
    close_fd(in_pipe[0]);
    close_fd(out_pipe[1]);
    if (rc != 0) {
      close_fd(in_pipe[1]);
      close_fd(out_pipe[0]);
      return "cannot start '" + argv[0] + "': " + std::strerror(rc);
    }
    pid_ = pid;
    stdin_w_ = in_pipe[1];
    stdout_r_ = out_pipe[0];
    return {};
  }

  bool running() const { return pid_ > 0; }
  /// Non-blocking: true (and the exit status) once the child has ended.
  bool exited(int* status = nullptr) {
    if (pid_ <= 0) return true;
    int st = 0;
    const pid_t r = waitpid(pid_, &st, WNOHANG);
    if (r == pid_ || (r < 0 && errno == ECHILD)) {
      pid_ = -1;
      status_ = st;
      if (status) *status = st;
      return true;
    }
    return false;
  }
  int status() const { return status_; }
  bool wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!exited()) {
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }
  void close_stdin() { close_fd(stdin_w_); }

  /// Reads the child's stdout until EOF or `deadline`. False when the deadline came first.
  bool read_stdout(std::string& out, Clock::time_point deadline) {
    if (stdout_r_ < 0) return true;
    char buf[4096];
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return false;
      pollfd pfd{stdout_r_, POLLIN, 0};
      const int n = poll(&pfd, 1, static_cast<int>(std::min<long long>(left, 200)));
      if (n < 0 && errno != EINTR) return false;
      if (n <= 0) continue;
      const ssize_t got = read(stdout_r_, buf, sizeof buf);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        close_fd(stdout_r_);
        return true;
      }
      out.append(buf, static_cast<std::size_t>(got));
    }
  }

  /// Closes stdin, waits up to `grace`, then SIGTERM (1 s) and SIGKILL. Always reaps.
  void stop(std::chrono::milliseconds grace) {
    close_stdin();
    close_fd(stdout_r_);
    if (pid_ <= 0) return;
    if (wait_exit(grace)) return;
    kill(pid_, SIGTERM);
    if (wait_exit(1000ms)) return;
    kill(pid_, SIGKILL);
    int st = 0;
    waitpid(pid_, &st, 0);
    status_ = st;
    pid_ = -1;
  }

 private:
  static void close_fd(int& fd) {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  pid_t pid_ = -1;
  int stdin_w_ = -1;
  int stdout_r_ = -1;
  int status_ = 0;
};

/// This process's environment, less `name` (empty: all of it).
std::vector<std::string> environment_without(const std::string& name) {
  std::vector<std::string> env;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    if (!name.empty() && std::strncmp(*e, name.c_str(), name.size()) == 0 && (*e)[name.size()] == '=') continue;
    env.emplace_back(*e);
  }
  return env;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

// --- statistics -----------------------------------------------------------------------------------

struct Stats {
  std::size_t n = 0;
  double p50 = NAN, p90 = NAN, p99 = NAN, max = NAN, mean = NAN;
};

double percentile(const std::vector<double>& sorted, double p) {  // nearest rank
  if (sorted.empty()) return NAN;
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * double(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

Stats stats_of(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.p50 = percentile(v, 50);
  s.p90 = percentile(v, 90);
  s.p99 = percentile(v, 99);
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// --- the echo side (--pong) ---------------------------------------------------------------------------

std::unique_ptr<Participant> make_participant(Vendor vendor, int domain) {
  scenebot::transport::TransportConfig config;  // the project's loopback defaults
  config.vendor = vendor;
  config.domain_id = domain;
  return Participant::create(config);
}

int run_pong(const Options& o) {
  const auto lifetime_end = Clock::now() + std::chrono::milliseconds(static_cast<long long>(o.lifetime_s * 1000));
  auto participant = make_participant(scenebot::transport::parse_vendor(o.vendor), o.domain);
  Publisher<LowState> pub(*participant, kPongTopic, bench_qos(o));
  Subscriber<LowState> sub(*participant, kPingTopic, bench_qos(o), [&pub](const LowState& s) { pub.publish(s); });
  Publisher<scenebot::msg::Health> ready(*participant, kReadyTopic, Qos::latched());
  // "matched" is one-sided: announce once both of our endpoints see the ping side; it waits for that.
  const bool matched = scenebot::transport::detail::wait_until(
      [&] { return pub.matched() >= 1 && sub.matched() >= 1; },
      std::chrono::milliseconds(static_cast<long long>(o.match_timeout_s * 1000)));
  if (!matched) {
    std::cerr << "scenebot-bench-transport --pong: no ping side matched within " << o.match_timeout_s << " s\n";
    return 2;
  }
  scenebot::msg::Health h;
  h.service = "ready";
  ready.publish(h);
  // Echo (on the vendor's thread) until the ping side closes our stdin, or dies, or the lifetime ends.
  char buf[64];
  while (Clock::now() < lifetime_end) {
    pollfd pfd{STDIN_FILENO, POLLIN, 0};
    const int n = poll(&pfd, 1, 200);
    if (n < 0 && errno != EINTR) break;
    if (n > 0) {
      const ssize_t got = read(STDIN_FILENO, buf, sizeof buf);
      if (got == 0 || (got < 0 && errno != EINTR && errno != EAGAIN)) break;  // EOF: we are done
    }
  }
  return 0;
}

// --- the ping side ----------------------------------------------------------------------------------------

struct PairResult {
  Vendor ping{}, pong{};
  bool bare = false;  // the vendor's own API and generated type, no SceneBot code (ping == pong)
  int domain = 0;
  bool ok = false;
  std::string error;
  double setup_s = 0;
  int sent = 0;
  int lost = 0;
  int late = 0;  // echoes that arrived after their timeout (already counted lost)
  bool truncated = false;
  std::vector<double> rtt_us;       // publish -> ping side's receive callback
  std::vector<double> rtt_wake_us;  // publish -> waiting thread awake
  Stats rtt, wake;
  std::string name() const {
    return std::string(bare ? "bare " : "") + std::string(scenebot::transport::to_string(ping)) + "->" +
           std::string(scenebot::transport::to_string(pong));
  }
};

// Drives the ping side; the pong subscriber's callback calls on_echo().
//   thread mode:   this thread publishes each ping, then waits on a condition variable that the
//                  callback signals (what an application's control loop does).
//   listener mode: the callback publishes the next ping itself (ddsperf's default); this thread only
//                  steps in when an echo is lost or time is up.
class Pinger {
 public:
  Pinger(Publisher<LowState>& pub, const Options& o, PairResult& result)
      : pub_(pub), o_(o), r_(result), timeout_(std::chrono::milliseconds(o.echo_timeout_ms)),
        total_(static_cast<std::uint32_t>(o.warmup + o.samples)) {
    fill_sample(sample_, 1);
    sample_.tick = 0;
    r_.rtt_us.reserve(static_cast<std::size_t>(o.samples));
    r_.rtt_wake_us.reserve(static_cast<std::size_t>(o.samples));
  }

  void on_echo(const LowState& s) {
    const auto now = Clock::now();
    std::unique_lock lock(mutex_);
    if (done_ || !outstanding_ || s.tick != sample_.tick) {
      ++r_.late;
      return;
    }
    outstanding_ = false;
    echoed_at_ = now;
    consecutive_losses_ = 0;
    if (!o_.listener_mode) {
      lock.unlock();
      cv_.notify_one();
      return;
    }
    record_locked(now, std::nullopt);
    if (done_ || sample_.tick >= total_) {
      done_ = true;
      lock.unlock();
      cv_.notify_one();
      return;
    }
    send_locked();
  }

  /// Returns when every ping was sent and answered or lost; throws when the pong side went silent.
  void run() {
    const auto pair_deadline = Clock::now() + std::chrono::milliseconds(static_cast<long long>(o_.pair_seconds * 1000));
    try {
      o_.listener_mode ? run_listener(pair_deadline) : run_thread(pair_deadline);
      std::lock_guard lock(mutex_);
      done_ = true;
    } catch (...) {
      std::lock_guard lock(mutex_);
      done_ = true;  // the callback publishes no more
      throw;
    }
  }

 private:
  void run_thread(Clock::time_point pair_deadline) {
    const auto period = o_.rate_hz > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o_.rate_hz))
                                       : Clock::duration::zero();
    auto next_send = Clock::now();
    for (std::uint32_t i = 0; i < total_; ++i) {
      if (Clock::now() >= pair_deadline) {
        r_.truncated = true;
        break;
      }
      if (period > Clock::duration::zero()) {
        next_send += period;
        std::this_thread::sleep_until(next_send);
      }
      std::unique_lock lock(mutex_);
      send_locked();
      const bool got = cv_.wait_until(lock, sent_at_ + timeout_, [&] { return !outstanding_; });
      const auto woke = Clock::now();
      if (got) {
        record_locked(echoed_at_, woke);
      } else {
        lose_locked();
      }
    }
  }

  void run_listener(Clock::time_point pair_deadline) {
    std::unique_lock lock(mutex_);
    send_locked();
    while (!done_) {
      cv_.wait_until(lock, std::min(sent_at_ + timeout_, pair_deadline), [&] { return done_; });
      if (done_) break;
      const auto now = Clock::now();
      if (now >= pair_deadline) {
        r_.truncated = true;
        done_ = true;
      } else if (outstanding_ && now >= sent_at_ + timeout_) {
        lose_locked();
        if (sample_.tick >= total_) {
          done_ = true;
        } else {
          send_locked();
        }
      }
    }
  }

  bool measured_locked() const { return sample_.tick > static_cast<std::uint32_t>(o_.warmup); }

  void send_locked() {
    ++sample_.tick;
    outstanding_ = true;
    if (measured_locked()) ++r_.sent;
    sent_at_ = Clock::now();
    if (!pub_.publish(sample_)) sent_at_ -= timeout_;  // refused: counts as lost at once
  }

  void record_locked(Clock::time_point echoed, std::optional<Clock::time_point> woke) {
    if (!measured_locked()) return;
    r_.rtt_us.push_back(std::chrono::duration<double, std::micro>(echoed - sent_at_).count());
    if (woke) r_.rtt_wake_us.push_back(std::chrono::duration<double, std::micro>(*woke - sent_at_).count());
  }

  void lose_locked() {
    outstanding_ = false;
    if (!measured_locked()) return;
    ++r_.lost;
    if (++consecutive_losses_ >= o_.max_consecutive_losses) {
      throw std::runtime_error(std::to_string(consecutive_losses_) +
                               " echoes in a row lost: the pong side stopped answering");
    }
  }

  Publisher<LowState>& pub_;
  const Options& o_;
  PairResult& r_;
  const Clock::duration timeout_;
  const std::uint32_t total_;
  std::mutex mutex_;
  std::condition_variable cv_;
  LowState sample_{};  // its tick numbers the pings 1, 2, ...
  bool outstanding_ = false;
  bool done_ = false;
  int consecutive_losses_ = 0;
  Clock::time_point sent_at_{}, echoed_at_{};
};

PairResult run_pair(const Options& o, Vendor ping, Vendor pong, int domain) {
  PairResult r;
  r.ping = ping;
  r.pong = pong;
  r.domain = domain;
  const auto t0 = Clock::now();
  const double lifetime = o.match_timeout_s + o.pair_seconds + 10.0;
  Child child;
  std::vector<std::string> argv = {"/proc/self/exe", "--pong", "--vendor", std::string(scenebot::transport::to_string(pong)),
                                   "--domain", std::to_string(domain), "--qos", o.qos,
                                   "--match-timeout", std::to_string(o.match_timeout_s),
                                   "--lifetime", std::to_string(lifetime)};
  if (auto err = child.spawn(argv, environment_without({}), false, true, false, false); !err.empty()) {
    r.error = err;
    return r;
  }
  try {
    auto participant = make_participant(ping, domain);
    Publisher<LowState> pub(*participant, kPingTopic, bench_qos(o));
    Pinger pinger(pub, o, r);  // outlives the subscriber whose callback uses it
    Subscriber<LowState> sub(*participant, kPongTopic, bench_qos(o), [&pinger](const LowState& s) { pinger.on_echo(s); });
    Subscriber<scenebot::msg::Health> ready(*participant, kReadyTopic, Qos::latched());

    // Handshake: our endpoints matched, and the pong side says its endpoints matched.
    const auto match_deadline = t0 + std::chrono::milliseconds(static_cast<long long>(o.match_timeout_s * 1000));
    bool peer_ready = false;
    scenebot::msg::Health h;
    while (true) {
      if (!peer_ready) peer_ready = ready.take_latest(h);
      if (peer_ready && pub.matched() >= 1 && sub.matched() >= 1) break;
      int st = 0;
      if (child.exited(&st)) throw std::runtime_error("the pong process ended early (" + describe_status(st) + ")");
      if (Clock::now() >= match_deadline) {
        throw std::runtime_error("no match within " + std::to_string(o.match_timeout_s) + " s (pub " +
                                 std::to_string(pub.matched()) + ", sub " + std::to_string(sub.matched()) +
                                 ", peer ready " + (peer_ready ? "yes" : "no") + ")");
      }
      std::this_thread::sleep_for(2ms);
    }
    r.setup_s = seconds_since(t0);

    pinger.run();
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  r.ok = r.error.empty() && !r.rtt_us.empty();
  if (r.error.empty() && !r.ok) r.error = "no echo measured";
  child.stop(3000ms);
  r.rtt = stats_of(r.rtt_us);
  r.wake = stats_of(r.rtt_wake_us);
  return r;
}

std::string fmt(double v, int precision = 1);

// --- the bare baselines: the vendor's own ping-pong of the same LowState_ ---------------------------------

/// The folder of this executable, where the bare baselines are built.
std::string own_folder() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string path(buf, static_cast<std::size_t>(n));
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

std::string cyclone_xml_like_ours(int domain);

// scenebot-bench-bare-cyclonedds / -fastdds as ping and pong (bench/bare_pingpong_*.cpp): the same
// sample, QoS, ping mode, counts and timing points as run_pair, with the vendor's generated type and
// API alone. Cyclone reads the XML our backend builds from CYCLONEDDS_URI; the Fast DDS program sets
// in code what our Fast backend sets (see its header).
PairResult run_bare(const Options& o, Vendor vendor, int domain) {
  PairResult r;
  r.ping = r.pong = vendor;
  r.bare = true;
  r.domain = domain;
  const auto t0 = Clock::now();
  const std::string exe = (o.bare_dir.empty() ? own_folder() : o.bare_dir) + "/scenebot-bench-bare-" +
                          std::string(scenebot::transport::to_string(vendor));
  if (access(exe.c_str(), X_OK) != 0) {
    r.error = "cannot run " + exe + " (build the target of that name)";
    return r;
  }
  auto env = environment_without("CYCLONEDDS_URI");
  if (vendor == Vendor::kCycloneDds) env.push_back("CYCLONEDDS_URI=" + cyclone_xml_like_ours(domain));
  const double lifetime = o.match_timeout_s + o.pair_seconds + 10.0;
  const std::vector<std::string> common = {"--domain", std::to_string(domain), "--qos", o.qos,
                                           "--match-timeout", std::to_string(o.match_timeout_s),
                                           "--lifetime", std::to_string(lifetime)};
  auto pong_argv = std::vector<std::string>{exe, "pong"};
  pong_argv.insert(pong_argv.end(), common.begin(), common.end());
  auto ping_argv = std::vector<std::string>{exe, "ping", "--mode", o.ping_mode, "--samples", std::to_string(o.samples),
                                            "--warmup", std::to_string(o.warmup), "--rate", fmt(o.rate_hz, 3),
                                            "--echo-timeout-ms", std::to_string(o.echo_timeout_ms),
                                            "--max-consecutive-losses", std::to_string(o.max_consecutive_losses)};
  ping_argv.insert(ping_argv.end(), common.begin(), common.end());
  Child pong, ping;
  if (auto err = pong.spawn(pong_argv, env, false, true, false, true); !err.empty()) {
    r.error = err;
    return r;
  }
  if (auto err = ping.spawn(ping_argv, env, false, true, true, false); !err.empty()) {
    r.error = err;
    return r;
  }
  std::string out;
  const auto deadline = t0 + std::chrono::milliseconds(static_cast<long long>((o.match_timeout_s + o.pair_seconds + 2) * 1000));
  const bool eof = ping.read_stdout(out, deadline);
  ping.stop(eof ? 3000ms : 0ms);
  pong.stop(2000ms);
  if (!eof) r.error = "the bare ping did not finish in time (killed)";
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) {
    std::istringstream f(l);
    std::string key;
    f >> key;
    if (key == "lost") f >> r.lost;
    if (key == "late") f >> r.late;
    auto& v = key == "rtt_us" ? r.rtt_us : r.rtt_wake_us;
    if (key == "rtt_us" || key == "wake_us") {
      for (double x; f >> x;) v.push_back(x);
    }
  }
  r.sent = static_cast<int>(r.rtt_us.size()) + r.lost;
  int st = ping.status();
  if (r.error.empty() && !(WIFEXITED(st) && WEXITSTATUS(st) == 0)) r.error = "the bare ping ended with " + describe_status(st);
  r.ok = r.error.empty() && !r.rtt_us.empty();
  if (r.error.empty() && !r.ok) r.error = "no echo measured";
  r.setup_s = seconds_since(t0);
  r.rtt = stats_of(r.rtt_us);
  r.wake = stats_of(r.rtt_wake_us);
  return r;
}

// --- the ddsperf baseline -----------------------------------------------------------------------------

struct DdsperfResult {
  bool ran = false;  // false: skipped (--no-ddsperf)
  bool ok = false;
  std::string error;
  std::string command;
  int domain = 0;
  int size = 0;
  int intervals_total = 0;
  int intervals_used = 0;
  long long roundtrips = 0;
  // Round trip = 2 x ddsperf's figures, which are half round trips (see below).
  // p50/p90/p99: median of the per-second figures; max: the largest; mean: count-weighted.
  Stats rtt;
  Stats printed;  // ddsperf's own (half round trip) figures, aggregated the same way
};

// The configuration our Cyclone backend uses, for ddsperf.
std::string cyclone_xml_like_ours(int domain) {
  scenebot::transport::TransportConfig c;
  c.domain_id = domain;
  return scenebot::transport::cyclone_config_xml(c);
}

DdsperfResult run_ddsperf(const Options& o, int domain, int size) {
  DdsperfResult r;
  r.ran = true;
  r.domain = domain;
  r.size = size;
  auto env = environment_without("CYCLONEDDS_URI");
  env.push_back("CYCLONEDDS_URI=" + cyclone_xml_like_ours(domain));
  std::vector<std::string> common = {o.ddsperf, "-i", std::to_string(domain), "-T", "KS"};
  if (o.qos == "sensor") common.push_back("-u");  // best effort, like Qos::sensor()
  auto pong_argv = common;
  pong_argv.insert(pong_argv.end(), {"-D", std::to_string(o.ddsperf_seconds + 3), "pong"});
  auto ping_argv = common;
  ping_argv.insert(ping_argv.end(), {"-D", std::to_string(o.ddsperf_seconds), "ping"});
  if (o.rate_hz > 0) ping_argv.push_back(fmt(o.rate_hz, 0) + "Hz");  // the same pacing as ours
  ping_argv.insert(ping_argv.end(), {"size", std::to_string(size)});
  for (const auto& a : ping_argv) r.command += (r.command.empty() ? "" : " ") + a;

  Child pong, ping;
  if (auto err = pong.spawn(pong_argv, env, true, false, false, true); !err.empty()) {
    r.error = err;
    return r;
  }
  if (auto err = ping.spawn(ping_argv, env, true, false, true, false); !err.empty()) {
    r.error = err;
    return r;
  }
  std::string out;
  const bool eof = ping.read_stdout(out, Clock::now() + std::chrono::seconds(o.ddsperf_seconds + 5));
  ping.stop(eof ? 3000ms : 0ms);
  pong.stop(0ms);  // its -D outlasts the ping on purpose; SIGTERM ends it now
  if (!eof) r.error = "ddsperf ping did not finish in time (killed)";

  // ddsperf 0.10 times each pong from the ping's source timestamp and records (now - sent) / 2, a
  // one-way estimate; its percentiles cover the first 20000 samples of each second. Its lines read
  // "[pid] 3.000  host:pid size 2092 mean 16.186us min 11.451us 50% 15.419us 90% 15.994us 99% 27.161us
  //  max 2400.709us cnt 30759": one line per second.
  static const std::regex line(
      R"(size (\d+) mean ([0-9.]+)us min ([0-9.]+)us 50% ([0-9.]+)us 90% ([0-9.]+)us 99% ([0-9.]+)us max ([0-9.]+)us cnt (\d+))");
  struct Interval {
    double mean, p50, p90, p99, max;
    long long cnt;
  };
  std::vector<Interval> intervals;
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_search(l, m, line)) continue;
    intervals.push_back({std::stod(m[2]), std::stod(m[4]), std::stod(m[5]), std::stod(m[6]), std::stod(m[7]),
                         std::stoll(m[8])});
  }
  r.intervals_total = static_cast<int>(intervals.size());
  // The first interval holds discovery and warm-up: dropped when at least two others remain.
  if (intervals.size() >= 3) intervals.erase(intervals.begin());
  r.intervals_used = static_cast<int>(intervals.size());
  if (intervals.empty()) {
    if (r.error.empty()) r.error = "ddsperf printed no latency lines (did ping and pong match?)";
    return r;
  }
  std::vector<double> p50, p90, p99;
  double mean_sum = 0;
  r.rtt.max = 0;
  for (const auto& i : intervals) {
    p50.push_back(i.p50);
    p90.push_back(i.p90);
    p99.push_back(i.p99);
    r.rtt.max = std::max(r.rtt.max, i.max);
    r.roundtrips += i.cnt;
    mean_sum += i.mean * double(i.cnt);
  }
  Stats& h = r.printed;
  h.n = static_cast<std::size_t>(r.roundtrips);
  h.p50 = median(p50);
  h.p90 = median(p90);
  h.p99 = median(p99);
  h.max = r.rtt.max;
  h.mean = r.roundtrips > 0 ? mean_sum / double(r.roundtrips) : NAN;
  r.rtt = {h.n, 2 * h.p50, 2 * h.p90, 2 * h.p99, 2 * h.max, 2 * h.mean};
  r.ok = true;
  return r;
}

// --- output ---------------------------------------------------------------------------------------------

std::string fmt(double v, int precision) {
  if (std::isnan(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

std::string json_number(double v, int precision = 3) { return std::isnan(v) ? "null" : fmt(v, precision); }

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_stats(const Stats& s) {
  return "{\"count\": " + std::to_string(s.n) + ", \"p50_us\": " + json_number(s.p50) + ", \"p90_us\": " +
         json_number(s.p90) + ", \"p99_us\": " + json_number(s.p99) + ", \"max_us\": " + json_number(s.max) +
         ", \"mean_us\": " + json_number(s.mean) + "}";
}

struct Verdict {
  double ratio_p50 = NAN, ratio_p99 = NAN;  // ours cyclonedds->cyclonedds / ddsperf
  // ours / bare, same vendor both ends: [0] Cyclone, [1] Fast DDS
  double bare_p50[2] = {NAN, NAN}, bare_p99[2] = {NAN, NAN};
  double bare_cyclone_over_ddsperf_p50 = NAN;  // what the type costs Cyclone itself
  std::optional<bool> within_goal;  // empty: not measurable
  bool all_p99_under = false;
};

constexpr double kRatioGoal = 1.3;
constexpr double kBareRatioGoal = 1.1;
constexpr double kP99GoalUs = 200.0;

/// The result of `vendor`->`vendor`, ours or bare; nullptr when it did not run.
const PairResult* same_vendor(const std::vector<PairResult>& pairs, Vendor vendor, bool bare) {
  for (const auto& p : pairs) {
    if (p.ping == vendor && p.pong == vendor && p.bare == bare) return &p;
  }
  return nullptr;
}

Verdict judge(const std::vector<PairResult>& pairs, const DdsperfResult& d) {
  Verdict v;
  const PairResult* cc = same_vendor(pairs, Vendor::kCycloneDds, false);
  const Vendor vendors[2] = {Vendor::kCycloneDds, Vendor::kFastDds};
  for (int i = 0; i < 2; ++i) {
    const PairResult* ours = same_vendor(pairs, vendors[i], false);
    const PairResult* bare = same_vendor(pairs, vendors[i], true);
    if (ours && bare && ours->ok && bare->ok) {
      v.bare_p50[i] = ours->rtt.p50 / bare->rtt.p50;
      v.bare_p99[i] = ours->rtt.p99 / bare->rtt.p99;
    }
  }
  if (const PairResult* bc = same_vendor(pairs, Vendor::kCycloneDds, true); bc && bc->ok && d.ok) {
    v.bare_cyclone_over_ddsperf_p50 = bc->rtt.p50 / d.rtt.p50;
  }
  if (cc != nullptr && cc->ok && d.ok) {
    v.ratio_p50 = cc->rtt.p50 / d.rtt.p50;
    v.ratio_p99 = cc->rtt.p99 / d.rtt.p99;
    v.within_goal = v.ratio_p50 <= kRatioGoal && v.ratio_p99 <= kRatioGoal;
  }
  v.all_p99_under = !pairs.empty();
  for (const auto& p : pairs) {
    if (!p.bare && (!p.ok || !(p.rtt.p99 < kP99GoalUs))) v.all_p99_under = false;
  }
  return v;
}

void print_report(const Options& o, std::size_t payload, const std::vector<PairResult>& pairs, const DdsperfResult& d,
                  const Verdict& v) {
  std::cout << "\nRound trip of unitree_hg::msg::LowState (" << payload << " B C layout), QoS " << o.qos
            << (o.qos == "sensor" ? " (best effort, keep last 1)" : " (reliable, keep last 1)") << ", "
            << (o.rate_hz > 0 ? fmt(o.rate_hz, 0) + " Hz" : std::string("back to back")) << ", " << o.warmup
            << " warm-up + " << o.samples << " samples per pair, one outstanding, loopback\n\n";
  std::cout << "| pair                         | samples | lost |  p50 us |  p90 us |  p99 us |  max us | wake p50 us |\n";
  std::cout << "|------------------------------|--------:|-----:|--------:|--------:|--------:|--------:|------------:|\n";
  auto cell = [](const std::string& s, int w) {
    std::ostringstream c;
    c << std::setw(w) << s;
    return c.str();
  };
  for (const auto& p : pairs) {
    std::cout << "| " << std::left << std::setw(28) << p.name() << std::right << " | " << cell(std::to_string(p.rtt.n), 7)
              << " | " << cell(p.ok || p.sent ? std::to_string(p.lost) : "-", 4) << " | " << cell(fmt(p.rtt.p50), 7)
              << " | " << cell(fmt(p.rtt.p90), 7) << " | " << cell(fmt(p.rtt.p99), 7) << " | "
              << cell(fmt(p.rtt.max), 7) << " | " << cell(fmt(p.wake.p50), 11) << " |\n";
  }
  if (d.ran) {
    const std::string name = std::string("ddsperf KS ") + std::to_string(d.size) + " B" + (o.qos == "sensor" ? " -u" : "") + " (2x)";
    std::cout << "| " << std::left << std::setw(28) << name << std::right << " | "
              << cell(d.ok ? std::to_string(d.roundtrips) : "0", 7) << " | " << cell("-", 4) << " | "
              << cell(fmt(d.rtt.p50), 7) << " | " << cell(fmt(d.rtt.p90), 7) << " | " << cell(fmt(d.rtt.p99), 7)
              << " | " << cell(fmt(d.rtt.max), 7) << " | " << cell("-", 11) << " |\n";
  }
  std::cout << "\n";
  for (const auto& p : pairs) {
    if (!p.error.empty()) std::cout << "error: " << p.name() << " (domain " << p.domain << "): " << p.error << "\n";
    if (p.truncated) {
      std::cout << "note: " << p.name() << " was cut short by its time limit (--pair-seconds, --max-seconds) after "
                << p.sent << " samples\n";
    }
  }
  if (d.ran) {
    if (!d.error.empty()) std::cout << "error: ddsperf: " << d.error << "\n";
    if (d.ok) std::cout << "ddsperf: `" << d.command << "` (pong alike), domain " << d.domain
              << "; it prints half round trips, shown here doubled (its own p50 " << fmt(d.printed.p50) << " us, p99 "
              << fmt(d.printed.p99) << " us); p50/p90/p99 = median of " << d.intervals_used << " per-second figures (of "
              << d.intervals_total << ", first dropped as warm-up), max = largest\n";
  }
  std::cout << "rtt = publish() to the ping side's receive callback; wake = to the waiting thread awake\n\n";
  const PairResult* cc = same_vendor(pairs, Vendor::kCycloneDds, false);
  if (cc && !cc->ok) cc = nullptr;
  auto ratio_line = [&](const char* what, double ratio, double ours, double theirs) {
    std::cout << "cyclonedds->cyclonedds " << what << " / ddsperf " << what << " = "
              << (std::isnan(ratio) ? std::string("n/a") : fmt(ratio, 2)) << " (goal <= " << fmt(kRatioGoal, 1)
              << ")   [" << fmt(ours) << " us / " << fmt(theirs) << " us]\n";
  };
  ratio_line("p50", v.ratio_p50, cc ? cc->rtt.p50 : NAN, d.rtt.p50);
  scenebot::bench::report_ratio("transport", "Cyclone round trip p50 vs ddsperf", v.ratio_p50, "ddsperf ping/pong", NAN, kRatioGoal);
  scenebot::bench::report_ratio("transport", "Cyclone round trip p99 vs ddsperf", v.ratio_p99, "ddsperf ping/pong", NAN, kRatioGoal);
  ratio_line("p99", v.ratio_p99, cc ? cc->rtt.p99 : NAN, d.rtt.p99);
  // ours / bare: the same type, QoS, configuration and timing points; the difference is our code
  const Vendor vendors[2] = {Vendor::kCycloneDds, Vendor::kFastDds};
  const char* vendor_names[2] = {"Cyclone", "Fast DDS"};
  for (int i = 0; i < 2; ++i) {
    const PairResult* ours = same_vendor(pairs, vendors[i], false);
    const PairResult* bare = same_vendor(pairs, vendors[i], true);
    if (!ours || !bare) continue;
    const std::string n = std::string(scenebot::transport::to_string(vendors[i]));
    auto line = [&](const char* what, double ratio, double a, double b) {
      std::cout << n << "->" << n << " " << what << " / bare " << what << " = "
                << (std::isnan(ratio) ? std::string("n/a") : fmt(ratio, 2)) << " (goal <= " << fmt(kBareRatioGoal, 1)
                << ")   [" << fmt(a) << " us / " << fmt(b) << " us]\n";
    };
    line("p50", v.bare_p50[i], ours->rtt.p50, bare->rtt.p50);
    line("p99", v.bare_p99[i], ours->rtt.p99, bare->rtt.p99);
    const std::string vn = vendor_names[i];
    scenebot::bench::report_ratio("transport", vn + " round trip p50 vs bare " + vn, v.bare_p50[i],
                                  "bare " + vn + " ping-pong of LowState_", NAN, kBareRatioGoal);
    scenebot::bench::report_ratio("transport", vn + " round trip p99 vs bare " + vn, v.bare_p99[i],
                                  "bare " + vn + " ping-pong of LowState_", NAN, kBareRatioGoal);
  }
  if (same_vendor(pairs, Vendor::kCycloneDds, true) && d.ran) {
    std::cout << "bare cyclonedds p50 / ddsperf p50 = "
              << (std::isnan(v.bare_cyclone_over_ddsperf_p50) ? std::string("n/a") : fmt(v.bare_cyclone_over_ddsperf_p50, 2))
              << " (what LowState_ costs Cyclone itself against ddsperf's octet sequence)\n";
    scenebot::bench::report_ratio("transport", "bare Cyclone LowState_ round trip p50 vs ddsperf",
                                  v.bare_cyclone_over_ddsperf_p50, "ddsperf ping/pong");
  }
  std::cout << "every pair p99 < " << fmt(kP99GoalUs, 0) << " us: " << (v.all_p99_under ? "yes" : "no") << "\n";
}

bool write_json(const std::string& path, const Options& o, std::size_t payload, const std::vector<PairResult>& pairs,
                const DdsperfResult& d, const Verdict& v) {
  std::ostringstream j;
  j << "{\n  \"benchmark\": \"transport_latency\",\n"
    << "  \"sample_type\": \"unitree_hg::msg::dds_::LowState_\",\n"
    << "  \"payload_bytes\": " << payload << ",\n"
    << "  \"qos\": " << json_string(o.qos) << ",\n"
    << "  \"rate_hz\": " << json_number(o.rate_hz) << ",\n"
    << "  \"warmup\": " << o.warmup << ",\n"
    << "  \"samples\": " << o.samples << ",\n"
    << "  \"pairs\": [";
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    j << (i ? ",\n" : "\n") << "    {\"name\": " << json_string(p.name()) << ", \"ping\": "
      << json_string(std::string(scenebot::transport::to_string(p.ping))) << ", \"pong\": "
      << json_string(std::string(scenebot::transport::to_string(p.pong))) << ", \"bare\": " << (p.bare ? "true" : "false")
      << ", \"domain\": " << p.domain
      << ", \"ok\": " << (p.ok ? "true" : "false") << ", \"error\": " << json_string(p.error)
      << ", \"setup_s\": " << json_number(p.setup_s) << ", \"sent\": " << p.sent << ", \"lost\": " << p.lost
      << ", \"late\": " << p.late << ", \"truncated\": " << (p.truncated ? "true" : "false")
      << ", \"rtt\": " << json_stats(p.rtt) << ", \"rtt_wake\": " << json_stats(p.wake) << "}";
  }
  j << "\n  ],\n  \"ddsperf\": ";
  if (!d.ran) {
    j << "null";
  } else {
    j << "{\"ok\": " << (d.ok ? "true" : "false") << ", \"error\": " << json_string(d.error)
      << ", \"command\": " << json_string(d.command) << ", \"domain\": " << d.domain << ", \"size\": " << d.size
      << ", \"intervals_total\": " << d.intervals_total << ", \"intervals_used\": " << d.intervals_used
      << ", \"rtt\": " << json_stats(d.rtt) << ", \"printed_half_rtt\": " << json_stats(d.printed) << "}";
  }
  j << ",\n  \"ratios\": {\"cyclonedds_p50_over_ddsperf\": " << json_number(v.ratio_p50)
    << ", \"cyclonedds_p99_over_ddsperf\": " << json_number(v.ratio_p99)
    << ", \"cyclonedds_p50_over_bare\": " << json_number(v.bare_p50[0])
    << ", \"cyclonedds_p99_over_bare\": " << json_number(v.bare_p99[0])
    << ", \"fastdds_p50_over_bare\": " << json_number(v.bare_p50[1])
    << ", \"fastdds_p99_over_bare\": " << json_number(v.bare_p99[1])
    << ", \"bare_cyclonedds_p50_over_ddsperf\": " << json_number(v.bare_cyclone_over_ddsperf_p50) << "},\n"
    << "  \"goals\": {\"ratio_max\": " << fmt(kRatioGoal, 1) << ", \"cyclonedds_within_ratio\": "
    << (v.within_goal ? (*v.within_goal ? "true" : "false") : "null") << ", \"p99_max_us\": " << fmt(kP99GoalUs, 0)
    << ", \"bare_ratio_max\": " << fmt(kBareRatioGoal, 1) << ", \"every_pair_p99_under\": " << (v.all_p99_under ? "true" : "false") << "}\n}\n";
  std::ofstream f(path);
  f << j.str();
  return static_cast<bool>(f);
}

std::vector<std::pair<Vendor, Vendor>> selected_pairs(const Options& o) {
  const auto have = scenebot::transport::available_vendors();
  auto built = [&](Vendor v) { return std::find(have.begin(), have.end(), v) != have.end(); };
  std::vector<std::pair<Vendor, Vendor>> all = {{Vendor::kFastDds, Vendor::kFastDds},
                                                {Vendor::kCycloneDds, Vendor::kCycloneDds},
                                                {Vendor::kFastDds, Vendor::kCycloneDds},
                                                {Vendor::kCycloneDds, Vendor::kFastDds}};
  std::vector<std::pair<Vendor, Vendor>> out;
  if (o.pairs.empty()) {
    for (const auto& p : all) {
      if (built(p.first) && built(p.second)) out.push_back(p);
    }
    return out;
  }
  for (const auto& name : o.pairs) {
    const auto arrow = name.find("->");
    if (arrow == std::string::npos) throw std::invalid_argument("--pairs: '" + name + "' is not PING->PONG");
    const Vendor a = scenebot::transport::parse_vendor(name.substr(0, arrow));
    const Vendor b = scenebot::transport::parse_vendor(name.substr(arrow + 2));
    if (!built(a) || !built(b)) throw std::invalid_argument("--pairs: '" + name + "' needs a backend this build lacks");
    out.emplace_back(a, b);
  }
  return out;
}

int run_bench(const Options& o) {
  const auto pairs_to_run = selected_pairs(o);
  const std::size_t payload = dds_type_ops(static_cast<const LowState*>(nullptr)).cyclone != nullptr
                                  ? dds_type_ops(static_cast<const LowState*>(nullptr)).cyclone->sample_size
                                  : 2092;
  const int ddsperf_size = o.ddsperf_size > 0 ? o.ddsperf_size : static_cast<int>(payload);
  const auto t0 = Clock::now();
  std::vector<PairResult> results;
  // One hop in one process, ours and bare (no socket, no hand-off): our code's own cost per hop.
  std::vector<scenebot::bench::LocalHopResult> local;
  if (!o.no_local) {
    for (const Vendor v : scenebot::transport::available_vendors()) {
      std::cerr << "[" << fmt(seconds_since(t0), 1) << " s] one hop in one process, " << scenebot::transport::to_string(v)
                << ", ours and bare, on domain " << o.domain_base + 7 << " ..." << std::endl;
      local.push_back(scenebot::bench::measure_local_hop(v, o.domain_base + 7, o.local_iterations));
    }
  }
  // Pairs take domains base+0.., ddsperf the next one, so that nothing here meets anything else.
  for (std::size_t i = 0; i < pairs_to_run.size(); ++i) {
    const auto [ping, pong] = pairs_to_run[i];
    const int domain = o.domain_base + static_cast<int>(i);
    std::cerr << "[" << fmt(seconds_since(t0), 1) << " s] " << scenebot::transport::to_string(ping) << "->"
              << scenebot::transport::to_string(pong) << " on domain " << domain << " ..." << std::endl;
    // The run's time budget: what ddsperf needs is kept back; a pair gets at most what is left.
    const double left = o.max_seconds - seconds_since(t0) - (o.no_ddsperf ? 0.0 : o.ddsperf_seconds + 8.0) -
                        (o.no_bare ? 0.0 : 2 * 4.0) - 5.0;
    if (left < 1.0) {
      PairResult skipped;
      skipped.ping = ping;
      skipped.pong = pong;
      skipped.domain = domain;
      skipped.error = "skipped: the run's --max-seconds budget is spent";
      results.push_back(std::move(skipped));
      continue;
    }
    Options budgeted = o;
    budgeted.match_timeout_s = std::min(o.match_timeout_s, left);
    budgeted.pair_seconds = std::min(o.pair_seconds, std::max(0.5, left - 1.0));
    results.push_back(run_pair(budgeted, ping, pong, domain));
    // the bare baseline of a same-vendor pair right after it, so that both see the same machine
    if (!o.no_bare && ping == pong) {
      const int bare_domain = o.domain_base + (ping == Vendor::kCycloneDds ? 5 : 6);
      std::cerr << "[" << fmt(seconds_since(t0), 1) << " s] bare " << scenebot::transport::to_string(ping) << "->"
                << scenebot::transport::to_string(pong) << " on domain " << bare_domain << " ..." << std::endl;
      results.push_back(run_bare(budgeted, ping, bare_domain));
    }
  }
  DdsperfResult d;
  if (!o.no_ddsperf) {
    const int domain = o.domain_base + 4;
    std::cerr << "[" << fmt(seconds_since(t0), 1) << " s] ddsperf ping/pong on domain " << domain << " for "
              << o.ddsperf_seconds << " s ..." << std::endl;
    d = run_ddsperf(o, domain, ddsperf_size);
  }
  std::cerr << "[" << fmt(seconds_since(t0), 1) << " s] done" << std::endl;
  const Verdict v = judge(results, d);
  print_report(o, payload, results, d, v);
  if (!local.empty()) {
    std::cout << "\nOne hop in one process (write -> serialize -> local delivery -> listener -> take -> callback; no\n"
                 "socket, no thread hand-off), median of " << o.local_iterations << " each, ours and bare alternating:\n\n"
              << "| vendor     | ours ns | bare ns | ours - bare ns | ours / bare |\n"
              << "|------------|--------:|--------:|---------------:|------------:|\n";
    for (const auto& h : local) {
      const std::string n(scenebot::transport::to_string(h.vendor));
      if (!h.ok) {
        std::cout << "| " << std::left << std::setw(10) << n << std::right << " | error: " << h.error << " |\n";
        continue;
      }
      std::cout << "| " << std::left << std::setw(10) << n << std::right << " | " << std::setw(7) << fmt(h.ours_ns, 0)
                << " | " << std::setw(7) << fmt(h.bare_ns, 0) << " | " << std::setw(14) << fmt(h.ours_ns - h.bare_ns, 0)
                << " | " << std::setw(11) << fmt(h.ours_ns / h.bare_ns, 2) << " |\n";
      scenebot::bench::report_ratio("transport", (h.vendor == Vendor::kCycloneDds ? "Cyclone" : "Fast DDS") +
                                                     std::string(" one in-process hop vs bare"),
                                    h.ours_ns / h.bare_ns, "bare vendor write -> listener take, same process");
    }
  }
  if (!o.json.empty() && !write_json(o.json, o, payload, results, d, v)) {
    std::cerr << "scenebot-bench-transport: cannot write " << o.json << "\n";
    return 1;
  }
  bool all_ok = (o.no_ddsperf || d.ok);
  for (const auto& r : results) all_ok = all_ok && r.ok;
  return all_ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "scenebot-bench-transport: round-trip latency (p50/p90/p99/max) of a LowState-sized sample through the\n"
      "SceneBot transport for each vendor pair (ping->pong: fastdds->fastdds, cyclonedds->cyclonedds,\n"
      "fastdds->cyclonedds, cyclonedds->fastdds), each against a spawned echo process on loopback, beside\n"
      "Cyclone's ddsperf ping/pong and each vendor's bare ping-pong of the same LowState_ (its own generated\n"
      "type and API, scenebot-bench-bare-<vendor>), measured in the same run; and one hop in one process, ours\n"
      "and bare. Prints a table and the goal checks (cyclonedds->cyclonedds within 1.3x of ddsperf; ours within\n"
      "1.1x of bare per vendor; every pair's p99 under 200 us).\n"
      "Exit status: 0 measured (goals are reported, not enforced), 1 a pair or ddsperf failed, other: bad flags."};
  Options o;
  app.add_option("-n,--samples", o.samples, "measured round trips per pair")->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--warmup", o.warmup, "round trips discarded first, per pair")->check(CLI::Range(0, 1000000))->capture_default_str();
  app.add_option("--rate", o.rate_hz, "ping rate [Hz]; 0: back to back (next ping once the echo is in)")
      ->check(CLI::Range(0.0, 100000.0))->capture_default_str();
  app.add_option("--echo-timeout-ms", o.echo_timeout_ms, "an echo not back within this is counted lost")
      ->check(CLI::Range(1, 10000))->capture_default_str();
  app.add_option("--match-timeout", o.match_timeout_s, "seconds to wait for discovery, per pair")
      ->check(CLI::Range(0.5, 120.0))->capture_default_str();
  app.add_option("--pair-seconds", o.pair_seconds, "at most this many seconds of pinging per pair (then the pair is cut short)")
      ->check(CLI::Range(0.1, 600.0))->capture_default_str();
  app.add_option("--max-seconds", o.max_seconds, "time budget of the whole run; pairs beyond it are cut short or skipped")
      ->check(CLI::Range(5.0, 3600.0))->capture_default_str();
  app.add_option("--max-consecutive-losses", o.max_consecutive_losses, "give a pair up after this many lost echoes in a row")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--domain-base", o.domain_base,
                 "DDS domain of the first pair; pairs use base..base+3, ddsperf base+4, the bare baselines base+5 "
                 "(Cyclone) and base+6 (Fast DDS), the in-process hop base+7")
      ->check(CLI::Range(0, 225))->capture_default_str();
  app.add_option("--qos", o.qos, "sensor: best effort keep-last-1, like rt/lowstate; command: reliable keep-last-1 (ddsperf then reliable too)")
      ->check(CLI::IsMember({"sensor", "command"}))->capture_default_str();
  app.add_option("--ping-mode", o.ping_mode,
                 "thread: the main thread publishes each ping and waits on a condition variable for the echo; "
                 "listener: the receive callback publishes the next ping (ddsperf's default; needs --rate 0)")
      ->check(CLI::IsMember({"thread", "listener"}))->capture_default_str();
  app.add_option("--pairs", o.pairs, "only these pairs, e.g. cyclonedds->cyclonedds (default: all four)")->delimiter(',');
  app.add_flag("--no-ddsperf", o.no_ddsperf, "skip the ddsperf baseline");
  app.add_flag("--no-bare", o.no_bare, "skip the bare vendor ping-pong baselines (scenebot-bench-bare-<vendor>)");
  app.add_flag("--no-local", o.no_local, "skip the in-process hop (ours and bare, no socket)");
  app.add_option("--local-iterations", o.local_iterations, "hops of each, ours and bare, in the in-process measurement")
      ->check(CLI::Range(500, 10000000))->capture_default_str();
  app.add_option("--bare-dir", o.bare_dir, "folder of scenebot-bench-bare-cyclonedds/-fastdds (default: this binary's)");
  app.add_option("--ddsperf", o.ddsperf, "ddsperf executable (from cyclonedds-tools)")->capture_default_str();
  app.add_option("--ddsperf-seconds", o.ddsperf_seconds, "ddsperf ping duration (-D) [s]")->check(CLI::Range(2, 120))->capture_default_str();
  app.add_option("--ddsperf-size", o.ddsperf_size, "ddsperf KS payload bytes; 0: LowState's C size")->check(CLI::Range(0, 1 << 20))->capture_default_str();
  app.add_option("--json", o.json, "also write the figures as JSON to this file");
  auto* internal = app.add_option_group("internal", "used by the benchmark when it spawns its echo side");
  internal->add_flag("--pong", o.pong, "run as the echo side");
  internal->add_option("--vendor", o.vendor, "echo side's vendor: fastdds|cyclonedds")->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  internal->add_option("--domain", o.domain, "echo side's domain")->check(CLI::Range(0, 232));
  internal->add_option("--lifetime", o.lifetime_s, "echo side exits after this many seconds at the latest")->check(CLI::Range(1.0, 3600.0));
  CLI11_PARSE(app, argc, argv);
  o.listener_mode = o.ping_mode == "listener";
  if (o.listener_mode && o.rate_hz > 0) {
    std::cerr << "scenebot-bench-transport: --ping-mode listener pings back to back; it takes no --rate\n";
    return 2;
  }
  try {
    return o.pong ? run_pong(o) : run_bench(o);
  } catch (const std::exception& e) {
    std::cerr << "scenebot-bench-transport: " << e.what() << "\n";
    return 2;
  }
}
