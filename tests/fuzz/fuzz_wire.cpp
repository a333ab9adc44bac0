// libFuzzer target for received wire samples: the bytes a DDS reader hands to the type's decoder (the
// 4-byte encapsulation header, then CDR), for every wire type, on both vendors' decoders as the
// backends use them:
//   Fast DDS:    the fastddsgen TopicDataType's deserialize(), then the generated from_wire glue;
//   Cyclone DDS: dds_stream_normalize_data() (the check serdata_default_from_ser runs on arrival),
//                dds_stream_read(), then the generated from_wire glue.
// LowCmd_ and LowState_ then go through Unitree's CRC check (crc_ok, robot_service's check_low_state).
// Input: byte 0 picks the type (index into SCENEBOT_WIRE_TYPES, modulo their count), the rest is
// the serialized payload.
//
// Contract: a decoder either accepts the payload or reports it bad (deserialize() returns false,
// normalize returns null): it never throws and never reads out of bounds. Whatever Fast DDS accepts
// re-serializes and decodes back to the same bytes. For the fixed-size Unitree types, a payload both
// vendors accept as XCDR1 decodes to the same message (compared in Unitree's C layout), and the CRC
// verdict agrees with compute_crc.
#include <cstdint>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "fuzz_support.hpp"
#include "scenebot/msg/all_types.hpp"
#include "scenebot/robot/crc.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "wire_codecs.hpp"

namespace {

using scenebot::fuzz::finding;

template <class T>
const scenebot::msg::TypeOps& ops_of() {
  return dds_type_ops(static_cast<const T*>(nullptr));
}

template <class T>
std::optional<T> decode_fast(const std::uint8_t* bytes, std::size_t size) {
  T out{};
  if (!scenebot::fuzz::decode_fastdds(ops_of<T>(), bytes, size, &out)) return std::nullopt;
  return out;
}

template <class T>
std::vector<std::uint8_t> encode_fast(const T& message) {
  return scenebot::fuzz::encode_fastdds(ops_of<T>(), &message);
}

template <class T>
std::optional<T> decode_cyclone(const std::uint8_t* bytes, std::size_t size, bool& xcdr1) {
  T out{};
  if (!scenebot::fuzz::decode_cyclonedds(ops_of<T>(), bytes, size, &out, xcdr1)) return std::nullopt;
  return out;
}

template <class T>
void check_unitree(const T& fast, const T& cyclone) {
  if (scenebot::robot::c_layout(fast) != scenebot::robot::c_layout(cyclone)) {
    finding(std::string(T::kTypeName) + ": Fast DDS and Cyclone DDS decode the same XCDR1 payload differently");
  }
}

template <class T>
void check_crc(const T& m) {
  const bool ok = scenebot::robot::crc_ok(m);
  if (ok != (m.crc == scenebot::robot::compute_crc(m))) finding(std::string(T::kTypeName) + ": crc_ok disagrees with compute_crc");
  if constexpr (std::is_same_v<T, unitree_hg::msg::LowState>) {
    const bool verdict = scenebot::robot_service::check_low_state(m) == scenebot::robot_service::LowStateVerdict::kOk;
    if (verdict != ok) finding("check_low_state disagrees with crc_ok");
  }
}

template <class T>
void fuzz_type(const std::uint8_t* bytes, std::size_t size) {
  const std::optional<T> fast = decode_fast<T>(bytes, size);
  if (fast) {
    const std::vector<std::uint8_t> again = encode_fast(*fast);
    const std::optional<T> back = decode_fast<T>(again.data(), again.size());
    if (!back) finding(std::string(T::kTypeName) + ": Fast DDS rejects what it serialized itself");
    if (encode_fast(*back) != again) finding(std::string(T::kTypeName) + ": Fast DDS round trip changed the sample");
  }
  bool xcdr1 = false;
  const std::optional<T> cyclone = decode_cyclone<T>(bytes, size, xcdr1);
  if constexpr (std::is_same_v<T, unitree_hg::msg::LowCmd> || std::is_same_v<T, unitree_hg::msg::LowState>) {
    if (fast) check_crc(*fast);
    if (cyclone) check_crc(*cyclone);
    if (fast && cyclone && xcdr1) check_unitree(*fast, *cyclone);
  }
}

using WireTypes = scenebot::msg::WireTypeList<std::tuple>;

template <std::size_t... I>
void dispatch(std::size_t index, const std::uint8_t* bytes, std::size_t size, std::index_sequence<I...>) {
  ((index == I ? fuzz_type<std::tuple_element_t<I, WireTypes>>(bytes, size) : void()), ...);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  constexpr std::size_t kTypes = std::tuple_size_v<WireTypes>;
  dispatch(data[0] % kTypes, data + 1, size - 1, std::make_index_sequence<kTypes>{});
  return 0;
}
