// Offscreen rendering of the G1 (EGL surfaceless + MuJoCo): the picture shows the robot in the
// middle, the right way up, and markers where they are in the world. Where no EGL display exists
// the rendering cases skip with the renderer's message; the no-EGL case itself runs this binary
// again with glvnd pointed at no vendor, and checks for a clean exception instead of a crash.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "../support/process.hpp"
#include "scenebot/robot/g1.hpp"
#include "scenebot/sim/mujoco.hpp"
#include "scenebot/sim/render.hpp"

using namespace std::chrono_literals;
namespace g1 = scenebot::robot::g1;
namespace sim = scenebot::sim;

namespace {

constexpr int kW = 320, kH = 240;

struct Pixel {
  double r = 0, g = 0, b = 0;
};

// Mean colour of the (2*half+1)^2 patch around (x, y).
Pixel patch(const std::vector<std::uint8_t>& rgb, int x, int y, int half = 4) {
  Pixel p;
  int n = 0;
  for (int yy = std::max(0, y - half); yy <= std::min(kH - 1, y + half); ++yy)
    for (int xx = std::max(0, x - half); xx <= std::min(kW - 1, x + half); ++xx) {
      const std::size_t i = (static_cast<std::size_t>(yy) * kW + static_cast<std::size_t>(xx)) * 3;
      p.r += rgb[i];
      p.g += rgb[i + 1];
      p.b += rgb[i + 2];
      ++n;
    }
  p.r /= n;
  p.g /= n;
  p.b /= n;
  return p;
}

double diff(const Pixel& a, const Pixel& b) {
  return std::fabs(a.r - b.r) + std::fabs(a.g - b.g) + std::fabs(a.b - b.b);
}

// Where MuJoCo's free camera puts world point p: forward from azimuth/elevation, +z up, fovy of
// the model's <visual><global>.
std::array<double, 2> project(const sim::RenderCamera& c, const std::array<double, 3>& p, double fovy_deg) {
  const double deg = 3.14159265358979323846 / 180.0;
  const double az = c.azimuth_deg * deg, el = c.elevation_deg * deg;
  const std::array<double, 3> fwd{std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
  const std::array<double, 3> eye{c.lookat[0] - c.distance_m * fwd[0], c.lookat[1] - c.distance_m * fwd[1],
                                  c.lookat[2] - c.distance_m * fwd[2]};
  // right = fwd x z, up = right x fwd
  std::array<double, 3> right{fwd[1], -fwd[0], 0.0};
  const double rn = std::hypot(right[0], right[1]);
  right = {right[0] / rn, right[1] / rn, 0.0};
  const std::array<double, 3> up{right[1] * fwd[2] - right[2] * fwd[1], right[2] * fwd[0] - right[0] * fwd[2],
                                 right[0] * fwd[1] - right[1] * fwd[0]};
  const std::array<double, 3> d{p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]};
  auto dot = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  const double z = dot(d, fwd);
  const double f = 0.5 * kH / std::tan(0.5 * fovy_deg * deg);
  return {0.5 * kW + f * dot(d, right) / z, 0.5 * kH - f * dot(d, up) / z};
}

class Render : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = sim::load_model(g1::asset_path("g1_flat.xml"));
    data_ = sim::make_data(model_.get(), "default");
    try {
      renderer_ = std::make_unique<sim::OffscreenRenderer>(model_.get(), kW, kH);
    } catch (const std::runtime_error& e) {
      GTEST_SKIP() << e.what();
    }
    camera_ = sim::RenderCamera::framing({data_->qpos[0], data_->qpos[1], data_->qpos[2]});
  }
  sim::ModelPtr model_;
  sim::DataPtr data_;
  std::unique_ptr<sim::OffscreenRenderer> renderer_;
  sim::RenderCamera camera_;
};

}  // namespace

