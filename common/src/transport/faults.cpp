// The transport's fault layer (transport.hpp, "Fault injection"): parsing SCENEBOT_FAULTS and the
// writer wrapper that drops, holds back, delays and duplicates samples before the vendor sees them.
#include <cerrno>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <random>
#include <stdexcept>
#include <thread>

#include "faults.hpp"

namespace scenebot::transport {
namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const auto at = s.find(sep, start);
    out.push_back(s.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start));
    if (at == std::string_view::npos) return out;
    start = at + 1;
  }
}

double parse_probability(const std::string& value, const std::string& where) {
  char* end = nullptr;
  const double p = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !(p >= 0.0 && p <= 1.0)) {
    throw std::invalid_argument(where + ": '" + value + "' is not a probability in [0, 1]");
  }
  return p;
}

long long parse_integer(const std::string& value, const std::string& where, long long lo, long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0' || errno != 0 || v < lo || v > hi) {
    throw std::invalid_argument(where + ": '" + value + "' is not an integer in " + std::to_string(lo) + ".." +
                                std::to_string(hi));
  }
  return v;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

bool FaultRule::matches(const std::string& topic_name) const {
  if (!topic.empty() && topic.back() == '*')
    return topic_name.compare(0, topic.size() - 1, topic, 0, topic.size() - 1) == 0;
  return topic_name == topic;
}

std::string FaultRule::to_string() const {
  std::string s = "topic=" + topic;
  if (drop > 0) s += ",drop=" + number(drop);
  if (reorder > 0) s += ",reorder=" + number(reorder);
  if (delay_ms > 0) s += ",delay_ms=" + std::to_string(delay_ms) + ",delay=" + number(delay);
  if (duplicate > 0) s += ",duplicate=" + number(duplicate);
  s += ",seed=" + std::to_string(seed);
  return s;
}

FaultPlan FaultPlan::parse(std::string_view text) {
  FaultPlan plan;
  int index = 0;
  for (const std::string_view rule_text : split(text, ';')) {
    ++index;
    if (trim(rule_text).empty()) continue;  // "a;;b" and a trailing ';' are fine
    const std::string rule_name = "fault rule " + std::to_string(index);
    FaultRule rule;
    bool have_topic = false, have_delay_p = false;
    for (const std::string_view field : split(rule_text, ',')) {
      const auto eq = field.find('=');
      const std::string key = trim(field.substr(0, eq));
      if (eq == std::string_view::npos || key.empty()) {
        throw std::invalid_argument(rule_name + ": '" + trim(field) + "' is not key=value");
      }
      const std::string value = trim(field.substr(eq + 1));
      const std::string where = rule_name + " field '" + key + "'";
      if (key == "topic") {
        if (value.empty()) throw std::invalid_argument(where + ": empty topic");
        rule.topic = value;
        have_topic = true;
      } else if (key == "drop") {
        rule.drop = parse_probability(value, where);
      } else if (key == "reorder") {
        rule.reorder = parse_probability(value, where);
      } else if (key == "delay") {
        rule.delay = parse_probability(value, where);
        have_delay_p = true;
      } else if (key == "delay_ms") {
        rule.delay_ms = static_cast<int>(parse_integer(value, where, 0, 10000));
      } else if (key == "duplicate") {
        rule.duplicate = parse_probability(value, where);
      } else if (key == "seed") {
        rule.seed = static_cast<std::uint64_t>(parse_integer(value, where, 0, (1ll << 62)));
      } else {
        throw std::invalid_argument(rule_name + ": unknown field '" + key +
                                    "' (topic, drop, reorder, delay_ms, delay, duplicate, seed)");
      }
    }
    if (!have_topic) throw std::invalid_argument(rule_name + ": no 'topic'");
    if (!have_delay_p && rule.delay_ms > 0) rule.delay = 1.0;
    if (have_delay_p && rule.delay > 0 && rule.delay_ms == 0) {
      throw std::invalid_argument(rule_name + " field 'delay': needs delay_ms");
    }
    plan.rules.push_back(std::move(rule));
  }
  return plan;
}

FaultPlan FaultPlan::from_environment() {
  const char* text = std::getenv("SCENEBOT_FAULTS");
  if (text == nullptr || *text == '\0') return {};
  try {
    return parse(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("SCENEBOT_FAULTS: ") + e.what());
  }
}

const FaultRule* FaultPlan::find(const std::string& topic) const {
  for (const auto& rule : rules) {
    if (rule.matches(topic)) return &rule;
  }
  return nullptr;
}

