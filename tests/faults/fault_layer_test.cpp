// The transport's fault layer (transport.hpp, "Fault injection"). FaultPlan.*: the SCENEBOT_FAULTS
// syntax, every bad field refused by name. FaultLayer.*: over loopback DDS on one vendor (writer and
// reader in two participants of this process, reliable keep-all so DDS itself loses nothing), the
// rates counted at the reader: dropped, duplicated, reordered and delayed samples against the
// configured probability (bounds of +-5 binomial standard deviations) and against the writer's own
// counts (exact). Reads SCENEBOT_TEST_DOMAIN and SCENEBOT_TEST_DDS (default cyclonedds).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <regex>
#include <thread>
#include <vector>

#include "scenebot/msg/scenebot.hpp"
#include "scenebot/transport/transport.hpp"

namespace st = scenebot::transport;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

void expect_refused(const std::string& text, const std::string& pattern) {
  try {
    st::FaultPlan::parse(text);
    ADD_FAILURE() << "'" << text << "' was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern))) << "'" << text << "': " << e.what();
  }
}

int test_domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 97;
}
st::Vendor test_vendor() {
  const char* v = std::getenv("SCENEBOT_TEST_DDS");
  return v != nullptr && *v != '\0' ? st::parse_vendor(v) : st::Vendor::kCycloneDds;
}

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

// What the reader got: every sample's seq in arrival order, and its latency from the stamp the
// writer put in it (steady clock, this process).
struct Arrivals {
  std::mutex mutex;
  std::vector<std::uint64_t> seqs;
  std::vector<std::int64_t> latency_ns;
  std::size_t size() {
    std::lock_guard lock(mutex);
    return seqs.size();
  }
};

// A writer with `rule` and a plain reader on one topic, matched both ways. Publishes `n` samples
// with seq 1..n (paced every `period`), then waits until the reader has all that the fault layer
// handed to DDS.
struct Outcome {
  st::FaultCounts counts;
  std::vector<std::uint64_t> seqs;
  std::vector<std::int64_t> latency_ns;
};

Outcome deliver(const std::string& rule, int n, std::chrono::microseconds period) {
  st::TransportConfig config;
  config.vendor = test_vendor();
  config.domain_id = test_domain();
  auto writer_side = st::Participant::create(config, st::FaultPlan::parse(rule));
  auto reader_side = st::Participant::create(config, st::FaultPlan{});
  Arrivals arrivals;
  st::Subscriber<scenebot::msg::JointTargets> sub(
      *reader_side, "rt/scenebot/fault_test", st::Qos::batch(), [&](const scenebot::msg::JointTargets& t) {
        const std::int64_t now = steady_ns();
        std::lock_guard lock(arrivals.mutex);
        arrivals.seqs.push_back(t.seq);
        arrivals.latency_ns.push_back(now - static_cast<std::int64_t>(t.stamp_ns));
      });
  st::Publisher<scenebot::msg::JointTargets> pub(*writer_side, "rt/scenebot/fault_test", st::Qos::batch());
  EXPECT_TRUE(pub.wait_for_subscribers(1, 20s));
  EXPECT_TRUE(sub.wait_for_publishers(1, 20s));
  std::this_thread::sleep_for(200ms);  // both sides' matches settle (one-sided "matched")
  auto next = Clock::now();
  for (int i = 1; i <= n; ++i) {
    scenebot::msg::JointTargets t;
    t.seq = static_cast<std::uint64_t>(i);
    t.stamp_ns = static_cast<std::uint64_t>(steady_ns());
    EXPECT_TRUE(pub.publish(t));
    next += period;
    std::this_thread::sleep_until(next);
  }
  Outcome r;
  // everything the layer will write is written once the delay queue is empty; then wait at the reader
  EXPECT_TRUE(st::detail::wait_until(
      [&] {
        const auto c = pub.fault_counts();
        const std::uint64_t expected = c.samples == 0 ? pub.published() : c.written;  // no layer: all
        return c.in_delay == 0 && arrivals.size() >= expected;
      },
      20s))
      << "reader has " << arrivals.size() << " of " << pub.fault_counts().written << " written";
  std::this_thread::sleep_for(100ms);  // a straggler would show as more arrivals than written
  r.counts = pub.fault_counts();
  // the layer's own bookkeeping: every sample is dropped, held back (the last one only) or written
  // once or twice
  EXPECT_EQ(r.counts.written + r.counts.dropped + r.counts.held, r.counts.samples + r.counts.duplicated);
  std::lock_guard lock(arrivals.mutex);
  r.seqs = arrivals.seqs;
  r.latency_ns = arrivals.latency_ns;
  return r;
}

