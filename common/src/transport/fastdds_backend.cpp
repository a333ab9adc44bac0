// Fast DDS 2.9 backend. Configured in code, not XML, so that nothing in the environment
// (FASTRTPS_DEFAULT_PROFILES_FILE, a stray DEFAULT_FASTRTPS_PROFILES.xml) changes it silently.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <map>
#include <mutex>
#include <stdexcept>

#include "backends.hpp"

namespace scenebot::transport::detail {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::Duration_t;

Duration_t to_duration(std::chrono::nanoseconds ns) {
  return Duration_t(static_cast<int32_t>(ns.count() / 1'000'000'000),
                    static_cast<uint32_t>(ns.count() % 1'000'000'000));
}

// The parts of writer and reader QoS that follow from the intent.
template <class EndpointQos>
void apply_intent(EndpointQos& q, const Qos& qos) {
  const bool reliable = qos.intent != Intent::kSensor;
  q.reliability().kind = reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind =
      qos.intent == Intent::kLatched ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  if (qos.intent == Intent::kBatch) {
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  } else {
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = qos.depth;
  }
  q.resource_limits().max_samples = std::max(q.resource_limits().max_samples, qos.depth * 4);
  q.resource_limits().max_samples_per_instance = std::max(q.resource_limits().max_samples_per_instance, qos.depth);
  // Unbounded sequences (point clouds, trajectory batches) need payloads that grow.
  q.endpoint().history_memory_policy = frtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  // Data sharing would put segments in /dev/shm that a killed process leaves behind.
  q.data_sharing().off();
}

class FastWriter final : public WriterImpl {
 public:
  FastWriter(fdds::Publisher* publisher, fdds::DataWriter* writer, const msg::FastTypeOps& ops)
      : publisher_(publisher), writer_(writer), ops_(ops), sample_(ops.new_sample()) {}
  ~FastWriter() override {
    publisher_->delete_datawriter(writer_);
    ops_.delete_sample(sample_);
  }
  bool write(const void* neutral) override {
    std::lock_guard lock(mutex_);
    ops_.to_wire(neutral, sample_);
    return writer_->write(sample_);
  }
  int matched() const override {
    fdds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

 private:
  fdds::Publisher* publisher_;
  fdds::DataWriter* writer_;
  const msg::FastTypeOps& ops_;
  std::mutex mutex_;
  void* sample_;
};

class FastReader final : public ReaderImpl, private fdds::DataReaderListener {
 public:
  FastReader(fdds::Subscriber* subscriber, const msg::FastTypeOps& ops, std::function<void()> on_data)
      : subscriber_(subscriber), ops_(ops), on_data_(std::move(on_data)), sample_(ops.new_sample()) {}
  void attach(fdds::DataReader* reader) { reader_ = reader; }
  fdds::DataReaderListener* listener() { return on_data_ ? this : nullptr; }
  ~FastReader() override {
    if (reader_ != nullptr) {  // null when the vendor refused the reader (e.g. DDS-Security permissions)
      reader_->set_listener(nullptr);
      subscriber_->delete_datareader(reader_);
    }
    ops_.delete_sample(sample_);
  }
  bool take(void* neutral) override {
    std::lock_guard lock(mutex_);
    fdds::SampleInfo info;
    while (reader_->take_next_sample(sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ops_.from_wire(sample_, neutral);
      return true;
    }
    return false;
  }
  int matched() const override {
    fdds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }

 private:
  void on_data_available(fdds::DataReader*) override { on_data_(); }

  fdds::Subscriber* subscriber_;
  fdds::DataReader* reader_ = nullptr;
  const msg::FastTypeOps& ops_;
  std::function<void()> on_data_;
  std::mutex mutex_;
  void* sample_;
};

// DDS-Security: the builtin plugins, their files as file:// URIs (Fast DDS 2.9 property names).
void add_security(fdds::DomainParticipantQos& pqos, const SecurityConfig& s) {
  auto& props = pqos.properties().properties();
  auto add = [&](const std::string& name, const std::string& value) { props.emplace_back(name, value); };
  add("dds.sec.auth.plugin", "builtin.PKI-DH");
  add("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + s.identity_ca);
  add("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + s.identity_certificate);
  add("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + s.private_key);
  add("dds.sec.access.plugin", "builtin.Access-Permissions");
  add("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + s.permissions_ca);
  add("dds.sec.access.builtin.Access-Permissions.governance", "file://" + s.governance);
  add("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + s.permissions);
  add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

// Fast DDS says why on its log (stdout); name the files so the reader knows where to look.
std::string security_hint(const SecurityConfig& s) {
  return " with DDS-Security (identity certificate " + s.identity_certificate + ", permissions " + s.permissions +
         ", governance " + s.governance +
         "): a certificate or document that does not verify against its CA, a key that does not match the "
         "certificate, or a permissions document that does not grant this domain (Fast DDS logs which)";
}

class FastParticipant final : public ParticipantImpl {
 public:
  explicit FastParticipant(const TransportConfig& config) {
    fdds::DomainParticipantQos pqos = fdds::PARTICIPANT_QOS_DEFAULT;
    pqos.name("scenebot");
    // Only our UDPv4 transport: no shared memory (it leaves files in /dev/shm after a kill).
    pqos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->sendBufferSize = static_cast<uint32_t>(config.socket_buffer_bytes);
    udp->receiveBufferSize = static_cast<uint32_t>(config.socket_buffer_bytes);
    udp->interfaceWhiteList = {config.interface_address};
    // Default 4: a fifth participant on the host would never be discovered over unicast.
    udp->maxInitialPeersRange = static_cast<uint32_t>(config.max_participants);
    pqos.transport().user_transports.push_back(udp);
    pqos.transport().send_socket_buffer_size = static_cast<uint32_t>(config.socket_buffer_bytes);
    pqos.transport().listen_socket_buffer_size = static_cast<uint32_t>(config.socket_buffer_bytes);

    auto& builtin = pqos.wire_protocol().builtin;
    for (const auto& peer : config.peers) {
      frtps::Locator_t locator;
      locator.kind = LOCATOR_KIND_UDPv4;
      if (!frtps::IPLocator::setIPv4(locator, peer)) {
        throw std::invalid_argument("transport config: peer '" + peer + "' is not an IPv4 address");
      }
      builtin.initialPeersList.push_back(locator);
    }
    frtps::Locator_t unicast;
    unicast.kind = LOCATOR_KIND_UDPv4;
    frtps::IPLocator::setIPv4(unicast, config.interface_address);
    builtin.metatrafficUnicastLocatorList.push_back(unicast);
    pqos.wire_protocol().default_unicast_locator_list.push_back(unicast);
    builtin.avoid_builtin_multicast = true;  // multicast, when on, for participant discovery only
    if (config.multicast) {
      // the RTPS default discovery group and port (239.255.0.1, 7400 + 250 d): where Cyclone's
      // default discovery, and so a G1's firmware, announces and listens
      frtps::Locator_t group;
      group.kind = LOCATOR_KIND_UDPv4;
      frtps::IPLocator::setIPv4(group, "239.255.0.1");
      group.port = static_cast<uint32_t>(7400 + 250 * config.domain_id);
      builtin.metatrafficMulticastLocatorList.push_back(group);
      builtin.initialPeersList.push_back(group);
    }
    // Announce often: the default 3 s period is what makes Fast<->Fast discovery take seconds.
    builtin.discovery_config.leaseDuration_announcementperiod = to_duration(config.announce_period);
    builtin.discovery_config.leaseDuration = to_duration(config.announce_period * 20);
    builtin.discovery_config.initial_announcements.count = 10;
    builtin.discovery_config.initial_announcements.period = to_duration(std::chrono::milliseconds(50));

    if (config.security.enabled()) add_security(pqos, config.security.resolved());

    auto* factory = fdds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(config.domain_id), pqos);
    if (participant_ == nullptr) {
      throw std::runtime_error("Fast DDS refused to create a participant on domain " +
                               std::to_string(config.domain_id) +
                               (config.security.enabled() ? security_hint(config.security.resolved()) : ""));
    }
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
      throw std::runtime_error("Fast DDS refused to create a publisher or subscriber");
    }
  }

  ~FastParticipant() override {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  std::unique_ptr<WriterImpl> create_writer(const msg::TypeOps& type, const std::string& topic,
                                            const Qos& qos) override {
    const auto& ops = fast_ops(type);
    fdds::Topic* t = find_or_create_topic(type, topic);
    fdds::DataWriterQos wqos = fdds::DATAWRITER_QOS_DEFAULT;
    apply_intent(wqos, qos);
    wqos.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
    // Default heartbeat period is 3 s: a lost fragment of a reliable sample would wait that long.
    wqos.reliable_writer_qos().times.heartbeatPeriod = to_duration(std::chrono::milliseconds(100));
    if (qos.intent == Intent::kLatched) {
      wqos.durability_service().history_kind = fdds::KEEP_LAST_HISTORY_QOS;
      wqos.durability_service().history_depth = qos.depth;
    }
    fdds::DataWriter* writer = publisher_->create_datawriter(t, wqos);
    if (writer == nullptr) throw std::runtime_error("Fast DDS refused a writer on '" + topic + "'");
    return std::make_unique<FastWriter>(publisher_, writer, ops);
  }

  std::unique_ptr<ReaderImpl> create_reader(const msg::TypeOps& type, const std::string& topic, const Qos& qos,
                                            std::function<void()> on_data) override {
    const auto& ops = fast_ops(type);
    fdds::Topic* t = find_or_create_topic(type, topic);
    fdds::DataReaderQos rqos = fdds::DATAREADER_QOS_DEFAULT;
    apply_intent(rqos, qos);
    auto reader = std::make_unique<FastReader>(subscriber_, ops, std::move(on_data));
    fdds::DataReader* dr = subscriber_->create_datareader(t, rqos, reader->listener(),
                                                          fdds::StatusMask::data_available());
    if (dr == nullptr) throw std::runtime_error("Fast DDS refused a reader on '" + topic + "'");
    reader->attach(dr);
    return reader;
  }

 private:
  static const msg::FastTypeOps& fast_ops(const msg::TypeOps& type) {
    if (type.fast == nullptr) throw std::logic_error(std::string(type.type_name) + " has no Fast DDS glue");
    return *type.fast;
  }

  fdds::Topic* find_or_create_topic(const msg::TypeOps& type, const std::string& name) {
    std::lock_guard lock(mutex_);
    if (auto it = topics_.find(name); it != topics_.end()) {
      if (it->second->get_type_name() != type.type_name) {
        throw std::invalid_argument("topic '" + name + "' already carries " + it->second->get_type_name() +
                                    ", not " + type.type_name);
      }
      return it->second;
    }
    if (participant_->find_type(type.type_name).empty()) {
      fdds::TypeSupport support(static_cast<fdds::TopicDataType*>(type.fast->make_type()));
      if (participant_->register_type(support) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error(std::string("Fast DDS refused to register type ") + type.type_name);
      }
    }
    fdds::Topic* topic = participant_->create_topic(name, type.type_name, fdds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) throw std::runtime_error("Fast DDS refused topic '" + name + "'");
    topics_.emplace(name, topic);
    return topic;
  }

  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, fdds::Topic*> topics_;
};

}  // namespace

std::unique_ptr<ParticipantImpl> make_fastdds_participant(const TransportConfig& config) {
  return std::make_unique<FastParticipant>(config);
}

}  // namespace scenebot::transport::detail
