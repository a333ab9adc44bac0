// Motion formats on the real shared data (skipped with a message when it is absent), round trips
// that must be bit-exact, and one test per class of bad input, each matching the error text
// (file and line or byte offset) by regex.
#include <gtest/gtest.h>
#include <regex.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "scenebot/core/data.hpp"
#include "scenebot/motion/formats.hpp"

namespace sm = scenebot::motion;
namespace fs = std::filesystem;

namespace {

// The path of a shared data file, or skip the test.
#define REQUIRE_DATA(var, relative)                                                                        \
  const auto var##_found = scenebot::data::shared_data_file(relative);                                     \
  if (!var##_found) GTEST_SKIP() << "shared data file " << (relative) << " not found (set SCENEBOT_DATA)"; \
  const std::string var = *var##_found

/// A fresh directory under /tmp, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/scenebot_formats_XXXXXX";
    const char* made = mkdtemp(tmpl);
    if (made == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = made;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string write(const std::string& name, const std::string& bytes) const {
    std::ofstream(file(name), std::ios::binary) << bytes;
    return file(name);
  }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(path_), fs::directory_iterator()));
  }

 private:
  std::string path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Whether `pattern` (POSIX extended regex; libstdc++'s <regex> trips GCC 12 warnings under the
/// sanitizers) occurs in `text`.
bool regex_search(const std::string& text, const std::string& pattern) {
  regex_t re;
  if (regcomp(&re, pattern.c_str(), REG_EXTENDED | REG_NOSUB) != 0) {
    ADD_FAILURE() << "bad regex " << pattern;
    return false;
  }
  const bool found = regexec(&re, text.c_str(), 0, nullptr, 0) == 0;
  regfree(&re);
  return found;
}

/// Runs fn, expects a FormatError whose what() matches `pattern` somewhere.
void expect_format_error(const std::function<void()>& fn, const std::string& pattern) {
  try {
    fn();
    ADD_FAILURE() << "no FormatError; expected one matching " << pattern;
  } catch (const sm::FormatError& e) {
    EXPECT_TRUE(regex_search(e.what(), pattern)) << "message: " << e.what() << "\npattern: " << pattern;
  }
}

/// `s` as a regex matching itself.
std::string esc(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (std::string_view(".^$|()[]{}*+?\\").find(c) != std::string_view::npos) out += '\\';
    out += c;
  }
  return out;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Element-wise bit equality (NaN payloads included).
bool same_data(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!same_bits(a[i], b[i])) return false;
  }
  return true;
}

void expect_same_motion(const sm::RobotMotion& a, const sm::RobotMotion& b) {
  ASSERT_EQ(a.num_frames(), b.num_frames());
  EXPECT_EQ(a.fps, b.fps);
  std::size_t differ = 0;
  for (std::size_t f = 0; f < a.root_pos_w.size(); ++f) {
    for (int k = 0; k < 3; ++k) differ += !same_bits(a.root_pos_w[f][k], b.root_pos_w[f][k]);
    for (int k = 0; k < 4; ++k) differ += !same_bits(a.root_quat_w[f].coeffs()[k], b.root_quat_w[f].coeffs()[k]);
    for (int k = 0; k < 29; ++k) differ += !same_bits(a.joint_pos[f][k], b.joint_pos[f][k]);
  }
  EXPECT_EQ(differ, 0u) << "doubles that changed in the round trip";
}

void expect_same_arrays(const std::map<std::string, sm::NpyArray>& a, const std::map<std::string, sm::NpyArray>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [key, x] : a) {
    ASSERT_EQ(b.count(key), 1u) << key;
    const sm::NpyArray& y = b.at(key);
    EXPECT_EQ(x.dtype, y.dtype) << key;
    EXPECT_EQ(x.shape, y.shape) << key;
    EXPECT_EQ(x.strings, y.strings) << key;
    EXPECT_TRUE(same_data(x.data, y.data)) << key;
  }
}

// A two-joint BVH with an End Site: 6 + 3 channels.
constexpr const char* kTinyBvh =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "  JOINT Chest\n"
    "  {\n"
    "    OFFSET 0 1 0\n"
    "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 1 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 3\n"
    "Frame Time: 0.5\n"
    "0 0 0 0 0 0 0 0 0\n"    // line 19
    "1 2 3 90 0 90 0 0 0\n"  // line 20
    "0 0 0 0 0 0 45 0 0\n";  // line 21

// One valid CSV row: identity root quaternion (x y z w = 0 0 0 1), 29 zero joints.
std::string csv_row(const std::string& override_col = "", int col = -1) {
  std::string row;
  for (int c = 0; c < 36; ++c) {
    std::string v = c == 6 ? "1" : (c == 2 ? "0.79" : "0");
    if (c == col) v = override_col;
    row += (c > 0 ? "," : "") + v;
  }
  return row + "\n";
}

}  // namespace

// --- BVH ----------------------------------------------------------------------------------------

