#pragma once
// SceneBot's typed DDS transport: one API over Fast DDS and Cyclone DDS, chosen at run time.
//
//   auto participant = Participant::create(TransportConfig::from_environment());
//   Publisher<scenebot::msg::RootState> pub(*participant, topics::kRootState, Qos::sensor());
//   Subscriber<scenebot::msg::RootState> sub(*participant, topics::kRootState, Qos::sensor(),
//                                            [](const auto& s) { ... });   // or sub.take_latest(s)
//
// No vendor header appears here; the message structs are the neutral ones generated from idl/.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "scenebot/msg/type_ops.hpp"

namespace scenebot::transport {

/// A DDS implementation. Both speak RTPS and interoperate for SceneBot's @final, XCDR1 types.
enum class Vendor { kFastDds, kCycloneDds };

std::string_view to_string(Vendor vendor);
/// Parses "fastdds" or "cyclonedds"; throws std::invalid_argument naming the bad value.
Vendor parse_vendor(std::string_view name);
/// The backends this build contains.
std::vector<Vendor> available_vendors();

/// QoS by intent (DESIGN.md): what a sample is for decides how it travels.
enum class Intent {
  kSensor,   ///< best effort, keep last 1, volatile: a late sample is worthless
  kCommand,  ///< reliable, keep last `depth`, volatile: a command sent once arrives, a newer one supersedes it
  kLatched,  ///< reliable, transient local, keep last `depth`: late joiners get the last `depth` samples
  kBatch,    ///< reliable, keep all, volatile: nothing may be dropped
};

struct Qos {
  Intent intent = Intent::kSensor;
  int depth = 1;  ///< history depth for keep-last intents (>= 1)

  static Qos sensor() { return {Intent::kSensor, 1}; }
  static Qos command(int depth = 1) { return {Intent::kCommand, depth}; }
  static Qos latched(int depth = 1) { return {Intent::kLatched, depth}; }
  static Qos batch() { return {Intent::kBatch, 1}; }
};

/// How a participant reaches its peers. The defaults are the loopback-only configuration that
/// avoids every pitfall DESIGN.md measured (unicast peers on lo, 4 MiB socket buffers, raised
/// participant limits, no shared memory).
struct TransportConfig {
  Vendor vendor = Vendor::kCycloneDds;
  int domain_id = 0;                                ///< 0..232 (RTPS port mapping)
  std::string interface_address = "127.0.0.1";      ///< the only interface used
  std::vector<std::string> peers{"127.0.0.1"};      ///< unicast discovery peers (lo has no multicast)
  int socket_buffer_bytes = 4 << 20;                ///< send and receive, both vendors
  int max_participants = 32;                        ///< per domain and host: ports probed per peer
  std::chrono::milliseconds announce_period{500};   ///< participant announcements (SPDP)

  /// Defaults overridden by SCENEBOT_DDS (fastdds|cyclonedds) and SCENEBOT_DOMAIN (integer).
  /// Throws std::invalid_argument naming the variable and its bad value.
  static TransportConfig from_environment();
  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// The Cyclone DDS configuration (CYCLONEDDS_URI XML) the Cyclone backend builds from `config`,
/// for running Cyclone's own tools (ddsperf) with the same settings.
std::string cyclone_config_xml(const TransportConfig& config);

namespace detail {

class WriterImpl {
 public:
  virtual ~WriterImpl() = default;
  virtual bool write(const void* neutral_sample) = 0;
  virtual int matched() const = 0;
};

class ReaderImpl {
 public:
  virtual ~ReaderImpl() = default;
  /// Takes the oldest unread sample into `neutral_sample`; false when none is left.
  virtual bool take(void* neutral_sample) = 0;
  virtual int matched() const = 0;
};

class ParticipantImpl {
 public:
  virtual ~ParticipantImpl() = default;
  virtual std::unique_ptr<WriterImpl> create_writer(const msg::TypeOps& type, const std::string& topic,
                                                    const Qos& qos) = 0;
  /// `on_data` (may be empty) is called on the vendor's thread whenever samples arrive.
  virtual std::unique_ptr<ReaderImpl> create_reader(const msg::TypeOps& type, const std::string& topic,
                                                    const Qos& qos, std::function<void()> on_data) = 0;
};

bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout);
/// Both vendors accept letters, digits, '_' and '/' (Cyclone refuses the rest with a bare
/// "bad parameter"). Returns `topic`, or throws std::invalid_argument naming it.
const std::string& checked_topic(const std::string& topic);

}  // namespace detail

/// One DDS domain participant of either vendor. Thread-safe; share it among a process's endpoints.
/// Destroy endpoints before their participant.
class Participant {
 public:
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  ~Participant();

