// numpy .npy (format versions 1-3): magic, a Python-literal header dict (descr, fortran_order,
// shape), then the raw C-order data. Only the dtypes motion files use are supported; every size is
// checked against the bytes present before anything is allocated, so a hostile header cannot make
// the reader allocate more than the file holds.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>

#include "file_io.hpp"
#include "scenebot/motion/formats.hpp"

namespace scenebot::motion {

static_assert(std::endian::native == std::endian::little, "the npy code copies little-endian data as is");

namespace {

constexpr std::uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
constexpr std::size_t kAlign = 64;  // numpy pads the header so the data starts 64-byte aligned

enum class Kind { kFloat, kInt, kUInt, kBool, kUnicode };

struct Dtype {
  Kind kind;
  std::size_t item_size;  ///< bytes per element
  std::size_t chars = 0;  ///< unicode: code points per element
};

/// The supported dtype of a descr, or false.
bool dtype_of(std::string_view descr, Dtype& out) {
  if (descr == "<f4")
    out = {Kind::kFloat, 4};
  else if (descr == "<f8")
    out = {Kind::kFloat, 8};
  else if (descr == "<i4")
    out = {Kind::kInt, 4};
  else if (descr == "<i8")
    out = {Kind::kInt, 8};
  else if (descr == "|u1" || descr == "<u1")
    out = {Kind::kUInt, 1};
  else if (descr == "|b1")
    out = {Kind::kBool, 1};
  else if (descr.size() > 2 && descr.substr(0, 2) == "<U") {
    std::size_t n = 0;
    for (const char c : descr.substr(2)) {
      if (c < '0' || c > '9' || n > 1'000'000) return false;
      n = n * 10 + static_cast<std::size_t>(c - '0');
    }
    if (n == 0) return false;
    out = {Kind::kUnicode, 4 * n, n};
  } else {
    return false;
  }
  return true;
}

/// The element count of a shape, or false on overflow.
bool element_count(const std::vector<std::size_t>& shape, std::size_t& out) {
  std::size_t n = 1;
  for (const std::size_t d : shape) {
    if (d != 0 && n > std::numeric_limits<std::size_t>::max() / d) return false;
    n *= d;
  }
  out = n;
  return true;
}

/// The header dict, a Python literal such as {'descr': '<f4', 'fortran_order': False, 'shape': (441, 29), }.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, std::size_t base, const std::string& source)
      : s_(text), base_(base), source_(source) {}

  void parse(std::string& descr, bool& fortran, std::vector<std::size_t>& shape) {
    bool have_descr = false, have_fortran = false, have_shape = false;
    skip_ws();
    expect('{');
    for (;;) {
      skip_ws();
      if (peek() == '}') break;
      const std::size_t key_at = i_;
      const std::string key = string();
      skip_ws();
      expect(':');
      skip_ws();
      if (key == "descr") {
        if (peek() == '[') fail("structured dtypes are not supported");
        descr = string();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran = boolean();
        have_fortran = true;
      } else if (key == "shape") {
        shape = tuple();
        have_shape = true;
      } else {
        i_ = key_at;
        fail("unknown header key " + detail::quote(key));
      }
      skip_ws();
      if (peek() == ',') ++i_;
    }
    ++i_;
    skip_ws();
    if (i_ != s_.size()) fail("unexpected text after the header dict");
    if (!have_descr || !have_fortran || !have_shape) fail("header lacks descr, fortran_order or shape");
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw FormatError(source_ + ": byte " + std::to_string(base_ + i_) + ": " + why);
  }

