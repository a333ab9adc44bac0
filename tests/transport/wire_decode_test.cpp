// The Fast DDS decoder of every wire type (idl/gen_wire.py's Checked_*PubSubType) against malformed
// samples from the network; regressions of tests/fuzz/fuzz_wire.cpp. Fast DDS 2.9's take() calls the
// type's deserialize() without catching and hands the sample on whatever it returns, so the decoder
// must refuse without throwing and leave a refused sample at its default value.
#include <gtest/gtest.h>

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "scenebot/msg/all_types.hpp"
#include "scenebot/robot/crc.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;
using Bytes = std::vector<std::uint8_t>;

/// One wire type's Fast DDS decoder with the vendor sample a reader reuses between takes.
template <class T>
class FastDecoder {
 public:
  FastDecoder()
      : ops_(*dds_type_ops(static_cast<const T*>(nullptr)).fast),
        type_(static_cast<fdds::TopicDataType*>(ops_.make_type())),
        sample_(ops_.new_sample(), ops_.delete_sample) {}

  Bytes encode(const T& message) {
    ops_.to_wire(&message, sample_.get());
    Payload p(type_->getSerializedSizeProvider(sample_.get())());
    EXPECT_TRUE(type_->serialize(sample_.get(), &p)) << T::kTypeName;
    return {p.data, p.data + p.length};
  }
  /// deserialize()'s verdict; `out` is what the reader would hand on either way.
  bool decode(const Bytes& bytes, T& out) {
    Payload p(static_cast<std::uint32_t>(bytes.size()));
    if (!bytes.empty()) std::memcpy(p.data, bytes.data(), bytes.size());
    p.length = static_cast<std::uint32_t>(bytes.size());
    const bool ok = type_->deserialize(&p, sample_.get());
    ops_.from_wire(sample_.get(), &out);
    return ok;
  }

 private:
  const scenebot::msg::FastTypeOps& ops_;
  std::unique_ptr<fdds::TopicDataType> type_;
  std::unique_ptr<void, void (*)(void*)> sample_;
};

using WireTypes = scenebot::msg::WireTypeList<std::tuple>;

template <class F, std::size_t... I>
void for_each_type(F&& f, std::index_sequence<I...>) {
  (f(std::tuple_element_t<I, WireTypes>{}), ...);
}
template <class F>
void for_each_type(F&& f) {
  for_each_type(f, std::make_index_sequence<std::tuple_size_v<WireTypes>>{});
}

}  // namespace

TEST(WireDecode, AcceptsWhatItSerializesForEveryType) {
  int types = 0;
  for_each_type([&](auto tag) {
    using T = decltype(tag);
    FastDecoder<T> d;
    T sent{};
    fill_sample(sent, 5);
    T got{};
    EXPECT_TRUE(d.decode(d.encode(sent), got)) << T::kTypeName;
    EXPECT_TRUE(got == sent) << T::kTypeName;
    ++types;
  });
  EXPECT_EQ(types, static_cast<int>(std::tuple_size_v<WireTypes>));
}

// fuzz_wire's first finding (ImuSample_, encapsulation kind 0x45): fastcdr threw BadParamException
// through deserialize(), which would have ended the subscriber's process.
TEST(WireDecode, RefusesAnUnknownEncapsulationWithoutThrowing) {
  const Bytes crash = {0x00, 0x45, 0x00, 0x8e, 0xb9, 0x45, 0x00, 0x90, 0xb9, 0x45, 0x25,
                       0x92, 0xb9, 0x45, 0x00, 0x94, 0xb9, 0x45, 0x00, 0x96, 0xb9, 0x45};
  {
    FastDecoder<scenebot::msg::ImuSample> d;
    scenebot::msg::ImuSample got{};
    bool ok = true;
    EXPECT_NO_THROW(ok = d.decode(crash, got));
    EXPECT_FALSE(ok);
    EXPECT_TRUE(got == scenebot::msg::ImuSample{});
  }
  int refused = 0;
  for_each_type([&](auto tag) {
    using T = decltype(tag);
    FastDecoder<T> d;
    T sent{};
    fill_sample(sent, 9);
    Bytes bytes = d.encode(sent);
    bytes[1] = 0x45;  // neither CDR_BE (0x00) nor CDR_LE (0x01)
    T got{};
    bool ok = true;
    EXPECT_NO_THROW(ok = d.decode(bytes, got)) << T::kTypeName;
    EXPECT_FALSE(ok) << T::kTypeName;
    EXPECT_TRUE(got == T{}) << T::kTypeName << ": a refused sample keeps decoded values";
    refused += !ok;
  });
  EXPECT_EQ(refused, static_cast<int>(std::tuple_size_v<WireTypes>));
}

// EStop_.engage is an IDL boolean: fastcdr throws BadParamException for a byte other than 0 or 1.
TEST(WireDecode, RefusesABoolByteOtherThanZeroOrOne) {
  FastDecoder<scenebot::msg::EStop> d;
  scenebot::msg::EStop e;
  e.stamp_ns = 123;
  e.source = "operator";
  e.reason = "test";
  e.engage = false;
  const Bytes clear = d.encode(e);
  e.engage = true;
  Bytes engage = d.encode(e);
  ASSERT_EQ(clear.size(), engage.size());
  std::size_t at = 0, differing = 0;
  for (std::size_t i = 0; i < clear.size(); ++i) {
    if (clear[i] != engage[i]) {
      at = i;
      ++differing;
    }
  }
  ASSERT_EQ(differing, 1u) << "engage is one byte";
  engage[at] = 2;
  scenebot::msg::EStop got;
  bool ok = true;
  EXPECT_NO_THROW(ok = d.decode(engage, got));
  EXPECT_FALSE(ok);
  EXPECT_FALSE(got.engage);
  EXPECT_EQ(got.source, "");
}

// A truncated LowCmd_ decoded into the sample that held a good one: the reader hands the sample on,
// and it must not be the good command's tail under a new head (crc_ok rejects the default sample).
TEST(WireDecode, ATruncatedLowCmdLeavesNothingOfThePreviousOne) {
  FastDecoder<unitree_hg::msg::LowCmd> d;
  unitree_hg::msg::LowCmd good{};
  good.mode_machine = 5;
  for (std::size_t j = 0; j < 29; ++j) {
    good.motor_cmd[j].mode = 1;
    good.motor_cmd[j].q = 0.1f * static_cast<float>(j);
    good.motor_cmd[j].kp = 60.0f;
  }
  scenebot::robot::seal(good);
  const Bytes bytes = d.encode(good);
  unitree_hg::msg::LowCmd got{};
  ASSERT_TRUE(d.decode(bytes, got));
  ASSERT_TRUE(got == good);
  const Bytes head(bytes.begin(), bytes.begin() + 500);
  EXPECT_FALSE(d.decode(head, got));
  EXPECT_TRUE(got == unitree_hg::msg::LowCmd{});
  EXPECT_FALSE(scenebot::robot::crc_ok(got));
}
