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
  /// Sensor data too large for one datagram (a 20,000-point LiDAR scan: 400 KB, about 290 UDP
  /// fragments): reliable, keep last 2. Best effort loses a whole sample for one lost fragment
  /// (over a link that drops 1 % of packets, 95 % of the scans); reliable repairs the fragment,
  /// and a newer sample still supersedes an older one (e2e.TwoHosts.LinkFaults).
  static Qos large_sensor() { return {Intent::kCommand, 2}; }
};

/// DDS-Security with the specification's builtin plugins (PKI-DH authentication, Access-Permissions
/// access control, AES-GCM-GMAC cryptography), on either vendor. Off when nothing is set. Either a
/// `directory` written by scripts/security/make_ca.sh plus the `identity` (a service name) to use
/// from it, or the six files given one by one (a file given wins over the directory's). Paths are
/// absolute by the time a participant is created. docs/SECURITY.md.
struct SecurityConfig {
  std::string directory;             ///< make_ca.sh's output: identity_ca.pem, permissions_ca.pem, governance.p7s, IDENTITY/
  std::string identity;              ///< the identity's folder in `directory` (cert.pem, key.pem, permissions.p7s)
  std::string identity_ca;           ///< PEM certificate of the CA that signed every identity
  std::string identity_certificate;  ///< PEM certificate of this participant's identity
  std::string private_key;           ///< PEM private key of that identity (not password-protected)
  std::string permissions_ca;        ///< PEM certificate of the CA that signed governance and permissions
  std::string governance;            ///< S/MIME-signed governance document: the domain's protection rules
  std::string permissions;           ///< S/MIME-signed permissions document of this identity

  bool enabled() const;
  /// The six files, each absolute: the one given, else the directory's file for `identity`.
  /// Throws std::invalid_argument naming the first one that neither names.
  SecurityConfig resolved() const;
  /// SCENEBOT_SECURITY_DIR and SCENEBOT_SECURITY_IDENTITY (either may be unset; off when both are).
  static SecurityConfig from_environment();
  /// Off, or all six files resolved, each a readable, non-empty regular file. Throws
  /// std::invalid_argument naming the field and the file: never a silent fallback to no security.
  void validate() const;
};

/// How a participant reaches its peers. The defaults are the loopback-only configuration that
/// avoids every pitfall DESIGN.md measured (unicast peers on lo, 4 MiB socket buffers, raised
/// participant limits, no shared memory).
struct TransportConfig {
  Vendor vendor = Vendor::kCycloneDds;
  int domain_id = 0;                                ///< 0..232 (RTPS port mapping)
  std::string interface_address = "127.0.0.1";      ///< the only interface used
  std::vector<std::string> peers{"127.0.0.1"};      ///< unicast discovery peers (lo has no multicast)
  /// Discovery also by multicast on `interface_address` (the RTPS default group 239.255.0.1, as
  /// Unitree's SDK and a G1's firmware use it: Cyclone's default discovery). `peers` may then be
  /// empty; unicast peers still given are contacted as well. Off on loopback (lo has no multicast).
  bool multicast = false;
  int socket_buffer_bytes = 4 << 20;                ///< send and receive, both vendors
  int max_participants = 32;                        ///< per domain and host: ports probed per peer
  std::chrono::milliseconds announce_period{500};   ///< participant announcements (SPDP)
  SecurityConfig security;                          ///< DDS-Security; off by default

  /// `base` (the defaults, or what a config file set) overridden by the variables that are set and
  /// not empty: SCENEBOT_DDS (fastdds|cyclonedds), SCENEBOT_DOMAIN (integer), SCENEBOT_INTERFACE
  /// (an IPv4 address), SCENEBOT_PEERS (comma-separated addresses), SCENEBOT_MULTICAST (0|1; 1 with
  /// no SCENEBOT_PEERS and no peers in `base` other than the default: no unicast peers),
  /// SCENEBOT_SECURITY_DIR, SCENEBOT_SECURITY_IDENTITY. The environment wins over a file, a command-line flag over both
  /// (config::choose_transport, the one rule every binary follows). Throws std::invalid_argument
  /// naming the variable and its bad value.
  static TransportConfig from_environment(TransportConfig base);
  static TransportConfig from_environment() { return from_environment(TransportConfig{}); }
  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// The Cyclone DDS configuration (CYCLONEDDS_URI XML) the Cyclone backend builds from `config`,
/// for running Cyclone's own tools (ddsperf) with the same settings.
std::string cyclone_config_xml(const TransportConfig& config);

/// Fault injection, for tests: a Publisher whose topic a rule names drops, duplicates, delays or
/// reorders its samples before the vendor sees them. Applied in the vendor-neutral layer (the
/// Publisher's write path), so it works on both vendors and in every service process, unchanged:
///
///   SCENEBOT_FAULTS="topic=rt/lowcmd,drop=0.2,duplicate=0.1,delay_ms=30,delay=0.5,reorder=0.1,seed=3"
///
/// Rules are separated by ';', their fields by ','. Fields (probabilities in [0, 1], default 0):
///   topic=NAME    required: the topic name, or a prefix ending in '*' ("rt/scenebot/*", "*")
///   drop=P        the sample is not written (publish() still returns true: the wire lost it)
///   reorder=P     the sample is held back and written right after the next one (adjacent swap;
///                 held when the publisher is destroyed, it is never written)
///   delay_ms=D    the sample is written D ms late (0..10000), from a thread of this publisher
///   delay=P       the fraction of samples delayed by delay_ms (default 1 when delay_ms is given)
///   duplicate=P   the sample is written twice
///   seed=N        the random stream (default 1): the same seed faults the same samples
/// Per sample, in that order: a dropped sample is neither held, delayed nor duplicated. The first
/// rule that names a topic applies. Every faulty publisher says so on stderr when it is created and
/// prints its counts when it is destroyed. Off (no variable, or empty): the vendor's writer is used
/// as it is, with no wrapper and no cost. Subscribers are never faulted.
struct FaultRule {
  std::string topic;          ///< exact name, or a prefix ending in '*'
  double drop = 0;            ///< probability, [0, 1]
  double reorder = 0;         ///< probability, [0, 1]
  double delay = 0;           ///< probability, [0, 1]
  int delay_ms = 0;           ///< 0..10000
  double duplicate = 0;       ///< probability, [0, 1]
  std::uint64_t seed = 1;