// +-5 standard deviations of a binomial(n, p) count
void expect_binomial(std::uint64_t count, int n, double p, const char* what) {
  const double mean = n * p, sd = std::sqrt(n * p * (1 - p));
  EXPECT_GE(static_cast<double>(count), mean - 5 * sd) << what << ": " << count << " of " << n << ", p " << p;
  EXPECT_LE(static_cast<double>(count), mean + 5 * sd) << what << ": " << count << " of " << n << ", p " << p;
}

}  // namespace

TEST(FaultPlan, ParsesEveryFieldAndSeveralRules) {
  const auto plan = st::FaultPlan::parse(
      "topic=rt/lowcmd,drop=0.2,duplicate=0.1,delay_ms=30,reorder=0.05,seed=3; topic=rt/scenebot/*, delay_ms=5, "
      "delay=0.5;");
  ASSERT_EQ(plan.rules.size(), 2u);
  const auto& a = plan.rules[0];
  EXPECT_EQ(a.topic, "rt/lowcmd");
  EXPECT_DOUBLE_EQ(a.drop, 0.2);
  EXPECT_DOUBLE_EQ(a.duplicate, 0.1);
  EXPECT_DOUBLE_EQ(a.reorder, 0.05);
  EXPECT_EQ(a.delay_ms, 30);
  EXPECT_DOUBLE_EQ(a.delay, 1.0) << "delay_ms alone delays every sample";
  EXPECT_EQ(a.seed, 3u);
  EXPECT_DOUBLE_EQ(plan.rules[1].delay, 0.5);
  EXPECT_EQ(plan.find("rt/lowcmd"), &plan.rules[0]);
  EXPECT_EQ(plan.find("rt/scenebot/joint_targets"), &plan.rules[1]);
  EXPECT_EQ(plan.find("rt/lowstate"), nullptr);
  EXPECT_EQ(plan.find("rt/lowcmd2"), nullptr) << "a name without '*' is exact";
  EXPECT_TRUE(st::FaultPlan::parse("").empty());
  EXPECT_TRUE(st::FaultPlan::parse(" ; ").empty());
  EXPECT_TRUE(st::FaultPlan::parse("topic=*").find("anything"));
}

TEST(FaultPlan, RefusesEachBadFieldByName) {
  expect_refused("drop=0.2", "fault rule 1: no 'topic'");
  expect_refused("topic=a;topic=b,dorp=0.1", "fault rule 2: unknown field 'dorp'");
  expect_refused("topic=a,drop=1.5", "field 'drop': '1.5' is not a probability");
  expect_refused("topic=a,drop=-0.1", "field 'drop'");
  expect_refused("topic=a,drop=nan", "field 'drop'");
  expect_refused("topic=a,duplicate=x", "field 'duplicate'");
  expect_refused("topic=a,reorder=", "field 'reorder'");
  expect_refused("topic=a,delay_ms=20000", "field 'delay_ms': '20000' is not an integer in 0..10000");
  expect_refused("topic=a,delay_ms=3.5", "field 'delay_ms'");
  expect_refused("topic=a,delay=0.5", "field 'delay': needs delay_ms");
  expect_refused("topic=a,seed=-1", "field 'seed'");
  expect_refused("topic=a,drop", "'drop' is not key=value");
  expect_refused("topic=", "field 'topic': empty topic");
}

TEST(FaultPlan, EnvironmentVariableIsReadAndNamedInErrors) {
  setenv("SCENEBOT_FAULTS", "topic=rt/lowstate,drop=0.5", 1);
  EXPECT_EQ(st::FaultPlan::from_environment().rules.size(), 1u);
  setenv("SCENEBOT_FAULTS", "topic=rt/lowstate,drop=2", 1);
  try {
    st::FaultPlan::from_environment();
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SCENEBOT_FAULTS: fault rule 1 field 'drop'"), std::string::npos) << e.what();
  }
  // a participant refuses to start on a bad plan rather than run without the faults asked for
  st::TransportConfig config;
  config.domain_id = test_domain();
  EXPECT_THROW(st::Participant::create(config), std::invalid_argument);
  setenv("SCENEBOT_FAULTS", "", 1);
  EXPECT_TRUE(st::FaultPlan::from_environment().empty());
  unsetenv("SCENEBOT_FAULTS");
  EXPECT_TRUE(st::FaultPlan::from_environment().empty());
}

// Off: no wrapper, nothing counted, every sample through in order.
TEST(FaultLayer, OffOrOtherTopicLeavesSamplesAlone) {
  const Outcome r = deliver("topic=rt/some/other_topic,drop=1", 300, 1ms);
  EXPECT_EQ(r.counts.samples, 0u) << "a publisher no rule names has no fault layer";
  ASSERT_EQ(r.seqs.size(), 300u);
  for (std::size_t i = 0; i < r.seqs.size(); ++i) EXPECT_EQ(r.seqs[i], i + 1);
}