TEST(Bvh, LafanExcerptSkeletonAndTiming) {
  REQUIRE_DATA(path, "lafan1_bvh/walk1_subject1_excerpt18.bvh");
  const sm::BvhClip clip = sm::read_bvh(path);
  EXPECT_EQ(clip.num_frames(), 18);
  EXPECT_EQ(clip.joints.size(), 27u);  // 22 joints + 5 End Sites
  int end_sites = 0;
  for (const auto& j : clip.joints) end_sites += j.end_site;
  EXPECT_EQ(end_sites, 5);
  EXPECT_EQ(clip.motion.cols(), 6 + 21 * 3);
  EXPECT_NEAR(clip.frame_time_s, 0.033333, 1e-9);
  EXPECT_EQ(clip.joints[4].name, "LeftToe");
  EXPECT_EQ(clip.joints[5].name, "LeftToe_end");
  EXPECT_EQ(clip.joints[5].parent, 4);

  const sm::HumanMotion human = sm::bvh_to_human(clip);
  human.validate(path);
  EXPECT_EQ(human.fps, 30.0);
  EXPECT_EQ(human.num_joints(), 27);
  EXPECT_EQ(human.num_frames(), 18);
  EXPECT_TRUE(human.has_orientations());

  const sm::HumanMotion no_ends = sm::bvh_to_human(clip, {.scale = 0.01, .y_up = true, .end_sites = false});
  EXPECT_EQ(no_ends.num_joints(), 22);
  EXPECT_EQ(no_ends.index_of("LeftToe_end"), -1);
  EXPECT_EQ(no_ends.parents[static_cast<std::size_t>(no_ends.index_of("LeftLeg"))], no_ends.index_of("LeftUpLeg"));
  for (int f = 0; f < 18; ++f) {
    const auto& a = human.positions[f][human.index_of("RightHand")];
    const auto& b = no_ends.positions[f][no_ends.index_of("RightHand")];
    EXPECT_EQ(a, b);
  }
}

// Forward kinematics of the LAFAN1 walk: feet on the ground, head at a standing adult's height.
TEST(Bvh, LafanExcerptFeetOnGroundHeadAtStandingHeight) {
  REQUIRE_DATA(path, "lafan1_bvh/walk1_subject1_excerpt18.bvh");
  const sm::HumanMotion human = sm::bvh_to_human(sm::read_bvh(path));
  const int toes[] = {human.index_of("LeftToe"), human.index_of("RightToe"), human.index_of("LeftToe_end"),
                      human.index_of("RightToe_end")};
  const int head = human.index_of("Head");
  ASSERT_GE(head, 0);
  double lowest_any = 1e9, highest_lowest = -1e9, head_lo = 1e9, head_hi = -1e9;
  for (int f = 0; f < human.num_frames(); ++f) {
    double lowest = 1e9;
    for (const int t : toes) {
      ASSERT_GE(t, 0);
      lowest = std::min(lowest, human.positions[f][t].z());
    }
    EXPECT_NEAR(lowest, 0.0, 0.01) << "frame " << f << ": lowest toe point";
    lowest_any = std::min(lowest_any, lowest);
    highest_lowest = std::max(highest_lowest, lowest);
    const double hz = human.positions[f][head].z();
    EXPECT_GE(hz, 1.55) << "frame " << f;
    EXPECT_LE(hz, 1.65) << "frame " << f;
    head_lo = std::min(head_lo, hz);
    head_hi = std::max(head_hi, hz);
    // Z-up: the head is above the hips (a plain y/z swap or a missed conversion fails here).
    EXPECT_GT(hz - human.positions[f][0].z(), 0.5);
  }
  std::printf("lowest toe point per frame: %.4f .. %.4f m; head height %.4f .. %.4f m\n", lowest_any, highest_lowest,
              head_lo, head_hi);
}

// Orientations agree with positions: child = parent + q_parent * offset * scale, in the Z-up world.
// A mirroring (improper) Y-up to Z-up conversion, or a wrong rotation order, breaks this.
TEST(Bvh, OrientationsAgreeWithPositions) {
  REQUIRE_DATA(path, "lafan1_bvh/walk1_subject1_excerpt18.bvh");
  const sm::BvhClip clip = sm::read_bvh(path);
  const sm::HumanMotion human = sm::bvh_to_human(clip);
  double worst = 0;
  for (int f = 0; f < human.num_frames(); ++f) {
    for (std::size_t j = 1; j < clip.joints.size(); ++j) {
      const int p = clip.joints[j].parent;
      const Eigen::Vector3d predicted =
          human.positions[f][p] + human.orientations[f][p] * (clip.joints[j].offset * 0.01);
      worst = std::max(worst, (predicted - human.positions[f][j]).norm());
    }
  }
  EXPECT_LT(worst, 1e-12);
}

// Local R = product of the channel rotations in channel order (Zrotation Yrotation Xrotation: Rz*Ry*Rx).
TEST(Bvh, RotationOrderAndRootPositionReplaceOffset) {
  const sm::BvhClip clip = sm::parse_bvh(kTinyBvh, "tiny.bvh");
  ASSERT_EQ(clip.num_frames(), 3);
  EXPECT_EQ(clip.joints.size(), 3u);
  EXPECT_EQ(clip.joints[2].name, "Chest_end");
  const sm::HumanMotion m = sm::bvh_to_human(clip, {.scale = 1.0, .y_up = false, .end_sites = true});
  EXPECT_EQ(m.fps, 2.0);
  // frame 1: root at (1,2,3), Rz(90)*Rx(90): the chest offset (0,1,0) -> Rx: (0,0,1) -> Rz: (0,0,1).
  // (Rx*Rz would give (-1,0,0).)
  EXPECT_LT((m.positions[1][1] - Eigen::Vector3d(1, 2, 4)).norm(), 1e-12);
  // frame 2: the chest turns 45 degrees about z: its end site goes to chest + (-sin45, cos45, 0).
  const double s = std::sqrt(0.5);
  EXPECT_LT((m.positions[2][2] - Eigen::Vector3d(-s, 1 + s, 0)).norm(), 1e-12);

  // Y-up to Z-up is (x, y, z) -> (x, -z, y): the root at (1, 2, 3) goes to (1, -3, 2).
  const sm::HumanMotion z = sm::bvh_to_human(clip, {.scale = 1.0, .y_up = true, .end_sites = true});
  EXPECT_LT((z.positions[1][0] - Eigen::Vector3d(1, -3, 2)).norm(), 1e-12);
  EXPECT_LT((z.positions[1][1] - Eigen::Vector3d(1, -4, 2)).norm(), 1e-12);
}

