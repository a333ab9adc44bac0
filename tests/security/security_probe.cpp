// scenebot-security-probe: one participant of a DDS-Security test (security_test.cpp starts several,
// each a process, as the services are: Cyclone keeps one security context per domain and process,
// so two identities, or a secured and an unsecured participant, cannot share a process there).
//
// A writer publishes at 50 Hz once --readers readers matched (or --match-timeout passed, for a
// writer that is expected never to match) and FILE --go exists, until --count samples or FILE --stop exists.
// A reader counts until FILE --stop exists, then drains for 0.5 s. Samples carry seq; --rogue
// writers use seq >= 1'000'000, so a reader reports "genuine" and "rogue" counts apart. Printed:
//   matched                                 an endpoint matched a peer (flushed at once)
//   first genuine | first rogue             a reader's first sample of each kind
//   published N (matched M)                 a writer, at its end
//   received genuine G rogue R              a reader, at its end
//   refused: WHAT                           the vendor refused the endpoint (exit 3)
// Exit 0, 2 for a participant that could not be created (its error on stderr), 3 for a refusal.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "scenebot/msg/all_types.hpp"
#include "scenebot/transport/topics.hpp"
#include "scenebot/transport/transport.hpp"

namespace st = scenebot::transport;
namespace msg = scenebot::msg;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint64_t kRogueSeq = 1'000'000;

struct Options {
  std::string dds = "cyclonedds";
  int domain = 0;
  std::string security_dir, identity;
  std::string write, read;  // topic kinds
  bool rogue = false;
  int count = 0;            // 0: until --stop
  int readers = 1;          // a writer waits for this many matched readers
  double match_timeout_s = 60;
  std::string go, stop;
  double max_seconds = 120;  // a hung peer cannot keep a probe alive past this
};

bool exists(const std::string& path) { return path.empty() || std::filesystem::exists(path); }

// seq in, seq out, for each topic kind.
template <class T>
struct Kind;
template <>
struct Kind<msg::JointTargets> {
  static msg::JointTargets make(std::uint64_t seq) {
    msg::JointTargets t;
    t.seq = seq;
    t.kp.fill(seq >= kRogueSeq ? 500.0f : 40.0f);
    return t;
  }
  static std::uint64_t seq(const msg::JointTargets& t) { return t.seq; }
};
template <>
struct Kind<msg::RootState> {
  static msg::RootState make(std::uint64_t seq) {
    msg::RootState r;
    r.stamp_ns = seq;
    r.quat_wxyz = {1, 0, 0, 0};
    return r;
  }
  static std::uint64_t seq(const msg::RootState& r) { return r.stamp_ns; }
};
template <>
struct Kind<msg::ReferenceFrame> {
  static msg::ReferenceFrame make(std::uint64_t seq) {
    msg::ReferenceFrame f;
    f.stamp_ns = seq;
    f.clip = "stand";
    return f;
  }
  static std::uint64_t seq(const msg::ReferenceFrame& f) { return f.stamp_ns; }
};
template <>
struct Kind<unitree_hg::msg::LowState> {
  static unitree_hg::msg::LowState make(std::uint64_t seq) {
    unitree_hg::msg::LowState s;
    s.tick = static_cast<std::uint32_t>(seq);
    return s;
  }
  static std::uint64_t seq(const unitree_hg::msg::LowState& s) { return s.tick; }
};

void say(const std::string& line) { std::cout << line << std::endl; }

