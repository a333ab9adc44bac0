// Pictures: PNG files (bytes on disk and decoded pixels), the bitmap font, the colormap, and the
// plots' contents where a person would look (a plateau's colour is its height, contacts sit in
// their row, curves and legends are drawn).
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "scenebot/core/image.hpp"

namespace fs = std::filesystem;
using scenebot::core::HAlign;
using scenebot::core::Image;
using scenebot::core::MapMarker;
using scenebot::core::PlotFrame;
using scenebot::core::Rgb;
using scenebot::core::Series;
using scenebot::core::VAlign;
namespace core = scenebot::core;

namespace {

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("scenebot_image_test_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}

int distance(Rgb a, Rgb b) { return std::abs(a.r - b.r) + std::abs(a.g - b.g) + std::abs(a.b - b.b); }

// The colormap parameter whose colour is nearest to c.
double invert_viridis(Rgb c) {
  double best_t = 0;
  int best = std::numeric_limits<int>::max();
  for (int k = 0; k <= 1000; ++k) {
    const double t = k / 1000.0;
    const int d = distance(core::viridis(t), c);
    if (d < best) {
      best = d;
      best_t = t;
    }
  }
  return best_t;
}

}  // namespace

TEST(Png, WritesSignatureHeaderAndPixelsThatDecodeBack) {
  TempDir dir;
  Image img(37, 23);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      img.set(x, y, static_cast<std::uint8_t>(7 * x), static_cast<std::uint8_t>(11 * y),
              static_cast<std::uint8_t>(x ^ y));
  const fs::path file = dir.path() / "pattern.png";
  core::write_png(img, file.string());

  const auto bytes = read_bytes(file);
  ASSERT_GE(bytes.size(), 33u);
  const std::array<std::uint8_t, 8> signature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  EXPECT_TRUE(std::equal(signature.begin(), signature.end(), bytes.begin()));
  EXPECT_EQ(be32(bytes, 8), 13u);  // IHDR length
  EXPECT_EQ(std::string(bytes.begin() + 12, bytes.begin() + 16), "IHDR");
  EXPECT_EQ(be32(bytes, 16), 37u);
  EXPECT_EQ(be32(bytes, 20), 23u);
  EXPECT_EQ(bytes[24], 8);  // bit depth
  EXPECT_EQ(bytes[25], 2);  // colour type: RGB

  const Image back = core::read_png(file.string());  // libpng's decoder
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 23);
  EXPECT_EQ(back.rgb, img.rgb);
  // Nothing but the picture is left in the folder (the temporary was renamed).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(Png, OverwritesAnExistingFile) {
  TempDir dir;
  const fs::path file = dir.path() / "a.png";
  core::write_png(Image(4, 4, Rgb{255, 0, 0}), file.string());
  core::write_png(Image(2, 3, Rgb{0, 0, 255}), file.string());
  const Image back = core::read_png(file.string());
  EXPECT_EQ(back.width, 2);
  EXPECT_EQ(back.get(1, 2), (Rgb{0, 0, 255}));
}