 private:
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip_ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t')) ++i_;
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "' in the header");
    ++i_;
  }
  std::string string() {
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted string in the header");
    const std::size_t start = ++i_;
    while (i_ < s_.size() && s_[i_] != q) {
      if (s_[i_] == '\\') fail("escapes in header strings are not supported");
      ++i_;
    }
    if (i_ >= s_.size()) fail("unterminated string in the header");
    return std::string(s_.substr(start, i_++ - start));
  }
  bool boolean() {
    if (s_.substr(i_, 4) == "True") {
      i_ += 4;
      return true;
    }
    if (s_.substr(i_, 5) == "False") {
      i_ += 5;
      return false;
    }
    fail("expected True or False");
  }
  std::vector<std::size_t> tuple() {
    std::vector<std::size_t> dims;
    expect('(');
    for (;;) {
      skip_ws();
      if (peek() == ')') break;
      if (peek() < '0' || peek() > '9') fail("expected a dimension in the shape");
      std::size_t d = 0;
      while (peek() >= '0' && peek() <= '9') {
        if (d > (std::numeric_limits<std::size_t>::max() - 9) / 10) fail("dimension too large");
        d = d * 10 + static_cast<std::size_t>(peek() - '0');
        ++i_;
      }
      if (peek() == 'L') ++i_;  // Python 2 longs, as old numpy wrote them
      dims.push_back(d);
      skip_ws();
      if (peek() == ',') {
        ++i_;
      } else if (peek() != ')') {
        fail("expected ',' or ')' in the shape");
      }
    }
    ++i_;
    if (dims.size() > 32) fail("more than 32 dimensions");
    return dims;
  }

  std::string_view s_;
  std::size_t base_;
  const std::string& source_;
  std::size_t i_ = 0;
};

/// UTF-32 code point to UTF-8; false for surrogates and values above U+10FFFF.
bool append_utf8(std::uint32_t c, std::string& out) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    if (c >= 0xD800 && c <= 0xDFFF) return false;
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c <= 0x10FFFF) {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    return false;
  }
  return true;
}

/// UTF-8 to code points; false on malformed input.
bool decode_utf8(std::string_view s, std::vector<std::uint32_t>& out) {
  out.clear();
  for (std::size_t i = 0; i < s.size();) {
    const auto b = static_cast<unsigned char>(s[i]);
    std::size_t len = 0;
    std::uint32_t c = 0;
    if (b < 0x80) {
      len = 1;
      c = b;
    } else if ((b & 0xE0) == 0xC0) {
      len = 2;
      c = b & 0x1F;
    } else if ((b & 0xF0) == 0xE0) {
      len = 3;
      c = b & 0x0F;
    } else if ((b & 0xF8) == 0xF0) {
      len = 4;
      c = b & 0x07;
    } else {
      return false;
    }
    if (i + len > s.size()) return false;
    for (std::size_t k = 1; k < len; ++k) {
      const auto cont = static_cast<unsigned char>(s[i + k]);
      if ((cont & 0xC0) != 0x80) return false;
      c = (c << 6) | (cont & 0x3F);
    }
    if (c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) return false;
    out.push_back(c);
    i += len;
  }
  return true;
}

[[noreturn]] void fail_at(const std::string& source, std::size_t offset, const std::string& why) {
  throw FormatError(source + ": byte " + std::to_string(offset) + ": " + why);
}

[[noreturn]] void throw_invalid(const std::string& why) { throw std::invalid_argument(why); }

std::string shape_literal(const std::vector<std::size_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

}  // namespace

std::size_t NpyArray::size() const {
  std::size_t n = 0;
  return element_count(shape, n) ? n : std::numeric_limits<std::size_t>::max();
}

