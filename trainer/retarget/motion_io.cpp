#include "scenebot/retarget/motion_io.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "scenebot/motion/formats.hpp"
#include "scenebot/motion/resample.hpp"
#include "scenebot/retarget/retargeter.hpp"
#include "scenebot/sim/motion_kinematics.hpp"

namespace scenebot::retarget {
namespace {

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

LoadedMotion load_motion(const std::string& path, std::string format, double fps) {
  if (format.empty()) format = extension_of(path);
  LoadedMotion out;
  out.format = format;
  if (format == "bvh") {
    out.human = motion::bvh_to_human(motion::read_bvh(path));
    if (fps > 0) out.human->fps = fps;
  } else if (format == "csv") {
    out.robot = motion::read_g1_csv(path, fps > 0 ? fps : 30.0);
  } else if (format == "npz") {
    out.robot = motion::read_motion_npz(path);
    if (fps > 0) out.robot->fps = fps;
    motion::ObjectTrack object;
    if (motion::read_object_npz(path, object)) out.object = std::move(object);
  } else if (format == "npy") {
    out.human = motion::read_holosoma_npy(path, fps > 0 ? fps : 120.0);
  } else if (format == "pt") {
    motion::ObjectTrack object;
    out.human = motion::read_omomo_pt(path, &object, fps > 0 ? fps : 30.0);
    if (!object.pos_w.empty()) out.object = std::move(object);
  } else {
    throw std::invalid_argument(path + ": unknown motion format '" + format + "' (bvh, csv, npz, npy, pt)");
  }
  return out;
}

motion::RobotMotion to_robot_motion(const LoadedMotion& loaded, const mjModel* model, double fps) {
  if (loaded.human) {
    RetargetOptions options;
    options.fps = fps;
    Retargeter retargeter(model, options);
    return retargeter.retarget(*loaded.human);
  }
  return motion::resample(*loaded.robot, fps);
}

void save_robot_motion(const motion::RobotMotion& m, const std::string& path, const mjModel* model) {
  const std::string ext = extension_of(path);
  if (ext == "csv") {
    motion::write_g1_csv(m, path);
  } else if (ext == "npz") {
    motion::write_motion_npz(m, sim::forward_kinematics(model, m), path);
  } else {
    throw std::invalid_argument(path + ": output must end in .csv (Unitree G1 CSV) or .npz (BeyondMimic npz)");
  }
}

}  // namespace scenebot::retarget
