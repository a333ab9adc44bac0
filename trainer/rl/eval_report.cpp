// One self-contained HTML page per evaluation (scenebot eval's report.html): every picture and
// video inlined as a data URI, so the file can be mailed or opened from anywhere.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "scenebot/core/image.hpp"
#include "scenebot/rl/eval.hpp"

namespace scenebot::rl {
namespace {

namespace fs = std::filesystem;

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k) v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63u] : '=';
  }
  return out;
}

std::string data_uri(const std::string& path, const char* mime) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read (for the report)");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return std::string("data:") + mime + ";base64," + base64(bytes);
}

// A sequence name as an HTML id: letters, digits, '-', '_' and '.' kept, anything else '_'.
std::string anchor(const std::string& name) {
  std::string out = "seq-";
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' ? c : '_';
  return out;
}

constexpr const char* kStyle =
    "body{font-family:sans-serif;margin:2em;max-width:1200px;color:#222}"
    "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
    "th{background:#eee}td:first-child,th:first-child{text-align:left}"
    ".ok{color:#186a18;font-weight:bold}.fail{color:#a01818;font-weight:bold}"
    "section{border-top:1px solid #ccc;margin-top:1.5em}img,video{max-width:100%}";

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error(path + ": cannot write");
  }
  fs::rename(tmp, path);
}

}  // namespace

