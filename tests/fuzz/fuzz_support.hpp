#pragma once
// Shared by the fuzz targets in tests/fuzz: a private scratch folder for readers that only take a
// path, and the input split into the files of a folder.
//
// Each target's LLVMFuzzerTestOneInput states its contract: what a valid input gives, and the one
// exception type a bad input may throw. Anything else (a crash, a sanitizer report, another exception,
// which ends in std::terminate) is a finding.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace scenebot::fuzz {

/// A folder of this process's own, created on first use and removed at exit ($TMPDIR, else /tmp).
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/scenebot-fuzz-XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error(pattern + ": mkdtemp failed");
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

/// Writes `bytes` to scratch_dir()/name (replacing it) and returns the path.
inline std::string write_scratch(const std::string& name, std::string_view bytes) {
  const std::filesystem::path path = scratch_dir() / name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error(path.string() + ": cannot write");
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(path.string() + ": write failed");
  return path.string();
}

/// The input as the files of a folder: parts separated by kPartSeparator, at most `max_parts`
/// (the last part keeps any further separators).
inline constexpr std::string_view kPartSeparator = "\n====\n";
inline std::vector<std::string_view> split_parts(std::string_view input, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const std::size_t at = input.find(kPartSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(input.substr(0, at));
    input.remove_prefix(at + kPartSeparator.size());
  }
  parts.push_back(input);
  return parts;
}

/// With SCENEBOT_FUZZ_VERBOSE set, prints the error a reader refused an input with (to see why a seed
/// does not get as far as it should); silent otherwise, as fuzzing needs.
inline void note_refusal(const std::exception& e) {
  static const bool verbose = std::getenv("SCENEBOT_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "refused: %s\n", e.what());
}

/// A finding the harness itself detects (a broken round trip, two decoders disagreeing): abort, so
/// libFuzzer saves the input.
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace scenebot::fuzz
