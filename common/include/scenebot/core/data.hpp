#pragma once
// Where the shared motion data lives: $SCENEBOT_DATA, else ../shared/data beside the source tree.
// Never copied into the project; tests skip with a message when it is absent.

#include <optional>
#include <string>

namespace scenebot::data {

/// The data folder if it exists.
std::optional<std::string> shared_data_dir();
/// The path of `relative` inside the data folder if that file exists.
std::optional<std::string> shared_data_file(const std::string& relative);

}  // namespace scenebot::data
