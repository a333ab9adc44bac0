// libFuzzer target for every YAML configuration SceneBot reads, each through the entry point its
// program uses (the readers take a path, so the input goes to a scratch file config.yaml):
//   the services' `transport:` section     config::service_transport (every service's --config)
//   scenebot-robot's `safety:` section      robot_service::safety_from_yaml
//   scenebot-odometry's `odometry:` section odometry::odometry_config_from_yaml
//   `scenebot reconstruct --config`         scene::load_scene_config
//   `scenebot train CONFIG`                 rl::load_train_config (clips may name motion.csv and
//                                           labels.csv, which the scratch folder holds)
//   scenebot-launch's launch files          deploy::load_launch_file
// Contract: each either returns a validated configuration or throws config::ConfigError (whose text
// names the file); nothing else escapes, but service_transport's documented std::invalid_argument
// for a DDS-Security file it cannot use.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "scenebot/core/config.hpp"
#include "scenebot/deploy/launch_file.hpp"
#include "scenebot/odometry/odometry_config.hpp"
#include "scenebot/rl/config.hpp"
#include "scenebot/robot_service/wire.hpp"
#include "scenebot/scene/scene.hpp"

namespace {

using scenebot::config::ConfigError;

template <class F>
void expect_config_error_only(const std::string& path, F&& read) {
  try {
    read();
  } catch (const ConfigError& e) {
    scenebot::fuzz::note_refusal(e);
    if (std::string_view(e.what()).find(path) == std::string_view::npos) {
      scenebot::fuzz::finding(std::string("ConfigError without the file name: ") + e.what());
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // what the clips of a training config may point at
  scenebot::fuzz::write_scratch("motion.csv", "0\n");
  scenebot::fuzz::write_scratch("labels.csv", "0,0,0,0,0,0,0,0,0,0,0,0\n");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sc = scenebot::config;
  const std::string path =
      scenebot::fuzz::write_scratch("config.yaml", std::string_view(reinterpret_cast<const char*>(data), size));
  expect_config_error_only(path, [&] {
    try {
      sc::service_transport(path, "", -1);
    } catch (const std::invalid_argument& e) {  // documented: a DDS-Security file that is missing or unreadable
      if (std::string_view(e.what()).find("security") == std::string_view::npos) throw;
    }
  });
  expect_config_error_only(path, [&] {
    scenebot::robot_service::safety_from_yaml(sc::yaml_section(sc::load_yaml_file(path), "safety", path), path);
  });
  expect_config_error_only(path, [&] {
    scenebot::odometry::odometry_config_from_yaml(sc::yaml_section(sc::load_yaml_file(path), "odometry", path), path);
  });
  expect_config_error_only(path, [&] { scenebot::scene::load_scene_config(path); });
  expect_config_error_only(path, [&] { scenebot::rl::load_train_config(path); });
  expect_config_error_only(path, [&] { scenebot::deploy::load_launch_file(path); });
  return 0;
}
