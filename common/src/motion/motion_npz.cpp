// Robot motions in npz: BeyondMimic's layout (fps, joint_pos N x 29, body_pos_w N x B x 3,
// body_quat_w N x B x 4 wxyz, root = body 0) and holosoma's (joint_pos N x 36 = root xyz,
// root quat wxyz, 29 joints; its body 0 is "world", so the root comes from joint_pos there).
#include <cmath>
#include <string>

#include "file_io.hpp"
#include "scenebot/motion/formats.hpp"

namespace scenebot::motion {

namespace {

constexpr std::size_t kJoints = robot::g1::kNumJoints;

using Arrays = std::map<std::string, NpyArray>;

[[noreturn]] void fail(const std::string& path, const std::string& key, const std::string& why) {
  throw FormatError(path + ":" + key + ".npy: " + why);
}

std::string shape_text(const std::vector<std::size_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i > 0 ? ", " : "") + std::to_string(shape[i]);
  return s + ")";
}

/// A numeric array of the given rank whose trailing dimensions match `dims` (0 = any).
const NpyArray& numeric(const Arrays& arrays, const std::string& path, const std::string& key,
                        const std::vector<std::size_t>& dims) {
  const auto it = arrays.find(key);
  if (it == arrays.end()) throw FormatError(path + ": no array '" + key + "'");
  const NpyArray& a = it->second;
  if (!a.strings.empty() || a.dtype.rfind("<U", 0) == 0) fail(path, key, "expected numbers, found strings");
  bool ok = a.shape.size() == dims.size();
  for (std::size_t i = 0; ok && i < dims.size(); ++i) ok = dims[i] == 0 || a.shape[i] == dims[i];
  if (!ok) fail(path, key, "unexpected shape " + shape_text(a.shape));
  return a;
}

/// fps stored as a scalar or a one-element array (BeyondMimic writes [fps]), any numeric dtype.
double fps_of(const Arrays& arrays, const std::string& path) {
  const auto it = arrays.find("fps");
  if (it == arrays.end()) throw FormatError(path + ": no array 'fps'");
  const NpyArray& a = it->second;
  if (a.data.size() != 1) fail(path, "fps", "expected one value, shape " + shape_text(a.shape));
  const double fps = a.data[0];
  if (!std::isfinite(fps) || fps <= 0) fail(path, "fps", "fps " + std::to_string(fps) + " is not positive");
  return fps;
}

Eigen::Quaterniond unit_wxyz(const double* wxyz, const std::string& path, const std::string& key, std::size_t frame) {
  Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  if (!detail::normalize_unit(q)) {
    fail(path, key, "frame " + std::to_string(frame) + ": quaternion norm " + std::to_string(q.norm()) + " is not 1");
  }
  return q;
}

/// A float32 array of the given shape; values are rounded to float here so encode_npy accepts them.
NpyArray float32(std::vector<std::size_t> shape) {
  NpyArray a;
  a.dtype = "<f4";
  a.shape = std::move(shape);
  a.data.reserve(a.size());
  return a;
}

void put(NpyArray& a, double v) { a.data.push_back(static_cast<double>(static_cast<float>(v))); }

}  // namespace

RobotMotion read_motion_npz(const std::string& path) {
  const Arrays arrays = read_npz(path);
  RobotMotion m;
  m.fps = fps_of(arrays, path);
  const auto jp_it = arrays.find("joint_pos");
  if (jp_it == arrays.end()) throw FormatError(path + ": no array 'joint_pos'");
  const std::vector<std::size_t>& jp_shape = jp_it->second.shape;
  const bool holosoma = jp_shape.size() == 2 && jp_shape[1] == 7 + kJoints;
  const NpyArray& jp = numeric(arrays, path, "joint_pos", {0, holosoma ? 7 + kJoints : kJoints});
  const std::size_t n = jp.shape[0];
  if (n == 0) fail(path, "joint_pos", "no frames");
  m.root_pos_w.reserve(n);
  m.root_quat_w.reserve(n);
  m.joint_pos.reserve(n);

  if (holosoma) {
    for (std::size_t f = 0; f < n; ++f) {
      const double* row = jp.data.data() + f * (7 + kJoints);
      m.root_pos_w.emplace_back(row[0], row[1], row[2]);
      m.root_quat_w.push_back(unit_wxyz(row + 3, path, "joint_pos", f));
      m.joint_pos.push_back(Eigen::Map<const JointVector>(row + 7));
    }
  } else {
    const NpyArray& pos = numeric(arrays, path, "body_pos_w", {n, 0, 3});
    const NpyArray& quat = numeric(arrays, path, "body_quat_w", {n, 0, 4});
    const std::size_t bodies = pos.shape[1];
    if (bodies == 0 || quat.shape[1] != bodies) {
      fail(path, "body_quat_w",
           "shape " + shape_text(quat.shape) + " does not match body_pos_w " + shape_text(pos.shape));
    }
    for (std::size_t f = 0; f < n; ++f) {
      const double* p = pos.data.data() + f * bodies * 3;  // body 0 is the root
      m.root_pos_w.emplace_back(p[0], p[1], p[2]);
      m.root_quat_w.push_back(unit_wxyz(quat.data.data() + f * bodies * 4, path, "body_quat_w", f));
      m.joint_pos.push_back(Eigen::Map<const JointVector>(jp.data.data() + f * kJoints));
    }
  }
  m.validate(path);
  return m;
}

