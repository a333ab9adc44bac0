// libFuzzer target for numpy .npz (a zip of .npy; common/src/motion/npz.cpp) and the robot motions
// and object tracks read from it (motion_npz.cpp: BeyondMimic's and holosoma's layouts). The readers
// take a path, so the input goes to a scratch file. Contract: each either returns a validated result
// or throws FormatError.
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "scenebot/motion/formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sm = scenebot::motion;
  const std::string path =
      scenebot::fuzz::write_scratch("fuzz.npz", std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    sm::read_npz(path);
  } catch (const sm::FormatError&) {
    return 0;  // the layouts below read through read_npz: nothing more to learn
  }
  try {
    sm::read_motion_npz(path);
  } catch (const sm::FormatError&) {
  }
  try {
    sm::ObjectTrack track;
    sm::read_object_npz(path, track);
  } catch (const sm::FormatError&) {
  }
  return 0;
}
