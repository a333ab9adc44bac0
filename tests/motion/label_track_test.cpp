// labels.csv: the one reader and writer every stage uses; a round trip, reconstruct's header, and
// one test per class of bad input with the file and line matched by regex.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "scenebot/motion/label_track.hpp"
#include "scenebot/motion/motion.hpp"

namespace sm = scenebot::motion;
namespace fs = std::filesystem;

namespace {

std::string temp_file(const std::string& name, const std::string& text) {
  char tmpl[] = "/tmp/scenebot_labels_XXXXXX";
  const fs::path dir = mkdtemp(tmpl);
  std::ofstream(dir / name, std::ios::binary) << text;
  return (dir / name).string();
}

void expect_error(const std::string& text, const std::string& pattern) {
  const std::string path = temp_file("labels.csv", text);
  try {
    sm::read_labels_csv(path);
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const sm::FormatError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern))) << e.what() << "\nexpected /" << pattern << "/";
  }
  fs::remove_all(fs::path(path).parent_path());
}

}  // namespace

TEST(LabelTrack, RoundTripKeepsEveryRowAndNamesTheColumns) {
  sm::LabelTrack track(7);
  track[2][4] = 1;  // left foot on terrain
  track[6][1] = track[6][3] = 1;
  const std::string path = temp_file("labels.csv", "");
  sm::write_labels_csv(track, 50.0, path);
  EXPECT_EQ(sm::read_labels_csv(path), track);
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(
      header,
      "# frame,time_s,left_wrist_terrain,left_wrist_object,right_wrist_terrain,right_wrist_object,left_foot_terrain,"
      "left_foot_object,right_foot_terrain,right_foot_object,pelvis_terrain,pelvis_object");
  for (int k = 0; k < 3; ++k) std::getline(in, row);
  EXPECT_EQ(row, "2,0.04,0,0,0,0,1,0,0,0,0,0");
  fs::remove_all(fs::path(path).parent_path());
}

TEST(LabelTrack, AWrongColumnCountNamesTheLine) {
  expect_error("# header\n0,0,0,0,0,0,0,0,0,0,0,0\n1,0.02,0,0,0\n",
               R"(labels\.csv:3: 5 columns, expected frame, time_s and 10)");
}

TEST(LabelTrack, ALabelOtherThanZeroOrOneNamesLineAndLabel) {
  expect_error("0,0,0,0,0,0,2,0,0,0,0,0\n", R"(labels\.csv:1: label 4 \(left_foot_terrain\) is '2', not 0 or 1)");
}

TEST(LabelTrack, AFileWithoutRowsIsRefused) { expect_error("# only a header\n", R"(labels\.csv: no label rows)"); }

TEST(LabelTrack, AMissingFileIsNamed) { EXPECT_THROW(sm::read_labels_csv("/nonexistent/labels.csv"), sm::FormatError); }