NpyArray parse_npy(const std::uint8_t* bytes, std::size_t size, const std::string& source) {
  auto fail = [&source](std::size_t offset, const std::string& why) { fail_at(source, offset, why); };
  if (size < 10 || std::memcmp(bytes, kMagic, sizeof kMagic) != 0) fail(0, "not an npy file (bad magic)");
  const unsigned major = bytes[6];
  if (major < 1 || major > 3) fail(6, "unsupported npy format version " + std::to_string(major));
  std::size_t header_len = 0, header_at = 0;
  if (major == 1) {
    header_len = static_cast<std::size_t>(bytes[8]) | static_cast<std::size_t>(bytes[9]) << 8;
    header_at = 10;
  } else {
    if (size < 12) fail(size, "file ends inside the header length");
    header_len = static_cast<std::size_t>(bytes[8]) | static_cast<std::size_t>(bytes[9]) << 8 |
                 static_cast<std::size_t>(bytes[10]) << 16 | static_cast<std::size_t>(bytes[11]) << 24;
    header_at = 12;
  }
  if (header_len > size - header_at) {
    fail(size, "file ends inside the header (" + std::to_string(header_len) + " header bytes declared)");
  }

  NpyArray out;
  bool fortran = false;
  HeaderParser(std::string_view(reinterpret_cast<const char*>(bytes + header_at), header_len), header_at, source)
      .parse(out.dtype, fortran, out.shape);
  if (fortran) fail(header_at, "fortran_order True is not supported (C order only)");
  Dtype dt{};
  if (!dtype_of(out.dtype, dt)) fail(header_at, "unsupported dtype " + detail::quote(out.dtype));

  const std::size_t data_at = header_at + header_len;
  std::size_t count = 0;
  if (!element_count(out.shape, count) ||
      (count != 0 && dt.item_size > std::numeric_limits<std::size_t>::max() / count)) {
    fail(header_at, "shape " + shape_literal(out.shape) + " overflows");
  }
  const std::size_t want = count * dt.item_size, have = size - data_at;
  if (have < want) {
    fail(size, "data truncated: shape " + shape_literal(out.shape) + " needs " + std::to_string(want) + " bytes, " +
                   std::to_string(have) + " present");
  }
  if (have > want) fail(data_at + want, std::to_string(have - want) + " unexpected bytes after the data");

  const std::uint8_t* p = bytes + data_at;
  if (dt.kind == Kind::kUnicode) {
    out.strings.resize(count);
    for (std::size_t e = 0; e < count; ++e) {
      std::string& s = out.strings[e];
      std::size_t n = dt.chars;  // numpy strips trailing NULs
      while (n > 0 && std::memcmp(p + e * dt.item_size + 4 * (n - 1), "\0\0\0\0", 4) == 0) --n;
      for (std::size_t k = 0; k < n; ++k) {
        std::uint32_t c = 0;
        std::memcpy(&c, p + e * dt.item_size + 4 * k, 4);
        if (!append_utf8(c, s)) fail(data_at + e * dt.item_size + 4 * k, "invalid code point in a unicode string");
      }
    }
    return out;
  }

  out.data.resize(count);
  for (std::size_t e = 0; e < count; ++e) {
    const std::uint8_t* q = p + e * dt.item_size;
    double& v = out.data[e];
    switch (dt.kind) {
      case Kind::kFloat:
        if (dt.item_size == 4) {
          float f = 0;
          std::memcpy(&f, q, 4);
          v = f;
        } else {
          std::memcpy(&v, q, 8);
        }
        break;
      case Kind::kInt:
        if (dt.item_size == 4) {
          std::int32_t i = 0;
          std::memcpy(&i, q, 4);
          v = i;
        } else {
          std::int64_t i = 0;
          std::memcpy(&i, q, 8);
          // Doubles hold integers exactly only up to 2^53; beyond, a round trip would change them.
          constexpr std::int64_t kExact = std::int64_t{1} << 53;
          if (i > kExact || i < -kExact) fail(data_at + e * 8, "int64 value " + std::to_string(i) + " exceeds 2^53");
          v = static_cast<double>(i);
        }
        break;
      case Kind::kUInt:
        v = *q;
        break;
      case Kind::kBool:
        if (*q > 1) fail(data_at + e, "bool byte " + std::to_string(*q) + " is neither 0 nor 1");
        v = *q;
        break;
      case Kind::kUnicode:
        break;
    }
  }
  return out;
}

NpyArray read_npy(const std::string& path) {
  const std::string bytes = detail::read_file(path);
  return parse_npy(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), path);
}