// Geno_stance: 6 channels on every joint; the position channels replace the OFFSET, so bone
// lengths stay those of the OFFSETs (adding both would double them).
TEST(Bvh, GenoStanceSixChannelsOnEveryJoint) {
  REQUIRE_DATA(path, "lafan1_bvh/Geno_stance.bvh");
  const sm::BvhClip clip = sm::read_bvh(path);
  EXPECT_EQ(clip.num_frames(), 2);
  EXPECT_NEAR(clip.frame_time_s, 0.016667, 1e-9);
  std::size_t with_six = 0, end_sites = 0;
  for (const auto& j : clip.joints) {
    with_six += j.channels.size() == 6;
    end_sites += j.end_site;
    if (!j.end_site) {
      EXPECT_EQ(j.channels.size(), 6u) << j.name;
    }
  }
  EXPECT_EQ(with_six, 75u);
  EXPECT_EQ(end_sites, 21u);
  EXPECT_EQ(clip.motion.cols(), 450);
  const sm::HumanMotion m = sm::bvh_to_human(clip);
  EXPECT_EQ(m.fps, 60.0);
  EXPECT_NEAR(m.positions[0][0].z(), 0.855290222, 1e-9);  // the root's Yposition, not OFFSET + Yposition
  for (std::size_t j = 1; j < clip.joints.size(); ++j) {
    const int p = clip.joints[j].parent;
    const double bone = (m.positions[0][j] - m.positions[0][p]).norm();
    EXPECT_NEAR(bone, clip.joints[j].offset.norm() * 0.01, 1e-6) << clip.joints[j].name;
  }
}

TEST(BvhBadInput, TruncatedAnywhereBeforeTheLastFrame) {
  const std::string text = kTinyBvh;
  const std::size_t last_frame = text.rfind("0 0 0 0 0 0 45");
  std::size_t failures = 0;
  for (std::size_t cut = 0; cut < last_frame; ++cut) {
    try {
      sm::parse_bvh(std::string_view(text).substr(0, cut), "cut.bvh");
    } catch (const sm::FormatError& e) {
      failures += regex_search(e.what(), R"(^cut\.bvh:[0-9]+: )");
    }
  }
  EXPECT_EQ(failures, last_frame) << "every prefix must fail with file:line";
  // Cut in the middle of MOTION, at a line end: the error names the line where frame 2 should be.
  const TempDir dir;
  const std::string path = dir.write("truncated.bvh", text.substr(0, text.find("1 2 3 90")));
  expect_format_error([&] { sm::read_bvh(path); }, "^" + esc(path) + R"(:20: file ends after 1 of 3 frames)");
}

TEST(BvhBadInput, NaNValue) {
  std::string text = kTinyBvh;
  text.replace(text.find("1 2 3 90"), 1, "nan");
  const TempDir dir;
  const std::string path = dir.write("nan.bvh", text);
  expect_format_error([&] { sm::read_bvh(path); }, "^" + esc(path) + R"(:20: value 'nan' is not finite)");
}

TEST(BvhBadInput, ShortFrameLine) {
  std::string text = kTinyBvh;
  text.replace(text.find("1 2 3 90 0 90 0 0 0"), 19, "1 2 3 90 0 90 0 0");
  const TempDir dir;
  const std::string path = dir.write("short.bvh", text);
  expect_format_error([&] { sm::read_bvh(path); },
                      "^" + esc(path) + R"(:20: frame 1 has 8 values, the hierarchy has 9)");
}

TEST(BvhBadInput, LongFrameLine) {
  std::string text = kTinyBvh;
  text.replace(text.find("1 2 3 90 0 90 0 0 0"), 19, "1 2 3 90 0 90 0 0 0 7");
  expect_format_error([&] { sm::parse_bvh(text, "long.bvh"); }, R"(^long\.bvh:20: frame 1 has more than 9 values)");
}

TEST(BvhBadInput, MoreFramesThanDeclared) {
  const std::string text = std::string(kTinyBvh) + "0 0 0 0 0 0 0 0 0\n";
  expect_format_error([&] { sm::parse_bvh(text, "extra.bvh"); }, R"(^extra\.bvh:22: more frame lines than Frames: 3)");
}

TEST(BvhBadInput, UnknownChannel) {
  std::string text = kTinyBvh;
  text.replace(text.find("Zrotation Yrotation Xrotation\n    End"), 9, "Wrotation");
  expect_format_error([&] { sm::parse_bvh(text, "chan.bvh"); }, R"(^chan\.bvh:9: unknown channel 'Wrotation')");
}

TEST(BvhBadInput, BadNumber) {
  std::string text = kTinyBvh;
  text.replace(text.find("OFFSET 0 1 0"), 12, "OFFSET 0 1.2.3 0");
  expect_format_error([&] { sm::parse_bvh(text, "num.bvh"); }, R"(^num\.bvh:8: bad number '1\.2\.3')");
}

// Robustness cases in the spirit of the fuzz target (tests/fuzz/fuzz_text_parsers.cpp).
TEST(BvhBadInput, HugeFrameCountFailsWithoutAllocatingIt) {
  std::string text = kTinyBvh;
  text.replace(text.find("Frames: 3"), 9, "Frames: 2147483647");
  expect_format_error([&] { sm::parse_bvh(text, "huge.bvh"); },
                      R"(^huge\.bvh:22: file ends after 3 of 2147483647 frames)");
  text.replace(text.find("Frames: 2147483647"), 18, "Frames: 2147483648");
  expect_format_error([&] { sm::parse_bvh(text, "huge.bvh"); },
                      R"(^huge\.bvh:17: Frames: '2147483648' is not a positive)");
}

