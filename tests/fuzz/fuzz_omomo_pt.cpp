// libFuzzer target for OMOMO's torch.save() zip (common/src/motion/omomo.cpp: the zip, the pickle
// stack machine, the tensor's storage). The reader takes a path, so the input goes to a scratch file.
// Contract: read_omomo_pt either returns a validated motion (and object track) or throws FormatError.
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "scenebot/motion/formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sm = scenebot::motion;
  const std::string path =
      scenebot::fuzz::write_scratch("fuzz.pt", std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    sm::ObjectTrack object;
    sm::read_omomo_pt(path, &object, 30.0);
  } catch (const sm::FormatError&) {
  }
  return 0;
}
