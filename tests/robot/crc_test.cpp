#include <gtest/gtest.h>

#include <cstring>
#include <string_view>

#include "scenebot/msg/unitree_hg_fill.hpp"
#include "scenebot/robot/crc.hpp"

namespace sr = scenebot::robot;

TEST(Crc, Mpeg2CheckValue) {
  constexpr std::string_view check = "123456789";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(check.data());
  EXPECT_EQ(sr::crc32_mpeg2({bytes, check.size()}), 0x0376E6E7u);
}

TEST(Crc, WordsAreFedMostSignificantByteFirst) {
  // "1234" as one big-endian word, then the same bytes through the byte-wise CRC.
  const std::uint32_t word = 0x31323334u;
  const std::uint8_t bytes[] = {0x31, 0x32, 0x33, 0x34};
  EXPECT_EQ(sr::crc32_words({&word, 1}), sr::crc32_mpeg2(bytes));
  EXPECT_NE(sr::crc32_words({&word, 1}), 0xFFFFFFFFu);
}

TEST(Crc, LayoutSizesMatchUnitreeStructs) {
  EXPECT_EQ(sr::c_layout(unitree_hg::msg::LowCmd{}).size(), 1004u);
  EXPECT_EQ(sr::c_layout(unitree_hg::msg::LowState{}).size(), 2092u);
  // The neutral structs are laid out like the C structs too (std::array of standard-layout types).
  EXPECT_EQ(sizeof(unitree_hg::msg::LowCmd), 1004u);
  EXPECT_EQ(sizeof(unitree_hg::msg::LowState), 2092u);
}

TEST(Crc, LayoutPlacesFieldsAtCOffsetsWithZeroPadding) {
  unitree_hg::msg::LowCmd cmd;
  cmd.mode_pr = 0xAA;
  cmd.mode_machine = 0x05;
  cmd.motor_cmd[0].mode = 0x01;
  cmd.motor_cmd[0].q = 1.5f;
  cmd.motor_cmd[34].reserve = 0xDEADBEEFu;
  cmd.crc = 0x12345678u;
  const auto image = sr::c_layout(cmd);
  EXPECT_EQ(image[0], 0xAA);
  EXPECT_EQ(image[1], 0x05);
  EXPECT_EQ(image[2], 0);  // padding before motor_cmd (4-aligned)
  EXPECT_EQ(image[3], 0);
  EXPECT_EQ(image[4], 0x01);  // motor_cmd[0].mode
  EXPECT_EQ(image[5] | image[6] | image[7], 0);
  float q = 0;
  std::memcpy(&q, &image[8], 4);
  EXPECT_EQ(q, 1.5f);
  std::uint32_t reserve = 0, crc = 0;
  std::memcpy(&reserve, &image[4 + 34 * 28 + 24], 4);
  std::memcpy(&crc, &image[1000], 4);
  EXPECT_EQ(reserve, 0xDEADBEEFu);
  EXPECT_EQ(crc, 0x12345678u);
}

TEST(Crc, SealThenVerifyAndDetectSingleBitFlip) {
  unitree_hg::msg::LowCmd cmd;
  fill_sample(cmd, 3);
  sr::seal(cmd);
  EXPECT_TRUE(sr::crc_ok(cmd));
  cmd.motor_cmd[7].mode ^= 0x01;
  EXPECT_FALSE(sr::crc_ok(cmd));

  unitree_hg::msg::LowState state;
  fill_sample(state, 9);
  sr::seal(state);
  EXPECT_TRUE(sr::crc_ok(state));
  state.wireless_remote[39] ^= 0x01;
  EXPECT_FALSE(sr::crc_ok(state));
}

TEST(Crc, CrcCoversEveryWordButItself) {
  unitree_hg::msg::LowState state;
  sr::seal(state);
  const auto before = state.crc;
  state.crc ^= 0xFFFFFFFFu;  // changing the crc field itself does not change the computed value
  EXPECT_EQ(sr::compute_crc(state), before);
  state.reserve[3] = 1;  // the last covered word does
  EXPECT_NE(sr::compute_crc(state), before);
}
