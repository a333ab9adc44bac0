// scenebot-dds-probe: one end of a cross-process DDS test. The tests start two probes, usually of
// different vendors, and read the counts each prints. Every mode waits for matching on both ends
// with an explicit "ready" handshake (a latched Health sample), because "matched" is one-sided.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>

#include "scenebot/msg/all_types.hpp"
#include "scenebot/transport/transport.hpp"

using namespace std::chrono_literals;
using scenebot::transport::Participant;
using scenebot::transport::Publisher;
using scenebot::transport::Qos;
using scenebot::transport::Subscriber;

namespace {

struct Options {
  std::string vendor = "cyclonedds";
  int domain = 0;
  int count = 3;
  int points = 20000;
  double rate_hz = 10.0;
  double seconds = 5.0;
  double timeout_s = 20.0;
  std::string tag = "a";
};

std::unique_ptr<Participant> make_participant(const Options& o) {
  auto config = scenebot::transport::TransportConfig{};
  config.vendor = scenebot::transport::parse_vendor(o.vendor);
  config.domain_id = o.domain;
  return Participant::create(config);
}

// Latched "ready" flags: each side announces that its endpoints have matched.
class Handshake {
 public:
  Handshake(Participant& p, const std::string& me, const std::string& peer)
      : pub_(p, "test/ready/" + me, Qos::latched()), sub_(p, "test/ready/" + peer, Qos::latched()) {}
  void announce() {
    scenebot::msg::Health h;
    h.service = "ready";
    pub_.publish(h);
  }
  bool wait_peer(std::chrono::milliseconds timeout) {
    scenebot::msg::Health h;
    return scenebot::transport::detail::wait_until([&] { return sub_.take_latest(h); }, timeout);
  }