TEST(Png, MissingDirectoryThrowsNamingThePathAndLeavesNoFile) {
  TempDir dir;
  const fs::path file = dir.path() / "no_such_dir" / "x.png";
  try {
    core::write_png(Image(8, 8), file.string());
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(dir.path() / "no_such_dir"));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(Png, FailedRenameLeavesNoTemporary) {
  TempDir dir;
  const fs::path target = dir.path() / "taken";
  fs::create_directories(target / "child");  // a non-empty directory cannot be replaced by a file
  EXPECT_THROW(core::write_png(Image(8, 8), target.string()), std::runtime_error);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(Png, EmptyImageAndBadFilesThrow) {
  TempDir dir;
  EXPECT_THROW(core::write_png(Image(), (dir.path() / "e.png").string()), std::runtime_error);
  const fs::path junk = dir.path() / "junk.png";
  std::ofstream(junk) << "not a png";
  EXPECT_THROW(core::read_png(junk.string()), std::runtime_error);
  EXPECT_THROW(core::read_png((dir.path() / "absent.png").string()), std::runtime_error);
  EXPECT_THROW(Image::from_rgb(2, 2, std::vector<std::uint8_t>(5)), std::invalid_argument);
  EXPECT_EQ(Image::from_rgb(2, 1, {1, 2, 3, 4, 5, 6}).get(1, 0), (Rgb{4, 5, 6}));
}

TEST(Draw, PrimitivesClipAtTheEdges) {
  Image img(10, 10, core::colors::kWhite);
  img.fill_rect(-5, -5, 8, 8, core::colors::kBlack);  // partly outside
  EXPECT_EQ(img.get(2, 2), core::colors::kBlack);
  EXPECT_EQ(img.get(3, 3), core::colors::kWhite);
  img.draw_line(-20, 9, 30, 9, Rgb{1, 2, 3});
  EXPECT_EQ(img.get(0, 9), (Rgb{1, 2, 3}));
  EXPECT_EQ(img.get(9, 9), (Rgb{1, 2, 3}));
  img.draw_line(0, 0, 9, 9, Rgb{9, 9, 9});
  for (int i = 0; i < 10; ++i) EXPECT_EQ(img.get(i, i), (Rgb{9, 9, 9}));
  EXPECT_THROW(img.get(10, 0), std::out_of_range);
}

TEST(Text, DrawsInkOnlyInsideItsBox) {
  for (const std::string text : {"Ab3", "x [m]", "gjpqy,;", "~{}|"}) {
    Image img(120, 40, core::colors::kWhite);
    const int x = 10, y = 6, scale = 2;
    core::draw_text(img, x, y, text, core::colors::kBlack, scale);
    const int w = core::text_width(text, scale), h = core::text_height(scale);
    EXPECT_EQ(w, (6 * static_cast<int>(text.size()) - 1) * scale);
    int inside = 0, outside = 0;
    for (int yy = 0; yy < img.height; ++yy)
      for (int xx = 0; xx < img.width; ++xx) {
        const bool ink = img.get(xx, yy) != core::colors::kWhite;
        const bool in_box = xx >= x && xx < x + w && yy >= y && yy < y + h;
        (in_box ? inside : outside) += ink ? 1 : 0;
      }
    EXPECT_GT(inside, 20 * scale * scale) << text;
    EXPECT_EQ(outside, 0) << text;
  }
}

TEST(Text, AlignsAndTurns) {
  Image img(100, 100, core::colors::kWhite);
  core::draw_text(img, 50, 50, "HI", core::colors::kBlack, 1, HAlign::kRight, VAlign::kBottom);
  // "HI" is 11x9 ending at (50, 50): its H's left column is ink, nothing right of x = 50.
  EXPECT_EQ(img.get(39, 41), core::colors::kBlack);
  for (int y = 0; y < 100; ++y)
    for (int x = 50; x < 100; ++x) ASSERT_EQ(img.get(x, y), core::colors::kWhite);

  Image v(40, 80, core::colors::kWhite);
  core::draw_text_vertical(v, 20, 40, "y [m]", core::colors::kBlack, 2);
  int top = 80, bottom = -1, left = 40, right = -1;
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x)
      if (v.get(x, y) != core::colors::kWhite) {
        top = std::min(top, y);
        bottom = std::max(bottom, y);
        left = std::min(left, x);
        right = std::max(right, x);
      }
  EXPECT_GT(bottom - top, right - left);  // taller than wide
  EXPECT_LE(bottom - top + 1, core::text_width("y [m]", 2));
}

TEST(Colormap, RunsDarkToBrightAndStaysInRange) {
  auto luminance = [](Rgb c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; };
  EXPECT_EQ(core::viridis(0.0), (Rgb{68, 1, 84}));
  EXPECT_EQ(core::viridis(1.0), (Rgb{253, 231, 37}));
  EXPECT_EQ(core::viridis(-3.0), core::viridis(0.0));
  EXPECT_EQ(core::viridis(7.0), core::viridis(1.0));
  EXPECT_EQ(core::viridis(std::nan("")), core::colors::kGrey);
  for (int k = 1; k <= 100; ++k)
    EXPECT_GT(luminance(core::viridis(k / 100.0)), luminance(core::viridis((k - 1) / 100.0)));
  EXPECT_NE(core::palette(0), core::palette(1));
  EXPECT_EQ(core::palette(10), core::palette(0));
}

TEST(Heightmap, PlateauColourMapsBackToItsHeight) {
  // 60 x 40 cells of 5 cm from (-1, -0.5): floor at 0, a 0.2 m plateau on the left, 0.5 m on the right.
  const int nx = 60, ny = 40;
  const double res = 0.05, ox = -1.0, oy = -0.5;
  std::vector<float> h(static_cast<std::size_t>(nx * ny), 0.0f);
  auto cell_x = [&](int i) { return ox + (i + 0.5) * res; };
  auto cell_y = [&](int j) { return oy + (j + 0.5) * res; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = cell_x(i), y = cell_y(j);
      if (x > -0.8 && x < -0.2 && y > -0.3 && y < 0.9) h[static_cast<std::size_t>(j * nx + i)] = 0.2f;
      if (x > 0.6 && x < 1.8 && y > 0.5 && y < 1.3) h[static_cast<std::size_t>(j * nx + i)] = 0.5f;
    }
  PlotFrame f;
  const std::vector<MapMarker> markers{{0.2, 0.0, Rgb{255, 0, 0}, 5, "contact"}};
  const Image img = core::plot_heightmap(h, nx, ny, res, ox, oy, "two plateaus", markers, &f);
  EXPECT_NEAR(f.xlo, ox, 1e-12);
  EXPECT_NEAR(f.xhi, ox + nx * res, 1e-12);
  EXPECT_NEAR(f.yhi, oy + ny * res, 1e-12);
  EXPECT_NEAR(static_cast<double>(f.w) / f.h, 1.5, 0.02);  // square cells

  struct Probe {
    double x, y, height;
  };
  for (const Probe p : {Probe{-0.5, 0.3, 0.2}, Probe{1.2, 0.9, 0.5}, Probe{0.2, -0.3, 0.0}}) {
    const Rgb c = img.get(f.px(p.x), f.py(p.y));
    EXPECT_NEAR(invert_viridis(c) * 0.5, p.height, 0.01) << p.x << ", " << p.y;  // range 0 .. 0.5 m
  }
  // +y is up: the 0.5 m plateau (high y) lies in the upper part of the map.
  EXPECT_LT(f.py(0.9), f.py(-0.3));
  // The marker covers its point, and the picture has a title, ticks and a colour bar (ink beyond the map).
  EXPECT_EQ(img.get(f.px(0.2), f.py(0.0)), (Rgb{255, 0, 0}));
  int ink_right = 0;
  for (int y = f.y0; y < f.y0 + f.h; ++y)
    for (int x = f.x0 + f.w + 2; x < img.width; ++x) ink_right += img.get(x, y) != core::colors::kWhite;
  EXPECT_GT(ink_right, 1000);
  EXPECT_THROW(core::plot_heightmap(h, nx + 1, ny, res, ox, oy, "bad"), std::invalid_argument);
}

TEST(Timeline, ContactsSitInTheirRowAtTheirTime) {
  const int frames = 500;  // 10 s at 50 fps
  std::vector<std::vector<std::uint8_t>> rows(3, std::vector<std::uint8_t>(frames, 0));
  for (int f = 100; f < 200; ++f) rows[0][static_cast<std::size_t>(f)] = 1;  // terrain, 2..4 s
  for (int f = 300; f < 450; ++f) rows[2][static_cast<std::size_t>(f)] = 2;  // object, 6..9 s
  rows[1][250] = 1;                                                          // one frame: still drawn
  const Image img = core::plot_timeline({"left_foot", "right_foot", "left_wrist"}, rows, 50.0, "timeline");

  // Find each row's band by colour: count terrain / object pixels per image row.
  auto count_in_row = [&](int y, Rgb c) {
    int n = 0;
    for (int x = 0; x < img.width; ++x) n += img.get(x, y) == c;
    return n;
  };
  int terrain_rows_max = 0, object_rows_max = 0, first_terrain_y = -1, first_object_y = -1;
  for (int y = 0; y < img.height; ++y) {
    const int t = count_in_row(y, core::colors::kTerrain), o = count_in_row(y, core::colors::kObject);
    if (t > 100 && first_terrain_y < 0) first_terrain_y = y;
    if (o > 100 && first_object_y < 0) first_object_y = y;
    terrain_rows_max = std::max(terrain_rows_max, t);
    object_rows_max = std::max(object_rows_max, o);
  }
  ASSERT_GE(first_terrain_y, 0);
  ASSERT_GE(first_object_y, 0);
  EXPECT_LT(first_terrain_y, first_object_y);  // row 0 above row 2
  // 3 s of object against 2 s of terrain: 1.5 times as long.
  EXPECT_NEAR(static_cast<double>(object_rows_max) / terrain_rows_max, 1.5, 0.05);
  EXPECT_THROW(core::plot_timeline({"a"}, rows, 50.0, "bad"), std::invalid_argument);
  EXPECT_THROW(core::plot_timeline({"a", "b", "c"}, rows, 0.0, "bad"), std::invalid_argument);
}

TEST(Curves, DrawsEachSeriesInItsColour) {
  std::vector<double> x;
  std::vector<Series> s{{"loss", {}}, {"reward", {}}};
  for (int k = 0; k < 100; ++k) {
    x.push_back(k * 1000.0);
    s[0].y.push_back(std::exp(-k / 20.0));
    s[1].y.push_back(k == 50 ? std::nan("") : k / 100.0);
  }
  const Image img = core::plot_curves(x, s, "training", "step", "value");
  int c0 = 0, c1 = 0;
  for (int y = 0; y < img.height; ++y)
    for (int xx = 0; xx < img.width; ++xx) {
      c0 += img.get(xx, y) == core::palette(0);
      c1 += img.get(xx, y) == core::palette(1);
    }
  EXPECT_GT(c0, 500);
  EXPECT_GT(c1, 500);
  s[1].y.pop_back();
  EXPECT_THROW(core::plot_curves(x, s, "bad"), std::invalid_argument);
  EXPECT_NO_THROW(core::plot_curves({}, {}, "empty"));
  EXPECT_NO_THROW(core::plot_curves({1.0}, {{"one", {2.0}}}, "one point"));
}
