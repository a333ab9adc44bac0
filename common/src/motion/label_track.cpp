#include "scenebot/motion/label_track.hpp"

#include <cstdio>
#include <string_view>

#include "file_io.hpp"

namespace scenebot::motion {
namespace {

namespace contact = control::contact;

constexpr std::size_t kColumns = 2 + contact::kNumLabels;  // frame, time_s, the labels

}  // namespace

LabelTrack read_labels_csv(const std::string& path) {
  const std::string text = detail::read_file(path);
  LabelTrack out;
  std::size_t begin = 0;
  for (int number = 1; begin < text.size(); ++number) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + begin, end - begin);
    begin = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(number) + ": ";
    std::vector<std::string_view> cells;
    for (std::size_t a = 0;;) {
      const std::size_t b = line.find(',', a);
      cells.push_back(line.substr(a, b == std::string_view::npos ? std::string_view::npos : b - a));
      if (b == std::string_view::npos) break;
      a = b + 1;
    }
    if (cells.size() != kColumns) {
      throw FormatError(where + std::to_string(cells.size()) + " columns, expected frame, time_s and " +
                        std::to_string(contact::kNumLabels) + " labels");
    }
    contact::Labels labels{};
    for (std::size_t i = 0; i < contact::kNumLabels; ++i) {
      const std::string_view c = cells[2 + i];
      if (c != "0" && c != "1") {
        throw FormatError(
            where + "label " + std::to_string(i) + " (" + std::string(contact::link_name(contact::link_of(i))) + "_" +
            std::string(contact::scene_name(contact::scene_of(i))) + ") is " + detail::quote(c) + ", not 0 or 1");
      }
      labels[i] = c == "1";
    }
    out.push_back(labels);
  }
  if (out.empty()) throw FormatError(path + ": no label rows");
  return out;
}

std::string format_labels_csv(const LabelTrack& labels, double fps) {
  std::string out = "# frame,time_s";
  for (std::size_t i = 0; i < contact::kNumLabels; ++i) {
    out += ",";
    out += contact::link_name(contact::link_of(i));
    out += "_";
    out += contact::scene_name(contact::scene_of(i));
  }
  out += "\n";
  for (std::size_t f = 0; f < labels.size(); ++f) {
    char time[32];
    std::snprintf(time, sizeof time, "%.6g", static_cast<double>(f) / fps);
    out += std::to_string(f) + "," + time;
    for (const std::uint8_t v : labels[f]) out += v ? ",1" : ",0";
    out += "\n";
  }
  return out;
}

void write_labels_csv(const LabelTrack& labels, double fps, const std::string& path) {
  detail::write_file_atomic(path, format_labels_csv(labels, fps));
}

}  // namespace scenebot::motion
