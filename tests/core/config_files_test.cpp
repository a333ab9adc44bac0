// Every YAML configuration reader, through the entry point its program uses, against files that are
// not configurations at all; regressions of tests/fuzz/fuzz_yaml_config.cpp. Each must throw
// config::ConfigError naming the file and line, never yaml-cpp's own exceptions (which the programs
// report without a file name, or not at all).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "scenebot/core/config.hpp"
#include "scenebot/deploy/launch_file.hpp"
#include "scenebot/odometry/odometry_config.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "scenebot/scene/scene.hpp"

namespace {

namespace fs = std::filesystem;
namespace sc = scenebot::config;

struct Reader {
  const char* name;
  std::function<void(const std::string&)> read;
};

const std::vector<Reader>& readers() {
  static const std::vector<Reader> kReaders = {
      {"service_transport", [](const std::string& p) { sc::service_transport(p, "", -1); }},
      {"safety_from_yaml",
       [](const std::string& p) { scenebot::robot_service::safety_from_yaml(sc::yaml_section(sc::load_yaml_file(p), "safety", p), p); }},
      {"odometry_config_from_yaml",
       [](const std::string& p) {
         scenebot::odometry::odometry_config_from_yaml(sc::yaml_section(sc::load_yaml_file(p), "odometry", p), p);
       }},
      {"load_scene_config", [](const std::string& p) { scenebot::scene::load_scene_config(p); }},
      {"load_train_config", [](const std::string& p) { scenebot::rl::load_train_config(p); }},
      {"load_launch_file", [](const std::string& p) { scenebot::deploy::load_launch_file(p); }},
  };
  return kReaders;
}

class ConfigFiles : public testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/scenebot_config_files_XXXXXX";
    ASSERT_NE(mkdtemp(dir), nullptr);
    dir_ = dir;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  /// Every reader throws ConfigError for `path`, its text naming the file and holding `needle`.
  void expect_config_error_from_all(const std::string& path, const std::string& needle) {
    for (const Reader& r : readers()) {
      try {
        r.read(path);
        ADD_FAILURE() << r.name << " accepted " << path;
      } catch (const sc::ConfigError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(path), std::string::npos) << r.name << ": " << what;
        EXPECT_NE(what.find(needle), std::string::npos) << r.name << ": " << what;
      } catch (const std::exception& e) {
        ADD_FAILURE() << r.name << " threw something else than ConfigError: " << e.what();
      }
    }
  }

  fs::path dir_;
};

}  // namespace

// fuzz_yaml_config's first finding: a file whose top level is a plain scalar made
// `load_yaml_file(path)["transport"]` throw YAML::BadSubscript (service_transport, scenebot-robot's
// `safety:`, scenebot-odometry's `odometry:`, load_scene_config).
TEST_F(ConfigFiles, AScalarTopLevelIsAConfigErrorForEveryReader) {
  const fs::path finding = fs::path(SCENEBOT_SOURCE_DIR) / "tests/fuzz/corpus/yaml_config/finding_scalar_document.yaml";
  std::ifstream in(finding);
  ASSERT_TRUE(in) << finding;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  expect_config_error_from_all(write("finding.yaml", text), ":2");
  expect_config_error_from_all(write("scalar.yaml", "just words\n"), ":1");
  expect_config_error_from_all(write("list.yaml", "- transport\n- safety\n"), ":1");
}

// A sequence, a mapping or null used as a key made kv.first.as<std::string>() throw
// YAML::TypedBadConversion in each reader's key loop (hand-made through the fuzz harness).
TEST_F(ConfigFiles, AKeyThatIsNotAStringIsAConfigErrorNamingTheLine) {
  write("motion.csv", "0\n");
  const std::vector<std::pair<const char*, const char*>> cases = {
      {"transport.yaml", "transport:\n  [a, b]: 1\n"},
      {"security.yaml", "transport:\n  security:\n    {x: 1}: 2\n"},
      {"safety.yaml", "safety:\n  {x: 1}: 2\n"},
      {"odometry.yaml", "odometry:\n  [1]: 2\n"},
      {"scene.yaml", "scene:\n  [1]: 2\n"},
      {"ppo.yaml", "ppo:\n  [1]: 2\nmotions: [{motion: motion.csv}]\n"},
      {"service.yaml", "services:\n  - {[1]: 2}\n"},
      {"top.yaml", "[1]: 2\nservices: []\n"},
  };
  int found = 0;
  for (const auto& [name, text] : cases) {
    const std::string path = write(name, text);
    for (const Reader& r : readers()) {
      try {
        r.read(path);
      } catch (const sc::ConfigError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(path + ":"), std::string::npos) << r.name << ": " << what;
        if (what.find("a key that is not a string") != std::string::npos) ++found;
      } catch (const std::exception& e) {
        ADD_FAILURE() << r.name << " on " << name << " threw something else than ConfigError: " << e.what();
      }
    }
  }
  // transport (2 files x 3 readers that read transport:), safety, odometry, scene, ppo, both launch keys
  EXPECT_EQ(found, 12);
}

TEST_F(ConfigFiles, YamlSectionOfAnEmptyFileIsNull) {
  const std::string path = write("empty.yaml", "");
  EXPECT_TRUE(sc::yaml_section(sc::load_yaml_file(path), "safety", path).IsNull());
  const std::string map = write("map.yaml", "other: 1\n");
  EXPECT_FALSE(sc::yaml_section(sc::load_yaml_file(map), "safety", map));
}