namespace detail {
namespace {

/// The vendor's writer behind the fault rule. Every write to the vendor happens under `mutex_`,
/// from publish() or from the delay thread, so the order on the wire is the order decided here.
class FaultyWriter final : public WriterImpl {
 public:
  FaultyWriter(std::unique_ptr<WriterImpl> inner, FaultRule rule, std::string topic, const SampleOps& ops)
      : inner_(std::move(inner)), rule_(std::move(rule)), topic_(std::move(topic)), ops_(ops), random_(rule_.seed) {
    std::fprintf(stderr, "scenebot transport: FAULT INJECTION on '%s': %s\n", topic_.c_str(),
                 rule_.to_string().c_str());
    if (rule_.delay > 0) thread_ = std::thread([this] { delay_loop(); });
  }
  ~FaultyWriter() override {
    {
      std::lock_guard lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
    for (auto& d : delayed_) ops_.destroy(d.sample);
    if (held_ != nullptr) ops_.destroy(held_);
    const FaultCounts c = fault_counts();
    std::fprintf(stderr,
                 "scenebot transport: faults on '%s': %llu samples, dropped %llu, reordered %llu, delayed %llu, "
                 "duplicated %llu, written %llu\n",
                 topic_.c_str(), static_cast<unsigned long long>(c.samples), static_cast<unsigned long long>(c.dropped),
                 static_cast<unsigned long long>(c.reordered), static_cast<unsigned long long>(c.delayed),
                 static_cast<unsigned long long>(c.duplicated), static_cast<unsigned long long>(c.written));
  }

  bool write(const void* sample) override {
    std::lock_guard lock(mutex_);
    ++counts_.samples;
    if (draw(rule_.drop)) {
      ++counts_.dropped;
      return true;
    }
    if (held_ == nullptr && draw(rule_.reorder)) {
      held_ = ops_.clone(sample);  // written after the next sample
      return true;
    }
    bool ok = pass_on(sample);
    if (held_ != nullptr) {
      ++counts_.reordered;
      ok = pass_on(held_) && ok;
      ops_.destroy(held_);
      held_ = nullptr;
    }
    return ok;
  }
  int matched() const override { return inner_->matched(); }
  FaultCounts fault_counts() const override {
    std::lock_guard lock(mutex_);
    FaultCounts c = counts_;
    c.held = held_ != nullptr ? 1 : 0;
    c.in_delay = delayed_.size();
    return c;
  }

 private:
  struct Delayed {
    std::chrono::steady_clock::time_point due;
    void* sample;
    int copies;
  };

  bool draw(double p) { return p > 0 && std::uniform_real_distribution<double>(0.0, 1.0)(random_) < p; }

  // the delay and duplicate stages (under mutex_)
  bool pass_on(const void* sample) {
    const int copies = draw(rule_.duplicate) ? 2 : 1;
    counts_.duplicated += copies - 1;
    if (draw(rule_.delay)) {
      ++counts_.delayed;
      delayed_.push_back(
          {std::chrono::steady_clock::now() + std::chrono::milliseconds(rule_.delay_ms), ops_.clone(sample), copies});
      wake_.notify_one();
      return true;
    }
    bool ok = true;
    for (int k = 0; k < copies; ++k) ok = write_now(sample) && ok;
    return ok;
  }
  bool write_now(const void* sample) {
    ++counts_.written;
    return inner_->write(sample);
  }

  // one delay for every delayed sample: due times are in publish order, the queue is FIFO
  void delay_loop() {
    std::unique_lock lock(mutex_);
    while (!quit_) {
      if (delayed_.empty()) {
        wake_.wait(lock);
        continue;
      }
      const auto due = delayed_.front().due;
      if (std::chrono::steady_clock::now() < due) {
        wake_.wait_until(lock, due);
        continue;
      }
      Delayed d = delayed_.front();
      delayed_.pop_front();
      for (int k = 0; k < d.copies; ++k) write_now(d.sample);
      ops_.destroy(d.sample);
    }
  }

  std::unique_ptr<WriterImpl> inner_;
  const FaultRule rule_;
  const std::string topic_;
  const SampleOps& ops_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::mt19937_64 random_;
  FaultCounts counts_;
  void* held_ = nullptr;
  std::deque<Delayed> delayed_;
  bool quit_ = false;
  std::thread thread_;
};

}  // namespace

std::unique_ptr<WriterImpl> make_faulty_writer(std::unique_ptr<WriterImpl> inner, const FaultRule& rule,
                                               const std::string& topic, const SampleOps& ops) {
  return std::make_unique<FaultyWriter>(std::move(inner), rule, topic, ops);
}

}  // namespace detail
}  // namespace scenebot::transport