TEST(Bvh, DeepNestingParsesWithoutRecursion) {
  constexpr int kDepth = 20000;
  std::string text = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n";
  for (int i = 1; i < kDepth; ++i) text += "JOINT J" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n";
  for (int i = 0; i < kDepth; ++i) text += "}\n";
  text += "MOTION\nFrames: 1\nFrame Time: 1\n0 0 0";
  for (int i = 1; i < kDepth; ++i) text += " 0";
  const sm::BvhClip clip = sm::parse_bvh(text + "\n", "deep.bvh");
  EXPECT_EQ(clip.joints.size(), static_cast<std::size_t>(kDepth));
  const sm::HumanMotion m = sm::bvh_to_human(clip, {.scale = 1.0, .y_up = false, .end_sites = true});
  EXPECT_NEAR(m.positions[0].back().y(), kDepth - 1, 1e-9);
}

TEST(BvhBadInput, OverflowInForwardKinematicsIsRefused) {
  std::string text = kTinyBvh;
  text.replace(text.find("OFFSET 0 1 0"), 12, "OFFSET 0 1e308 0");
  text.replace(text.find("0 0 0 0 0 0 45 0 0\n"), 19, std::string("0 1e308 0 0 0 0 0 0 0\n"));
  const sm::BvhClip clip = sm::parse_bvh(text, "big.bvh");  // every value is finite...
  // ...but root + offset is not: the importer refuses instead of returning inf.
  expect_format_error([&] { sm::bvh_to_human(clip); }, R"(^bvh_to_human: frame 2: joint Chest: position not finite)");
}

// --- Unitree G1 CSV -----------------------------------------------------------------------------

TEST(G1Csv, LafanReadWriteReadIsBitExact) {
  REQUIRE_DATA(path, "g1_lafan1_csv/walk1_subject1.csv");
  const std::string text = slurp(path);
  const auto t0 = std::chrono::steady_clock::now();
  const sm::RobotMotion a = sm::parse_g1_csv(text, path, 30.0);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("parse_g1_csv: %.1f MB in %.1f ms = %.0f MB/s\n", text.size() / 1e6, s * 1e3, text.size() / 1e6 / s);
  EXPECT_EQ(a.num_frames(), 7707);
  EXPECT_EQ(a.fps, 30.0);
  EXPECT_EQ(a.root_pos_w[0].x(), 0.227583);  // the file's first values, exactly
  EXPECT_EQ(a.root_pos_w[0].z(), 0.772245);
  EXPECT_EQ(a.joint_pos[0][28], -0.235604);

  const TempDir dir;
  const std::string out = dir.file("walk1.csv");
  sm::write_g1_csv(a, out);
  const sm::RobotMotion b = sm::read_g1_csv(out, 30.0);
  expect_same_motion(a, b);
  EXPECT_EQ(dir.entries(), 1u) << "no temporary file is left";
  // Written again, the bytes do not change: the format is a fixed point.
  sm::write_g1_csv(b, dir.file("again.csv"));
  EXPECT_EQ(slurp(out), slurp(dir.file("again.csv")));
}

TEST(G1Csv, G1MovesReadWriteReadIsBitExact) {
  REQUIRE_DATA(path, "g1_moves/B_HandsUp.csv");
  const sm::RobotMotion a = sm::read_g1_csv(path, 60.0);
  EXPECT_EQ(a.num_frames(), 442);
  EXPECT_DOUBLE_EQ(a.duration_s(), 441.0 / 60.0);
  const TempDir dir;
  sm::write_g1_csv(a, dir.file("hands_up.csv"));
  expect_same_motion(a, sm::read_g1_csv(dir.file("hands_up.csv"), 60.0));
}

TEST(G1Csv, QuaternionWithinToleranceIsNormalised) {
  // x y z w = 0 0 0 1.0005: accepted and normalised; 1.01 is refused.
  const sm::RobotMotion m = sm::parse_g1_csv(csv_row("1.0005", 6), "q.csv", 50.0);
  EXPECT_NEAR(m.root_quat_w[0].norm(), 1.0, 1e-15);
  expect_format_error([] { sm::parse_g1_csv(csv_row("1.01", 6), "q.csv", 50.0); },
                      R"(^q\.csv:1: root quaternion norm 1\.01)");
  // CRLF line ends and a missing final newline are fine.
  std::string crlf = csv_row() + csv_row();
  crlf.replace(crlf.find('\n'), 1, "\r\n");
  crlf.pop_back();
  EXPECT_EQ(sm::parse_g1_csv(crlf, "crlf.csv", 50.0).num_frames(), 2);
}

TEST(G1CsvBadInput, ThirtyFiveColumnsOnLine3) {
  std::string row3 = csv_row();
  row3.erase(row3.rfind(','));
  row3 += "\n";
  const TempDir dir;
  const std::string path = dir.write("cols.csv", csv_row() + csv_row() + row3 + csv_row());
  expect_format_error([&] { sm::read_g1_csv(path, 30.0); }, "^" + esc(path) + R"(:3: 35 columns, expected 36)");
}

TEST(G1CsvBadInput, NotANumber) {
  const TempDir dir;
  const std::string path = dir.write("abc.csv", csv_row() + csv_row("abc", 4));
  expect_format_error([&] { sm::read_g1_csv(path, 30.0); }, "^" + esc(path) + R"(:2: column 5: bad number 'abc')");
}

TEST(G1CsvBadInput, NaN) {
  const TempDir dir;
  const std::string path = dir.write("nan.csv", csv_row("nan", 8));
  expect_format_error([&] { sm::read_g1_csv(path, 30.0); },
                      "^" + esc(path) + R"(:1: column 9: value 'nan' is not finite)");
}

TEST(G1CsvBadInput, Empty) {
  const TempDir dir;
  const std::string path = dir.write("empty.csv", "");
  expect_format_error([&] { sm::read_g1_csv(path, 30.0); }, "^" + esc(path) + R"(:1: no frames)");
  expect_format_error([&] { sm::parse_g1_csv("\n \n", "blank.csv", 30.0); }, R"(^blank\.csv:1: no frames)");
}

