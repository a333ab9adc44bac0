#include "scenebot/motion/reference_file.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "file_io.hpp"
#include "scenebot/control/contact_labels.hpp"
#include "scenebot/control/observation.hpp"
#include "scenebot/robot/g1.hpp"

namespace scenebot::motion {
namespace {

namespace contact = control::contact;
namespace g1 = robot::g1;

constexpr std::string_view kMagic = "# scenebot reference file 1";
// joints (angle, velocity), root (position, quaternion, linear and angular velocity), three poses
constexpr std::size_t kNumFloats = 2 * g1::kNumJoints + 3 + 4 + 3 + 3 + 3 * (3 + 4);
constexpr std::size_t kNumColumns = 1 + kNumFloats + contact::kNumLabels;

// Every float field of a frame, in column order (reference_columns() names them in the same order).
std::array<float*, kNumFloats> floats_of(msg::ReferenceFrame& r) {
  std::array<float*, kNumFloats> out{};
  std::size_t k = 0;
  auto add = [&](auto& values) {
    for (float& v : values) out[k++] = &v;
  };
  add(r.joint_pos);
  add(r.joint_vel);
  add(r.root_pos_w);
  add(r.root_quat_wxyz);
  add(r.root_lin_vel_w);
  add(r.root_ang_vel_w);
  for (msg::Pose* pose : {&r.head_b, &r.left_wrist_b, &r.right_wrist_b}) {
    add(pose->position);
    add(pose->quat_wxyz);
  }
  return out;
}

std::vector<std::string> make_columns() {
  std::vector<std::string> c{"frame_index"};
  for (const char* field : {"joint_pos", "joint_vel"}) {
    for (const g1::JointSpec& j : g1::kJoints) c.push_back(std::string(field) + "." + std::string(j.name));
  }
  auto xyz = [&](const std::string& field) {
    for (const char* a : {"x", "y", "z"}) c.push_back(field + "." + a);
  };
  auto wxyz = [&](const std::string& field) {
    for (const char* a : {"w", "x", "y", "z"}) c.push_back(field + "." + a);
  };
  xyz("root_pos_w");
  wxyz("root_quat_wxyz");
  xyz("root_lin_vel_w");
  xyz("root_ang_vel_w");
  for (const char* pose : {"head_b", "left_wrist_b", "right_wrist_b"}) {
    xyz(std::string(pose) + ".position");
    wxyz(std::string(pose) + ".quat_wxyz");
  }
  for (std::size_t i = 0; i < contact::kNumLabels; ++i) {
    c.push_back("contact_labels." + std::string(contact::link_name(contact::link_of(i))) + "_" +
                std::string(contact::scene_name(contact::scene_of(i))));
  }
  return c;
}

// The quaternions a frame carries, with the column prefix that names them in errors.
std::array<std::pair<const char*, const std::array<float, 4>*>, 4> quaternions_of(const msg::ReferenceFrame& r) {
  return {{{"root_quat_wxyz", &r.root_quat_wxyz},
           {"head_b.quat_wxyz", &r.head_b.quat_wxyz},
           {"left_wrist_b.quat_wxyz", &r.left_wrist_b.quat_wxyz},
           {"right_wrist_b.quat_wxyz", &r.right_wrist_b.quat_wxyz}}};
}

void append_number(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

void append_number(std::string& out, float v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back to v
  out.append(buf, res.ptr);
}

template <class T>
bool parse_number(std::string_view s, T& out) {
  const auto res = std::from_chars(s.data(), s.data() + s.size(), out);
  return res.ec == std::errc() && res.ptr == s.data() + s.size() && !s.empty();
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> cells;
  for (std::size_t a = 0;;) {
    const std::size_t b = line.find(',', a);
    cells.push_back(line.substr(a, b == std::string_view::npos ? std::string_view::npos : b - a));
    if (b == std::string_view::npos) return cells;
    a = b + 1;
  }
}

bool has_line_break(std::string_view s) { return s.find_first_of("\r\n") != std::string_view::npos; }

}  // namespace

const std::vector<std::string>& reference_columns() {
  static const std::vector<std::string> columns = make_columns();
  return columns;
}

void write_reference_file(const ReferenceClip& clip, const std::string& path) {
  const std::string where = path + ": ";
  if (clip.clip.empty() || has_line_break(clip.clip)) {
    throw std::invalid_argument(where + "clip name '" + clip.clip + "' is empty or holds a line break");
  }
  if (clip.frames.empty()) throw std::invalid_argument(where + "no frames");
  for (const std::string* name : {&clip.source.motion, &clip.source.labels}) {
    if (has_line_break(*name)) throw std::invalid_argument(where + "a source name holds a line break");
  }
  std::string out(kMagic);
  out += "\n# clip: " + clip.clip + "\n# fps: ";
  append_number(out, control::kPolicyHz);
  auto entry = [&out](const char* key, const std::string& value) {  // no trailing space for an empty value
    out += std::string("\n# ") + key + ":" + (value.empty() ? "" : " " + value);
  };
  entry("source", clip.source.motion);
  out += "\n# source_fps: ";
  append_number(out, clip.source.fps);
  out += "\n# start_s: ";
  append_number(out, clip.source.start_s);
  out += "\n# end_s: ";
  append_number(out, clip.source.end_s);
  entry("labels", clip.source.labels);
  out += "\n";
  const auto& columns = reference_columns();
  for (std::size_t c = 0; c < columns.size(); ++c) out += (c ? "," : "") + columns[c];
  out += "\n";
  for (std::size_t f = 0; f < clip.frames.size(); ++f) {
    msg::ReferenceFrame r = clip.frames[f];
    if (r.frame_index != f) {
      throw std::invalid_argument(where + "frame " + std::to_string(f) + " has frame_index " +
                                  std::to_string(r.frame_index));
    }
    out += std::to_string(f);
    const auto floats = floats_of(r);
    for (std::size_t k = 0; k < kNumFloats; ++k) {
      if (!std::isfinite(*floats[k])) {
        throw std::invalid_argument(where + "frame " + std::to_string(f) + ": " + columns[1 + k] + " is not finite");
      }
      out += ",";
      append_number(out, *floats[k]);
    }
    for (const std::uint8_t v : r.contact_labels) out += v ? ",1" : ",0";
    out += "\n";
  }
  detail::write_file_atomic(path, out);
}

ReferenceClip read_reference_file(const std::string& path) {
  const std::string text = detail::read_file(path);
  const auto& columns = reference_columns();
  ReferenceClip out;
  bool have_clip = false, have_fps = false, have_header = false;
  std::vector<std::string> seen_keys;
  std::size_t begin = 0;
  int number = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + begin, end - begin);
    begin = end + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (number == 1) {
      if (line != kMagic)
        throw FormatError(where + "not a reference file (the first line is not '" + std::string(kMagic) + "')");
      continue;
    }
    if (!have_header && line.starts_with("# ")) {  // "# key: value"
      const std::size_t colon = line.find(':');
      if (colon == std::string_view::npos) throw FormatError(where + "expected '# key: value'");
      const std::string key(line.substr(2, colon - 2));
      std::string_view value = line.substr(colon + 1);
      if (value.starts_with(' ')) value.remove_prefix(1);
      for (const std::string& k : seen_keys) {
        if (k == key) throw FormatError(where + "'" + key + "' given twice");
      }
      seen_keys.push_back(key);
      auto number_of = [&](double& v) {
        if (!parse_number(value, v) || !std::isfinite(v))
          throw FormatError(where + key + ": " + detail::quote(value) + " is not a number");
      };
      if (key == "clip") {
        if (value.empty()) throw FormatError(where + "clip: the name is empty");
        out.clip = std::string(value);
        have_clip = true;
      } else if (key == "fps") {
        double fps = 0;
        number_of(fps);
        if (fps != control::kPolicyHz) {
          throw FormatError(where + "fps: " + std::string(value) + ", but reference frames are at the policy's 50 Hz");
        }
        have_fps = true;
      } else if (key == "source") {
        out.source.motion = std::string(value);
      } else if (key == "source_fps") {
        number_of(out.source.fps);
      } else if (key == "start_s") {
        number_of(out.source.start_s);
      } else if (key == "end_s") {
        number_of(out.source.end_s);
      } else if (key == "labels") {
        out.source.labels = std::string(value);
      } else {
        throw FormatError(where + "unknown header entry '" + key +
                          "' (clip, fps, source, source_fps, start_s, end_s, labels)");
      }
      continue;
    }
    if (line.empty()) continue;
    const std::vector<std::string_view> cells = split(line);
    if (!have_header) {  // the column names
      if (!have_clip) throw FormatError(where + "no '# clip:' entry before the column names");
      if (!have_fps) throw FormatError(where + "no '# fps:' entry before the column names");
      for (std::size_t c = 0; c < std::min(cells.size(), columns.size()); ++c) {
        if (cells[c] != columns[c]) {
          throw FormatError(where + "column " + std::to_string(c + 1) + " is " + detail::quote(cells[c]) +
                            ", expected '" + columns[c] + "'");
        }
      }
      if (cells.size() != columns.size()) {
        throw FormatError(where + std::to_string(cells.size()) + " columns, expected " +
                          std::to_string(columns.size()) +
                          (cells.size() > columns.size() ? "" : " (next: '" + columns[cells.size()] + "')"));
      }
      have_header = true;
      continue;
    }
    if (cells.size() != kNumColumns) {
      throw FormatError(where + std::to_string(cells.size()) + " cells, expected " + std::to_string(kNumColumns));
    }
    msg::ReferenceFrame r;
    r.clip = out.clip;
    std::uint32_t index = 0;
    if (!parse_number(cells[0], index) || index != out.frames.size()) {
      throw FormatError(where + "frame_index " + detail::quote(cells[0]) + ", expected " +
                        std::to_string(out.frames.size()));
    }
    r.frame_index = index;
    const auto floats = floats_of(r);
    for (std::size_t k = 0; k < kNumFloats; ++k) {
      const std::string_view cell = cells[1 + k];
      if (!parse_number(cell, *floats[k]) || !std::isfinite(*floats[k])) {
        throw FormatError(where + columns[1 + k] + ": " + detail::quote(cell) + " is not a finite number");
      }
    }
    for (std::size_t i = 0; i < contact::kNumLabels; ++i) {
      const std::string_view cell = cells[1 + kNumFloats + i];
      if (cell != "0" && cell != "1") {
        throw FormatError(where + columns[1 + kNumFloats + i] + ": " + detail::quote(cell) + ", not 0 or 1");
      }
      r.contact_labels[i] = cell == "1";
    }
    for (const auto& [name, q] : quaternions_of(r)) {
      double norm2 = 0;
      for (const float c : *q) norm2 += static_cast<double>(c) * c;
      const double norm = std::sqrt(norm2);
      if (std::abs(norm - 1.0) > detail::kUnitQuatTolerance) {
        throw FormatError(where + name + ": norm " + std::to_string(norm) + ", not a unit quaternion");
      }
    }
    out.frames.push_back(std::move(r));
  }
  if (number == 0) throw FormatError(path + ": empty file, not a reference file");
  if (!have_header) throw FormatError(path + ": no column names");
  if (out.frames.empty()) throw FormatError(path + ": no frames");
  return out;
}

bool is_reference_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string first;
  if (!in || !std::getline(in, first)) return false;
  if (!first.empty() && first.back() == '\r') first.pop_back();
  return first == kMagic;
}

std::string reference_file_beside(const std::string& motion_path) {
  const std::filesystem::path p(motion_path);
  return (p.parent_path() / (p.stem().string() + ".reference.csv")).string();
}

}  // namespace scenebot::motion
