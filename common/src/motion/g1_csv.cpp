// Unitree's G1 motion CSV: no header, one frame per line, 36 comma-separated columns:
// root x y z (m, Z-up), root quaternion x y z w, 29 joint angles (rad) in motor order.
// The parser does no per-number allocation (std::from_chars into a fixed row); the writer prints
// the shortest text that reads back to the same double (std::to_chars), so Unitree's own values
// come out as Unitree wrote them and any double round-trips bit-exactly.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include "file_io.hpp"
#include "scenebot/motion/formats.hpp"

namespace scenebot::motion {

namespace {

constexpr std::size_t kColumns = 7 + robot::g1::kNumJoints;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

[[noreturn]] void fail(const std::string& source, std::size_t line, const std::string& why) {
  throw FormatError(source + ":" + std::to_string(line) + ": " + why);
}

}  // namespace

RobotMotion parse_g1_csv(std::string_view text, const std::string& source, double fps) {
  if (!std::isfinite(fps) || fps <= 0) throw std::invalid_argument(source + ": fps must be positive");
  RobotMotion motion;
  motion.fps = fps;
  const auto lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  motion.root_pos_w.reserve(lines);
  motion.root_quat_w.reserve(lines);
  motion.joint_pos.reserve(lines);

  const char* p = text.data();
  const char* const end = text.data() + text.size();
  double row[kColumns];
  for (std::size_t line = 1; p < end; ++line) {
    const char* eol = std::find(p, end, '\n');
    const char* q = p;
    while (q != eol && is_space(*q)) ++q;
    if (q == eol) {  // blank lines (a trailing newline, CRLF ends) carry no frame
      p = eol + (eol != end ? 1 : 0);
      continue;
    }
    std::size_t col = 0;
    for (const char* field = p;; ++col) {
      const char* comma = std::find(field, eol, ',');
      if (col < kColumns) {
        const char* a = field;
        const char* b = comma;
        while (a != b && is_space(*a)) ++a;
        while (b != a && is_space(b[-1])) --b;
        const std::string_view tok(a, static_cast<std::size_t>(b - a));
        if (a != b && *a == '+') ++a;  // from_chars refuses a leading '+'
        const auto [stop, ec] = std::from_chars(a, b, row[col]);
        if (ec != std::errc() || stop != b || !std::isfinite(row[col])) {
          const std::string where = "column " + std::to_string(col + 1) + ": ";
          if (tok.empty()) fail(source, line, where + "empty value");
          if (ec == std::errc::result_out_of_range)
            fail(source, line, where + "number " + detail::quote(tok) + " out of range");
          if (ec != std::errc() || stop != b) fail(source, line, where + "bad number " + detail::quote(tok));
          fail(source, line, where + "value " + detail::quote(tok) + " is not finite");
        }
      }
      if (comma == eol) break;
      field = comma + 1;
    }
    if (col + 1 != kColumns) {
      fail(source, line, std::to_string(col + 1) + " columns, expected " + std::to_string(kColumns));
    }
    Eigen::Quaterniond quat(row[6], row[3], row[4], row[5]);  // file order x y z w
    if (!detail::normalize_unit(quat)) {
      fail(source, line,
           "root quaternion norm " + std::to_string(quat.norm()) + " is not 1 (tolerance " +
               std::to_string(detail::kUnitQuatTolerance) + ")");
    }
    motion.root_pos_w.emplace_back(row[0], row[1], row[2]);
    motion.root_quat_w.push_back(quat);
    motion.joint_pos.push_back(Eigen::Map<const JointVector>(row + 7));
    p = eol + (eol != end ? 1 : 0);
  }
  if (motion.root_pos_w.empty()) throw FormatError(source + ":1: no frames");
  return motion;
}

RobotMotion read_g1_csv(const std::string& path, double fps) {
  return parse_g1_csv(detail::read_file(path), path, fps);
}

void write_g1_csv(const RobotMotion& motion, const std::string& path) {
  motion.validate(path);
  std::string out;
  out.reserve(static_cast<std::size_t>(motion.num_frames()) * kColumns * 12);
  char buf[32];
  auto put = [&](double v, char sep) {
    const auto [stop, ec] = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
    (void)ec;                                                         // 32 bytes always hold a double
    out.append(buf, stop);
    out.push_back(sep);
  };
  for (int f = 0; f < motion.num_frames(); ++f) {
    const auto i = static_cast<std::size_t>(f);
    const Eigen::Vector3d& pos = motion.root_pos_w[i];
    const Eigen::Quaterniond& quat = motion.root_quat_w[i];
    put(pos.x(), ',');
    put(pos.y(), ',');
    put(pos.z(), ',');
    put(quat.x(), ',');
    put(quat.y(), ',');
    put(quat.z(), ',');
    put(quat.w(), ',');
    for (Eigen::Index j = 0; j < motion.joint_pos[i].size(); ++j) {
      put(motion.joint_pos[i][j], j + 1 < motion.joint_pos[i].size() ? ',' : '\n');
    }
  }
  detail::write_file_atomic(path, out);
}

}  // namespace scenebot::motion
