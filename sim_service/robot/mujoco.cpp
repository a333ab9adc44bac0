#include "scenebot/sim/mujoco.hpp"

#include <filesystem>
#include <stdexcept>

namespace scenebot::sim {

ModelPtr load_model(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": no such file");
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (m == nullptr) throw std::runtime_error(path + ": " + error);
  return ModelPtr(m);
}

DataPtr make_data(const mjModel* model, const char* key) {
  DataPtr d(mj_makeData(model));
  if (d == nullptr) throw std::runtime_error("mj_makeData failed");
  const int k = key ? mj_name2id(model, mjOBJ_KEY, key) : -1;
  if (k >= 0) mj_resetDataKeyframe(model, d.get(), k);
  mj_forward(model, d.get());
  return d;
}

int require_id(const mjModel* model, mjtObj type, const std::string& name) {
  const int id = mj_name2id(model, type, name.c_str());
  if (id < 0) throw std::invalid_argument("model has no " + std::string(mju_type2Str(type)) + " named '" + name + "'");
  return id;
}

}  // namespace scenebot::sim