  /// Throws std::invalid_argument for a bad config, std::runtime_error when the vendor refuses.
  static std::unique_ptr<Participant> create(const TransportConfig& config);

  const TransportConfig& config() const { return config_; }
  Vendor vendor() const { return config_.vendor; }
  detail::ParticipantImpl& impl() { return *impl_; }

 private:
  Participant(TransportConfig config, std::unique_ptr<detail::ParticipantImpl> impl);
  TransportConfig config_;
  std::unique_ptr<detail::ParticipantImpl> impl_;
};

/// Writes samples of wire type T on one topic.
template <class T>
class Publisher {
 public:
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;
  Publisher(Participant& participant, const std::string& topic, const Qos& qos)
      : topic_(topic),
        impl_(participant.impl().create_writer(dds_type_ops(static_cast<const T*>(nullptr)),
                                               detail::checked_topic(topic), qos)) {}

  /// False if the vendor refused the sample (never blocks longer than the reliable queue allows).
  bool publish(const T& sample) {
    const bool ok = impl_->write(&sample);
    if (ok) published_.fetch_add(1, std::memory_order_relaxed);
    return ok;
  }
  /// Subscribers currently matched. One-sided: a match here does not mean the reader has matched us.
  int matched() const { return impl_->matched(); }
  /// Waits until at least `count` subscribers are matched.
  bool wait_for_subscribers(int count, std::chrono::milliseconds timeout) const {
    return detail::wait_until([&] { return matched() >= count; }, timeout);
  }
  std::uint64_t published() const { return published_.load(std::memory_order_relaxed); }
  const std::string& topic() const { return topic_; }

 private:
  std::string topic_;
  std::unique_ptr<detail::WriterImpl> impl_;
  std::atomic<std::uint64_t> published_{0};
};

/// Reads samples of wire type T on one topic, by callback (called on the vendor's receive thread)
/// or by polling with take_latest() (for control loops).
template <class T>
class Subscriber {
 public:
  using Callback = std::function<void(const T&)>;

  Subscriber(Participant& participant, const std::string& topic, const Qos& qos, Callback callback = {})
      : topic_(topic), callback_(std::move(callback)) {
    std::function<void()> on_data;
    if (callback_) on_data = [this] { drain(); };
    impl_ = participant.impl().create_reader(dds_type_ops(static_cast<const T*>(nullptr)),
                                             detail::checked_topic(topic), qos, std::move(on_data));
    ready_.store(impl_.get(), std::memory_order_release);
    if (callback_) drain();  // samples that arrived before the reader was ready
  }
  ~Subscriber() {
    {
      std::lock_guard lock(callback_mutex_);  // waits for a callback in flight
      ready_.store(nullptr, std::memory_order_release);
    }
    impl_.reset();
  }
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  /// Polling mode: the newest unread sample into `out`, discarding older unread ones.
  /// Returns false (leaving `out` as it was) when nothing new arrived.
  bool take_latest(T& out) {
    bool got = false;
    while (impl_->take(&scratch_)) got = true;
    if (got) {
      out = scratch_;
      received_.fetch_add(1, std::memory_order_relaxed);
    }
    return got;
  }
  /// Polling mode: every unread sample, oldest first.
  std::vector<T> take_all() {
    std::vector<T> out;
    while (impl_->take(&scratch_)) out.push_back(scratch_);
    received_.fetch_add(out.size(), std::memory_order_relaxed);
    return out;
  }
  int matched() const { return impl_->matched(); }
  bool wait_for_publishers(int count, std::chrono::milliseconds timeout) const {
    return detail::wait_until([&] { return matched() >= count; }, timeout);
  }
  /// Samples handed to the callback or returned by take_latest/take_all.
  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  const std::string& topic() const { return topic_; }

 private:
  void drain() {
    std::lock_guard lock(callback_mutex_);
    detail::ReaderImpl* reader = ready_.load(std::memory_order_acquire);
    if (reader == nullptr) return;
    while (reader->take(&callback_scratch_)) {
      received_.fetch_add(1, std::memory_order_relaxed);
      callback_(callback_scratch_);
    }
  }

  std::string topic_;
  Callback callback_;
  std::mutex callback_mutex_;
  T scratch_{};
  T callback_scratch_{};
  std::atomic<std::uint64_t> received_{0};
  std::unique_ptr<detail::ReaderImpl> impl_;
  std::atomic<detail::ReaderImpl*> ready_{nullptr};  // set once impl_ is complete, cleared on destruction
};

}  // namespace scenebot::transport
