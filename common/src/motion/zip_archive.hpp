#pragma once
// libzip plumbing shared by the npz and OMOMO .pt readers (private to common/src/motion).

#include <zip.h>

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
inline std::vector<std::uint8_t> read_zip_entry(zip_t* zip, zip_uint64_t index, zip_uint64_t size,
                                                const std::string& source) {
  if (size > kMaxZipEntryBytes) {
    throw FormatError(source + ": byte 0: entry of " + std::to_string(size) + " bytes is too large");
  }
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  std::unique_ptr<zip_file_t, ZipFileClose> file(zip_fopen_index(zip, index, 0));
  if (!file) throw FormatError(source + ": byte 0: cannot open entry: " + zip_strerror(zip));
  std::size_t got = 0;
  while (got < bytes.size()) {
    const zip_int64_t n = zip_fread(file.get(), bytes.data() + got, bytes.size() - got);
    if (n < 0) throw FormatError(source + ": byte " + std::to_string(got) + ": " + zip_file_strerror(file.get()));
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got != bytes.size()) {
    throw FormatError(source + ": byte " + std::to_string(got) + ": entry ends before its " +
                      std::to_string(bytes.size()) + " bytes");
  }
  return bytes;
}

}  // namespace scenebot::motion::detail