TEST(G1CsvBadInput, EmptyField) {
  expect_format_error([] { sm::parse_g1_csv(csv_row(" ", 10), "f.csv", 30.0); },
                      R"(^f\.csv:1: column 11: empty value)");
}

TEST(G1CsvBadInput, MissingFile) {
  expect_format_error([] { sm::read_g1_csv("/nonexistent/x.csv", 30.0); }, R"(^/nonexistent/x\.csv: cannot open)");
}

TEST(G1CsvWrite, InvalidMotionThrowsAndLeavesNoFile) {
  sm::RobotMotion m = sm::parse_g1_csv(csv_row() + csv_row(), "ok.csv", 30.0);
  m.joint_pos[1][3] = std::nan("");
  const TempDir dir;
  expect_format_error([&] { sm::write_g1_csv(m, dir.file("nan.csv")); },
                      R"(nan\.csv: frame 1: joint angle not finite)");
  EXPECT_EQ(dir.entries(), 0u);
  m.joint_pos[1][3] = 0.0;
  m.root_quat_w[0].coeffs() *= 2.0;
  expect_format_error([&] { sm::write_g1_csv(m, dir.file("q.csv")); }, R"(q\.csv: frame 0: root quaternion norm 2)");
  EXPECT_EQ(dir.entries(), 0u);
}

TEST(G1CsvWrite, MissingDirectoryThrowsAndLeavesNothing) {
  const sm::RobotMotion m = sm::parse_g1_csv(csv_row(), "ok.csv", 30.0);
  const TempDir dir;
  EXPECT_THROW(sm::write_g1_csv(m, dir.file("no/such/dir/out.csv")), std::runtime_error);
  EXPECT_EQ(dir.entries(), 0u);
}

// Shortest round-trip printing keeps every double, including the awkward ones.
TEST(G1CsvWrite, ExtremeDoublesRoundTripBitExact) {
  sm::RobotMotion m = sm::parse_g1_csv(csv_row(), "ok.csv", 30.0);
  const double values[] = {
      5e-324, -2.2250738585072014e-308, 1.7976931348623157e308, -0.0, 1.0 / 3.0, 0.1 + 0.2, 1e-5, 123456789.123456789,
      -1e22,  9007199254740993.0};
  for (std::size_t i = 0; i < std::size(values); ++i) m.joint_pos[0][static_cast<Eigen::Index>(i)] = values[i];
  m.root_pos_w[0] = {1.0 / 7.0, -1e-300, 6.02214076e23};
  m.root_quat_w[0] = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const TempDir dir;
  sm::write_g1_csv(m, dir.file("x.csv"));
  expect_same_motion(m, sm::read_g1_csv(dir.file("x.csv"), 30.0));
}

TEST(G1CsvWrite, ReplacesAnExistingFileWhole) {
  const TempDir dir;
  const std::string path = dir.write("m.csv", "old contents\n");
  sm::write_g1_csv(sm::parse_g1_csv(csv_row() + csv_row(), "ok.csv", 30.0), path);
  EXPECT_EQ(sm::read_g1_csv(path, 30.0).num_frames(), 2);
  EXPECT_EQ(dir.entries(), 1u);
}

// --- npy / npz ----------------------------------------------------------------------------------

TEST(Npz, HandsUpWriteReadIsBitExact) {
  REQUIRE_DATA(path, "g1_moves/B_HandsUp.npz");
  const auto arrays = sm::read_npz(path);
  ASSERT_EQ(arrays.size(), 7u);
  EXPECT_EQ(arrays.at("fps").dtype, "<f8");
  EXPECT_EQ(arrays.at("fps").data, std::vector<double>{60.0});
  EXPECT_EQ(arrays.at("joint_pos").dtype, "<f4");
  EXPECT_EQ(arrays.at("joint_pos").shape, (std::vector<std::size_t>{441, 29}));
  EXPECT_EQ(arrays.at("body_quat_w").shape, (std::vector<std::size_t>{441, 30, 4}));
  const TempDir dir;
  sm::write_npz(arrays, dir.file("copy.npz"));
  expect_same_arrays(arrays, sm::read_npz(dir.file("copy.npz")));
  EXPECT_EQ(dir.entries(), 1u);
}

TEST(Npz, HolosomaWithStringsAndIntsWriteReadIsBitExact) {
  REQUIRE_DATA(path, "holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz");
  const auto arrays = sm::read_npz(path);
  ASSERT_EQ(arrays.size(), 13u);
  EXPECT_EQ(arrays.at("fps").dtype, "<i8");
  EXPECT_EQ(arrays.at("body_names").dtype, "<U31");
  ASSERT_EQ(arrays.at("body_names").strings.size(), 52u);
  EXPECT_EQ(arrays.at("body_names").strings[0], "world");
  EXPECT_EQ(arrays.at("body_names").strings[1], "pelvis");
  EXPECT_EQ(arrays.at("joint_names").strings[0], "left_hip_pitch_joint");
  const TempDir dir;
  sm::write_npz(arrays, dir.file("copy.npz"));
  expect_same_arrays(arrays, sm::read_npz(dir.file("copy.npz")));
}

// encode_npy writes numpy's own header: a real .npy comes back byte for byte.
TEST(Npy, EncodeReproducesNumpysBytes) {
  REQUIRE_DATA(path, "holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy");
  const std::string bytes = slurp(path);
  const sm::NpyArray a = sm::read_npy(path);
  const std::vector<std::uint8_t> encoded = sm::encode_npy(a);
  EXPECT_TRUE(std::string(encoded.begin(), encoded.end()) == bytes);
}

