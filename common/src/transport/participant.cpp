#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>

#include "backends.hpp"
#include "faults.hpp"
#include "scenebot/transport/transport.hpp"

namespace scenebot::transport {

std::string_view to_string(Vendor vendor) {
  return vendor == Vendor::kFastDds ? "fastdds" : "cyclonedds";
}

Vendor parse_vendor(std::string_view name) {
  if (name == "fastdds") return Vendor::kFastDds;
  if (name == "cyclonedds") return Vendor::kCycloneDds;
  throw std::invalid_argument("unknown DDS vendor '" + std::string(name) + "' (expected fastdds or cyclonedds)");
}

std::vector<Vendor> available_vendors() {
  std::vector<Vendor> vendors;
  if (SCENEBOT_WITH_FASTDDS) vendors.push_back(Vendor::kFastDds);
  if (SCENEBOT_WITH_CYCLONEDDS) vendors.push_back(Vendor::kCycloneDds);
  return vendors;
}

TransportConfig TransportConfig::from_environment(TransportConfig config) {
  if (const char* vendor = std::getenv("SCENEBOT_DDS"); vendor != nullptr && *vendor != '\0') {
    try {
      config.vendor = parse_vendor(vendor);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("SCENEBOT_DDS: ") + e.what());
    }
  }
  if (const char* domain = std::getenv("SCENEBOT_DOMAIN"); domain != nullptr && *domain != '\0') {
    char* end = nullptr;
    const long value = std::strtol(domain, &end, 10);
    if (*end != '\0' || value < 0 || value > 232) {
      throw std::invalid_argument(std::string("SCENEBOT_DOMAIN: '") + domain + "' is not a domain id in 0..232");
    }
    config.domain_id = static_cast<int>(value);
  }
  // the network: what differs between loopback and a laptop on the robot's Ethernet
  if (const char* address = std::getenv("SCENEBOT_INTERFACE"); address != nullptr && *address != '\0') {
    config.interface_address = address;
  }
  const char* peers = std::getenv("SCENEBOT_PEERS");
  if (peers != nullptr && *peers != '\0') {
    config.peers.clear();
    std::string list(peers);
    for (std::size_t start = 0; start <= list.size();) {
      const std::size_t end = std::min(list.find(',', start), list.size());
      if (end == start) throw std::invalid_argument("SCENEBOT_PEERS: '" + list + "' has an empty entry");
      config.peers.push_back(list.substr(start, end - start));
      start = end + 1;
    }
  }
  if (const char* multicast = std::getenv("SCENEBOT_MULTICAST"); multicast != nullptr && *multicast != '\0') {
    const std::string m(multicast);
    if (m != "0" && m != "1") throw std::invalid_argument("SCENEBOT_MULTICAST: '" + m + "' is not 0 or 1");
    config.multicast = m == "1";
    // multicast alone: the default loopback peer means nothing on another interface
    if (config.multicast && (peers == nullptr || *peers == '\0') && config.peers == TransportConfig{}.peers) {
      config.peers.clear();
    }
  }
  // each variable on its own: SCENEBOT_SECURITY_DIR alone keeps a file's identity
  const SecurityConfig env = SecurityConfig::from_environment();
  if (!env.directory.empty()) config.security.directory = env.directory;
  if (!env.identity.empty()) config.security.identity = env.identity;
  return config;
}

void TransportConfig::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("transport config: " + what); };
  // RTPS maps domain d to UDP ports 7400 + 250 d + ...; above 232 they leave the 16-bit range.
  if (domain_id < 0 || domain_id > 232) fail("domain_id " + std::to_string(domain_id) + " is outside 0..232");
  if (interface_address.empty()) fail("interface_address is empty");
  if (peers.empty() && !multicast) {
    fail("peers is empty and multicast is off (loopback has no multicast: name at least one unicast peer)");
  }
  for (const auto& peer : peers) {
    if (peer.empty()) fail("peers has an empty entry");
  }
  if (socket_buffer_bytes < (64 << 10)) fail("socket_buffer_bytes " + std::to_string(socket_buffer_bytes) + " is below 64 KiB");
  if (max_participants < 1 || max_participants > 120) fail("max_participants " + std::to_string(max_participants) + " is outside 1..120");
  if (announce_period.count() < 10) fail("announce_period must be at least 10 ms");
  security.validate();
}

