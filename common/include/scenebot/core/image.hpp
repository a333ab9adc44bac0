#pragma once
// Pictures for people: an RGB image with a few drawing primitives, a built-in 5x7 bitmap font (no
// system fonts), a viridis-like colormap, PNG files (libpng), and the three plots the scene
// reconstruction and evaluation stages write: a top-down elevation map, a contact timeline, and
// training/evaluation curves. No MuJoCo here (renders come from scenebot/sim/render.hpp and can be
// wrapped in an Image).
//
// Coordinates: pixel (0, 0) is the top-left corner, x to the right, y down; `rgb` holds the rows
// top row first, 3 bytes a pixel. Drawing outside the image is clipped silently.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace scenebot::core {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

namespace colors {
inline constexpr Rgb kWhite{255, 255, 255};
inline constexpr Rgb kBlack{0, 0, 0};
inline constexpr Rgb kGrey{128, 128, 128};
inline constexpr Rgb kLightGrey{225, 225, 225};
inline constexpr Rgb kTerrain{214, 130, 40};  ///< contact with reconstructed terrain
inline constexpr Rgb kObject{40, 110, 210};   ///< contact with the object
}  // namespace colors

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;

  Image() = default;
  /// Throws std::invalid_argument for a negative size.
  Image(int w, int h, Rgb background = colors::kWhite);
  /// Wraps `pixels` (w*h*3 bytes, top row first, e.g. an OffscreenRenderer picture); throws
  /// std::invalid_argument when the size does not match.
  static Image from_rgb(int w, int h, std::vector<std::uint8_t> pixels);

  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b);
  void set(int x, int y, Rgb c) { set(x, y, c.r, c.g, c.b); }
  /// The pixel at (x, y); throws std::out_of_range outside the image.
  Rgb get(int x, int y) const;

  void fill(Rgb c) { fill_rect(0, 0, width, height, c); }
  /// Fills the w x h rectangle whose top-left corner is (x, y).
  void fill_rect(int x, int y, int w, int h, Rgb c);
  /// One-pixel outline of the same rectangle.
  void draw_rect(int x, int y, int w, int h, Rgb c);
  /// Bresenham line from (x0, y0) to (x1, y1), both ends included; `thickness` pixels wide.
  void draw_line(int x0, int y0, int x1, int y1, Rgb c, int thickness = 1);
  void fill_circle(int cx, int cy, int radius, Rgb c);
  /// Copies `src` with its top-left corner at (x, y).
  void blit(const Image& src, int x, int y);
};

/// Writes an 8-bit RGB PNG atomically (a temporary file in the same directory, then rename), so a
/// reader never sees half a file. Throws std::runtime_error naming `path` (a missing directory, a
/// full disk, an empty image), and leaves no file behind.
void write_png(const Image& image, const std::string& path);
/// Reads a PNG of any colour type into RGB (alpha dropped, against black); throws
/// std::runtime_error naming `path`.
Image read_png(const std::string& path);

// --- text: the built-in 5x7 font, ASCII 32..126 (other bytes draw as '?') ----------------------
// Capitals and digits are 5x7; g j p q y , ; reach two rows lower, so a line is 9 rows tall.
inline constexpr int kGlyphWidth = 5, kGlyphHeight = 9, kGlyphAdvance = 6;

enum class HAlign { kLeft, kCenter, kRight };
enum class VAlign { kTop, kMiddle, kBottom };

/// Width and height in pixels of `text` (one line) at `scale` (each font pixel is scale x scale).
int text_width(std::string_view text, int scale = 1);
inline int text_height(int scale = 1) { return kGlyphHeight * scale; }
/// Draws `text` anchored at (x, y): by default (x, y) is its top-left corner.
void draw_text(Image& image, int x, int y, std::string_view text, Rgb color, int scale = 1,
               HAlign halign = HAlign::kLeft, VAlign valign = VAlign::kTop);
/// Draws `text` turned 90 degrees counter-clockwise (reads bottom to top, for y-axis labels),
/// centred on (cx, cy).
void draw_text_vertical(Image& image, int cx, int cy, std::string_view text, Rgb color, int scale = 1);

// --- colour -------------------------------------------------------------------------------------
/// A viridis-like colormap: dark purple at t = 0 through teal to yellow at t = 1 (t is clamped; NaN
/// gives grey). Interpolated from nine samples of matplotlib's viridis.
Rgb viridis(double t);
/// A distinct colour for series i (the ten "tab10" colours, repeating).
Rgb palette(int i);

// --- plots ----------------------------------------------------------------------------------------
/// Where a plot's data area lies in its picture, for annotations drawn afterwards: the w x h
/// pixels from (x0, y0) show data [xlo, xhi] x [ylo, yhi], y up.
struct PlotFrame {
  int x0 = 0, y0 = 0, w = 1, h = 1;
  double xlo = 0, xhi = 1, ylo = 0, yhi = 1;
  /// Pixel column / row of a data coordinate (clamped to the data area).
  int px(double x) const;
  int py(double y) const;
};

/// A point drawn over a map, in world metres (e.g. a contact position).
struct MapMarker {
  double x_m = 0, y_m = 0;
  Rgb color{230, 30, 30};
  int radius_px = 4;
  std::string label;  ///< markers with a label get a legend entry (one per distinct label)
};

/// Top-down elevation map: cell (i, j) is heights_m[j * nx + i] and covers world
/// [origin_x + i*res, origin_x + (i+1)*res) x [origin_y + j*res, ...) (scenebot::scene::ElevationMap's
/// layout). Drawn with +x to the right and +y up, coloured by height with a colour bar in metres,
/// metre ticks on both axes, and `markers` on top. NaN cells (unknown) are grey. Throws
/// std::invalid_argument when heights_m.size() != nx * ny or the grid is empty.
/// `frame`, when given, receives the map's place in world metres.
Image plot_heightmap(const std::vector<float>& heights_m, int nx, int ny, double resolution_m, double origin_x,
                     double origin_y, const std::string& title, const std::vector<MapMarker>& markers = {},
                     PlotFrame* frame = nullptr);

/// Contact timeline: one row per label (e.g. per key link), rows[r][f] for frame f: 0 no contact,
/// 1 terrain, 2 object (other values draw grey). Time in seconds on the x axis (frame f starts at
/// f / fps), a legend for "terrain" and "object". A frame too short for a pixel still shows: a
/// pixel column takes the strongest value of its frames (object, other, terrain, none). Throws
/// std::invalid_argument when the label and row counts differ, rows have different lengths, or
/// fps <= 0.
Image plot_timeline(const std::vector<std::string>& row_labels, const std::vector<std::vector<std::uint8_t>>& rows,
                    double fps, const std::string& title);

/// One named curve; y[k] belongs to x[k]. A NaN leaves a gap.
struct Series {
  std::string name;
  std::vector<double> y;
};
/// Curves against shared x values (e.g. training step), with ticks on both axes and a legend.
/// Throws std::invalid_argument when a series' length differs from x's.
Image plot_curves(const std::vector<double>& x, const std::vector<Series>& series, const std::string& title,
                  const std::string& x_label = "", const std::string& y_label = "");

}  // namespace scenebot::core
