// scenebot-bench-bare-fastdds: the like-for-like baseline of scenebot-bench-transport for Fast DDS.
// A bare Fast DDS 2.9 ping-pong of unitree_hg's LowState_ in fastddsgen's generated class (the
// build's own output, build/idl/gen/fastdds/unitree_hg.h) with a plain DomainParticipant,
// DataWriter and DataReader (take_next_sample in on_data_available). No SceneBot transport code.
//
// Configured as our Fast DDS backend configures itself where it matters for latency and for
// discovery on loopback (common/src/transport/fastdds_backend.cpp, TransportConfig's defaults):
// UDPv4 only (no shared memory, no data sharing), 127.0.0.1 only, unicast initial peer 127.0.0.1
// with 32 participants probed, 4 MiB socket buffers, SPDP every 500 ms; writer synchronous, QoS as
// Qos::sensor() (best effort, keep last 1, volatile) or Qos::command(1) (reliable, keep last 1).
//   ping: one outstanding LowState_ on "bench/ping", timed until its echo on "bench/pong" arrives
//   pong: every sample taken from "bench/ping" is written back on "bench/pong" from the listener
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

#include <cstdio>
#include <memory>

#include "bare_pingpong.hpp"
#include "fastdds/unitree_hg.h"
#include "fastdds/unitree_hgPubSubTypes.h"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;
using Sample = unitree_hg::msg::dds_::LowState_;
using eprosima::fastrtps::types::ReturnCode_t;

class Listener final : public fdds::DataReaderListener {
 public:
  fdds::DataWriter* writer = nullptr;  // pong side: echo here
  bare::Pinger* pinger = nullptr;      // ping side
  void on_data_available(fdds::DataReader* reader) override {
    const auto now = bare::Clock::now();
    fdds::SampleInfo info;
    while (reader->take_next_sample(&in_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (pinger != nullptr) {
        pinger->on_echo(in_.tick(), now);
      } else {
        writer->write(&in_);
      }
    }
  }

 private:
  Sample in_;
};

template <class Q>
void endpoint_qos(Q& q, bool reliable) {
  q.reliability().kind = reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.endpoint().history_memory_policy = frtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  q.data_sharing().off();
}

}  // namespace

int main(int argc, char** argv) {
  const bare::Args a = bare::parse(argc, argv);
  constexpr uint32_t kBuffer = 4u << 20;
  fdds::DomainParticipantQos pqos = fdds::PARTICIPANT_QOS_DEFAULT;
  pqos.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->sendBufferSize = kBuffer;
  udp->receiveBufferSize = kBuffer;
  udp->interfaceWhiteList = {"127.0.0.1"};
  udp->maxInitialPeersRange = 32;
  pqos.transport().user_transports.push_back(udp);
  pqos.transport().send_socket_buffer_size = kBuffer;
  pqos.transport().listen_socket_buffer_size = kBuffer;
  auto& builtin = pqos.wire_protocol().builtin;
  frtps::Locator_t lo;
  lo.kind = LOCATOR_KIND_UDPv4;
  frtps::IPLocator::setIPv4(lo, "127.0.0.1");
  builtin.initialPeersList.push_back(lo);
  builtin.metatrafficUnicastLocatorList.push_back(lo);
  pqos.wire_protocol().default_unicast_locator_list.push_back(lo);
  builtin.avoid_builtin_multicast = true;
  builtin.discovery_config.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(0, 500'000'000);
  builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(10, 0);
  builtin.discovery_config.initial_announcements.count = 10;
  builtin.discovery_config.initial_announcements.period = eprosima::fastrtps::Duration_t(0, 50'000'000);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipant* participant = factory->create_participant(static_cast<fdds::DomainId_t>(a.domain), pqos);
  if (participant == nullptr) {
    std::fprintf(stderr, "scenebot-bench-bare-fastdds: no participant\n");
    return 1;
  }
  fdds::TypeSupport type(new unitree_hg::msg::dds_::LowState_PubSubType());
  type.register_type(participant);
  fdds::Topic* ping_topic = participant->create_topic("bench/ping", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::Topic* pong_topic = participant->create_topic("bench/pong", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::Publisher* publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::Subscriber* subscriber = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  const bool reliable = a.qos == "command";
  fdds::DataWriterQos wqos = fdds::DATAWRITER_QOS_DEFAULT;
  endpoint_qos(wqos, reliable);
  wqos.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  wqos.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100'000'000);
  fdds::DataReaderQos rqos = fdds::DATAREADER_QOS_DEFAULT;
  endpoint_qos(rqos, reliable);

  fdds::DataWriter* writer = publisher->create_datawriter(a.ping ? ping_topic : pong_topic, wqos);
  Listener listener;
  listener.writer = writer;
  Sample out;  // the ping's sample; its tick numbers the pings
  std::unique_ptr<bare::Pinger> pinger;
  if (a.ping) {
    pinger = std::make_unique<bare::Pinger>(a, [&](std::uint32_t tick) {
      out.tick(tick);
      return writer->write(&out);
    });
    listener.pinger = pinger.get();
  }
  fdds::DataReader* reader =
      subscriber->create_datareader(a.ping ? pong_topic : ping_topic, rqos, &listener, fdds::StatusMask::data_available());
  if (writer == nullptr || reader == nullptr) {
    std::fprintf(stderr, "scenebot-bench-bare-fastdds: no writer or reader\n");
    return 1;
  }

  const int rc = bare::run_matched("scenebot-bench-bare-fastdds", a, [&] {
    fdds::PublicationMatchedStatus pm;
    fdds::SubscriptionMatchedStatus sm;
    writer->get_publication_matched_status(pm);
    reader->get_subscription_matched_status(sm);
    return pm.current_count >= 1 && sm.current_count >= 1;
  }, pinger.get());
  reader->set_listener(nullptr);
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  return rc;
}
