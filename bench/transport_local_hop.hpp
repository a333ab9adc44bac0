#pragma once
// One hop's CPU cost in one process, ours against the bare vendor API (transport_local_hop.cpp).
#include <string>

#include "scenebot/transport/transport.hpp"

namespace scenebot::bench {

struct LocalHopResult {
  transport::Vendor vendor{};
  bool ok = false;
  std::string error;
  double ours_ns = 0;  ///< median: Publisher::publish -> Subscriber callback, delivered locally
  double bare_ns = 0;  ///< median: the vendor's write -> listener take, delivered locally
};

/// `iterations` hops of each (alternating blocks) on `domain`, which nothing else may use.
LocalHopResult measure_local_hop(transport::Vendor vendor, int domain, int iterations);

}  // namespace scenebot::bench