std::string cyclone_config_xml(const TransportConfig& c) {
  std::string peers;
  for (const auto& p : c.peers) peers += "<Peer address=\"" + p + "\"/>";
  const std::string buffer = std::to_string(c.socket_buffer_bytes) + "B";
  return "<CycloneDDS><Domain id=\"" + std::to_string(c.domain_id) + "\">"
         "<General><Interfaces><NetworkInterface address=\"" + c.interface_address +
         "\"/></Interfaces><AllowMulticast>" + (c.multicast ? "default" : "false") + "</AllowMulticast></General>"
         // multicast: Cyclone's default discovery (SPDP to 239.255.0.1, ports chosen freely), as
         // Unitree's SDK; unicast: fixed participant indices, so that peers can be probed by port
         + (c.multicast ? std::string("<Discovery>")
                        : "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
                          "<MaxAutoParticipantIndex>" + std::to_string(c.max_participants - 1) + "</MaxAutoParticipantIndex>") +
         (peers.empty() ? std::string() : "<Peers>" + peers + "</Peers>") +
         "<SPDPInterval>" + std::to_string(c.announce_period.count()) + "ms</SPDPInterval></Discovery>"
         "<Internal><SocketReceiveBufferSize min=\"" + buffer + "\"/>"
         "<SocketSendBufferSize min=\"" + buffer + "\"/></Internal></Domain></CycloneDDS>";
}

namespace detail {
bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}
const std::string& checked_topic(const std::string& topic) {
  const bool ok = !topic.empty() && topic.front() != '/' && topic.find_first_not_of(
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_/") == std::string::npos;
  if (!ok) {
    throw std::invalid_argument("topic '" + topic + "': use letters, digits, '_' and '/' only (not leading '/')");
  }
  return topic;
}
}  // namespace detail

Participant::Participant(TransportConfig config, FaultPlan faults, std::unique_ptr<detail::ParticipantImpl> impl)
    : config_(std::move(config)), faults_(std::move(faults)), impl_(std::move(impl)) {}

Participant::~Participant() = default;

std::unique_ptr<detail::WriterImpl> Participant::create_writer(const msg::TypeOps& type, const std::string& topic,
                                                               const Qos& qos, const detail::SampleOps& sample) {
  std::unique_ptr<detail::WriterImpl> writer = impl_->create_writer(type, topic, qos);
  if (faults_.empty()) return writer;  // the common case: the vendor's writer, untouched
  const FaultRule* rule = faults_.find(topic);
  return rule == nullptr ? std::move(writer) : detail::make_faulty_writer(std::move(writer), *rule, topic, sample);
}

std::unique_ptr<Participant> Participant::create(const TransportConfig& config) {
  return create(config, FaultPlan::from_environment());
}

std::unique_ptr<Participant> Participant::create(const TransportConfig& config, FaultPlan faults) {
  config.validate();
  // checked here, not in validate(): a file may say multicast and leave the address to SCENEBOT_INTERFACE
  if (config.multicast && config.interface_address.rfind("127.", 0) == 0) {
    throw std::invalid_argument("transport config: multicast on " + config.interface_address +
                                " (lo has no multicast): set transport.interface or SCENEBOT_INTERFACE to this "
                                "machine's address on the robot's network");
  }
  std::unique_ptr<detail::ParticipantImpl> impl;
  switch (config.vendor) {
    case Vendor::kFastDds:
#if SCENEBOT_WITH_FASTDDS
      impl = detail::make_fastdds_participant(config);
#else
      throw std::invalid_argument("this build has no Fast DDS backend (SCENEBOT_WITH_FASTDDS=OFF)");
#endif
      break;
    case Vendor::kCycloneDds:
#if SCENEBOT_WITH_CYCLONEDDS
      impl = detail::make_cyclonedds_participant(config);
#else
      throw std::invalid_argument("this build has no Cyclone DDS backend (SCENEBOT_WITH_CYCLONEDDS=OFF)");
#endif
      break;
  }
  return std::unique_ptr<Participant>(new Participant(config, std::move(faults), std::move(impl)));
}

}  // namespace scenebot::transport
