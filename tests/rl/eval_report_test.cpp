// The evaluation's HTML report: self-contained (every picture inlined, decodable back to the very
// bytes of its file), names escaped, every sequence in it; and a browser finds every sequence's
// section, its plot and its video (headless Chromium; skipped with a message where it is absent).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "scenebot/core/image.hpp"
#include "scenebot/rl/eval.hpp"
#include "support/process.hpp"

namespace {

namespace fs = std::filesystem;
namespace rl = scenebot::rl;
using namespace std::chrono_literals;

rl::SequenceResult sequence(const std::string& name, rl::Category category, double survived_s) {
  rl::SequenceResult s;
  s.name = name;
  s.category = category;
  s.play.duration_s = 4.0;
  s.play.survived_s = survived_s;
  s.success = survived_s >= 4.0;
  s.play.ended_by = s.success ? "clip end" : "fall";
  for (int k = 1; k <= static_cast<int>(survived_s * 50); ++k) {
    s.play.time_s.push_back(k / 50.0);
    s.play.root_error_per_step_m.push_back(0.05 + 0.02 * std::sin(0.1 * k));
    s.play.joint_error_per_step_rad.push_back(0.2);
  }
  return s;
}

std::vector<rl::MethodResult> results() {
  rl::MethodResult m;
  m.method = "SceneBot <ours>";
  m.add(sequence("walk1_subject1", rl::Category::kFree, 4.0));
  m.add(sequence("sit_0.38", rl::Category::kSit, 2.5));
  m.add(sequence("climb seq & 1", rl::Category::kTerrain, 1.0));
  rl::MethodResult zeroed = m;
  zeroed.method = "labels zeroed";
  return {m, zeroed};
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string unbase64(const std::string& s) {
  std::string out;
  std::uint32_t v = 0;
  int bits = 0;
  for (char c : s) {
    int x = -1;
    if (c >= 'A' && c <= 'Z') x = c - 'A';
    if (c >= 'a' && c <= 'z') x = c - 'a' + 26;
    if (c >= '0' && c <= '9') x = c - '0' + 52;
    if (c == '+') x = 62;
    if (c == '/') x = 63;
    if (x < 0) break;  // '=' padding
    v = (v << 6) | static_cast<std::uint32_t>(x);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((v >> bits) & 0xFFu);
    }
  }
  return out;
}

struct Report {
  fs::path dir, html;
  std::string text;
};

Report write_report() {
  Report r;
  r.dir = fs::temp_directory_path() / ("scenebot_report_" + std::to_string(::getpid()));
  fs::create_directories(r.dir);
  const auto m = results();
  scenebot::core::write_png(rl::radar_plot(m, "radar"), (r.dir / "radar.png").string());
  std::ofstream(r.dir / "walk.mp4", std::ios::binary) << std::string(
      "\0\0\0\x18"
      "ftypmp42 not a real video",
      29);
  rl::ReportInputs in;
  in.radar_png = (r.dir / "radar.png").string();
  in.plot_dir = (r.dir / "plots").string();
  in.videos["walk1_subject1"] = (r.dir / "walk.mp4").string();
  r.text = rl::report_html(m, in);
  r.html = r.dir / "report.html";
  std::ofstream(r.html) << r.text;
  return r;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(ReportHtml, InlinesEveryPictureAsItsFileAndEscapesNames) {
  const Report r = write_report();
  // the table: the paper's row and both methods; names escaped
  EXPECT_NE(r.text.find("paper, Table 3 (Ours)"), std::string::npos);
  EXPECT_NE(r.text.find("SceneBot &lt;ours&gt;"), std::string::npos);
  EXPECT_EQ(r.text.find("SceneBot <ours>"), std::string::npos);
  EXPECT_NE(r.text.find("climb seq &amp; 1"), std::string::npos);
  EXPECT_EQ(count(r.text, "100 % (1/1)"), 2u);  // free, for both methods
  EXPECT_EQ(count(r.text, "0 % (0/1)"), 4u);    // terrain and sit
  // a section per sequence, a plot each (written to plot_dir), one video
  EXPECT_EQ(count(r.text, "<section id=\"seq-"), 3u);
  EXPECT_TRUE(fs::exists(r.dir / "plots" / "seq-walk1_subject1.png"));
  EXPECT_TRUE(fs::exists(r.dir / "plots" / "seq-climb_seq___1.png"));
  EXPECT_EQ(count(r.text, "src=\"data:image/png;base64,"), 4u);  // radar + 3 plots
  EXPECT_EQ(count(r.text, "<video"), 1u);
  // no outside references, and a data URI decodes to its file's bytes
  EXPECT_EQ(r.text.find("src=\"/"), std::string::npos);
  EXPECT_EQ(r.text.find("src=\"file:"), std::string::npos);
  const std::string key = "src=\"data:image/png;base64,";
  const std::size_t at = r.text.find(key) + key.size();
  EXPECT_EQ(unbase64(r.text.substr(at, r.text.find('"', at) - at)), read(r.dir / "radar.png"));
  const std::string vkey = "src=\"data:video/mp4;base64,";
  const std::size_t vat = r.text.find(vkey) + vkey.size();
  EXPECT_EQ(unbase64(r.text.substr(vat, r.text.find('"', vat) - vat)), read(r.dir / "walk.mp4"));
  fs::remove_all(r.dir);
}

TEST(ReportHtml, AnAbsentVideoOrRadarIsLeftOut) {
  // as after a render that was skipped (no ffmpeg, no EGL): the page still has every sequence
  rl::ReportInputs in;
  in.videos["walk1_subject1"] = "/nonexistent/walk.mp4";
  in.radar_png = "/nonexistent/radar.png";
  const std::string html = rl::report_html(results(), in);
  EXPECT_EQ(count(html, "<video"), 0u);
  EXPECT_EQ(count(html, "<img"), 0u);  // and no plots without a plot folder
  EXPECT_EQ(count(html, "<section id=\"seq-"), 3u);
}

TEST(ReportHtml, HeadlessChromiumFindsEverySequence) {
  if (std::system("command -v chromium >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "chromium not installed (scripts/setup.sh installs it)";
  const Report r = write_report();
  scenebot::testing::Process browser(
      {"/bin/sh", "-c",
       "exec chromium --headless --no-sandbox --disable-gpu --dump-dom 'file://" + r.html.string() + "' 2>/dev/null"});
  ASSERT_EQ(browser.wait(60s), 0) << browser.output();
  const std::string& dom = browser.output();
  for (const char* id : {"seq-walk1_subject1", "seq-sit_0.38", "seq-climb_seq___1"}) {
    EXPECT_NE(dom.find(std::string("<section id=\"") + id + "\""), std::string::npos) << id;
    EXPECT_NE(dom.find(std::string("href=\"#") + id + "\""), std::string::npos) << id;  // linked from the table
  }
  EXPECT_EQ(count(dom, "<img"), 4u);
  EXPECT_EQ(count(dom, "<video"), 1u);
  EXPECT_NE(dom.find("</table>"), std::string::npos);
  fs::remove_all(r.dir);
}
