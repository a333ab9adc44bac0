#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "wire_codecs.hpp"

namespace scenebot::fuzz {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;
using Sample = std::unique_ptr<void, void (*)(void*)>;

/// One TopicDataType per wire type, made once (as a participant registers it once).
fdds::TopicDataType& topic_type(const msg::TypeOps& type) {
  static std::map<const msg::FastTypeOps*, std::unique_ptr<fdds::TopicDataType>> types;
  auto& t = types[type.fast];
  if (!t) t.reset(static_cast<fdds::TopicDataType*>(type.fast->make_type()));
  return *t;
}

}  // namespace

bool decode_fastdds(const msg::TypeOps& type, const std::uint8_t* payload, std::size_t size, void* neutral) {
  SerializedPayload_t p(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(p.data, payload, size);
  p.length = static_cast<std::uint32_t>(size);
  Sample sample(type.fast->new_sample(), type.fast->delete_sample);
  if (!topic_type(type).deserialize(&p, sample.get())) return false;
  type.fast->from_wire(sample.get(), neutral);
  return true;
}

std::vector<std::uint8_t> encode_fastdds(const msg::TypeOps& type, const void* neutral) {
  Sample sample(type.fast->new_sample(), type.fast->delete_sample);
  type.fast->to_wire(neutral, sample.get());
  fdds::TopicDataType& t = topic_type(type);
  SerializedPayload_t p(t.getSerializedSizeProvider(sample.get())());
  if (!t.serialize(sample.get(), &p)) throw std::logic_error(std::string(type.type_name) + ": Fast DDS cannot serialize");
  return {p.data, p.data + p.length};
}

}  // namespace scenebot::fuzz
