// Reference files (what scenebot-reference streams): an exact round trip of every ReferenceFrame_
// field, and one test per class of bad input, the file, line and column matched by regex.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "scenebot/motion/motion.hpp"
#include "scenebot/motion/reference_file.hpp"

namespace sm = scenebot::motion;
namespace fs = std::filesystem;
namespace msg = scenebot::msg;

namespace {

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/scenebot_reference_XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// Frames whose every float differs (so a column written into the wrong field shows) and whose
// quaternions are unit.
sm::ReferenceClip random_clip(int frames) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  auto unit = [&](std::array<float, 4>& q) {
    for (float& c : q) c = u(rng);
    const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (float& c : q) c /= n;
  };
  sm::ReferenceClip clip;
  clip.clip = "walk_mirror";
  clip.source = {"walk.csv", 30, 0.5, 2.0, "labels.csv"};
  for (int f = 0; f < frames; ++f) {
    msg::ReferenceFrame r;
    r.clip = clip.clip;
    r.frame_index = static_cast<std::uint32_t>(f);
    for (auto* a : {&r.joint_pos, &r.joint_vel}) {
      for (float& v : *a) v = u(rng);
    }
    for (auto* a : {&r.root_pos_w, &r.root_lin_vel_w, &r.root_ang_vel_w}) {
      for (float& v : *a) v = u(rng) * 1e-3f;  // small numbers need their exponent
    }
    unit(r.root_quat_wxyz);
    for (msg::Pose* p : {&r.head_b, &r.left_wrist_b, &r.right_wrist_b}) {
      for (float& v : p->position) v = u(rng);
      unit(p->quat_wxyz);
    }
    for (std::size_t i = 0; i < r.contact_labels.size(); ++i) r.contact_labels[i] = (f + i) % 3 == 0;
    clip.frames.push_back(r);
  }
  return clip;
}

// The text of a valid two-frame file, for the bad-input tests to corrupt.
std::string valid_text() {
  TempDir dir;
  sm::write_reference_file(random_clip(2), dir.file("r.csv"));
  std::ifstream in(dir.file("r.csv"));
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The n-th (1-based) line of the text.
std::string line(const std::string& text, int n) {
  std::istringstream in(text);
  std::string l;
  for (int k = 0; k < n; ++k) std::getline(in, l);
  return l;
}

// `text` with cell `cell` (0-based) of line `n` replaced.
std::string with_cell(const std::string& text, int n, std::size_t cell, const std::string& value) {
  std::string l = line(text, n);
  std::size_t a = 0;
  for (std::size_t k = 0; k < cell; ++k) a = l.find(',', a) + 1;
  const std::size_t b = l.find(',', a);
  std::string changed = l;
  changed.replace(a, (b == std::string::npos ? l.size() : b) - a, value);
  return replace(text, l, changed);
}

void expect_error(const std::string& text, const std::string& pattern) {
  TempDir dir;
  std::ofstream(dir.file("bad.reference.csv"), std::ios::binary) << text;
  try {
    sm::read_reference_file(dir.file("bad.reference.csv"));
    ADD_FAILURE() << "no error, expected /" << pattern << "/";
  } catch (const sm::FormatError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern))) << e.what() << "\nexpected /" << pattern << "/";
  }
}

constexpr int kHeaderLine = 9;  // magic, 7 entries, the column names
constexpr std::size_t kFirstLabel = 1 + 2 * 29 + 13 + 21;

}  // namespace

TEST(ReferenceFile, RoundTripIsExactForEveryField) {
  TempDir dir;
  const sm::ReferenceClip clip = random_clip(40);
  sm::write_reference_file(clip, dir.file("walk.reference.csv"));
  const sm::ReferenceClip back = sm::read_reference_file(dir.file("walk.reference.csv"));
  EXPECT_EQ(back.clip, "walk_mirror");
  EXPECT_EQ(back.source, clip.source);
  ASSERT_EQ(back.frames.size(), 40u);
  for (std::size_t f = 0; f < back.frames.size(); ++f) EXPECT_EQ(back.frames[f], clip.frames[f]) << "frame " << f;
  EXPECT_TRUE(sm::is_reference_file(dir.file("walk.reference.csv")));
}

TEST(ReferenceFile, ColumnsAreTheReferenceFrameFields) {
  const auto& c = sm::reference_columns();
  ASSERT_EQ(c.size(), 1 + 2 * 29 + 3 + 4 + 3 + 3 + 3 * 7 + 10u);
  EXPECT_EQ(c[0], "frame_index");
  EXPECT_EQ(c[1], "joint_pos.left_hip_pitch");
  EXPECT_EQ(c[30], "joint_vel.left_hip_pitch");
  EXPECT_EQ(c[59], "root_pos_w.x");
  EXPECT_EQ(c[62], "root_quat_wxyz.w");
  EXPECT_EQ(c[72], "head_b.position.x");
  EXPECT_EQ(c[kFirstLabel - 1], "right_wrist_b.quat_wxyz.z");
  EXPECT_EQ(c[kFirstLabel + 4], "contact_labels.left_foot_terrain");
  EXPECT_EQ(c.back(), "contact_labels.pelvis_object");
  EXPECT_EQ(line(valid_text(), kHeaderLine).substr(0, 37), "frame_index,joint_pos.left_hip_pitch,");
}

