// Cyclone DDS 0.10 backend. Each domain is created from an XML string built here, so that
// CYCLONEDDS_URI cannot silently change it; Cyclone stays on UDP (its shared memory needs iceoryx).
#include <dds/dds.h>

#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends.hpp"

namespace scenebot::transport::detail {
namespace {

std::string cyclone_error(dds_return_t rc) { return std::string(dds_strretcode(rc)); }

// Cyclone keeps one configuration per domain and process: the first participant's wins.
class DomainRegistry {
 public:
  static DomainRegistry& instance() {
    static DomainRegistry registry;
    return registry;
  }
  void acquire(const TransportConfig& config) {
    std::lock_guard lock(mutex_);
    auto& entry = domains_[config.domain_id];
    if (entry.users++ > 0) return;
    const std::string xml = cyclone_config_xml(config);
    entry.handle = dds_create_domain(static_cast<dds_domainid_t>(config.domain_id), xml.c_str());
    if (entry.handle < 0) {
      const dds_return_t rc = entry.handle;
      domains_.erase(config.domain_id);
      throw std::runtime_error("Cyclone DDS refused domain " + std::to_string(config.domain_id) + ": " +
                               cyclone_error(rc));
    }
  }
  void release(int domain_id) {
    std::lock_guard lock(mutex_);
    auto it = domains_.find(domain_id);
    if (it == domains_.end() || --it->second.users > 0) return;
    dds_delete(it->second.handle);
    domains_.erase(it);
  }

 private:
  struct Entry {
    dds_entity_t handle = 0;
    int users = 0;
  };
  std::mutex mutex_;
  std::map<int, Entry> domains_;
};

dds_qos_t* make_qos(const Qos& qos) {
  dds_qos_t* q = dds_create_qos();
  if (qos.intent == Intent::kSensor) {
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  } else {
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  }
  if (qos.intent == Intent::kBatch) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, qos.depth);
  }
  if (qos.intent == Intent::kLatched) {
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    // Cyclone serves late joiners from the durability service's history (default depth 1),
    // not from the writer's history QoS.
    dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, qos.depth, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  }
  return q;
}

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};

const msg::CycloneTypeOps& cyclone_ops(const msg::TypeOps& type) {
  if (type.cyclone == nullptr) throw std::logic_error(std::string(type.type_name) + " has no Cyclone DDS glue");
  return *type.cyclone;
}

const dds_topic_descriptor_t* descriptor(const msg::CycloneTypeOps& ops) {
  return static_cast<const dds_topic_descriptor_t*>(ops.descriptor);
}

// Fixed-size types (no sequence, no string) own no heap memory: their C samples need neither
// clearing nor freeing, and a reader can take them into its own buffer instead of a loan (both
// walks of the type cost about 1.2 us per sample for LowState_).
bool fixed_size(const msg::CycloneTypeOps& ops) { return (descriptor(ops)->m_flagset & DDS_TOPIC_FIXED_SIZE) != 0; }

class CycloneWriter final : public WriterImpl {
 public:
  CycloneWriter(dds_entity_t writer, const msg::CycloneTypeOps& ops)
      : writer_(writer), ops_(ops), fixed_size_(fixed_size(ops)), sample_(ops.sample_size) {}
  ~CycloneWriter() override { dds_delete(writer_); }
  bool write(const void* neutral) override {
    std::lock_guard lock(mutex_);
    if (!fixed_size_) std::memset(sample_.data(), 0, sample_.size());
    ops_.to_wire(neutral, sample_.data());
    const dds_return_t rc = dds_write(writer_, sample_.data());
    if (!fixed_size_) dds_sample_free(sample_.data(), descriptor(ops_), DDS_FREE_CONTENTS);
    return rc == DDS_RETCODE_OK;
  }
  int matched() const override {
    dds_publication_matched_status_t status{};
    if (dds_get_publication_matched_status(writer_, &status) != DDS_RETCODE_OK) return 0;
    return static_cast<int>(status.current_count);
  }

 private:
  dds_entity_t writer_;
  const msg::CycloneTypeOps& ops_;
  const bool fixed_size_;
  std::mutex mutex_;
  std::vector<unsigned char> sample_;
};

class CycloneReader final : public ReaderImpl {
 public:
  CycloneReader(const msg::CycloneTypeOps& ops, std::function<void()> on_data)
      : ops_(ops), on_data_(std::move(on_data)), fixed_size_(fixed_size(ops)),
        own_sample_(fixed_size_ ? ops.sample_size : 0) {}
  ~CycloneReader() override {
    if (reader_ > 0) dds_delete(reader_);  // waits for a listener call in flight
  }
  void attach(dds_entity_t reader) { reader_ = reader; }
  bool take(void* neutral) override {
    std::lock_guard lock(mutex_);
    while (true) {
      void* samples[1] = {fixed_size_ ? own_sample_.data() : nullptr};  // null: a loan
      dds_sample_info_t info[1];
      const dds_return_t n = dds_take(reader_, samples, info, 1, 1);
      if (n <= 0) return false;
      const bool valid = info[0].valid_data;
      if (valid) ops_.from_wire(samples[0], neutral);
      if (!fixed_size_) dds_return_loan(reader_, samples, n);
      if (valid) return true;
    }
  }
  int matched() const override {
    dds_subscription_matched_status_t status{};
    if (dds_get_subscription_matched_status(reader_, &status) != DDS_RETCODE_OK) return 0;
    return static_cast<int>(status.current_count);
  }
  static void on_data_available(dds_entity_t, void* self) { static_cast<CycloneReader*>(self)->on_data_(); }
  bool has_callback() const { return static_cast<bool>(on_data_); }

