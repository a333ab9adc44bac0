// libFuzzer target for numpy .npy (common/src/motion/npy.cpp) and holosoma's joint-position .npy on
// top of it. Contract: parse_npy either returns an array or throws FormatError; what it returns
// encodes again (encode_npy) and parses back to the same array; read_holosoma_npy either returns a
// validated motion or throws FormatError.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "scenebot/motion/formats.hpp"

namespace {

namespace sm = scenebot::motion;

bool same_value(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void check_round_trip(const sm::NpyArray& a) {
  const std::vector<std::uint8_t> bytes = sm::encode_npy(a);  // throws std::invalid_argument: a finding
  const sm::NpyArray b = sm::parse_npy(bytes.data(), bytes.size(), "round trip");
  if (b.dtype != a.dtype || b.shape != a.shape || b.strings != a.strings || b.data.size() != a.data.size()) {
    scenebot::fuzz::finding("npy round trip changed dtype, shape or strings of a " + a.dtype + " array");
  }
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    if (!same_value(a.data[i], b.data[i])) scenebot::fuzz::finding("npy round trip changed element " + std::to_string(i));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    check_round_trip(sm::parse_npy(data, size, "fuzz.npy"));
  } catch (const sm::FormatError&) {
  }
  const std::string path =
      scenebot::fuzz::write_scratch("fuzz.npy", std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    sm::read_holosoma_npy(path, 120.0);
  } catch (const sm::FormatError&) {
  }
  return 0;
}