TEST(Npy, EveryDtypeRoundTrips) {
  const std::vector<sm::NpyArray> arrays = {
      {"<f4", {2, 2}, {0.5, -1.25, static_cast<double>(3.0e38f), std::nan("")}, {}},
      {"<f8", {3}, {0.1, -1e-300, 1.0 / 3.0}, {}},
      {"<i4", {2}, {-2147483648.0, 2147483647.0}, {}},
      {"<i8", {2}, {-9007199254740992.0, 42}, {}},
      {"|u1", {3}, {0, 7, 255}, {}},
      {"|b1", {2}, {0, 1}, {}},
      {"<U5", {2}, {}, {"pelvi", "h\xc3\xa9"}},
      {"<f8", {}, {60.0}, {}},
      {"<f4", {0, 3}, {}, {}},
  };
  for (const sm::NpyArray& a : arrays) {
    const auto bytes = sm::encode_npy(a);
    const std::size_t item = a.dtype == "<U5" ? 20 : static_cast<std::size_t>(a.dtype[2] - '0');
    EXPECT_EQ((bytes.size() - a.size() * item) % 64, 0u) << a.dtype << ": data starts 64-byte aligned";
    const sm::NpyArray b = sm::parse_npy(bytes.data(), bytes.size(), "mem.npy");
    EXPECT_EQ(b.dtype, a.dtype);
    EXPECT_EQ(b.shape, a.shape);
    EXPECT_EQ(b.strings, a.strings);
    EXPECT_TRUE(same_data(a.data, b.data)) << a.dtype;
  }
  // Values a dtype cannot hold exactly are refused, never rounded silently.
  EXPECT_THROW(sm::encode_npy({"<f4", {1}, {0.1}, {}}), std::invalid_argument);
  EXPECT_THROW(sm::encode_npy({"<i4", {1}, {1.5}, {}}), std::invalid_argument);
  EXPECT_THROW(sm::encode_npy({"<U2", {1}, {}, {"abc"}}), std::invalid_argument);
  EXPECT_THROW(sm::encode_npy({"<f8", {2}, {1.0}, {}}), std::invalid_argument);
}

TEST(NpyBadInput, BadMagic) {
  const TempDir dir;
  const std::string path = dir.write("magic.npy", "\x93NUMPX\x01\x00" + std::string(120, ' '));
  expect_format_error([&] { sm::read_npy(path); }, "^" + esc(path) + R"(: byte 0: not an npy file \(bad magic\))");
}

TEST(NpyBadInput, Truncated) {
  const auto bytes = sm::encode_npy({"<f8", {4}, {1, 2, 3, 4}, {}});
  const TempDir dir;
  const std::string path = dir.write("short.npy", std::string(bytes.begin(), bytes.end() - 5));
  expect_format_error([&] { sm::read_npy(path); },
                      "^" + esc(path) + R"(: byte 155: data truncated: shape \(4,\) needs 32 bytes, 27 present)");
  // Cut inside the header.
  const std::string head = dir.write("head.npy", std::string(bytes.begin(), bytes.begin() + 40));
  expect_format_error([&] { sm::read_npy(head); }, "^" + esc(head) + R"(: byte 40: file ends inside the header)");
}

TEST(NpyBadInput, FortranOrder) {
  const auto bytes = sm::encode_npy({"<f8", {2, 2}, {1, 2, 3, 4}, {}});
  std::string text(bytes.begin(), bytes.end());
  text.replace(text.find("False"), 5, "True ");
  const TempDir dir;
  const std::string path = dir.write("fortran.npy", text);
  expect_format_error([&] { sm::read_npy(path); },
                      "^" + esc(path) + R"(: byte 10: fortran_order True is not supported)");
}

TEST(NpyBadInput, UnsupportedDtypeAndBadHeader) {
  auto with_header = [](const std::string& dict) {
    std::string h = dict;
    h.append(64 - (10 + h.size() + 1) % 64, ' ');
    h += '\n';
    std::string s = "\x93NUMPY\x01";
    s += '\0';
    s += static_cast<char>(h.size() & 0xFF);
    s += static_cast<char>(h.size() >> 8);
    return s + h;
  };
  expect_format_error(
      [&] {
        const std::string s = with_header("{'descr': '>f8', 'fortran_order': False, 'shape': (0,), }");
        sm::parse_npy(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), "be.npy");
      },
      R"(^be\.npy: byte 10: unsupported dtype '>f8')");
  expect_format_error(
      [&] {
        const std::string s = with_header("{'descr': '<f8', 'fortran_order': False, 'shape': (2 3), }");
        sm::parse_npy(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), "shape.npy");
      },
      R"(^shape\.npy: byte 63: expected ',' or '\)' in the shape)");
}

TEST(NpzBadInput, NotAZip) {
  const TempDir dir;
  const std::string path = dir.write("bad.npz", "this is not a zip archive at all\n");
  expect_format_error([&] { sm::read_npz(path); }, "^" + esc(path) + R"(: byte 0: not a readable zip archive)");
  expect_format_error([&] { sm::read_motion_npz(path); }, "^" + esc(path) + R"(: byte 0: )");
}

TEST(NpzBadInput, EntryWithBadNpyNamesEntryAndOffset) {
  const TempDir dir;
  sm::write_npz({{"x", {"<f8", {1}, {1.0}, {}}}}, dir.file("ok.npz"));
  std::string zip = slurp(dir.file("ok.npz"));
  // The entry is stored: corrupt the npy magic inside it. libzip's CRC check catches it first.
  zip[zip.find("NUMPY") + 4] = 'X';
  const std::string path = dir.write("crc.npz", zip);
  expect_format_error([&] { sm::read_npz(path); }, "^" + esc(path) + R"(:x\.npy: byte [0-9]+: )");
}

