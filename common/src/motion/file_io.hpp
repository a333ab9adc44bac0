#pragma once
// File helpers shared by the motion readers and writers (private to common/src/motion).
// Readers load the whole file: every format here is a few MB, and the parsers then work on
// one contiguous buffer. Writers go through "<path>.tmp" and a rename so that a failed write
// never leaves a partial file where the final one should be.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

#include "scenebot/motion/motion.hpp"

namespace scenebot::motion::detail {

/// Quaternions within this of unit norm are accepted (and normalised); beyond it a reader refuses.
/// Unitree's CSV prints 6 decimals, so its norms are off by up to ~1e-5.
inline constexpr double kUnitQuatTolerance = 1e-3;
/// Below this |norm^2 - 1| a quaternion is left untouched, so normalising is idempotent and a
/// read -> write -> read round trip reproduces every bit.
inline constexpr double kAlreadyUnit = 1e-12;

/// Normalises q if its norm is within kUnitQuatTolerance of 1; returns false (q untouched) beyond it.
inline bool normalize_unit(Eigen::Quaterniond& q) {
  const double n2 = q.squaredNorm();
  if (!std::isfinite(n2) || std::abs(std::sqrt(n2) - 1.0) > kUnitQuatTolerance) return false;
  if (std::abs(n2 - 1.0) > kAlreadyUnit) q.normalize();
  return true;
}

/// A token as it may appear in an error message: at most 24 bytes, non-printable bytes as '?'.
inline std::string quote(std::string_view token) {
  constexpr std::size_t kMax = 24;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (token.size() > kMax) out += "...";
  out += "'";
  return out;
}

/// The whole file; FormatError "path: cannot open: why" when it cannot be read.
inline std::string read_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw FormatError(path + ": cannot open: " + std::strerror(errno));
  std::string bytes;
  char buf[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw FormatError(path + ": read error");
  return bytes;
}

/// Renames tmp onto path; removes tmp and throws if that fails.
inline void rename_into_place(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename " + tmp + " onto it: " + std::strerror(err));
  }
}

/// Writes bytes to "<path>.tmp", then renames it onto path; on any failure nothing is left behind.
inline void write_file_atomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error(path + ": cannot create " + tmp + ": " + std::strerror(errno));
  bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  int err = ok ? 0 : errno;
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (!ok) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": write failed: " + std::strerror(err));
  }
  rename_into_place(tmp, path);
}

}  // namespace scenebot::motion::detail
