#pragma once
// Unitree's LowCmd_/LowState_ checksum: CRC-32/MPEG-2 (poly 0x04C11DB7, init 0xFFFFFFFF, no
// reflection, no final xor) over the message's C struct layout as 32-bit words, MSB first, all
// words but the trailing crc. The layout image is rebuilt field by field into zeroed memory, so
// padding is always zero whatever the struct held before (the SDK's classic CRC bug).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "scenebot/msg/unitree_hg.hpp"

namespace scenebot::robot {

/// Byte-wise CRC-32/MPEG-2. Check value: "123456789" -> 0x0376E6E7.
std::uint32_t crc32_mpeg2(std::span<const std::uint8_t> bytes);
/// Unitree's crc32_core: words as native integers, each fed MSB first.
std::uint32_t crc32_words(std::span<const std::uint32_t> words);

/// The natural-alignment C layout of the message (LowCmd_ 1004 B, LowState_ 2092 B), padding zeroed.
std::vector<std::uint8_t> c_layout(const unitree_hg::msg::LowCmd& cmd);
std::vector<std::uint8_t> c_layout(const unitree_hg::msg::LowState& state);

/// The CRC the robot expects in `crc` (computed over every word before it).
std::uint32_t compute_crc(const unitree_hg::msg::LowCmd& cmd);
std::uint32_t compute_crc(const unitree_hg::msg::LowState& state);

/// Sets msg.crc.
void seal(unitree_hg::msg::LowCmd& cmd);
void seal(unitree_hg::msg::LowState& state);

/// True if msg.crc matches its contents.
bool crc_ok(const unitree_hg::msg::LowCmd& cmd);
bool crc_ok(const unitree_hg::msg::LowState& state);

inline constexpr std::size_t kLowCmdLayoutBytes = 1004;
inline constexpr std::size_t kLowStateLayoutBytes = 2092;

}  // namespace scenebot::robot
