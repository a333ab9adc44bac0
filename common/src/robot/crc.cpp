#include "scenebot/robot/crc.hpp"

#include <array>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace scenebot::robot {
namespace {

constexpr std::uint32_t kPoly = 0x04C11DB7u;

constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i << 24;
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 0x80000000u) ? (crc << 1) ^ kPoly : crc << 1;
    table[i] = crc;
  }
  return table;
}
constexpr auto kTable = make_table();

constexpr std::uint32_t update(std::uint32_t crc, std::uint8_t byte) {
  return (crc << 8) ^ kTable[((crc >> 24) ^ byte) & 0xFFu];
}

// Writes scalars at their natural alignment, as a C compiler lays out a struct.
class CLayoutWriter {
 public:
  explicit CLayoutWriter(std::size_t size) : bytes_(size, 0) {}
  template <class T>
  void put(T value) {
    static_assert(std::is_arithmetic_v<T>);
    align(alignof(T));
    if (offset_ + sizeof(T) > bytes_.size()) throw std::logic_error("C layout overflow");
    std::memcpy(bytes_.data() + offset_, &value, sizeof(T));
    offset_ += sizeof(T);
  }
  template <class T, std::size_t N>
  void put(const std::array<T, N>& values) {
    for (const T& v : values) put(v);
  }
  void align(std::size_t a) { offset_ = (offset_ + a - 1) / a * a; }
  std::vector<std::uint8_t> finish(std::size_t struct_align) {
    align(struct_align);
    if (offset_ != bytes_.size()) throw std::logic_error("C layout size mismatch");
    return std::move(bytes_);
  }

 private:
  std::vector<std::uint8_t> bytes_;
  std::size_t offset_ = 0;
};

// Every Unitree struct holds a 4-byte scalar, so each is 4-aligned and padded to a multiple of 4.
constexpr std::size_t kAlign = 4;

void put(CLayoutWriter& w, const unitree_hg::msg::MotorCmd& m) {
  w.align(kAlign);
  w.put(m.mode);
  w.put(m.q);
  w.put(m.dq);
  w.put(m.tau);
  w.put(m.kp);
  w.put(m.kd);
  w.put(m.reserve);
  w.align(kAlign);
}

void put(CLayoutWriter& w, const unitree_hg::msg::IMUState& s) {
  w.align(kAlign);
  w.put(s.quaternion);
  w.put(s.gyroscope);
  w.put(s.accelerometer);
  w.put(s.rpy);
  w.put(s.temperature);
  w.align(kAlign);
}

void put(CLayoutWriter& w, const unitree_hg::msg::MotorState& s) {
  w.align(kAlign);
  w.put(s.mode);
  w.put(s.q);
  w.put(s.dq);
  w.put(s.ddq);
  w.put(s.tau_est);
  w.put(s.temperature);
  w.put(s.vol);
  w.put(s.sensor);
  w.put(s.motorstate);
  w.put(s.reserve);
  w.align(kAlign);
}

std::uint32_t crc_of_layout(const std::vector<std::uint8_t>& image) {
  std::vector<std::uint32_t> words(image.size() / 4 - 1);  // all but the trailing crc
  std::memcpy(words.data(), image.data(), words.size() * 4);
  return crc32_words(words);
}

}  // namespace

std::uint32_t crc32_mpeg2(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) crc = update(crc, b);
  return crc;
}

std::uint32_t crc32_words(std::span<const std::uint32_t> words) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::uint32_t w : words) {
    crc = update(crc, static_cast<std::uint8_t>(w >> 24));
    crc = update(crc, static_cast<std::uint8_t>(w >> 16));
    crc = update(crc, static_cast<std::uint8_t>(w >> 8));
    crc = update(crc, static_cast<std::uint8_t>(w));
  }
  return crc;
}

std::vector<std::uint8_t> c_layout(const unitree_hg::msg::LowCmd& cmd) {
  CLayoutWriter w(kLowCmdLayoutBytes);
  w.put(cmd.mode_pr);
  w.put(cmd.mode_machine);
  for (const auto& m : cmd.motor_cmd) put(w, m);
  w.put(cmd.reserve);
  w.put(cmd.crc);
  return w.finish(kAlign);
}

std::vector<std::uint8_t> c_layout(const unitree_hg::msg::LowState& state) {
  CLayoutWriter w(kLowStateLayoutBytes);
  w.put(state.version);
  w.put(state.mode_pr);
  w.put(state.mode_machine);
  w.put(state.tick);
  put(w, state.imu_state);
  for (const auto& m : state.motor_state) put(w, m);
  w.put(state.wireless_remote);
  w.put(state.reserve);
  w.put(state.crc);
  return w.finish(kAlign);
}

std::uint32_t compute_crc(const unitree_hg::msg::LowCmd& cmd) { return crc_of_layout(c_layout(cmd)); }
std::uint32_t compute_crc(const unitree_hg::msg::LowState& state) { return crc_of_layout(c_layout(state)); }
void seal(unitree_hg::msg::LowCmd& cmd) { cmd.crc = compute_crc(cmd); }
void seal(unitree_hg::msg::LowState& state) { state.crc = compute_crc(state); }
bool crc_ok(const unitree_hg::msg::LowCmd& cmd) { return cmd.crc == compute_crc(cmd); }
bool crc_ok(const unitree_hg::msg::LowState& state) { return state.crc == compute_crc(state); }

}  // namespace scenebot::robot
