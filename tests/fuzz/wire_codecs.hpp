#pragma once
// Both DDS vendors' decoders and Fast DDS's encoder for one wire type, as the transport backends use
// them (common/src/transport/*_backend.cpp), on neutral messages behind the type's TypeOps. Two
// translation units: Fast DDS's and Cyclone DDS's headers cannot meet in one (their PID_ names clash).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "scenebot/msg/type_ops.hpp"

namespace scenebot::fuzz {

/// Fast DDS: `payload` (encapsulation header + CDR) as a reader's history holds it, through the
/// fastddsgen TopicDataType's deserialize() and the from_wire glue into `*neutral`. False: rejected.
bool decode_fastdds(const msg::TypeOps& type, const std::uint8_t* payload, std::size_t size, void* neutral);

/// Fast DDS: `*neutral` serialized as a writer sends it (encapsulation header included).
std::vector<std::uint8_t> encode_fastdds(const msg::TypeOps& type, const void* neutral);

/// Cyclone DDS: the encapsulation header checked and the data normalized as serdata_default_from_ser
/// does on arrival (plain CDR and CDR2 only: a @final type takes no other), then dds_stream_read and
/// the from_wire glue into `*neutral`. False: rejected. `xcdr1` tells whether the header said XCDR1.
bool decode_cyclonedds(const msg::TypeOps& type, const std::uint8_t* payload, std::size_t size, void* neutral,
                       bool& xcdr1);

}  // namespace scenebot::fuzz
