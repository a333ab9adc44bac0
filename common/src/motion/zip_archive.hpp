#pragma once
// libzip plumbing shared by the npz and OMOMO .pt readers (private to common/src/motion).

#include <zip.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "scenebot/motion/motion.hpp"

namespace scenebot::motion::detail {

/// Larger entries are refused before allocating: a zip header can claim any size.
inline constexpr zip_uint64_t kMaxZipEntryBytes = zip_uint64_t{1} << 31;

struct ZipDiscard {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileClose {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};
using ZipArchive = std::unique_ptr<zip_t, ZipDiscard>;

inline std::string zip_error_text(int code) {
  zip_error_t err;
  zip_error_init_with_code(&err, code);
  std::string text = zip_error_strerror(&err);
  zip_error_fini(&err);
  return text;
}

/// All bytes of entry `index` (`size` from its stat); errors name `source` ("FILE:ENTRY") and the byte.
/// The buffer grows with what the entry really holds: a header claiming 2 GiB in a 100-byte file
/// (a fuzz finding) costs nothing until 2 GiB actually inflate.
inline std::vector<std::uint8_t> read_zip_entry(zip_t* zip, zip_uint64_t index, zip_uint64_t size,
                                                const std::string& source) {
  if (size > kMaxZipEntryBytes) {
    throw FormatError(source + ": byte 0: entry of " + std::to_string(size) + " bytes is too large");
  }
  std::unique_ptr<zip_file_t, ZipFileClose> file(zip_fopen_index(zip, index, 0));
  if (!file) throw FormatError(source + ": byte 0: cannot open entry: " + zip_strerror(zip));
  std::vector<std::uint8_t> bytes;
  std::vector<std::uint8_t> chunk(std::size_t{1} << 16);
  while (bytes.size() < size) {
    const zip_uint64_t want = std::min<zip_uint64_t>(chunk.size(), size - bytes.size());
    const zip_int64_t n = zip_fread(file.get(), chunk.data(), want);
    if (n < 0) throw FormatError(source + ": byte " + std::to_string(bytes.size()) + ": " + zip_file_strerror(file.get()));
    if (n == 0) break;
    bytes.insert(bytes.end(), chunk.begin(), chunk.begin() + n);
  }
  if (bytes.size() != size) {
    throw FormatError(source + ": byte " + std::to_string(bytes.size()) + ": entry ends before its " +
                      std::to_string(size) + " bytes");
  }
  return bytes;
}

}  // namespace scenebot::motion::detail
