#include "scenebot/core/data.hpp"

#include <cstdlib>
#include <filesystem>

namespace scenebot::data {

std::optional<std::string> shared_data_dir() {
  namespace fs = std::filesystem;
  const char* env = std::getenv("SCENEBOT_DATA");
  const fs::path dir = (env != nullptr && *env != '\0') ? fs::path(env) : fs::path(SCENEBOT_SOURCE_DIR) / ".." / "shared" / "data";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return std::nullopt;
  return fs::weakly_canonical(dir, ec).string();
}

std::optional<std::string> shared_data_file(const std::string& relative) {
  const auto dir = shared_data_dir();
  if (!dir) return std::nullopt;
  const std::string path = *dir + "/" + relative;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  return path;
}

}  // namespace scenebot::data
