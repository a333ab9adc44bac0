// The CPU cost of one hop in one process, ours against the bare vendor API (scenebot-bench-transport
// prints it beside the round trips): a writer and a reader of LowState_ on one topic in one process,
// so that each vendor delivers the sample locally, on the writing thread, before the write returns:
//   write (our to_wire copy) -> serialize -> local delivery -> data-available listener -> take ->
//   deserialize (our from_wire copy) -> callback
// No socket and no thread hand-off: what remains is the software path of a hop, so a difference
// between ours and bare is our code's own cost, and it is measured well under load (blocks of ours
// and bare alternate; the figures are medians over all blocks).
#include "transport_local_hop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "scenebot/msg/all_types.hpp"
#include "scenebot/transport/transport.hpp"

#if SCENEBOT_WITH_CYCLONEDDS
#include <dds/dds.h>

#include "cyclonedds/unitree_hg.h"
#endif
#if SCENEBOT_WITH_FASTDDS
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

#include "fastdds/unitree_hg.h"
#include "fastdds/unitree_hgPubSubTypes.h"
#endif

namespace scenebot::bench {
namespace {

using Clock = std::chrono::steady_clock;
using scenebot::transport::Vendor;

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// One hop: `write(tick)` must have run the reader's callback, which stores the tick, before it returns.
struct Hop {
  std::function<bool(std::uint32_t)> write;
  std::uint32_t received = 0;
};

// Alternating blocks of the two hops; per-hop ns. False when a callback did not run inside its write.
bool measure(Hop& ours, Hop& bare, int iterations, std::vector<double>& ours_ns, std::vector<double>& bare_ns) {
  constexpr int kBlock = 250;
  std::uint32_t tick = 0;
  for (int done = 0; done < iterations; done += kBlock) {
    for (Hop* h : {&ours, &bare}) {
      auto& out = h == &ours ? ours_ns : bare_ns;
      for (int i = 0; i < kBlock; ++i) {
        ++tick;
        const auto t0 = Clock::now();
        if (!h->write(tick)) return false;
        const auto t1 = Clock::now();
        if (h->received != tick) return false;  // not delivered on this thread
        if (done > 0) out.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());  // first block: warm-up
      }
    }
  }
  return true;
}

transport::TransportConfig config_for(Vendor vendor, int domain) {
  transport::TransportConfig c;
  c.vendor = vendor;
  c.domain_id = domain;
  return c;
}

}  // namespace