TEST(NpzWrite, MissingDirectoryThrowsAndLeavesNothing) {
  const TempDir dir;
  EXPECT_THROW(sm::write_npz({{"x", {"<f8", {1}, {1.0}, {}}}}, dir.file("no/dir/x.npz")), std::runtime_error);
  EXPECT_THROW(sm::write_npz({{"x", {"<f4", {1}, {0.1}, {}}}}, dir.file("x.npz")), std::invalid_argument);
  EXPECT_EQ(dir.entries(), 0u);
}

// --- BeyondMimic / holosoma motion npz ------------------------------------------------------------

// B_HandsUp.npz is the same clip as B_HandsUp.csv at the same 60 fps, one frame shorter
// (BeyondMimic's resampling drops the last): joint angles agree to float32 + 6-decimal rounding.
TEST(MotionNpz, BeyondMimicLayoutAgreesWithTheCsv) {
  REQUIRE_DATA(npz, "g1_moves/B_HandsUp.npz");
  REQUIRE_DATA(csv, "g1_moves/B_HandsUp.csv");
  const sm::RobotMotion a = sm::read_motion_npz(npz);
  const sm::RobotMotion b = sm::read_g1_csv(csv, 60.0);
  EXPECT_EQ(a.fps, 60.0);
  ASSERT_EQ(a.num_frames(), 441);
  ASSERT_EQ(b.num_frames(), 442);
  double joint_err = 0, pos_err = 0, quat_err = 0;
  for (int f = 0; f < a.num_frames(); ++f) {
    joint_err = std::max(joint_err, (a.joint_pos[f] - b.joint_pos[f]).cwiseAbs().maxCoeff());
    pos_err = std::max(pos_err, (a.root_pos_w[f] - b.root_pos_w[f]).norm());
    quat_err = std::max(quat_err, a.root_quat_w[f].angularDistance(b.root_quat_w[f]));
  }
  std::printf("B_HandsUp npz vs csv: joints %.2e rad, root %.2e m, %.2e rad\n", joint_err, pos_err, quat_err);
  EXPECT_LT(joint_err, 1e-5);
  EXPECT_LT(pos_err, 1e-6);
  EXPECT_LT(quat_err, 1e-5);
}

TEST(MotionNpz, HolosomaLayoutRootIsThePelvis) {
  REQUIRE_DATA(path, "holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz");
  const sm::RobotMotion m = sm::read_motion_npz(path);
  EXPECT_EQ(m.fps, 50.0);
  ASSERT_EQ(m.num_frames(), 325);
  // Body 0 is "world"; body 1, the pelvis, must be where joint_pos puts the root.
  const auto arrays = sm::read_npz(path);
  const auto& pos = arrays.at("body_pos_w").data;
  const auto& quat = arrays.at("body_quat_w").data;
  double worst = 0;
  for (std::size_t f = 0; f < 325; ++f) {
    const double* p = pos.data() + (f * 52 + 1) * 3;
    const double* q = quat.data() + (f * 52 + 1) * 4;
    worst = std::max(worst, (m.root_pos_w[f] - Eigen::Vector3d(p[0], p[1], p[2])).norm());
    worst = std::max(worst, m.root_quat_w[f].angularDistance(Eigen::Quaterniond(q[0], q[1], q[2], q[3])));
  }
  EXPECT_LT(worst, 1e-6);

  sm::ObjectTrack box;
  ASSERT_TRUE(sm::read_object_npz(path, box));
  EXPECT_EQ(box.fps, 50.0);
  ASSERT_EQ(box.pos_w.size(), 325u);
  EXPECT_NEAR(box.pos_w[0].z(), 0.1844, 1e-3);  // the large box on the floor, centre ~18 cm up

  REQUIRE_DATA(hands_up, "g1_moves/B_HandsUp.npz");
  EXPECT_FALSE(sm::read_object_npz(hands_up, box));
}

TEST(MotionNpz, WriteReadRoundTrip) {
  REQUIRE_DATA(path, "g1_moves/B_HandsUp.npz");
  const sm::RobotMotion m = sm::read_motion_npz(path);
  const auto arrays = sm::read_npz(path);
  const std::size_t n = 441, nb = 30;
  sm::BodyTrajectories bodies;
  for (std::size_t b = 0; b < nb; ++b) bodies.body_names.push_back("body" + std::to_string(b));
  auto vec = [&](const char* key, std::size_t f, std::size_t b) {
    const double* p = arrays.at(key).data.data() + (f * nb + b) * 3;
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  for (std::size_t f = 0; f < n; ++f) {
    bodies.pos_w.emplace_back();
    bodies.quat_w.emplace_back();
    bodies.lin_vel_w.emplace_back();
    bodies.ang_vel_w.emplace_back();
    for (std::size_t b = 0; b < nb; ++b) {
      const double* q = arrays.at("body_quat_w").data.data() + (f * nb + b) * 4;
      bodies.pos_w[f].push_back(vec("body_pos_w", f, b));
      bodies.quat_w[f].emplace_back(q[0], q[1], q[2], q[3]);
      bodies.lin_vel_w[f].push_back(vec("body_lin_vel_w", f, b));
      bodies.ang_vel_w[f].push_back(vec("body_ang_vel_w", f, b));
    }
    bodies.joint_vel.push_back(Eigen::Map<const sm::JointVector>(arrays.at("joint_vel").data.data() + f * 29));
  }
  const TempDir dir;
  sm::write_motion_npz(m, bodies, dir.file("m.npz"));
  const auto written = sm::read_npz(dir.file("m.npz"));
  EXPECT_EQ(written.size(), 8u);
  EXPECT_EQ(written.at("fps").dtype, "<f8");
  EXPECT_EQ(written.at("fps").shape, std::vector<std::size_t>{1});
  EXPECT_EQ(written.at("body_names").strings[29], "body29");
  for (const char* key : {"joint_pos", "joint_vel", "body_pos_w", "body_quat_w", "body_lin_vel_w", "body_ang_vel_w"}) {
    EXPECT_EQ(written.at(key).dtype, "<f4") << key;
    // The source is float32 already: every value comes back exactly.
    EXPECT_EQ(written.at(key).data, arrays.at(key).data) << key;
  }
  const sm::RobotMotion back = sm::read_motion_npz(dir.file("m.npz"));
  ASSERT_EQ(back.num_frames(), m.num_frames());
  for (std::size_t f = 0; f < n; ++f) {
    EXPECT_EQ(back.joint_pos[f], m.joint_pos[f]);
    EXPECT_LT(back.root_quat_w[f].angularDistance(m.root_quat_w[f]), 1e-6);
  }

  // Body 0 must be the root: a file whose body 0 is elsewhere would read back as another motion.
  bodies.pos_w[7][0].x() += 0.1;
  EXPECT_THROW(sm::write_motion_npz(m, bodies, dir.file("bad.npz")), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.file("bad.npz")));
}