std::string report_html(const std::vector<MethodResult>& methods, const ReportInputs& in) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << escape(in.title)
    << "</title><style>" << kStyle << "</style></head><body>\n<h1>" << escape(in.title) << "</h1>\n";
  if (!in.subtitle.empty()) h << "<p>" << escape(in.subtitle) << "</p>\n";

  // the table in the paper's layout, the paper's row first
  h << "<h2>Success and tracking error per category</h2>\n<table><tr><th rowspan=\"2\">method</th>";
  for (int c = 0; c < kNumCategories; ++c)
    h << "<th colspan=\"3\">" << category_name(static_cast<Category>(c)) << "</th>";
  h << "</tr><tr>";
  for (int c = 0; c < kNumCategories; ++c) h << "<th>success</th><th>E_root (m)</th><th>E_joint (rad)</th>";
  h << "</tr>\n<tr><td>paper, Table 3 (Ours)</td>";
  for (const PaperFigures& p : kPaperOurs) {
    h << "<td>" << fixed(100 * p.success, 0) << " %</td><td>" << fixed(p.root_position_error_m, 3) << "</td><td>"
      << fixed(p.joint_error_rad, 3) << "</td>";
  }
  h << "</tr>\n";
  for (const MethodResult& m : methods) {
    h << "<tr><td>" << escape(m.method) << "</td>";
    for (const auto& c : m.cells) {
      if (c.sequences == 0) {
        h << "<td>-</td><td>-</td><td>-</td>";
        continue;
      }
      h << "<td>" << fixed(100 * c.success_rate(), 0) << " % (" << c.successes << "/" << c.sequences << ")";
      if (c.trials > 0)
        h << "<br>" << fixed(100 * c.trial_success_rate(), 0) << " % (" << c.trial_successes << "/" << c.trials
          << ") perturbed";
      h << "</td><td>" << fixed(c.root_position_error_m, 3) << "</td><td>" << fixed(c.joint_error_rad, 3) << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table>\n";
  if (!in.radar_png.empty() && fs::is_regular_file(in.radar_png))
    h << "<img alt=\"radar\" src=\"" << data_uri(in.radar_png, "image/png") << "\">\n";

  // every sequence of every method, at a glance
  h << "<h2>Sequences</h2>\n<table><tr><th>sequence</th><th>category</th>";
  for (const MethodResult& m : methods) h << "<th>" << escape(m.method) << "</th>";
  h << "</tr>\n";
  if (!methods.empty()) {
    for (std::size_t s = 0; s < methods.front().sequences.size(); ++s) {
      const SequenceResult& first = methods.front().sequences[s];
      h << "<tr><td><a href=\"#" << anchor(first.name) << "\">" << escape(first.name) << "</a></td><td>"
        << category_name(first.category) << "</td>";
      for (const MethodResult& m : methods) {
        if (s >= m.sequences.size()) {
          h << "<td>-</td>";
          continue;
        }
        const SequenceResult& r = m.sequences[s];
        h << "<td class=\"" << (r.success ? "ok" : "fail") << "\">" << (r.success ? "success" : "failure") << ", "
          << fixed(r.play.survived_s, 2) << " of " << fixed(r.play.duration_s, 2) << " s";
        if (r.trials > 0) h << "; perturbed " << r.trial_successes << " of " << r.trials;
        h << "</td>";
      }
      h << "</tr>\n";
    }
  }
  h << "</table>\n";

  // per sequence of the first method: outcome, errors over time, video
  if (!methods.empty()) {
    if (!in.plot_dir.empty()) fs::create_directories(in.plot_dir);
    for (const SequenceResult& r : methods.front().sequences) {
      const PlayResult& p = r.play;
      h << "<section id=\"" << anchor(r.name) << "\"><h3>" << escape(r.name) << "</h3>\n<p>"
        << category_name(r.category) << ": <span class=\"" << (r.success ? "ok" : "fail") << "\">"
        << (r.success ? "success" : "failure") << "</span>, survived " << fixed(p.survived_s, 2) << " of "
        << fixed(p.duration_s, 2) << " s (" << escape(p.ended_by) << "); E_root " << fixed(p.root_error_m, 3)
        << " m (max " << fixed(p.max_root_error_m, 3) << "), E_ori " << fixed(p.root_orientation_error_rad, 3)
        << " rad, E_joint " << fixed(p.joint_error_rad, 3) << " rad";
      if (p.contact_accuracy == p.contact_accuracy)
        h << ", contacts as labelled " << fixed(100 * p.contact_accuracy, 0) << " %";
      h << "</p>\n";
      if (!in.plot_dir.empty() && p.time_s.size() > 1 && p.root_error_per_step_m.size() == p.time_s.size() &&
          p.joint_error_per_step_rad.size() == p.time_s.size()) {
        const std::string png = (fs::path(in.plot_dir) / (anchor(r.name) + ".png")).string();
        core::write_png(
            core::plot_curves(p.time_s,
                              {{"root position error (m)", p.root_error_per_step_m},
                               {"mean joint error (rad)", p.joint_error_per_step_rad}},
                              r.name + ": survived " + fixed(p.survived_s, 2) + " of " + fixed(p.duration_s, 2) + " s",
                              "time (s)", ""),
            png);
        h << "<img alt=\"" << escape(r.name) << " errors over time\" src=\"" << data_uri(png, "image/png") << "\">\n";
      }
      const auto video = in.videos.find(r.name);
      if (video != in.videos.end() && fs::is_regular_file(video->second)) {
        h << "<video controls muted loop width=\"640\" src=\"" << data_uri(video->second, "video/mp4")
          << "\"></video>\n";
      }
      h << "</section>\n";
    }
  }
  h << "</body></html>\n";
  return h.str();
}

void write_evaluation(const std::vector<MethodResult>& methods, const std::string& dir, ReportInputs inputs) {
  fs::create_directories(dir);
  write_text_atomic((fs::path(dir) / "table.md").string(), table_markdown(methods));
  write_text_atomic((fs::path(dir) / "table.csv").string(), table_csv(methods));
  inputs.radar_png = (fs::path(dir) / "radar.png").string();
  core::write_png(radar_plot(methods, inputs.title), inputs.radar_png);
  inputs.plot_dir = (fs::path(dir) / "plots").string();
  write_text_atomic((fs::path(dir) / "report.html").string(), report_html(methods, inputs));
}

}  // namespace scenebot::rl
