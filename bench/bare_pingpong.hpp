#pragma once
// The harness shared by the two bare ping-pong baselines of scenebot-bench-transport
// (bare_pingpong_cyclonedds.cpp, bare_pingpong_fastdds.cpp): argument parsing, the ping loop and
// its timing, the pong's lifetime. No DDS and no SceneBot code here: each baseline brings its own
// vendor's generated type and its own writer/reader, and calls this with two hooks (write a ping
// with a given tick; the listener calls on_echo(tick)).
//
// The ping loop times exactly what scenebot-bench-transport times for our transport (its Pinger):
// steady_clock from just before the write to the start of the ping side's data-available listener
// ("rtt"), and to the waiting thread awake ("wake", thread mode). Output on stdout, parsed by the
// parent: "lost N", "late N", "rtt_us v v ...", "wake_us v v ...".
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace bare {

using Clock = std::chrono::steady_clock;

struct Args {
  bool ping = false;            // first argument: ping | pong
  int domain = 0;
  std::string mode = "thread";  // thread | listener
  std::string qos = "sensor";   // sensor | command
  int samples = 2000;
  int warmup = 200;
  double rate_hz = 0;
  int echo_timeout_ms = 100;
  double match_timeout_s = 10;
  double lifetime_s = 30;
  int max_consecutive_losses = 50;
};

inline Args parse(int argc, char** argv) {
  Args a;
  if (argc < 2 || (std::strcmp(argv[1], "ping") != 0 && std::strcmp(argv[1], "pong") != 0)) {
    std::fprintf(stderr, "usage: %s ping|pong [--domain N] [--mode thread|listener] [--qos sensor|command] "
                         "[--samples N] [--warmup N] [--rate HZ] [--echo-timeout-ms N] [--match-timeout S] "
                         "[--lifetime S] [--max-consecutive-losses N]\n", argv[0]);
    std::exit(2);
  }
  a.ping = std::strcmp(argv[1], "ping") == 0;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const char* v = argv[i + 1];
    if (k == "--domain") a.domain = std::atoi(v);
    else if (k == "--mode") a.mode = v;
    else if (k == "--qos") a.qos = v;
    else if (k == "--samples") a.samples = std::atoi(v);
    else if (k == "--warmup") a.warmup = std::atoi(v);
    else if (k == "--rate") a.rate_hz = std::atof(v);
    else if (k == "--echo-timeout-ms") a.echo_timeout_ms = std::atoi(v);
    else if (k == "--match-timeout") a.match_timeout_s = std::atof(v);
    else if (k == "--lifetime") a.lifetime_s = std::atof(v);
    else if (k == "--max-consecutive-losses") a.max_consecutive_losses = std::atoi(v);
    else {
      std::fprintf(stderr, "%s: unknown option %s\n", argv[0], k.c_str());
      std::exit(2);
    }
  }
  if ((a.mode != "thread" && a.mode != "listener") || (a.qos != "sensor" && a.qos != "command") ||
      a.samples < 1 || a.warmup < 0 || a.echo_timeout_ms < 1) {
    std::fprintf(stderr, "%s: bad option value\n", argv[0]);
    std::exit(2);
  }
  return a;
}