std::vector<std::uint8_t> encode_npy(const NpyArray& array) {
  auto bad = [](const std::string& why) { throw_invalid("encode_npy: " + why); };
  Dtype dt{};
  if (!dtype_of(array.dtype, dt)) bad("unsupported dtype " + detail::quote(array.dtype));
  std::size_t count = 0;
  if (!element_count(array.shape, count)) bad("shape overflows");
  if (dt.kind == Kind::kUnicode ? array.strings.size() != count : array.data.size() != count) {
    bad("shape " + shape_literal(array.shape) + " holds " + std::to_string(count) + " elements, the array has " +
        std::to_string(dt.kind == Kind::kUnicode ? array.strings.size() : array.data.size()));
  }

  // The same header numpy writes, byte for byte: dict, spaces, '\n', total a multiple of 64.
  std::string header =
      "{'descr': '" + array.dtype + "', 'fortran_order': False, 'shape': " + shape_literal(array.shape) + ", }";
  std::size_t prefix = 10;
  std::size_t pad = kAlign - (prefix + header.size() + 1) % kAlign;
  if (header.size() + pad + 1 > 0xFFFF) {  // version 2: 4-byte header length
    prefix = 12;
    pad = kAlign - (prefix + header.size() + 1) % kAlign;
  }
  header.append(pad, ' ');
  header += '\n';

  std::vector<std::uint8_t> out(prefix + header.size() + count * dt.item_size, 0);
  std::memcpy(out.data(), kMagic, sizeof kMagic);
  out[6] = prefix == 10 ? 1 : 2;
  out[7] = 0;
  const std::size_t len = header.size();
  out[8] = static_cast<std::uint8_t>(len & 0xFF);
  out[9] = static_cast<std::uint8_t>((len >> 8) & 0xFF);
  if (prefix == 12) {
    out[10] = static_cast<std::uint8_t>((len >> 16) & 0xFF);
    out[11] = static_cast<std::uint8_t>((len >> 24) & 0xFF);
  }
  std::memcpy(out.data() + prefix, header.data(), header.size());

  std::uint8_t* p = out.data() + prefix + header.size();
  if (dt.kind == Kind::kUnicode) {
    std::vector<std::uint32_t> cps;
    for (std::size_t e = 0; e < count; ++e) {
      if (!decode_utf8(array.strings[e], cps)) bad("string " + std::to_string(e) + " is not valid UTF-8");
      if (cps.size() > dt.chars) {
        bad("string " + std::to_string(e) + " has " + std::to_string(cps.size()) + " characters, dtype " + array.dtype +
            " holds " + std::to_string(dt.chars));
      }
      if (!cps.empty()) std::memcpy(p + e * dt.item_size, cps.data(), 4 * cps.size());
    }
    return out;
  }
  for (std::size_t e = 0; e < count; ++e) {
    const double v = array.data[e];
    std::uint8_t* q = p + e * dt.item_size;
    // Every value must be exactly what the dtype can hold: a round trip then reproduces it.
    auto integral_in = [&](double lo, double hi) {
      if (!(v >= lo && v <= hi) || v != std::trunc(v)) {
        bad("value " + std::to_string(v) + " at element " + std::to_string(e) + " is not a " + array.dtype);
      }
    };
    switch (dt.kind) {
      case Kind::kFloat:
        if (dt.item_size == 4) {
          const auto f = static_cast<float>(v);
          if (static_cast<double>(f) != v && !std::isnan(v)) {
            bad("value " + std::to_string(v) + " at element " + std::to_string(e) + " is not exactly a float32");
          }
          std::memcpy(q, &f, 4);
        } else {
          std::memcpy(q, &v, 8);
        }
        break;
      case Kind::kInt:
        if (dt.item_size == 4) {
          integral_in(-2147483648.0, 2147483647.0);
          const auto i = static_cast<std::int32_t>(v);
          std::memcpy(q, &i, 4);
        } else {
          integral_in(-9007199254740992.0, 9007199254740992.0);
          const auto i = static_cast<std::int64_t>(v);
          std::memcpy(q, &i, 8);
        }
        break;
      case Kind::kUInt:
        integral_in(0, 255);
        *q = static_cast<std::uint8_t>(v);
        break;
      case Kind::kBool:
        integral_in(0, 1);
        *q = static_cast<std::uint8_t>(v);
        break;
      case Kind::kUnicode:
        break;
    }
  }
  return out;
}

void write_npy(const NpyArray& array, const std::string& path) {
  const std::vector<std::uint8_t> bytes = encode_npy(array);
  detail::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace scenebot::motion
