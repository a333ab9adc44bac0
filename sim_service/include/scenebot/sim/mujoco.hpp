#pragma once
// RAII handles for MuJoCo's C objects, and loading with errors that name the file.

#include <memory>
#include <mujoco/mujoco.h>
#include <string>

namespace scenebot::sim {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Loads an MJCF file; throws std::runtime_error("PATH: <MuJoCo's message>").
ModelPtr load_model(const std::string& path);
/// mj_makeData, reset to the keyframe `key` when it exists.
DataPtr make_data(const mjModel* model, const char* key = "default");

/// Id of a named object; throws std::invalid_argument naming it when absent.
int require_id(const mjModel* model, mjtObj type, const std::string& name);

}  // namespace scenebot::sim
