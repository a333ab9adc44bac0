// scenebot-bench-bare-cyclonedds: the like-for-like baseline of scenebot-bench-transport for Cyclone
// DDS. A bare Cyclone C API ping-pong of unitree_hg's LowState_ in idlc's C layout (the build's own
// idlc output, build/idl/gen/cyclonedds/unitree_hg.h): dds_write, and dds_take into the reader's own
// sample in a data-available listener. No SceneBot transport code; the configuration comes from
// CYCLONEDDS_URI, which scenebot-bench-transport sets to the XML our Cyclone backend builds (as for
// ddsperf). QoS as Qos::sensor() (best effort, keep last 1, volatile) or Qos::command(1) (reliable,
// max blocking 100 ms, keep last 1).
//   ping: one outstanding LowState_ on "bench/ping", timed until its echo on "bench/pong" arrives
//   pong: every sample taken from "bench/ping" is written back on "bench/pong" from the listener
#include <dds/dds.h>

#include <cstdio>
#include <cstring>

#include "bare_pingpong.hpp"
#include "cyclonedds/unitree_hg.h"

namespace {

using Sample = unitree_hg_msg_dds__LowState_;

struct Ctx {
  dds_entity_t writer = 0;
  bare::Pinger* pinger = nullptr;  // ping side
  Sample in{};                     // the listener's own sample (LowState_ is fixed-size: no loan)
};

void on_pong_data(dds_entity_t reader, void* arg) {  // pong side: echo
  auto* c = static_cast<Ctx*>(arg);
  void* samples[1] = {&c->in};
  dds_sample_info_t info[1];
  while (dds_take(reader, samples, info, 1, 1) > 0) {
    if (info[0].valid_data) dds_write(c->writer, &c->in);
  }
}

void on_ping_data(dds_entity_t reader, void* arg) {  // ping side: the echo is back
  const auto now = bare::Clock::now();
  auto* c = static_cast<Ctx*>(arg);
  void* samples[1] = {&c->in};
  dds_sample_info_t info[1];
  while (dds_take(reader, samples, info, 1, 1) > 0) {
    if (info[0].valid_data) c->pinger->on_echo(c->in.tick, now);
  }
}

int fail(const char* what, dds_return_t rc) {
  std::fprintf(stderr, "scenebot-bench-bare-cyclonedds: %s: %s\n", what, dds_strretcode(rc));
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  const bare::Args a = bare::parse(argc, argv);
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(a.domain), nullptr, nullptr);
  if (participant < 0) return fail("dds_create_participant", participant);
  dds_qos_t* qos = dds_create_qos();
  if (a.qos == "sensor") {
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  } else {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  }
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  const dds_entity_t ping_topic = dds_create_topic(participant, &unitree_hg_msg_dds__LowState__desc, "bench/ping", nullptr, nullptr);
  const dds_entity_t pong_topic = dds_create_topic(participant, &unitree_hg_msg_dds__LowState__desc, "bench/pong", nullptr, nullptr);
  if (ping_topic < 0) return fail("dds_create_topic", ping_topic);
  if (pong_topic < 0) return fail("dds_create_topic", pong_topic);

  Ctx ctx;
  bare::Pinger* pinger = nullptr;
  Sample out{};  // the ping's sample; its tick numbers the pings
  dds_listener_t* listener = dds_create_listener(&ctx);
  dds_lset_data_available(listener, a.ping ? on_ping_data : on_pong_data);
  ctx.writer = dds_create_writer(participant, a.ping ? ping_topic : pong_topic, qos, nullptr);
  if (ctx.writer < 0) return fail("dds_create_writer", ctx.writer);
  if (a.ping) {
    pinger = new bare::Pinger(a, [&](std::uint32_t tick) {
      out.tick = tick;
      return dds_write(ctx.writer, &out) == DDS_RETCODE_OK;
    });
    ctx.pinger = pinger;
  }
  const dds_entity_t reader = dds_create_reader(participant, a.ping ? pong_topic : ping_topic, qos, listener);
  if (reader < 0) return fail("dds_create_reader", reader);
  dds_delete_listener(listener);
  dds_delete_qos(qos);

  const int rc = bare::run_matched("scenebot-bench-bare-cyclonedds", a, [&] {
    dds_publication_matched_status_t pm{};
    dds_subscription_matched_status_t sm{};
    dds_get_publication_matched_status(ctx.writer, &pm);
    dds_get_subscription_matched_status(reader, &sm);
    return pm.current_count >= 1 && sm.current_count >= 1;
  }, pinger);
  dds_set_listener(reader, nullptr);
  dds_delete(participant);
  delete pinger;
  return rc;
}
