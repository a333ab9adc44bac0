// libFuzzer target for the policy file (common/control/policy.hpp): the safetensors container, then
// the policy built from it, as scenebot-policy and the rollout workers (PolicyWeights_.blob) read it.
// Contract: SafeTensors::parse and Policy::from_safetensors either succeed or throw
// std::runtime_error; every tensor parsed holds exactly the product of its shape in elements;
// serialize() parses back to the same tensors and metadata; a loaded policy acts on an observation of
// its size without a sanitizer report.
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "scenebot/control/policy.hpp"

namespace {

namespace sc = scenebot::control;
using scenebot::fuzz::finding;

void check_shapes(const sc::SafeTensors& f) {
  for (const auto& [name, t] : f.tensors) {
    std::uint64_t numel = 1;
    for (const std::int64_t d : t.shape) {
      if (d < 0) finding("tensor '" + name + "' parsed with a negative dimension");
      const auto u = static_cast<std::uint64_t>(d);
      if (u != 0 && numel > std::numeric_limits<std::uint64_t>::max() / u) {
        finding("tensor '" + name + "' parsed with a shape whose product overflows 64 bits");
      }
      numel *= u;
    }
    if (numel != t.numel()) {
      finding("tensor '" + name + "': shape product " + std::to_string(numel) + ", " + std::to_string(t.numel()) +
              " elements");
    }
  }
}

void check_round_trip(const sc::SafeTensors& f) {
  const std::vector<std::uint8_t> bytes = f.serialize();
  const sc::SafeTensors g = sc::SafeTensors::parse(bytes, "round trip");
  if (g.metadata != f.metadata) finding("safetensors round trip changed the metadata");
  if (g.tensors.size() != f.tensors.size()) finding("safetensors round trip changed the tensor count");
  for (const auto& [name, t] : f.tensors) {
    const auto it = g.tensors.find(name);
    if (it == g.tensors.end() || it->second.shape != t.shape || it->second.data.size() != t.data.size() ||
        (!t.data.empty() && std::memcmp(it->second.data.data(), t.data.data(), 4 * t.data.size()) != 0)) {
      finding("safetensors round trip changed tensor '" + name + "'");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sc::SafeTensors file;
  try {
    file = sc::SafeTensors::parse(std::span<const std::uint8_t>(data, size), "fuzz.safetensors");
  } catch (const std::runtime_error&) {
    return 0;
  }
  check_shapes(file);
  check_round_trip(file);
  try {
    const sc::Policy policy = sc::Policy::from_safetensors(file, "fuzz.safetensors");
    std::vector<float> observation(static_cast<std::size_t>(policy.obs_dim()), 0.5f);
    std::vector<float> action(static_cast<std::size_t>(policy.act_dim()), 0.0f);
    policy.act(observation, action);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