void write_motion_npz(const RobotMotion& motion, const BodyTrajectories& bodies, const std::string& path) {
  motion.validate(path);
  const std::size_t n = static_cast<std::size_t>(motion.num_frames());
  const std::size_t nb = bodies.body_names.size();
  auto bad = [&path](const std::string& why) { throw std::invalid_argument(path + ": write_motion_npz: " + why); };
  if (nb == 0) bad("no bodies");
  auto check_frames = [&](const auto& v, const char* name) {
    if (v.size() != n)
      bad(std::string(name) + " has " + std::to_string(v.size()) + " frames, motion " + std::to_string(n));
    for (std::size_t f = 0; f < n; ++f) {
      if (v[f].size() != nb)
        bad(std::string(name) + " frame " + std::to_string(f) + " has " + std::to_string(v[f].size()) + " bodies");
    }
  };
  check_frames(bodies.pos_w, "pos_w");
  check_frames(bodies.quat_w, "quat_w");
  check_frames(bodies.lin_vel_w, "lin_vel_w");
  check_frames(bodies.ang_vel_w, "ang_vel_w");
  if (bodies.joint_vel.size() != n) bad("joint_vel has " + std::to_string(bodies.joint_vel.size()) + " frames");
  for (std::size_t f = 0; f < n; ++f) {
    // Readers take body 0 as the root: a file whose body 0 is something else would read back wrong.
    const double dp = (bodies.pos_w[f][0] - motion.root_pos_w[f]).norm();
    const double dq = bodies.quat_w[f][0].angularDistance(motion.root_quat_w[f]);
    if (!(dp < 1e-4 && dq < 1e-4)) {
      bad("frame " + std::to_string(f) + ": body 0 (" + bodies.body_names[0] + ") is not the root (off by " +
          std::to_string(dp) + " m, " + std::to_string(dq) + " rad)");
    }
    for (std::size_t b = 0; b < nb; ++b) {
      if (!bodies.pos_w[f][b].allFinite() || !bodies.quat_w[f][b].coeffs().allFinite() ||
          !bodies.lin_vel_w[f][b].allFinite() || !bodies.ang_vel_w[f][b].allFinite()) {
        bad("frame " + std::to_string(f) + " body " + bodies.body_names[b] + ": value not finite");
      }
    }
    if (!bodies.joint_vel[f].allFinite()) bad("frame " + std::to_string(f) + ": joint_vel not finite");
  }

  Arrays arrays;
  NpyArray fps;  // float64 [fps], as BeyondMimic's files hold it
  fps.dtype = "<f8";
  fps.shape = {1};
  fps.data = {motion.fps};
  arrays["fps"] = fps;

  NpyArray joint_pos = float32({n, kJoints}), joint_vel = float32({n, kJoints});
  NpyArray body_pos = float32({n, nb, 3}), body_quat = float32({n, nb, 4});
  NpyArray body_lin = float32({n, nb, 3}), body_ang = float32({n, nb, 3});
  for (std::size_t f = 0; f < n; ++f) {
    for (std::size_t j = 0; j < kJoints; ++j) {
      put(joint_pos, motion.joint_pos[f][static_cast<Eigen::Index>(j)]);
      put(joint_vel, bodies.joint_vel[f][static_cast<Eigen::Index>(j)]);
    }
    for (std::size_t b = 0; b < nb; ++b) {
      const Eigen::Quaterniond& q = bodies.quat_w[f][b];
      for (int k = 0; k < 3; ++k) {
        put(body_pos, bodies.pos_w[f][b][k]);
        put(body_lin, bodies.lin_vel_w[f][b][k]);
        put(body_ang, bodies.ang_vel_w[f][b][k]);
      }
      put(body_quat, q.w());
      put(body_quat, q.x());
      put(body_quat, q.y());
      put(body_quat, q.z());
    }
  }
  arrays["joint_pos"] = std::move(joint_pos);
  arrays["joint_vel"] = std::move(joint_vel);
  arrays["body_pos_w"] = std::move(body_pos);
  arrays["body_quat_w"] = std::move(body_quat);
  arrays["body_lin_vel_w"] = std::move(body_lin);
  arrays["body_ang_vel_w"] = std::move(body_ang);

  NpyArray names;
  std::size_t longest = 1;
  for (const std::string& s : bodies.body_names) longest = std::max(longest, s.size());  // bytes >= code points
  names.dtype = "<U" + std::to_string(longest);
  names.shape = {nb};
  names.strings = bodies.body_names;
  arrays["body_names"] = std::move(names);
  write_npz(arrays, path);
}

bool read_object_npz(const std::string& path, ObjectTrack& out) {
  const Arrays arrays = read_npz(path);
  const bool has_pos = arrays.count("object_pos_w") != 0, has_quat = arrays.count("object_quat_w") != 0;
  if (!has_pos && !has_quat) return false;
  const NpyArray& pos = numeric(arrays, path, "object_pos_w", {0, 3});
  const std::size_t n = pos.shape[0];
  const NpyArray& quat = numeric(arrays, path, "object_quat_w", {n, 4});
  if (n == 0) fail(path, "object_pos_w", "no frames");
  ObjectTrack track;
  track.fps = fps_of(arrays, path);
  track.pos_w.reserve(n);
  track.quat_w.reserve(n);
  for (std::size_t f = 0; f < n; ++f) {
    const Eigen::Vector3d p(pos.data[3 * f], pos.data[3 * f + 1], pos.data[3 * f + 2]);
    if (!p.allFinite()) fail(path, "object_pos_w", "frame " + std::to_string(f) + ": position not finite");
    track.pos_w.push_back(p);
    track.quat_w.push_back(unit_wxyz(quat.data.data() + 4 * f, path, "object_quat_w", f));
  }
  out = std::move(track);
  return true;
}

}  // namespace scenebot::motion