 private:
  Publisher<scenebot::msg::Health> pub_;
  Subscriber<scenebot::msg::Health> sub_;
};

// One type's ping and pong endpoints.
template <class T>
struct EchoPair {
  using Type = T;
  EchoPair(Participant& p, const std::string& name, bool server)
      : pub(p, "test/" + name + (server ? "/pong" : "/ping"), Qos::command(16)),
        sub(p, "test/" + name + (server ? "/ping" : "/pong"), Qos::command(16)) {}
  bool matched() const { return pub.matched() >= 1 && sub.matched() >= 1; }
  Publisher<T> pub;
  Subscriber<T> sub;
};

#define SCENEBOT_TYPE_NAME(T) #T,
const char* const kTypeNames[] = {SCENEBOT_WIRE_TYPES(SCENEBOT_TYPE_NAME)};
#undef SCENEBOT_TYPE_NAME

template <class... T>
struct EchoSet {
  EchoSet(Participant& p, bool server) : pairs(std::make_unique<EchoPair<T>>(p, name_of<T>(), server)...) {}
  template <class U>
  static std::string name_of() {
    std::string n = U::kTypeName;
    for (auto& c : n) if (c == ':') c = '_';
    return n;
  }
  bool all_matched() const {
    return std::apply([](const auto&... e) { return (e->matched() && ...); }, pairs);
  }
  std::tuple<std::unique_ptr<EchoPair<T>>...> pairs;
};

using AllEcho = scenebot::msg::WireTypeList<EchoSet>;

int run_server(const Options& o) {
  auto p = make_participant(o);
  AllEcho echo(*p, true);
  Handshake hs(*p, "server", "client");
  if (!scenebot::transport::detail::wait_until([&] { return echo.all_matched(); },
                                               std::chrono::milliseconds(int(o.timeout_s * 1000)))) {
    std::cout << "server: endpoints did not match" << std::endl;
    return 2;
  }
  hs.announce();
  // Echo every sample back until each type has echoed `count`.
  int echoed = 0;
  const int expected = o.count * int(std::size(kTypeNames));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(int(o.timeout_s * 1000));
  while (echoed < expected && std::chrono::steady_clock::now() < deadline) {
    std::apply([&](auto&... e) {
      auto step = [&](auto& ptr) {
        auto& pair = *ptr;
        for (const auto& s : pair.sub.take_all()) {
          pair.pub.publish(s);
          ++echoed;
        }
      };
      (step(e), ...);
    }, echo.pairs);
    std::this_thread::sleep_for(1ms);
  }
  std::cout << "server: echoed " << echoed << " of " << expected << std::endl;
  std::this_thread::sleep_for(300ms);  // let reliable echoes drain before the participant goes
  return echoed == expected ? 0 : 1;
}

int run_client(const Options& o) {
  auto p = make_participant(o);
  AllEcho echo(*p, false);
  Handshake hs(*p, "client", "server");
  const auto timeout = std::chrono::milliseconds(int(o.timeout_s * 1000));
  if (!scenebot::transport::detail::wait_until([&] { return echo.all_matched(); }, timeout) || !hs.wait_peer(timeout)) {
    std::cout << "client: no match with the server" << std::endl;
    return 2;
  }
  int ok = 0, total = 0;
  std::apply([&](auto&... e) {
    auto step = [&](auto& ptr) {
        auto& pair = *ptr;
      {
        for (int i = 0; i < o.count; ++i) {
          typename std::decay_t<decltype(pair)>::Type sent;
          fill_sample(sent, static_cast<std::uint32_t>(i + 1));
          pair.pub.publish(sent);
          ++total;
          decltype(sent) back;
          if (!scenebot::transport::detail::wait_until([&] { return pair.sub.take_latest(back); }, 3s)) {
            std::cout << "client: no echo of " << pair.pub.topic() << " #" << i << std::endl;
            continue;
          }
          if (back == sent) {
            ++ok;
          } else {
            std::cout << "client: echo of " << pair.pub.topic() << " #" << i << " differs" << std::endl;
          }
        }
      }
    };
    (step(e), ...);
  }, echo.pairs);
  std::cout << "client: " << std::size(kTypeNames) << " types, round trips equal " << ok << " of " << total << std::endl;
  return ok == total ? 0 : 1;
}

int run_latched_writer(const Options& o) {
  auto p = make_participant(o);
  Publisher<scenebot::msg::JointState> pub(*p, "test/latched", Qos::latched(o.count));
  for (int i = 0; i < o.count; ++i) {
    scenebot::msg::JointState s;
    fill_sample(s, static_cast<std::uint32_t>(i + 1));
    s.seq = static_cast<std::uint64_t>(i);
    pub.publish(s);
  }
  std::cout << "latched-writer: published " << o.count << std::endl;
  // Stay until the late reader confirms, so its history request can be served.
  Handshake hs(*p, "latched_writer", "latched_reader");
  const bool confirmed = hs.wait_peer(std::chrono::milliseconds(int(o.timeout_s * 1000)));
  std::this_thread::sleep_for(200ms);
  return confirmed ? 0 : 2;
}

int run_latched_reader(const Options& o) {
  auto p = make_participant(o);
  Subscriber<scenebot::msg::JointState> sub(*p, "test/latched", Qos::latched(o.count));
  Handshake hs(*p, "latched_reader", "latched_writer");
  std::vector<scenebot::msg::JointState> got;
  scenebot::transport::detail::wait_until([&] {
    for (auto& s : sub.take_all()) got.push_back(std::move(s));
    return int(got.size()) >= o.count;
  }, std::chrono::milliseconds(int(o.timeout_s * 1000)));
  int in_order = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    scenebot::msg::JointState expected;
    fill_sample(expected, static_cast<std::uint32_t>(i + 1));
    expected.seq = i;
    if (got[i] == expected) ++in_order;
  }
  hs.announce();
  std::cout << "latched-reader: received " << got.size() << " of " << o.count << ", intact and in order " << in_order
            << std::endl;
  std::this_thread::sleep_for(300ms);
  return (int(got.size()) == o.count && in_order == o.count) ? 0 : 1;
}

scenebot::msg::PointCloud make_cloud(int points, std::uint64_t seq) {
  scenebot::msg::PointCloud c;
  c.seq = seq;
  c.frame_id = "lidar";
  c.points.resize(static_cast<std::size_t>(points));
  for (int i = 0; i < points; ++i) {
    auto& pt = c.points[static_cast<std::size_t>(i)];
    pt.x = float(i) * 0.001f;
    pt.y = float(seq);
    pt.z = -float(i) * 0.002f;
    pt.intensity = float(i % 256);
    pt.offset_time_s = float(i) * 5e-6f;
  }
  return c;
}

