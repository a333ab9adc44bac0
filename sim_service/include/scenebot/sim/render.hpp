#pragma once
// Offscreen pictures of a MuJoCo model state, for people to look at (scene reconstruction and
// evaluation reports). No window and no X server: the OpenGL context comes from EGL's surfaceless
// Mesa platform (EGL_MESA_platform_surfaceless), which renders with llvmpipe on the CPU or with a
// Mesa GPU driver when /dev/dri has one. Measured on llvmpipe (2 shared cores): 45-65 ms a frame at
// 640x480 with shadows and 4x multisampling, ~30 ms at 320x240.
//
// Background: the SceneBot models have no skybox, so MuJoCo leaves the background black; render()
// puts a pale sky gradient behind, weighted by each pixel's coverage (the resolved alpha), so
// antialiased silhouettes and the horizon stay clean. set_sky_background(false) keeps MuJoCo's black.
//
// Packages (Debian 12): libegl-dev libopengl-dev (link), libegl-mesa0 libgl1-mesa-dri (runtime).
//
// Size limit: MuJoCo allocates its offscreen framebuffer once, at the model's
// <visual><global offwidth=".." offheight=".."/> (default 640x480; common/assets/g1_flat.xml sets
// 1280x720). A renderer larger than that would be clamped silently by MuJoCo, so the constructor
// throws std::invalid_argument instead; raise offwidth/offheight in the MJCF for bigger pictures.
//
// Threads: one renderer owns one EGL context. render() makes it current on the calling thread and
// releases it before returning, so a renderer may move between threads but must not be used by two
// at once. Different renderers are independent.

#include <mujoco/mujoco.h>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace scenebot::sim {

/// A free camera orbiting `lookat` (MuJoCo's mjCAMERA_FREE): azimuth about +z from +x, elevation
/// negative when looking down, distance from lookat.
struct RenderCamera {
  std::array<double, 3> lookat{0.0, 0.0, 0.75};
  double azimuth_deg = 150.0;
  double elevation_deg = -15.0;
  double distance_m = 3.0;

  /// Frames a standing humanoid whose root (pelvis) is at `root`, `height_m` tall (feet on z=0):
  /// looks at mid-height from a distance that fits the whole body, with a margin, in MuJoCo's
  /// default 45 degree vertical view (<visual><global fovy>).
  static RenderCamera framing(const std::array<double, 3>& root, double height_m = 1.35, double azimuth_deg = 150.0,
                              double elevation_deg = -15.0);
};

/// An annotation drawn into the scene: a sphere (e.g. a contact point), mostly self-lit so its
/// colour reads the same in light and shadow. It is part of the 3D scene: geometry in front hides it.
struct Marker {
  std::array<double, 3> pos{};
  double radius = 0.03;
  std::array<float, 4> rgba{1.0f, 0.1f, 0.1f, 1.0f};
};

/// A second state of the same model drawn translucent into the scene: the reference pose beside
/// the robot that tracks it, so a viewer sees how far off it is. Only the bodies of one kinematic
/// tree are drawn (the robot: not the terrain, nor an object), flat-tinted, without shadows.
struct Ghost {
  const mjData* data = nullptr;  ///< positions computed (mj_kinematics); null: no ghost
  int root_body = -1;            ///< the tree drawn: the bodies whose body_rootid is this
  std::array<float, 4> rgba{0.30f, 0.62f, 1.00f, 0.35f};
};

class OffscreenRenderer {
 public:
  /// Creates the EGL context and MuJoCo's GPU resources for `model` (which must outlive the
  /// renderer). Throws std::runtime_error("offscreen rendering unavailable: ...") when there is no
  /// EGL display or OpenGL context, so callers can skip their pictures, and std::invalid_argument
  /// when width x height exceeds the model's offscreen buffer (see above).
  explicit OffscreenRenderer(const mjModel* model, int width = 640, int height = 480);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }

  /// Renders data's current state (it is read, not changed) seen from `camera`; `rgb` becomes
  /// width*height*3 bytes, top row first. Throws std::runtime_error when MuJoCo or EGL fails.
  void render(const mjData* data, const RenderCamera& camera, std::vector<std::uint8_t>& rgb);
  /// Same, with `markers` added to the scene (those beyond the scene's free geom slots are dropped).
  void render(const mjData* data, const RenderCamera& camera, const std::vector<Marker>& markers,
              std::vector<std::uint8_t>& rgb);
  /// Same, with `ghost` drawn over it (geoms beyond the scene's free slots are dropped).
  void render(const mjData* data, const RenderCamera& camera, const std::vector<Marker>& markers, const Ghost& ghost,
              std::vector<std::uint8_t>& rgb);

  /// The scene flags (mjRND_SHADOW, mjRND_REFLECTION, ...) and visual options used by render().
  mjvScene& scene();
  mjvOption& options();
  /// Pixels where nothing was drawn (MuJoCo leaves them black without a skybox) get a pale sky
  /// gradient; on by default.
  void set_sky_background(bool on) { sky_background_ = on; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const mjModel* model_;
  int width_;
  int height_;
  bool sky_background_ = true;
};

}  // namespace scenebot::sim