TEST(ReferenceFile, BesideAMotionIsItsStemDotReference) {
  EXPECT_EQ(sm::reference_file_beside("deploy/motions/stand.csv"), "deploy/motions/stand.reference.csv");
  EXPECT_EQ(sm::reference_file_beside("scenes/climb/motion.csv"), "scenes/climb/motion.reference.csv");
  EXPECT_FALSE(sm::is_reference_file("/nonexistent.csv"));
}

TEST(ReferenceFile, AnotherFileIsRefusedAtItsFirstLine) {
  expect_error("0,0,0.7842,0,0,0,1\n", R"(bad\.reference\.csv:1: not a reference file)");
}

TEST(ReferenceFile, AnUnknownOrRepeatedHeaderEntryIsNamed) {
  const std::string text = valid_text();
  expect_error(replace(text, "# labels:", "# label:"), R"(bad\.reference\.csv:8: unknown header entry 'label')");
  expect_error(replace(text, "# labels:", "# clip:"), R"(bad\.reference\.csv:8: 'clip' given twice)");
}

TEST(ReferenceFile, AMissingClipOrARateOtherThanFiftyIsRefused) {
  const std::string text = valid_text();
  expect_error(replace(text, "# clip: walk_mirror\n", ""), R"(bad\.reference\.csv:8: no '# clip:' entry)");
  expect_error(replace(text, "# fps: 50", "# fps: 30"),
               R"(bad\.reference\.csv:3: fps: 30, but reference frames are at .*50 Hz)");
  expect_error(replace(text, "# start_s: 0.5", "# start_s: soon"),
               R"(bad\.reference\.csv:6: start_s: 'soon' is not a number)");
}

TEST(ReferenceFile, AColumnOutOfPlaceIsNamedWithTheExpectedOne) {
  const std::string text = valid_text();
  expect_error(replace(text, ",root_pos_w.y,", ",root_pos_w.z,"),
               R"(bad\.reference\.csv:9: column 61 is 'root_pos_w\.z', expected 'root_pos_w\.y')");
  expect_error(replace(text, ",contact_labels.pelvis_object\n", "\n"),
               R"(bad\.reference\.csv:9: 102 columns, expected 103 \(next: 'contact_labels\.pelvis_object'\))");
}

TEST(ReferenceFile, ARowWithTooFewCellsNamesItsLine) {
  const std::string text = valid_text();
  const std::string row = line(text, kHeaderLine + 2);
  expect_error(replace(text, row, row.substr(0, row.rfind(','))), R"(bad\.reference\.csv:11: 102 cells, expected 103)");
}

TEST(ReferenceFile, ANumberThatDoesNotParseOrIsNotFiniteNamesTheColumn) {
  const std::string text = valid_text();
  expect_error(with_cell(text, kHeaderLine + 1, 3, "0.1x"),
               R"(bad\.reference\.csv:10: joint_pos\.left_hip_yaw: '0\.1x' is not)");
  expect_error(with_cell(text, kHeaderLine + 2, 59, "nan"),
               R"(bad\.reference\.csv:11: root_pos_w\.x: 'nan' is not a finite)");
  expect_error(with_cell(text, kHeaderLine + 2, 60, "inf"),
               R"(bad\.reference\.csv:11: root_pos_w\.y: 'inf' is not a finite)");
}

TEST(ReferenceFile, AQuaternionOffUnitNormNamesIt) {
  expect_error(with_cell(valid_text(), kHeaderLine + 1, 72 + 3, "9"),
               R"(bad\.reference\.csv:10: head_b\.quat_wxyz: norm .*, not a unit)");
}

TEST(ReferenceFile, ALabelOtherThanZeroOrOneNamesItsColumn) {
  expect_error(with_cell(valid_text(), kHeaderLine + 1, kFirstLabel + 8, "2"),
               R"(bad\.reference\.csv:10: contact_labels\.pelvis_terrain: '2', not 0 or 1)");
}

TEST(ReferenceFile, FramesOutOfOrderOrNoneAreRefused) {
  const std::string text = valid_text();
  expect_error(with_cell(text, kHeaderLine + 2, 0, "5"), R"(bad\.reference\.csv:11: frame_index '5', expected 1)");
  expect_error(text.substr(0, text.find('\n', text.find("frame_index,")) + 1), R"(bad\.reference\.csv: no frames)");
}

TEST(ReferenceFile, TheWriterRefusesWhatTheReaderWould) {
  TempDir dir;
  sm::ReferenceClip clip = random_clip(3);
  clip.frames[1].joint_vel[3] = std::nanf("");
  try {
    sm::write_reference_file(clip, dir.file("r.csv"));
    ADD_FAILURE() << "a NaN was written";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(R"(r\.csv: frame 1: joint_vel\.left_knee is not finite)")))
        << e.what();
  }
  clip = random_clip(3);
  clip.frames[2].frame_index = 7;
  EXPECT_THROW(sm::write_reference_file(clip, dir.file("r.csv")), std::invalid_argument);
  clip = random_clip(3);
  clip.clip = "";
  EXPECT_THROW(sm::write_reference_file(clip, dir.file("r.csv")), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.file("r.csv"))) << "a refused write leaves no file";
}