int run_cloud_writer(const Options& o) {
  auto p = make_participant(o);
  Publisher<scenebot::msg::PointCloud> pub(*p, "test/cloud", Qos::sensor());
  Handshake hs(*p, "cloud_writer", "cloud_reader");
  const auto timeout = std::chrono::milliseconds(int(o.timeout_s * 1000));
  if (!pub.wait_for_subscribers(1, timeout) || !hs.wait_peer(timeout)) {
    std::cout << "cloud-writer: no reader" << std::endl;
    return 2;
  }
  const int n = int(o.rate_hz * o.seconds + 0.5);
  const auto period = std::chrono::duration<double>(1.0 / o.rate_hz);
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) {
    pub.publish(make_cloud(o.points, std::uint64_t(i)));
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  std::cout << "cloud-writer: published " << n << std::endl;
  std::this_thread::sleep_for(500ms);
  return 0;
}

int run_cloud_reader(const Options& o) {
  auto p = make_participant(o);
  // `received` counts a cloud once it has been checked: the main thread stops waiting on it, and a
  // count bumped before the check (as it was) let it report "intact 49 of 50" while the 50th cloud
  // was still being compared (TSan's slowdown made that every run).
  std::atomic<int> intact{0}, received{0};
  std::mutex fault_mutex;
  std::string first_fault;  // what the first damaged cloud looked like
  const int n = int(o.rate_hz * o.seconds + 0.5);
  Subscriber<scenebot::msg::PointCloud> sub(*p, "test/cloud", Qos::sensor(), [&](const scenebot::msg::PointCloud& c) {
    const scenebot::msg::PointCloud want = make_cloud(o.points, c.seq);
    if (c == want) {
      ++intact;
    } else {
      std::lock_guard lock(fault_mutex);
      if (first_fault.empty()) {
        std::size_t i = 0;
        while (i < c.points.size() && i < want.points.size() && c.points[i] == want.points[i]) ++i;
        first_fault = "seq " + std::to_string(c.seq) + ": " + std::to_string(c.points.size()) + " points, frame_id '" +
                      c.frame_id + "', stamp " + std::to_string(c.stamp_ns) + ", first differing point " + std::to_string(i);
        if (i < c.points.size()) first_fault += " (y " + std::to_string(c.points[i].y) + ")";
      }
    }
    ++received;
  });
  Handshake hs(*p, "cloud_reader", "cloud_writer");
  if (!sub.wait_for_publishers(1, std::chrono::milliseconds(int(o.timeout_s * 1000)))) {
    std::cout << "cloud-reader: no writer" << std::endl;
    return 2;
  }
  hs.announce();
  scenebot::transport::detail::wait_until([&] { return received.load() >= n; },
                                          std::chrono::milliseconds(int((o.seconds + o.timeout_s) * 1000)));
  std::lock_guard lock(fault_mutex);
  std::cout << "cloud-reader: received " << received.load() << " of " << n << ", intact " << intact.load()
            << (first_fault.empty() ? "" : "; first damaged: " + first_fault) << std::endl;
  return (received.load() == n && intact.load() == n) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scenebot-dds-probe: one end of a cross-process DDS test"};
  Options o;
  std::string mode;
  app.add_option("mode", mode, "server|client|latched-writer|latched-reader|cloud-writer|cloud-reader")->required();
  app.add_option("--dds", o.vendor, "fastdds|cyclonedds");
  app.add_option("--domain", o.domain, "DDS domain id");
  app.add_option("--count", o.count, "samples per type / latched depth");
  app.add_option("--points", o.points, "points per cloud");
  app.add_option("--rate", o.rate_hz, "cloud rate [Hz]");
  app.add_option("--seconds", o.seconds, "cloud stream duration [s]");
  app.add_option("--timeout", o.timeout_s, "give up after [s]");
  CLI11_PARSE(app, argc, argv);
  try {
    if (mode == "server") return run_server(o);
    if (mode == "client") return run_client(o);
    if (mode == "latched-writer") return run_latched_writer(o);
    if (mode == "latched-reader") return run_latched_reader(o);
    if (mode == "cloud-writer") return run_cloud_writer(o);
    if (mode == "cloud-reader") return run_cloud_reader(o);
    std::cerr << "scenebot-dds-probe: unknown mode '" << mode << "'" << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "scenebot-dds-probe: " << e.what() << std::endl;
  }
  return 3;
}