TEST_F(Render, RobotFillsTheMiddleOfAPictureThatIsNotUniform) {
  std::vector<std::uint8_t> rgb;
  renderer_->render(data_.get(), camera_, rgb);
  ASSERT_EQ(rgb.size(), static_cast<std::size_t>(kW * kH * 3));
  std::set<std::array<std::uint8_t, 3>> colours;
  for (std::size_t i = 0; i < rgb.size(); i += 3) colours.insert({rgb[i], rgb[i + 1], rgb[i + 2]});
  EXPECT_GT(colours.size(), 100u);

  const Pixel centre = patch(rgb, kW / 2, kH / 2);
  EXPECT_GT(diff(centre, patch(rgb, 4, 4)), 40.0);            // top-left: sky
  EXPECT_GT(diff(centre, patch(rgb, 4, kH - 5)), 40.0);       // bottom-left: floor
  EXPECT_GT(diff(centre, patch(rgb, kW - 5, kH - 5)), 40.0);  // bottom-right: floor

  // The same camera with the robot 50 m away: the middle changes, the corners do not.
  data_->qpos[0] += 50.0;
  mj_forward(model_.get(), data_.get());
  std::vector<std::uint8_t> empty;
  renderer_->render(data_.get(), camera_, empty);
  EXPECT_GT(diff(centre, patch(empty, kW / 2, kH / 2)), 40.0);
  EXPECT_LT(diff(patch(rgb, 4, 4), patch(empty, 4, 4)), 3.0);
}

TEST_F(Render, TopRowComesFirst) {
  // Sky above, floor below: the top rows are the (lighter, bluer) sky gradient where nothing is drawn.
  data_->qpos[0] += 50.0;
  mj_forward(model_.get(), data_.get());
  std::vector<std::uint8_t> rgb;
  renderer_->render(data_.get(), camera_, rgb);
  renderer_->set_sky_background(false);
  std::vector<std::uint8_t> black_sky;
  renderer_->render(data_.get(), camera_, black_sky);
  const Pixel top = patch(black_sky, kW / 2, 3, 2), bottom = patch(black_sky, kW / 2, kH - 4, 2);
  EXPECT_LT(top.r + top.g + top.b, 5.0);  // nothing drawn up there: MuJoCo's black
  EXPECT_GT(bottom.r + bottom.g + bottom.b, 100.0);
  const Pixel sky = patch(rgb, kW / 2, 3, 2);
  EXPECT_GT(sky.b, 150.0);
}

TEST_F(Render, MarkerAppearsWhereItsPointProjects) {
  // A sphere beside the robot, up at chest height and off to the camera's right.
  const double deg = 3.14159265358979323846 / 180.0;
  const double az = camera_.azimuth_deg * deg;
  const std::array<double, 3> right{std::sin(az), -std::cos(az), 0.0};
  const std::array<double, 3> point{camera_.lookat[0] + 0.55 * right[0], camera_.lookat[1] + 0.55 * right[1], 1.1};
  const auto expected = project(camera_, point, model_->vis.global.fovy);
  ASSERT_GT(expected[0], kW / 2.0);  // right half
  ASSERT_LT(expected[1], kH / 2.0);  // upper half

  renderer_->scene().flags[mjRND_SHADOW] = 0;  // the sphere's shadow would change the floor too
  std::vector<std::uint8_t> plain, marked;
  renderer_->render(data_.get(), camera_, plain);
  renderer_->render(data_.get(), camera_, {sim::Marker{point, 0.06, {1.0f, 0.0f, 1.0f, 1.0f}}}, marked);
  double sx = 0, sy = 0;
  int changed = 0, changed_far = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * kW + static_cast<std::size_t>(x)) * 3;
      const int d = std::abs(plain[i] - marked[i]) + std::abs(plain[i + 1] - marked[i + 1]) +
                    std::abs(plain[i + 2] - marked[i + 2]);
      if (d < 60) continue;
      if (std::hypot(x - expected[0], y - expected[1]) > 25) {
        ++changed_far;
        continue;
      }
      ++changed;
      sx += x;
      sy += y;
    }
  ASSERT_GT(changed, 50) << "expected near (" << expected[0] << ", " << expected[1] << ")";
  EXPECT_NEAR(sx / changed, expected[0], 3.0);
  EXPECT_NEAR(sy / changed, expected[1], 3.0);
  EXPECT_EQ(changed_far, 0);
}

