// libFuzzer target for the text motion parsers (BVH, Unitree G1 CSV): any input must either parse
// or throw FormatError; anything else (a crash, a sanitizer report, another exception) is a bug.
//
// Build (from the repository root, after configuring build-formats so the IDL headers exist):
//   clang++-14 -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
//     -I common/include -I idl/include -I build-formats/idl/gen/include -I /usr/include/eigen3 \
//     tests/fuzz/fuzz_text_parsers.cpp common/src/motion/bvh.cpp common/src/motion/g1_csv.cpp \
//     common/src/motion/motion.cpp -o build-formats/fuzz_text_parsers
// Run (new inputs go to the first folder, so keep it out of the source tree):
//   mkdir -p build-formats/fuzz-corpus build-formats/fuzz-artifacts
//   build-formats/fuzz_text_parsers -max_total_time=60 -artifact_prefix=build-formats/fuzz-artifacts/ \
//     build-formats/fuzz-corpus tests/fuzz/corpus/bvh tests/fuzz/corpus/csv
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
