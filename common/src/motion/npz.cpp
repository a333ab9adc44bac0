// numpy .npz: a zip of .npy files, one per array (libzip reads stored and deflated entries;
// writing stores them uncompressed, as numpy.savez does).
#include <zip.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "file_io.hpp"
#include "zip_archive.hpp"
#include "scenebot/motion/formats.hpp"

namespace scenebot::motion {

namespace {

using detail::ZipDiscard;
using detail::zip_error_text;

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::map<std::string, NpyArray> read_npz(const std::string& path) {
  int code = 0;
  std::unique_ptr<zip_t, ZipDiscard> zip(zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code));
  if (!zip) {
    if (code == ZIP_ER_OPEN || code == ZIP_ER_NOENT) throw FormatError(path + ": cannot open: " + zip_error_text(code));
    throw FormatError(path + ": byte 0: not a readable zip archive: " + zip_error_text(code));
  }
  std::map<std::string, NpyArray> arrays;
  const zip_int64_t entries = zip_get_num_entries(zip.get(), 0);
  for (zip_int64_t i = 0; i < entries; ++i) {
    const auto index = static_cast<zip_uint64_t>(i);
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(zip.get(), index, 0, &st) != 0 || (st.valid & ZIP_STAT_NAME) == 0 ||
        (st.valid & ZIP_STAT_SIZE) == 0) {
      throw FormatError(path + ": entry " + std::to_string(i) + ": " + zip_strerror(zip.get()));
    }
    const std::string name = st.name;
    if (ends_with(name, "/")) continue;  // directory entries hold nothing
    const std::string source = path + ":" + name;
    if (!ends_with(name, ".npy")) throw FormatError(source + ": byte 0: entry is not a .npy array");
    const std::vector<std::uint8_t> bytes = detail::read_zip_entry(zip.get(), index, st.size, source);
    const std::string key = name.substr(0, name.size() - 4);
    if (arrays.count(key) != 0) throw FormatError(source + ": byte 0: duplicate array '" + key + "'");
    arrays.emplace(key, parse_npy(bytes.data(), bytes.size(), source));
  }
  if (arrays.empty()) throw FormatError(path + ": byte 0: no arrays in the archive");
  return arrays;
}

void write_npz(const std::map<std::string, NpyArray>& arrays, const std::string& path) {
  // libzip writes nothing at all for an archive without entries, so refuse it up front.
  if (arrays.empty()) throw std::invalid_argument(path + ": write_npz: no arrays");
  // Encode everything first: a bad array fails before any file is touched.
  std::vector<std::vector<std::uint8_t>> encoded;
  encoded.reserve(arrays.size());
  for (const auto& [key, array] : arrays) {
    if (key.empty()) throw std::invalid_argument(path + ": write_npz: empty array name");
    encoded.push_back(encode_npy(array));
  }

  const std::string tmp = path + ".tmp";
  int code = 0;
  std::unique_ptr<zip_t, ZipDiscard> zip(zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code));
  if (!zip) throw std::runtime_error(path + ": cannot create " + tmp + ": " + zip_error_text(code));
  std::size_t k = 0;
  for (const auto& [key, array] : arrays) {
    const std::vector<std::uint8_t>& bytes = encoded[k++];
    // The buffers outlive zip_close (freep = 0): libzip reads them only when it writes the archive.
    zip_source_t* src = zip_source_buffer(zip.get(), bytes.data(), bytes.size(), 0);
    if (src == nullptr) throw std::runtime_error(path + ": " + zip_strerror(zip.get()));
    const zip_int64_t index = zip_file_add(zip.get(), (key + ".npy").c_str(), src, ZIP_FL_ENC_UTF_8 | ZIP_FL_OVERWRITE);
    if (index < 0) {
      zip_source_free(src);
      throw std::runtime_error(path + ": cannot add " + key + ".npy: " + zip_strerror(zip.get()));
    }
    if (zip_set_file_compression(zip.get(), static_cast<zip_uint64_t>(index), ZIP_CM_STORE, 0) != 0) {
      throw std::runtime_error(path + ": " + zip_strerror(zip.get()));
    }
  }
  if (zip_close(zip.get()) != 0) {
    const std::string why = zip_strerror(zip.get());
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write " + tmp + ": " + why);
  }
  zip.release();  // zip_close freed it
  detail::rename_into_place(tmp, path);
}

}  // namespace scenebot::motion
