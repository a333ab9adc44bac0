#include <cstdlib>
#include <string>

#include "scenebot/robot/g1.hpp"

namespace scenebot::robot::g1 {

std::string asset_path(std::string_view file) {
  const char* dir = std::getenv("SCENEBOT_ASSET_DIR");
  std::string base = (dir != nullptr && *dir != '\0') ? dir : SCENEBOT_ASSET_DIR;
  return base + "/" + std::string(file);
}

}  // namespace scenebot::robot::g1