  bool matches(const std::string& topic_name) const;
  /// "topic=rt/lowcmd,drop=0.2,...": the fields that are set.
  std::string to_string() const;
};

/// What each faulty publisher did (counts since it was created).
struct FaultCounts {
  std::uint64_t samples = 0;     ///< publish() calls
  std::uint64_t dropped = 0;
  std::uint64_t reordered = 0;   ///< samples held back and written after their successor
  std::uint64_t delayed = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t written = 0;     ///< samples handed to the vendor (duplicates included)
  std::uint64_t held = 0;        ///< 1 while a sample waits for its successor (reorder)
  std::uint64_t in_delay = 0;    ///< delayed samples not written yet
};

struct FaultPlan {
  std::vector<FaultRule> rules;

  /// Parses the SCENEBOT_FAULTS syntax above; throws std::invalid_argument naming the rule and field.
  static FaultPlan parse(std::string_view text);
  /// SCENEBOT_FAULTS, or no rules when it is unset or empty. Throws as parse(), naming the variable.
  static FaultPlan from_environment();
  /// The first rule naming `topic`, or nullptr.
  const FaultRule* find(const std::string& topic) const;
  bool empty() const { return rules.empty(); }
};

namespace detail {

class WriterImpl {
 public:
  virtual ~WriterImpl() = default;
  virtual bool write(const void* neutral_sample) = 0;
  virtual int matched() const = 0;
  /// The fault layer's counts; all zero for a vendor's own writer.
  virtual FaultCounts fault_counts() const { return {}; }
};

class ReaderImpl {
 public:
  virtual ~ReaderImpl() = default;
  /// Takes the oldest unread sample into `neutral_sample`; false when none is left.
  virtual bool take(void* neutral_sample) = 0;
  virtual int matched() const = 0;
};

/// Copies and frees a neutral sample of a Publisher's type (the fault layer holds samples back).
struct SampleOps {
  void* (*clone)(const void* sample);
  void (*destroy)(void* sample);
};
template <class T>
const SampleOps& sample_ops() {
  static const SampleOps ops{[](const void* s) -> void* { return new T(*static_cast<const T*>(s)); },
                             [](void* s) { delete static_cast<T*>(s); }};
  return ops;
}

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
  /// Fault injection from SCENEBOT_FAULTS (FaultPlan::from_environment(); off when unset).
  static std::unique_ptr<Participant> create(const TransportConfig& config);
  /// As above, with the fault rules given here instead of the environment's (tests).
  static std::unique_ptr<Participant> create(const TransportConfig& config, FaultPlan faults);

  const TransportConfig& config() const { return config_; }
  Vendor vendor() const { return config_.vendor; }
  const FaultPlan& faults() const { return faults_; }
  detail::ParticipantImpl& impl() { return *impl_; }
  /// The vendor's writer, inside the fault layer when a fault rule names `topic` (Publisher uses this).
  std::unique_ptr<detail::WriterImpl> create_writer(const msg::TypeOps& type, const std::string& topic, const Qos& qos,
                                                    const detail::SampleOps& sample);

 private:
  Participant(TransportConfig config, FaultPlan faults, std::unique_ptr<detail::ParticipantImpl> impl);
  TransportConfig config_;
  FaultPlan faults_;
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
        impl_(participant.create_writer(dds_type_ops(static_cast<const T*>(nullptr)), detail::checked_topic(topic),
                                        qos, detail::sample_ops<T>())) {}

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
  /// What the fault layer did to this publisher's samples (all zero when no fault rule names its topic).
  FaultCounts fault_counts() const { return impl_->fault_counts(); }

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
  // Callbacks run one at a time, on whichever thread drains. Fast DDS calls on_data_available with its
  // reader's mutex held, so its thread must never block on callback_mutex_ while another thread holds
  // that and waits in take() for the reader's mutex (the lock-order inversion TSan reported between
  // this constructor's drain and the listener): a drain that finds the lock taken leaves `pending_`
  // to the holder, which drains again before it returns.
  void drain() {
    pending_.store(true);
    std::unique_lock lock(callback_mutex_, std::try_to_lock);
    while (lock.owns_lock()) {
      pending_.store(false);
      detail::ReaderImpl* reader = ready_.load(std::memory_order_acquire);
      if (reader == nullptr) return;
      while (reader->take(&callback_scratch_)) {
        received_.fetch_add(1, std::memory_order_relaxed);
        callback_(callback_scratch_);
      }
      lock.unlock();
      if (!pending_.load() || !lock.try_lock()) return;
    }
  }

  std::string topic_;
  Callback callback_;
  std::mutex callback_mutex_;
  std::atomic<bool> pending_{false};  // a drain found callback_mutex_ taken
  T scratch_{};
  T callback_scratch_{};
  std::atomic<std::uint64_t> received_{0};
  std::unique_ptr<detail::ReaderImpl> impl_;
  std::atomic<detail::ReaderImpl*> ready_{nullptr};  // set once impl_ is complete, cleared on destruction
};

}  // namespace scenebot::transport
