#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/q_protocol.h>

#include <vector>

#include "wire_codecs.hpp"

namespace scenebot::fuzz {

bool decode_cyclonedds(const msg::TypeOps& type, const std::uint8_t* payload, std::size_t size, void* neutral,
                       bool& xcdr1) {
  const auto* desc = static_cast<const dds_topic_descriptor_t*>(type.cyclone->descriptor);
  if (size < 4 || size > (1u << 30)) return false;
  const unsigned id = static_cast<unsigned>(payload[0]) << 8 | payload[1];  // big-endian on the wire
  std::uint32_t xcdr_version = 0;
  bool little = false;
  switch (id) {
    case 0x0000: xcdr_version = CDR_ENC_VERSION_1; little = false; break;  // CDR_BE
    case 0x0001: xcdr_version = CDR_ENC_VERSION_1; little = true; break;   // CDR_LE
    case 0x0006: xcdr_version = CDR_ENC_VERSION_2; little = false; break;  // CDR2_BE
    case 0x0007: xcdr_version = CDR_ENC_VERSION_2; little = true; break;   // CDR2_LE
    default: return false;
  }
  xcdr1 = xcdr_version == CDR_ENC_VERSION_1;
  const std::uint32_t pad = payload[3] & 3u;  // the options' padding count (XTypes 7.4.3.4.2)
  auto data_size = static_cast<std::uint32_t>(size - 4);
  if (pad > data_size) return false;
  data_size -= pad;
  std::vector<std::uint8_t> data(payload + 4, payload + 4 + data_size);  // normalize works in place
  data.push_back(0);  // a valid pointer even for an empty payload
  std::uint32_t off = 0;
  if (dds_stream_normalize_data(reinterpret_cast<char*>(data.data()), &off, data_size, !little, xcdr_version,
                                desc->m_ops) == nullptr) {
    return false;
  }
  std::vector<std::uint8_t> sample(type.cyclone->sample_size, 0);
  dds_istream_t is;
  dds_istream_init(&is, data_size, data.data(), xcdr_version);
  dds_stream_read(&is, reinterpret_cast<char*>(sample.data()), desc->m_ops);
  dds_istream_fini(&is);
  type.cyclone->from_wire(sample.data(), neutral);
  dds_stream_free_sample(sample.data(), desc->m_ops);
  return true;
}

}  // namespace scenebot::fuzz