 private:
  dds_entity_t reader_ = 0;
  const msg::CycloneTypeOps& ops_;
  std::function<void()> on_data_;
  const bool fixed_size_;
  std::vector<unsigned char> own_sample_;
  std::mutex mutex_;
};

// DDS-Security as participant QoS properties, so that participants of one process (one Cyclone
// domain) may hold different identities. The plugin libraries are Cyclone's builtin ones, by name:
// Debian's libddsc looks them up in its own folder (/usr/lib/<arch>/libddsc0debian/).
void add_security(dds_qos_t* q, const SecurityConfig& s) {
  const std::pair<const char*, std::string> props[] = {
      {"dds.sec.auth.library.path", "dds_security_auth"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.auth.identity_ca", "file:" + s.identity_ca},
      {"dds.sec.auth.identity_certificate", "file:" + s.identity_certificate},
      {"dds.sec.auth.private_key", "file:" + s.private_key},
      {"dds.sec.access.library.path", "dds_security_ac"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.access.permissions_ca", "file:" + s.permissions_ca},
      {"dds.sec.access.governance", "file:" + s.governance},
      {"dds.sec.access.permissions", "file:" + s.permissions},
      {"dds.sec.crypto.library.path", "dds_security_crypto"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
  };
  for (const auto& [name, value] : props) dds_qset_prop(q, name, value.c_str());
}

class CycloneParticipant final : public ParticipantImpl {
 public:
  explicit CycloneParticipant(const TransportConfig& config) : domain_id_(config.domain_id) {
    DomainRegistry::instance().acquire(config);
    std::unique_ptr<dds_qos_t, QosDeleter> qos;
    if (config.security.enabled()) {
      qos.reset(dds_create_qos());
      add_security(qos.get(), config.security.resolved());
    }
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(config.domain_id), qos.get(), nullptr);
    if (participant_ < 0) {
      DomainRegistry::instance().release(domain_id_);
      std::string why = cyclone_error(participant_);
      if (config.security.enabled()) {
        const SecurityConfig s = config.security.resolved();
        why += " with DDS-Security (identity certificate " + s.identity_certificate + ", permissions " +
               s.permissions + ", governance " + s.governance +
               "): a certificate or document that does not verify against its CA, a key that does not match the "
               "certificate, or a permissions document that does not grant this domain";
      }
      throw std::runtime_error("Cyclone DDS refused a participant on domain " + std::to_string(domain_id_) + ": " +
                               why);
    }
  }
  ~CycloneParticipant() override {
    dds_delete(participant_);
    DomainRegistry::instance().release(domain_id_);
  }

  std::unique_ptr<WriterImpl> create_writer(const msg::TypeOps& type, const std::string& topic,
                                            const Qos& qos) override {
    const auto& ops = cyclone_ops(type);
    std::unique_ptr<dds_qos_t, QosDeleter> q(make_qos(qos));
    const dds_entity_t writer = dds_create_writer(participant_, find_or_create_topic(type, topic), q.get(), nullptr);
    if (writer < 0) throw std::runtime_error("Cyclone DDS refused a writer on '" + topic + "': " + cyclone_error(writer));
    return std::make_unique<CycloneWriter>(writer, ops);
  }

  std::unique_ptr<ReaderImpl> create_reader(const msg::TypeOps& type, const std::string& topic, const Qos& qos,
                                            std::function<void()> on_data) override {
    const auto& ops = cyclone_ops(type);
    std::unique_ptr<dds_qos_t, QosDeleter> q(make_qos(qos));
    auto reader = std::make_unique<CycloneReader>(ops, std::move(on_data));
    dds_listener_t* listener = nullptr;
    if (reader->has_callback()) {
      listener = dds_create_listener(reader.get());
      dds_lset_data_available(listener, &CycloneReader::on_data_available);
    }
    const dds_entity_t r = dds_create_reader(participant_, find_or_create_topic(type, topic), q.get(), listener);
    if (listener != nullptr) dds_delete_listener(listener);
    if (r < 0) throw std::runtime_error("Cyclone DDS refused a reader on '" + topic + "': " + cyclone_error(r));
    reader->attach(r);
    return reader;
  }

 private:
  dds_entity_t find_or_create_topic(const msg::TypeOps& type, const std::string& name) {
    std::lock_guard lock(mutex_);
    if (auto it = topics_.find(name); it != topics_.end()) {
      if (it->second.type_name != type.type_name) {
        throw std::invalid_argument("topic '" + name + "' already carries " + it->second.type_name + ", not " +
                                    type.type_name);
      }
      return it->second.handle;
    }
    const dds_entity_t topic =
        dds_create_topic(participant_, descriptor(cyclone_ops(type)), name.c_str(), nullptr, nullptr);
    if (topic < 0) throw std::runtime_error("Cyclone DDS refused topic '" + name + "': " + cyclone_error(topic));
    topics_.emplace(name, TopicEntry{topic, type.type_name});
    return topic;
  }

  struct TopicEntry {
    dds_entity_t handle;
    std::string type_name;
  };
  int domain_id_;
  dds_entity_t participant_ = 0;
  std::mutex mutex_;
  std::map<std::string, TopicEntry> topics_;
};

}  // namespace

std::unique_ptr<ParticipantImpl> make_cyclonedds_participant(const TransportConfig& config) {
  return std::make_unique<CycloneParticipant>(config);
}

}  // namespace scenebot::transport::detail