template <class T>
int run_writer(st::Participant& p, const char* topic, const Options& o, Clock::time_point deadline) {
  st::Publisher<T> pub(p, topic, st::Qos::sensor());
  if (pub.wait_for_subscribers(o.readers, std::chrono::milliseconds(static_cast<int>(o.match_timeout_s * 1000)))) {
    say("matched");
  }
  while (!exists(o.go) && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
  const std::uint64_t base = o.rogue ? kRogueSeq : 0;
  std::uint64_t n = 0;
  while ((o.count == 0 || n < static_cast<std::uint64_t>(o.count)) && (o.stop.empty() || !exists(o.stop)) &&
         Clock::now() < deadline) {
    pub.publish(Kind<T>::make(base + n++));
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(300ms);  // the last samples leave before the participant goes
  say("published " + std::to_string(n) + " (matched " + std::to_string(pub.matched()) + ")");
  return 0;
}

template <class T>
int run_reader(st::Participant& p, const char* topic, const Options& o, Clock::time_point deadline) {
  std::atomic<int> genuine{0}, rogue{0};
  st::Subscriber<T> sub(p, topic, st::Qos::sensor(), [&](const T& s) {
    const bool is_rogue = Kind<T>::seq(s) >= kRogueSeq;
    if ((is_rogue ? rogue : genuine).fetch_add(1) == 0) say(is_rogue ? "first rogue" : "first genuine");
  });
  int matched = 0;
  const auto start = Clock::now();
  while (!exists(o.stop) && Clock::now() < deadline) {
    const int now_matched = sub.matched();
    if (now_matched != matched) {  // the first match, then every change (a lost peer shows here)
      const double t = std::chrono::duration<double>(Clock::now() - start).count();
      say(matched == 0 && now_matched > 0 ? "matched" : "matched count " + std::to_string(now_matched) + " at " +
                                                            std::to_string(t) + " s");
      matched = now_matched;
    }
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(500ms);
  say("received genuine " + std::to_string(genuine.load()) + " rogue " + std::to_string(rogue.load()));
  return 0;
}

template <class T>
int run_endpoint(st::Participant& p, const char* topic, bool writer, const Options& o, Clock::time_point deadline) {
  try {
    return writer ? run_writer<T>(p, topic, o, deadline) : run_reader<T>(p, topic, o, deadline);
  } catch (const std::runtime_error& e) {  // the vendor refused the endpoint
    say(std::string("refused: ") + e.what());
    return 3;
  }
}

int run(const Options& o) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<int>(o.max_seconds * 1000));
  st::TransportConfig c;
  c.vendor = st::parse_vendor(o.dds);
  c.domain_id = o.domain;
  c.security.directory = o.security_dir;
  c.security.identity = o.identity;
  auto participant = st::Participant::create(c);
  const bool writer = !o.write.empty();
  const std::string& kind = writer ? o.write : o.read;
  if (kind == "joint_targets") return run_endpoint<msg::JointTargets>(*participant, scenebot::topics::kJointTargets, writer, o, deadline);
  if (kind == "root_state") return run_endpoint<msg::RootState>(*participant, scenebot::topics::kRootState, writer, o, deadline);
  if (kind == "reference") return run_endpoint<msg::ReferenceFrame>(*participant, scenebot::topics::kReference, writer, o, deadline);
  return run_endpoint<unitree_hg::msg::LowState>(*participant, scenebot::topics::kLowState, writer, o, deadline);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-security-probe: one participant of a DDS-Security test"};
  Options o;
  const auto kinds = CLI::IsMember({"joint_targets", "root_state", "reference", "lowstate"});
  app.add_option("--dds", o.dds)->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--domain", o.domain)->check(CLI::Range(0, 232));
  app.add_option("--security-dir", o.security_dir, "make_ca.sh's output (none: an unauthenticated participant)");
  app.add_option("--identity", o.identity, "the identity in --security-dir");
  auto* w = app.add_option("--write", o.write, "topic kind to publish")->check(kinds);
  auto* r = app.add_option("--read", o.read, "topic kind to count")->check(kinds)->excludes(w);
  app.add_flag("--rogue", o.rogue, "mark samples as a rogue's (seq >= 1000000)");
  app.add_option("--count", o.count, "samples to publish (0: until --stop)");
  app.add_option("--readers", o.readers, "matched readers a writer waits for")->check(CLI::Range(1, 16));
  app.add_option("--match-timeout", o.match_timeout_s, "seconds a writer waits for them before it publishes");
  app.add_option("--go", o.go, "a writer publishes once this file exists");
  app.add_option("--stop", o.stop, "the probe ends once this file exists");
  app.add_option("--max-seconds", o.max_seconds);
  CLI11_PARSE(app, argc, argv);
  if (o.write.empty() && r->count() == 0) {
    std::cerr << "scenebot-security-probe: give --write or --read\n";
    return 2;
  }
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << "scenebot-security-probe: " << e.what() << std::endl;
    return 2;
  }
}
