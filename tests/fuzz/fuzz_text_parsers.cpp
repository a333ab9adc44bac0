// libFuzzer target for the text motion parsers (BVH, Unitree G1 CSV): any input must either parse
// or throw FormatError; anything else (a crash, a sanitizer report, another exception) is a bug.
// Built and run by bench/fuzz_all (tests/fuzz/CMakeLists.txt), seeds in corpus/text_parsers/.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "scenebot/motion/formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sm = scenebot::motion;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const sm::BvhClip clip = sm::parse_bvh(text, "fuzz.bvh");
    // Whatever parses must also go through forward kinematics, with and without End Sites.
    sm::bvh_to_human(clip).validate("fuzz.bvh");
    sm::bvh_to_human(clip, {.scale = 1.0, .y_up = false, .end_sites = false});
  } catch (const sm::FormatError&) {
  }
  try {
    sm::parse_g1_csv(text, "fuzz.csv", 30.0).validate("fuzz.csv");
  } catch (const sm::FormatError&) {
  }
  return 0;
}