TEST_F(Render, GhostIsDrawnTranslucentWhereItsPoseIs) {
  // The same robot 0.6 m to the camera's right as a ghost: pixels change there (tinted blue, the
  // floor seen through it), not over the robot on the left; an opaque ghost changes them more.
  const double deg = 3.14159265358979323846 / 180.0;
  const double az = camera_.azimuth_deg * deg;
  sim::DataPtr ghost_data = sim::make_data(model_.get(), "default");
  ghost_data->qpos[0] += 0.6 * std::sin(az);
  ghost_data->qpos[1] -= 0.6 * std::cos(az);
  mj_kinematics(model_.get(), ghost_data.get());
  const int root = model_->body_rootid[mj_name2id(model_.get(), mjOBJ_BODY, "pelvis")];
  const auto ghost_x =
      project(camera_, {ghost_data->qpos[0], ghost_data->qpos[1], ghost_data->qpos[2]}, model_->vis.global.fovy)[0];
  ASSERT_GT(ghost_x, kW / 2.0 + 30);

  renderer_->scene().flags[mjRND_SHADOW] = 0;
  std::vector<std::uint8_t> plain, ghosted, opaque;
  renderer_->render(data_.get(), camera_, plain);
  renderer_->render(data_.get(), camera_, {}, sim::Ghost{ghost_data.get(), root}, ghosted);
  renderer_->render(data_.get(), camera_, {}, sim::Ghost{ghost_data.get(), root, {0.30f, 0.62f, 1.00f, 1.0f}}, opaque);
  int changed = 0, changed_left = 0;
  double sx = 0, shift = 0, shift_opaque = 0, blue = 0, red = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * kW + static_cast<std::size_t>(x)) * 3;
      int d = 0, d_opaque = 0;
      for (std::size_t c = 0; c < 3; ++c) {
        d += std::abs(plain[i + c] - ghosted[i + c]);
        d_opaque += std::abs(plain[i + c] - opaque[i + c]);
      }
      if (d < 30) continue;
      if (x < kW / 2 - 30) ++changed_left;
      ++changed;
      sx += x;
      shift += d;
      shift_opaque += d_opaque;
      blue += ghosted[i + 2];
      red += ghosted[i];
    }
  std::printf("ghost: %d pixels changed, centre x %.0f (expected about %.0f), mean change %.0f (opaque %.0f)\n",
              changed, changed ? sx / changed : 0.0, ghost_x, changed ? shift / changed : 0.0,
              changed ? shift_opaque / changed : 0.0);
  ASSERT_GT(changed, 500);
  EXPECT_NEAR(sx / changed, ghost_x, 20.0);
  EXPECT_EQ(changed_left, 0);
  EXPECT_GT(blue, red);                  // the tint
  EXPECT_GT(shift_opaque, 1.3 * shift);  // translucent: less change than an opaque ghost

  sim::Ghost bad{ghost_data.get(), model_->nbody};
  EXPECT_THROW(renderer_->render(data_.get(), camera_, {}, bad, ghosted), std::invalid_argument);
}

TEST(RenderSize, BeyondTheModelsOffscreenBufferIsRefused) {
  const auto model = sim::load_model(g1::asset_path("g1_flat.xml"));
  ASSERT_EQ(model->vis.global.offwidth, 1280);
  ASSERT_EQ(model->vis.global.offheight, 720);
  try {
    sim::OffscreenRenderer r(model.get(), 1920, 1080);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1280x720"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sim::OffscreenRenderer(model.get(), 0, 10), std::invalid_argument);
  EXPECT_THROW(sim::OffscreenRenderer(nullptr), std::invalid_argument);
}

// Child half of the next case: only runs when asked to by the parent.
TEST(RenderNoEgl, Child) {
  if (std::getenv("SCENEBOT_RENDER_TEST_CHILD") == nullptr)
    GTEST_SKIP() << "runs as the child of RenderNoEgl.ThrowsAClearMessage";
  const auto model = sim::load_model(g1::asset_path("g1_flat.xml"));
  try {
    sim::OffscreenRenderer r(model.get(), kW, kH);
    std::printf("CHILD: rendering available\n");
  } catch (const std::runtime_error& e) {
    std::printf("CHILD: %s\n", e.what());
  }
}

TEST(RenderNoEgl, ThrowsAClearMessage) {
  // glvnd reads its vendor list when EGL is first used: a child with none has no EGL display.
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  ::setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/scenebot_no_vendor.json", 1);
  ::setenv("SCENEBOT_RENDER_TEST_CHILD", "1", 1);
  std::optional<scenebot::testing::Process> child;
  child.emplace(std::vector<std::string>{self, "--gtest_filter=RenderNoEgl.Child"});
  ::unsetenv("__EGL_VENDOR_LIBRARY_FILENAMES");
  ::unsetenv("SCENEBOT_RENDER_TEST_CHILD");
  const int rc = child->wait(60s);
  EXPECT_EQ(rc, 0) << child->output();
  EXPECT_NE(child->output().find("CHILD: offscreen rendering unavailable: "), std::string::npos) << child->output();
}