LocalHopResult measure_local_hop(Vendor vendor, int domain, int iterations) {
  LocalHopResult r;
  r.vendor = vendor;
  try {
    using unitree_hg::msg::LowState;
    auto participant = transport::Participant::create(config_for(vendor, domain));
    Hop ours, bare;
    transport::Publisher<LowState> pub(*participant, "bench/local_ours", transport::Qos::sensor());
    transport::Subscriber<LowState> sub(*participant, "bench/local_ours", transport::Qos::sensor(),
                                        [&ours](const LowState& s) { ours.received = s.tick; });
    LowState sample{};
    ours.write = [&](std::uint32_t tick) {
      sample.tick = tick;
      return pub.publish(sample);
    };
    std::vector<double> ours_ns, bare_ns;
    if (vendor == Vendor::kCycloneDds) {
#if SCENEBOT_WITH_CYCLONEDDS
      // the domain our participant created, with its configuration; a participant of its own
      const dds_entity_t dp = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
      if (dp < 0) throw std::runtime_error("dds_create_participant failed");
      struct Ctx {
        Hop* hop;
        unitree_hg_msg_dds__LowState_ in;
      } ctx{&bare, {}};
      dds_qos_t* q = dds_create_qos();
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      const dds_entity_t topic = dds_create_topic(dp, &unitree_hg_msg_dds__LowState__desc, "bench/local_bare", nullptr, nullptr);
      dds_listener_t* l = dds_create_listener(&ctx);
      dds_lset_data_available(l, [](dds_entity_t rd, void* arg) {
        auto* c = static_cast<Ctx*>(arg);
        void* samples[1] = {&c->in};
        dds_sample_info_t info[1];
        while (dds_take(rd, samples, info, 1, 1) > 0) {
          if (info[0].valid_data) c->hop->received = c->in.tick;
        }
      });
      const dds_entity_t rd = dds_create_reader(dp, topic, q, l);
      const dds_entity_t wr = dds_create_writer(dp, topic, q, nullptr);
      dds_delete_listener(l);
      dds_delete_qos(q);
      unitree_hg_msg_dds__LowState_ out{};
      bare.write = [&](std::uint32_t tick) {
        out.tick = tick;
        return dds_write(wr, &out) == DDS_RETCODE_OK;
      };
      transport::detail::wait_until([&] { return sub.matched() >= 1; }, std::chrono::seconds(5));
      r.ok = measure(ours, bare, iterations, ours_ns, bare_ns);
      dds_set_listener(rd, nullptr);
      dds_delete(dp);
#endif
    } else {
#if SCENEBOT_WITH_FASTDDS
      namespace fdds = eprosima::fastdds::dds;
      using eprosima::fastrtps::types::ReturnCode_t;
      // UDPv4 on loopback only, as ours (no shared memory); intraprocess delivery is the default
      fdds::DomainParticipantQos pqos = fdds::PARTICIPANT_QOS_DEFAULT;
      pqos.transport().use_builtin_transports = false;
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList = {"127.0.0.1"};
      pqos.transport().user_transports.push_back(udp);
      auto* factory = fdds::DomainParticipantFactory::get_instance();
      fdds::DomainParticipant* dp = factory->create_participant(static_cast<fdds::DomainId_t>(domain), pqos);
      if (dp == nullptr) throw std::runtime_error("no Fast DDS participant");
      fdds::TypeSupport type(new unitree_hg::msg::dds_::LowState_PubSubType());
      type.register_type(dp);
      fdds::Topic* topic = dp->create_topic("bench/local_bare", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
      struct Listener final : fdds::DataReaderListener {
        Hop* hop = nullptr;
        unitree_hg::msg::dds_::LowState_ in;
        void on_data_available(fdds::DataReader* reader) override {
          fdds::SampleInfo info;
          while (reader->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data) hop->received = in.tick();
          }
        }
      } listener;
      listener.hop = &bare;
      auto qos = [](auto& q) {
        q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
        q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
        q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
        q.history().depth = 1;
        q.data_sharing().off();
      };
      fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
      qos(wq);
      wq.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
      fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
      qos(rq);
      fdds::Publisher* p = dp->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
      fdds::Subscriber* s = dp->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
      fdds::DataReader* rd = s->create_datareader(topic, rq, &listener, fdds::StatusMask::data_available());
      fdds::DataWriter* wr = p->create_datawriter(topic, wq);
      unitree_hg::msg::dds_::LowState_ out;
      bare.write = [&](std::uint32_t tick) {
        out.tick(tick);
        return wr->write(&out);
      };
      const bool matched = transport::detail::wait_until(
          [&] {
            fdds::PublicationMatchedStatus pm;
            wr->get_publication_matched_status(pm);
            return sub.matched() >= 1 && pm.current_count >= 1;
          },
          std::chrono::seconds(5));
      r.ok = matched && measure(ours, bare, iterations, ours_ns, bare_ns);
      rd->set_listener(nullptr);
      dp->delete_contained_entities();
      factory->delete_participant(dp);
#endif
    }
    if (!r.ok) r.error = "a callback did not run inside its write (no local delivery)";
    r.ours_ns = median(ours_ns);
    r.bare_ns = median(bare_ns);
  } catch (const std::exception& e) {
    r.ok = false;
    r.error = e.what();
  }
  return r;
}

}  // namespace scenebot::bench