TEST(FaultLayer, DropsAtTheConfiguredRate) {
  const int n = 2000;
  const Outcome r = deliver("topic=rt/scenebot/fault_test,drop=0.2,seed=3", n, 500us);
  EXPECT_EQ(r.counts.samples, static_cast<std::uint64_t>(n));
  expect_binomial(r.counts.dropped, n, 0.2, "dropped");
  EXPECT_EQ(r.counts.written, n - r.counts.dropped);
  EXPECT_EQ(r.seqs.size(), r.counts.written) << "reliable keep-all: the reader gets every written sample";
  EXPECT_TRUE(std::is_sorted(r.seqs.begin(), r.seqs.end()));
  EXPECT_EQ(std::adjacent_find(r.seqs.begin(), r.seqs.end()), r.seqs.end()) << "no duplicates";
}

TEST(FaultLayer, DuplicatesAtTheConfiguredRate) {
  const int n = 2000;
  const Outcome r = deliver("topic=rt/scenebot/fault_test,duplicate=0.1,seed=4", n, 500us);
  expect_binomial(r.counts.duplicated, n, 0.1, "duplicated");
  EXPECT_EQ(r.seqs.size(), n + r.counts.duplicated);
  std::map<std::uint64_t, int> seen;
  for (auto s : r.seqs) ++seen[s];
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(n)) << "every sample arrived";
  std::uint64_t twice = 0;
  for (const auto& [seq, k] : seen) {
    EXPECT_LE(k, 2) << "seq " << seq;
    twice += k == 2;
  }
  EXPECT_EQ(twice, r.counts.duplicated) << "counted at the reader as at the writer";
}

TEST(FaultLayer, ReordersAdjacentSamplesAtTheConfiguredRate) {
  const int n = 2000;
  const Outcome r = deliver("topic=rt/scenebot/fault_test,reorder=0.1,seed=5", n, 500us);
  // a sample is held with p 0.1 when none is held: about n p / (1 + p) swaps
  expect_binomial(r.counts.reordered, n, 0.1 / 1.1, "reordered");
  ASSERT_GE(r.seqs.size(), static_cast<std::size_t>(n - 1)) << "only a sample held at the very end may be missing";
  std::uint64_t swaps = 0;
  for (std::size_t i = 0; i + 1 < r.seqs.size(); ++i) {
    if (r.seqs[i] > r.seqs[i + 1]) {
      ++swaps;
      EXPECT_EQ(r.seqs[i], r.seqs[i + 1] + 1) << "only adjacent samples swap";
    }
  }
  EXPECT_EQ(swaps, r.counts.reordered);
  std::vector<std::uint64_t> sorted = r.seqs;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "reordering loses and repeats nothing";
}

TEST(FaultLayer, DelaysEverySampleByAtLeastDelayMs) {
  const int n = 500;
  const Outcome r = deliver("topic=rt/scenebot/fault_test,delay_ms=150", n, 1ms);
  EXPECT_EQ(r.counts.delayed, static_cast<std::uint64_t>(n));
  ASSERT_EQ(r.seqs.size(), static_cast<std::size_t>(n));
  EXPECT_TRUE(std::is_sorted(r.seqs.begin(), r.seqs.end())) << "one delay for all: order kept";
  const auto min_latency = *std::min_element(r.latency_ns.begin(), r.latency_ns.end());
  EXPECT_GE(min_latency, 150'000'000) << "a sample arrived before its delay";
}

TEST(FaultLayer, DelaysAFractionAndSoReorders) {
  const int n = 1000;
  const Outcome r = deliver("topic=rt/scenebot/fault_test,delay_ms=300,delay=0.3,seed=6", n, 1ms);
  expect_binomial(r.counts.delayed, n, 0.3, "delayed");
  ASSERT_EQ(r.seqs.size(), static_cast<std::size_t>(n));
  // every delayed sample is at least 300 ms late; an undelayed one on loopback is far quicker, so
  // the late ones are the delayed ones (a little slack for a starved machine)
  const auto late = static_cast<std::uint64_t>(
      std::count_if(r.latency_ns.begin(), r.latency_ns.end(), [](std::int64_t l) { return l >= 300'000'000; }));
  EXPECT_GE(late, r.counts.delayed);
  EXPECT_LE(late, r.counts.delayed + n / 50);
  EXPECT_FALSE(std::is_sorted(r.seqs.begin(), r.seqs.end())) << "undelayed samples overtake delayed ones";
}

TEST(FaultLayer, SameSeedFaultsTheSameSamples) {
  const Outcome a = deliver("topic=rt/scenebot/fault_test,drop=0.3,seed=11", 400, 500us);
  const Outcome b = deliver("topic=rt/scenebot/fault_test,drop=0.3,seed=11", 400, 500us);
  const Outcome c = deliver("topic=rt/scenebot/fault_test,drop=0.3,seed=12", 400, 500us);
  EXPECT_EQ(a.seqs, b.seqs);
  EXPECT_NE(a.seqs, c.seqs);
}