/// Polls `matched` every 2 ms until it holds or the timeout passes.
inline bool wait_until(const std::function<bool()>& matched, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000));
  while (!matched()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

/// The pong's main thread: returns when stdin closes (the parent is done or dead) or at the lifetime.
inline void wait_for_eof(double lifetime_s) {
  const auto end = Clock::now() + std::chrono::milliseconds(static_cast<long long>(lifetime_s * 1000));
  char buf[64];
  while (Clock::now() < end) {
    pollfd pfd{STDIN_FILENO, POLLIN, 0};
    const int n = poll(&pfd, 1, 200);
    if (n < 0 && errno != EINTR) return;
    if (n > 0) {
      const ssize_t got = read(STDIN_FILENO, buf, sizeof buf);
      if (got == 0 || (got < 0 && errno != EINTR && errno != EAGAIN)) return;
    }
  }
}

/// One outstanding ping at a time, as scenebot-bench-transport's Pinger (thread and listener modes).
class Pinger {
 public:
  Pinger(const Args& a, std::function<bool(std::uint32_t)> write)
      : a_(a), write_(std::move(write)), timeout_(std::chrono::milliseconds(a.echo_timeout_ms)),
        total_(static_cast<std::uint32_t>(a.warmup + a.samples)), listener_(a.mode == "listener") {
    rtt_.reserve(static_cast<std::size_t>(a.samples));
    wake_.reserve(static_cast<std::size_t>(a.samples));
  }

  /// Called from the vendor's data-available listener with the echoed sample's tick.
  void on_echo(std::uint32_t tick, Clock::time_point now) {
    std::unique_lock lock(mutex_);
    if (done_ || !outstanding_ || tick != tick_) {
      ++late_;
      return;
    }
    outstanding_ = false;
    echoed_at_ = now;
    consecutive_losses_ = 0;
    if (!listener_) {
      lock.unlock();
      cv_.notify_one();
      return;
    }
    record(now, nullptr);
    if (tick_ >= total_) {
      done_ = true;
      lock.unlock();
      cv_.notify_one();
      return;
    }
    send();
  }

  /// Runs every ping; prints the figures. Returns the exit status.
  int run() {
    bool ok = true;
    if (listener_) {
      std::unique_lock lock(mutex_);
      send();
      while (!done_) {
        cv_.wait_until(lock, sent_at_ + timeout_, [&] { return done_; });
        if (done_) break;
        if (outstanding_ && Clock::now() >= sent_at_ + timeout_) {
          if (!lose()) {
            ok = false;
            done_ = true;
          } else if (tick_ >= total_) {
            done_ = true;
          } else {
            send();
          }
        }
      }
    } else {
      const auto period = a_.rate_hz > 0 ? std::chrono::duration_cast<Clock::duration>(
                                               std::chrono::duration<double>(1.0 / a_.rate_hz))
                                         : Clock::duration::zero();
      auto next_send = Clock::now();
      for (std::uint32_t i = 0; i < total_ && ok; ++i) {
        if (period > Clock::duration::zero()) {
          next_send += period;
          std::this_thread::sleep_until(next_send);
        }
        std::unique_lock lock(mutex_);
        send();
        const bool got = cv_.wait_until(lock, sent_at_ + timeout_, [&] { return !outstanding_; });
        const auto woke = Clock::now();
        if (got) {
          record(echoed_at_, &woke);
        } else {
          ok = lose();
        }
      }
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    std::lock_guard lock(mutex_);
    std::printf("lost %d\nlate %d\nrtt_us", lost_, late_);
    for (double v : rtt_) std::printf(" %.3f", v);
    std::printf("\nwake_us");
    for (double v : wake_) std::printf(" %.3f", v);
    std::printf("\n");
    std::fflush(stdout);
    if (!ok) std::fprintf(stderr, "%d echoes in a row lost: the pong side stopped answering\n", consecutive_losses_);
    return ok ? 0 : 1;
  }

 private:
  bool measured() const { return tick_ > static_cast<std::uint32_t>(a_.warmup); }
  void send() {
    ++tick_;
    outstanding_ = true;
    sent_at_ = Clock::now();
    if (!write_(tick_)) sent_at_ -= timeout_;  // refused: lost at once
  }
  void record(Clock::time_point echoed, const Clock::time_point* woke) {
    if (!measured()) return;
    rtt_.push_back(std::chrono::duration<double, std::micro>(echoed - sent_at_).count());
    if (woke) wake_.push_back(std::chrono::duration<double, std::micro>(*woke - sent_at_).count());
  }
  bool lose() {  // false: too many in a row
    outstanding_ = false;
    if (!measured()) return true;
    ++lost_;
    return ++consecutive_losses_ < a_.max_consecutive_losses;
  }

  const Args& a_;
  std::function<bool(std::uint32_t)> write_;
  const Clock::duration timeout_;
  const std::uint32_t total_;
  const bool listener_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint32_t tick_ = 0;
  bool outstanding_ = false, done_ = false;
  int lost_ = 0, late_ = 0, consecutive_losses_ = 0;
  Clock::time_point sent_at_{}, echoed_at_{};
  std::vector<double> rtt_, wake_;
};

/// Both sides once their endpoints are set up: wait for the match both ways, then the ping side
/// times its round trips and the pong side echoes until stdin closes. Returns the exit status.
inline int run_matched(const char* program, const Args& a, const std::function<bool()>& matched, Pinger* pinger) {
  if (!wait_until(matched, a.match_timeout_s)) {
    std::fprintf(stderr, "%s %s: no match within %.1f s\n", program, a.ping ? "ping" : "pong", a.match_timeout_s);
    return 2;
  }
  if (!a.ping) {
    wait_for_eof(a.lifetime_s);
    return 0;
  }
  // "matched" is one-sided: give the pong side's endpoints a moment (lost warm-up pings are retried)
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  return pinger->run();
}

}  // namespace bare