// --- holosoma joint positions, OMOMO ------------------------------------------------------------

TEST(HolosomaNpy, ClimbJointPositions) {
  REQUIRE_DATA(path, "holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy");
  const sm::HumanMotion m = sm::read_holosoma_npy(path);
  ASSERT_EQ(m.num_frames(), 2423);
  ASSERT_EQ(m.num_joints(), 53);
  EXPECT_TRUE(m.parents.empty());
  EXPECT_FALSE(m.has_orientations());
  const int head = m.index_of("Head"), hips = m.index_of("Hips");
  const int feet[] = {m.index_of("LeftFoot"),     m.index_of("LeftToeBase"), m.index_of("RightFoot"),
                      m.index_of("RightToeBase"), m.index_of("LeftFootMod"), m.index_of("RightFootMod")};
  double ground = 1e9, top = -1e9;
  for (int f = 0; f < m.num_frames(); ++f) {
    EXPECT_GT(m.positions[f][head].z(), m.positions[f][hips].z()) << "frame " << f << ": Z-up, upright";
    double lowest = 1e9;
    for (const int j : feet) lowest = std::min(lowest, m.positions[f][j].z());
    ground = std::min(ground, lowest);
    top = std::max(top, lowest);
  }
  // Metres, Z-up: the feet touch the floor, and at some point stand on the 0.95 m box.
  EXPECT_GT(ground, 0.0);
  EXPECT_LT(ground, 0.05);
  EXPECT_GT(top, 0.95);
  EXPECT_LT(top, 1.05);
}

TEST(OmomoPt, JointsAndObjectTrack) {
  REQUIRE_DATA(path, "holosoma/omomo/sub3_largebox_003.pt");
  sm::ObjectTrack box;
  const sm::HumanMotion m = sm::read_omomo_pt(path, &box);
  EXPECT_EQ(m.num_joints(), 52);
  ASSERT_EQ(m.num_frames(), 196);
  EXPECT_EQ(m.fps, 30.0);
  ASSERT_EQ(box.pos_w.size(), 196u);
  ASSERT_EQ(box.quat_w.size(), 196u);
  double lowest = 1e9, head_hi = -1e9;
  for (int f = 0; f < m.num_frames(); ++f) {
    for (const auto& p : m.positions[f]) lowest = std::min(lowest, p.z());
    head_hi = std::max(head_hi, m.positions[f][m.index_of("Head")].z());
  }
  EXPECT_GT(lowest, 0.0);
  EXPECT_LT(lowest, 0.1);
  EXPECT_GT(head_hi, 1.6);
  EXPECT_LT(head_hi, 1.9);

  // The holosoma npz of the same clip starts with the same box orientation and height (its
  // retargeting scales only the horizontal placement): checks the x y z w column order.
  REQUIRE_DATA(npz, "holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz");
  sm::ObjectTrack g1_box;
  ASSERT_TRUE(sm::read_object_npz(npz, g1_box));
  EXPECT_LT(box.quat_w[0].angularDistance(g1_box.quat_w[0]), 1e-6);
  EXPECT_NEAR(box.pos_w[0].z(), g1_box.pos_w[0].z(), 1e-6);
  // Frame counts agree: 196 frames at 30 fps and 325 at 50 fps are the same 6.5 s.
  EXPECT_NEAR((m.num_frames() - 1) / m.fps, (g1_box.pos_w.size() - 1) / g1_box.fps, 0.05);
}

// Found with a hand-made input through tests/fuzz/fuzz_omomo_pt.cpp: a 432-byte .pt whose deflated
// data.pkl nests 300,000 one-element tuples overflowed the stack when the chain was released.
TEST(OmomoBadInput, DeeplyNestedTuplesFailWithoutRecursion) {
  const std::string path = std::string(SCENEBOT_SOURCE_DIR) + "/tests/fuzz/corpus/omomo_pt/finding_deep_tuples.pt";
  expect_format_error([&] { sm::read_omomo_pt(path); },
                      esc(path) + R"(:x/data\.pkl: byte [0-9]+: pickle nests tuples more than 64 deep)");
}

// Found with a hand-made input through tests/fuzz/fuzz_npz.cpp: a 123-byte npz whose headers claim a
// 2 GiB entry made read_npz allocate (and zero) the 2 GiB before reading a byte; the OMOMO reader shares
// the code. The buffer now grows with what inflates, so the peak memory stays where it was.
TEST(NpzBadInput, AnEntryClaimingGigabytesCostsNoMemory) {
  const std::string path = std::string(SCENEBOT_SOURCE_DIR) + "/tests/fuzz/corpus/npz/finding_claims_2gib.npz";
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  expect_format_error([&] { sm::read_npz(path); }, esc(path) + R"(:fps\.npy: byte [0-9]+: entry ends before its 2146435072 bytes)");
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 256 * 1024) << "peak RSS grew by " << (after.ru_maxrss - before.ru_maxrss) << " KiB";
}
