#include "scenebot/core/image.hpp"

#include <png.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <unistd.h>

namespace scenebot::core {
namespace {

// --- the font: ASCII 32..126, 7 rows of 5 bits each (bit 4 = leftmost column) --------------------
// The classic 5x7 dot-matrix shapes (as on HD44780 character LCDs).
constexpr std::array<std::array<std::uint8_t, 7>, 95> kFont{{
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // ' '
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04},  // !
    {0x0A, 0x0A, 0x0A, 0x00, 0x00, 0x00, 0x00},  // "
    {0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A},  // #
    {0x04, 0x0F, 0x14, 0x0E, 0x05, 0x1E, 0x04},  // $
    {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03},  // %
    {0x0C, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0D},  // &
    {0x0C, 0x04, 0x08, 0x00, 0x00, 0x00, 0x00},  // '
    {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02},  // (
    {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08},  // )
    {0x00, 0x04, 0x15, 0x0E, 0x15, 0x04, 0x00},  // *
    {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00},  // +
    {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08},  // ,
    {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00},  // -
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C},  // .
    {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00},  // /
    {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E},  // 0
    {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},  // 1
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F},  // 2
    {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},  // 3
    {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02},  // 4
    {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},  // 5
    {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E},  // 6
    {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},  // 7
    {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E},  // 8
    {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C},  // 9
    {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00},  // :
    {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x04, 0x08},  // ;
    {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02},  // <
    {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00},  // =
    {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08},  // >
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04},  // ?
    {0x0E, 0x11, 0x01, 0x0D, 0x15, 0x15, 0x0E},  // @
    {0x0E, 0x11, 0x11, 0x11, 0x1F, 0x11, 0x11},  // A
    {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},  // B
    {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E},  // C
    {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C},  // D
    {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F},  // E
    {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},  // F
    {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F},  // G
    {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},  // H
    {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},  // I
    {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},  // J
    {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11},  // K
    {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},  // L
    {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11},  // M
    {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},  // N
    {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E},  // O
    {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},  // P
    {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D},  // Q
    {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},  // R
    {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E},  // S
    {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // T
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E},  // U
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},  // V
    {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A},  // W
    {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},  // X
    {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04},  // Y
    {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F},  // Z
    {0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E},  // [
    {0x00, 0x10, 0x08, 0x04, 0x02, 0x01, 0x00},  // backslash
    {0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E},  // ]
    {0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00},  // ^
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F},  // _
    {0x08, 0x04, 0x02, 0x00, 0x00, 0x00, 0x00},  // `
    {0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F},  // a
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E},  // b
    {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E},  // c
    {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F},  // d
    {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E},  // e
    {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08},  // f
    {0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // g
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11},  // h
    {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E},  // i
    {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0C},  // j
    {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12},  // k
    {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},  // l
    {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11},  // m
    {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11},  // n
    {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E},  // o
    {0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10},  // p
    {0x00, 0x00, 0x0D, 0x13, 0x0F, 0x01, 0x01},  // q
    {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10},  // r
    {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E},  // s
    {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06},  // t
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D},  // u
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04},  // v
    {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A},  // w
    {0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11},  // x
    {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // y
    {0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F},  // z
    {0x02, 0x04, 0x04, 0x08, 0x04, 0x04, 0x02},  // {
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // |
    {0x08, 0x04, 0x04, 0x02, 0x04, 0x04, 0x08},  // }
    {0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00},  // ~
}};

// Lower-case letters with descenders (and , ;) drawn two rows lower, into rows 7 and 8 of the
// 9-row cell: {character, 9 rows}.
struct Descender {
  char c;
  std::array<std::uint8_t, 9> rows;
};
constexpr std::array<Descender, 7> kDescenders{{
    {'g', {0x00, 0x00, 0x0F, 0x11, 0x11, 0x11, 0x0F, 0x01, 0x0E}},
    {'j', {0x02, 0x00, 0x06, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'p', {0x00, 0x00, 0x1E, 0x11, 0x11, 0x11, 0x1E, 0x10, 0x10}},
    {'q', {0x00, 0x00, 0x0F, 0x11, 0x11, 0x11, 0x0F, 0x01, 0x01}},
    {'y', {0x00, 0x00, 0x11, 0x11, 0x11, 0x11, 0x0F, 0x01, 0x0E}},
    {',', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C, 0x04, 0x08}},
    {';', {0x00, 0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x04, 0x08}},
}};

std::array<std::uint8_t, 9> glyph(char c) {
  for (const auto& d : kDescenders)
    if (d.c == c) return d.rows;
  auto u = static_cast<unsigned char>(c);
  if (u < 32 || u > 126) u = '?';
  std::array<std::uint8_t, 9> rows{};
  std::copy(kFont[u - 32].begin(), kFont[u - 32].end(), rows.begin());
  return rows;
}

// Nine samples of matplotlib's viridis at t = 0, 1/8, ..., 1.
constexpr std::array<Rgb, 9> kViridis{{{68, 1, 84},
                                       {72, 40, 120},
                                       {59, 82, 139},
                                       {44, 114, 142},
                                       {33, 145, 140},
                                       {40, 174, 128},
                                       {94, 201, 98},
                                       {173, 220, 48},
                                       {253, 231, 37}}};

constexpr std::array<Rgb, 10> kTab10{{{31, 119, 180},
                                      {255, 127, 14},
                                      {44, 160, 44},
                                      {214, 39, 40},
                                      {148, 103, 189},
                                      {140, 86, 75},
                                      {227, 119, 194},
                                      {127, 127, 127},
                                      {188, 189, 34},
                                      {23, 190, 207}}};

// --- axes ---------------------------------------------------------------------------------------
constexpr int kTitleScale = 2;
constexpr int kLabelScale = 2;
constexpr int kTickScale = 2;
constexpr Rgb kInk{30, 30, 30};
constexpr Rgb kGrid{232, 232, 232};

struct Ticks {
  std::vector<double> values;
  double step = 1;
  double unit = 1;          ///< labels show value / unit ...
  const char* suffix = "";  ///< ... followed by this (k, M for big numbers)
  int decimals = 0;
};

// Round steps (1, 2, 5 x 10^k) giving about `target` ticks in [lo, hi]; one label format for all.
Ticks nice_ticks(double lo, double hi, int target) {
  Ticks t;
  const double range = hi - lo;
  if (!(range > 0) || !std::isfinite(range)) {
    t.values.push_back(lo);
    t.decimals = 2;
    return t;
  }
  const double raw = range / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  t.step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
  const double first = std::ceil(lo / t.step - 1e-9);
  double biggest = 0;
  for (double k = first; k * t.step <= hi + 1e-9 * t.step; k += 1.0) {
    double v = k * t.step;
    if (std::fabs(v) < 1e-12 * t.step) v = 0.0;  // no "-0"
    t.values.push_back(v);
    biggest = std::max(biggest, std::fabs(v));
  }
  if (biggest >= 1e6 && t.step >= 1e5) {
    t.unit = 1e6;
    t.suffix = "M";
  } else if (biggest >= 1e4 && t.step >= 1e2) {
    t.unit = 1e3;
    t.suffix = "k";
  }
  const double s = t.step / t.unit;
  t.decimals = s >= 1.0 ? 0 : std::min(6, static_cast<int>(std::ceil(-std::log10(s) - 1e-9)));
  return t;
}

std::string format_tick(double v, const Ticks& t) {
  char buf[64];
  if (v == 0.0 && t.suffix[0] != '\0') return "0";
  std::snprintf(buf, sizeof buf, "%.*f%s", t.decimals, v / t.unit, t.suffix);
  return buf;
}

void draw_title(Image& img, const std::string& title) {
  int scale = kTitleScale;
  while (scale > 1 && text_width(title, scale) > img.width - 16) --scale;
  // Bold: the text twice, one pixel apart.
  for (int dx = 0; dx < 2; ++dx)
    draw_text(img, img.width / 2 + dx, 10, title, kInk, scale, HAlign::kCenter, VAlign::kTop);
}

// Ticks and labels below and left of `f`, optional grid lines inside; a frame around it.
void draw_axes(Image& img, const PlotFrame& f, const Ticks& xt, const Ticks& yt, bool grid, const std::string& x_label,
               const std::string& y_label) {
  if (grid) {
    for (double v : xt.values) img.fill_rect(f.px(v), f.y0, 1, f.h, kGrid);
    for (double v : yt.values) img.fill_rect(f.x0, f.py(v), f.w, 1, kGrid);
  }
  img.draw_rect(f.x0 - 1, f.y0 - 1, f.w + 2, f.h + 2, kInk);
  int widest = 0;
  for (double v : xt.values) {
    const int x = f.px(v);
    img.fill_rect(x, f.y0 + f.h, 1, 5, kInk);
    draw_text(img, x, f.y0 + f.h + 8, format_tick(v, xt), kInk, kTickScale, HAlign::kCenter);
  }
  for (double v : yt.values) {
    const int y = f.py(v);
    img.fill_rect(f.x0 - 6, y, 5, 1, kInk);
    const std::string s = format_tick(v, yt);
    widest = std::max(widest, text_width(s, kTickScale));
    draw_text(img, f.x0 - 10, y, s, kInk, kTickScale, HAlign::kRight, VAlign::kMiddle);
  }
  if (!x_label.empty())
    draw_text(img, f.x0 + f.w / 2, f.y0 + f.h + 8 + text_height(kTickScale) + 10, x_label, kInk, kLabelScale,
              HAlign::kCenter);
  if (!y_label.empty())
    draw_text_vertical(img, f.x0 - 10 - widest - 8 - text_height(kLabelScale) / 2, f.y0 + f.h / 2, y_label, kInk,
                       kLabelScale);
}

int y_tick_width(const Ticks& t) {
  int w = 0;
  for (double v : t.values) w = std::max(w, text_width(format_tick(v, t), kTickScale));
  return w;
}

void draw_swatch_legend(Image& img, int x, int y, const std::vector<std::pair<std::string, Rgb>>& items, bool circles) {
  const int s = text_height(kLabelScale);
  for (const auto& [name, color] : items) {
    if (circles) {
      img.fill_circle(x + s / 2, y + s / 2, s / 2, kInk);
      img.fill_circle(x + s / 2, y + s / 2, s / 2 - 1, color);
    } else {
      img.fill_rect(x, y, s, s, color);
      img.draw_rect(x, y, s, s, kInk);
    }
    draw_text(img, x + s + 8, y, name, kInk, kLabelScale);
    x += s + 8 + text_width(name, kLabelScale) + 24;
  }
}

int swatch_legend_width(const std::vector<std::pair<std::string, Rgb>>& items) {
  int w = 0;
  const int s = text_height(kLabelScale);
  for (const auto& [name, color] : items) w += s + 8 + text_width(name, kLabelScale) + 24;
  return items.empty() ? 0 : w - 24;
}

}  // namespace

// --- PlotFrame ----------------------------------------------------------------------------------
int PlotFrame::px(double x) const {
  const double u = (x - xlo) / (xhi - xlo);
  return x0 + std::clamp(static_cast<int>(std::floor(u * w)), 0, w - 1);
}

int PlotFrame::py(double y) const {
  const double v = (y - ylo) / (yhi - ylo);
  return y0 + h - 1 - std::clamp(static_cast<int>(std::floor(v * h)), 0, h - 1);
}

// --- Image --------------------------------------------------------------------------------------
Image::Image(int w, int h, Rgb background) : width(w), height(h) {
  if (w < 0 || h < 0) throw std::invalid_argument("Image: negative size");
  rgb.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  fill(background);
}

Image Image::from_rgb(int w, int h, std::vector<std::uint8_t> pixels) {
  if (w < 0 || h < 0 || pixels.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3)
    throw std::invalid_argument("Image::from_rgb: " + std::to_string(pixels.size()) + " bytes are not " +
                                std::to_string(w) + "x" + std::to_string(h) + " RGB pixels");
  Image img;
  img.width = w;
  img.height = h;
  img.rgb = std::move(pixels);
  return img;
}

void Image::set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (!inside(x, y)) return;
  std::uint8_t* p =
      rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  p[0] = r;
  p[1] = g;
  p[2] = b;
}

Rgb Image::get(int x, int y) const {
  if (!inside(x, y))
    throw std::out_of_range("Image::get(" + std::to_string(x) + ", " + std::to_string(y) + ") outside " +
                            std::to_string(width) + "x" + std::to_string(height));
  const std::uint8_t* p =
      rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  return {p[0], p[1], p[2]};
}

void Image::fill_rect(int x, int y, int w, int h, Rgb c) {
  const int xa = std::max(0, x), xb = std::min(width, x + w);
  const int ya = std::max(0, y), yb = std::min(height, y + h);
  for (int yy = ya; yy < yb; ++yy)
    for (int xx = xa; xx < xb; ++xx) set(xx, yy, c);
}

void Image::draw_rect(int x, int y, int w, int h, Rgb c) {
  if (w <= 0 || h <= 0) return;
  fill_rect(x, y, w, 1, c);
  fill_rect(x, y + h - 1, w, 1, c);
  fill_rect(x, y, 1, h, c);
  fill_rect(x + w - 1, y, 1, h, c);
}

void Image::draw_line(int x0, int y0, int x1, int y1, Rgb c, int thickness) {
  const int t = std::max(1, thickness);
  const int off = (t - 1) / 2;
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    if (t == 1)
      set(x0, y0, c);
    else
      fill_rect(x0 - off, y0 - off, t, t, c);
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

void Image::fill_circle(int cx, int cy, int radius, Rgb c) {
  if (radius < 0) return;
  for (int y = -radius; y <= radius; ++y)
    for (int x = -radius; x <= radius; ++x)
      if (x * x + y * y <= radius * radius + radius) set(cx + x, cy + y, c);
}

void Image::blit(const Image& src, int x, int y) {
  for (int yy = 0; yy < src.height; ++yy)
    for (int xx = 0; xx < src.width; ++xx) set(x + xx, y + yy, src.get(xx, yy));
}

// --- PNG ----------------------------------------------------------------------------------------
void write_png(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0)
    throw std::runtime_error("write_png: " + path + ": empty image (" + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + ")");
  if (image.rgb.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3)
    throw std::runtime_error("write_png: " + path + ": pixel buffer does not match " + std::to_string(image.width) +
                             "x" + std::to_string(image.height));
  static std::atomic<unsigned> counter{0};
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) {
    std::error_code ec(errno, std::generic_category());
    throw std::runtime_error("write_png: " + path + ": cannot create (" + ec.message() + ")");
  }
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  const bool wrote = png_image_write_to_stdio(&png, f, 0, image.rgb.data(), image.width * 3, nullptr) != 0;
  const std::string png_message = wrote ? "" : png.message;
  png_image_free(&png);
  const bool flushed = std::fflush(f) == 0;
  const int flush_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !flushed || !closed) {
    std::error_code ec(flush_errno, std::generic_category());
    std::remove(tmp.c_str());
    throw std::runtime_error("write_png: " + path + ": " +
                             (wrote ? "write failed (" + ec.message() + ")" : png_message));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error("write_png: " + path + ": rename failed (" + ec.message() + ")");
  }
}

Image read_png(const std::string& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&png, path.c_str()) == 0) {
    const std::string msg = png.message;
    png_image_free(&png);
    throw std::runtime_error("read_png: " + path + ": " + msg);
  }
  png.format = PNG_FORMAT_RGB;
  Image img(static_cast<int>(png.width), static_cast<int>(png.height));
  const png_color black{0, 0, 0};
  if (png_image_finish_read(&png, &black, img.rgb.data(), img.width * 3, nullptr) == 0) {
    const std::string msg = png.message;
    png_image_free(&png);
    throw std::runtime_error("read_png: " + path + ": " + msg);
  }
  png_image_free(&png);
  return img;
}

// --- text ---------------------------------------------------------------------------------------
int text_width(std::string_view text, int scale) {
  if (text.empty()) return 0;
  return (static_cast<int>(text.size()) * kGlyphAdvance - (kGlyphAdvance - kGlyphWidth)) * std::max(1, scale);
}

void draw_text(Image& image, int x, int y, std::string_view text, Rgb color, int scale, HAlign halign, VAlign valign) {
  scale = std::max(1, scale);
  const int w = text_width(text, scale), h = text_height(scale);
  if (halign == HAlign::kCenter) x -= w / 2;
  if (halign == HAlign::kRight) x -= w;
  if (valign == VAlign::kMiddle) y -= h / 2;
  if (valign == VAlign::kBottom) y -= h;
  for (char c : text) {
    const auto g = glyph(c);
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (g[static_cast<std::size_t>(row)] & (0x10 >> col))
          image.fill_rect(x + col * scale, y + row * scale, scale, scale, color);
    x += kGlyphAdvance * scale;
  }
}

void draw_text_vertical(Image& image, int cx, int cy, std::string_view text, Rgb color, int scale) {
  scale = std::max(1, scale);
  const int w = text_width(text, scale), h = text_height(scale);
  // Text box (w x h) turned counter-clockwise: box pixel (u, v) lands at (left + v, bottom - u).
  const int left = cx - h / 2, bottom = cy + w / 2;
  int u0 = 0;
  for (char c : text) {
    const auto g = glyph(c);
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (g[static_cast<std::size_t>(row)] & (0x10 >> col))
          image.fill_rect(left + row * scale, bottom - (u0 + (col + 1) * scale) + 1, scale, scale, color);
    u0 += kGlyphAdvance * scale;
  }
}

// --- colour -------------------------------------------------------------------------------------
Rgb viridis(double t) {
  if (std::isnan(t)) return colors::kGrey;
  t = std::clamp(t, 0.0, 1.0) * static_cast<double>(kViridis.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(t), kViridis.size() - 2);
  const double a = t - static_cast<double>(i);
  const Rgb& p = kViridis[i];
  const Rgb& q = kViridis[i + 1];
  auto mix = [a](std::uint8_t u, std::uint8_t v) {
    return static_cast<std::uint8_t>(std::lround((1.0 - a) * u + a * v));
  };
  return {mix(p.r, q.r), mix(p.g, q.g), mix(p.b, q.b)};
}

Rgb palette(int i) { return kTab10[static_cast<std::size_t>(((i % 10) + 10) % 10)]; }

// --- plots --------------------------------------------------------------------------------------
Image plot_heightmap(const std::vector<float>& heights_m, int nx, int ny, double resolution_m, double origin_x,
                     double origin_y, const std::string& title, const std::vector<MapMarker>& markers,
                     PlotFrame* frame) {
  if (nx <= 0 || ny <= 0) throw std::invalid_argument("plot_heightmap: empty grid");
  if (heights_m.size() != static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny))
    throw std::invalid_argument("plot_heightmap: " + std::to_string(heights_m.size()) + " heights for a " +
                                std::to_string(nx) + "x" + std::to_string(ny) + " grid");
  if (!(resolution_m > 0)) throw std::invalid_argument("plot_heightmap: resolution must be positive");

  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (float h : heights_m) {
    if (std::isnan(h)) continue;
    lo = std::min(lo, static_cast<double>(h));
    hi = std::max(hi, static_cast<double>(h));
  }
  if (!std::isfinite(lo)) lo = hi = 0.0;
  if (hi - lo < 1e-6) hi = lo + 0.1;

  // The map keeps square cells and fits in about 560 x 560 pixels.
  const double cells = std::max(nx, ny);
  const double ppc = std::clamp(560.0 / cells, 0.25, 40.0);
  PlotFrame f;
  f.w = std::max(1, static_cast<int>(std::lround(nx * ppc)));
  f.h = std::max(1, static_cast<int>(std::lround(ny * ppc)));
  f.xlo = origin_x;
  f.xhi = origin_x + nx * resolution_m;
  f.ylo = origin_y;
  f.yhi = origin_y + ny * resolution_m;
  const Ticks xt = nice_ticks(f.xlo, f.xhi, std::max(2, f.w / 90));
  const Ticks yt = nice_ticks(f.ylo, f.yhi, std::max(2, f.h / 70));
  const Ticks ct = nice_ticks(lo, hi, 6);

  std::vector<std::pair<std::string, Rgb>> legend;
  for (const auto& m : markers) {
    if (m.label.empty()) continue;
    const bool seen = std::any_of(legend.begin(), legend.end(), [&](const auto& e) { return e.first == m.label; });
    if (!seen) legend.emplace_back(m.label, m.color);
  }

  const int top = 10 + text_height(kTitleScale) + 12 + text_height(kTickScale) + 10;  // title, "z [m]"
  f.x0 = 10 + text_height(kLabelScale) + 8 + y_tick_width(yt) + 10 + 6;
  f.y0 = top;
  const int bar_x = f.x0 + f.w + 30, bar_w = 22;
  int bar_labels = 0;
  for (double v : ct.values) bar_labels = std::max(bar_labels, text_width(format_tick(v, ct), kTickScale));
  const int below = 8 + text_height(kTickScale) + 10 + text_height(kLabelScale) + 14;
  const int legend_h = legend.empty() ? 0 : text_height(kLabelScale) + 14;
  int width = bar_x + bar_w + 10 + bar_labels + 16;
  width = std::max({width, text_width(title, kTitleScale) + 20, f.x0 + swatch_legend_width(legend) + 16});
  Image img(width, f.y0 + std::max(f.h, 120) + below + legend_h, colors::kWhite);
  draw_title(img, title);

  // Cells: +x right, +y up; each pixel shows the cell under its centre.
  const double span_h = hi - lo;
  for (int py = 0; py < f.h; ++py) {
    const double y = f.yhi - (py + 0.5) / f.h * (f.yhi - f.ylo);
    const int j = std::clamp(static_cast<int>(std::floor((y - origin_y) / resolution_m)), 0, ny - 1);
    for (int px = 0; px < f.w; ++px) {
      const double x = f.xlo + (px + 0.5) / f.w * (f.xhi - f.xlo);
      const int i = std::clamp(static_cast<int>(std::floor((x - origin_x) / resolution_m)), 0, nx - 1);
      const float h =
          heights_m[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i)];
      img.set(f.x0 + px, f.y0 + py, viridis((static_cast<double>(h) - lo) / span_h));
    }
  }
  draw_axes(img, f, xt, yt, false, "x [m]", "y [m]");

  for (const auto& m : markers) {
    if (!(m.x_m >= f.xlo && m.x_m <= f.xhi && m.y_m >= f.ylo && m.y_m <= f.yhi)) continue;
    const int x = f.px(m.x_m), y = f.py(m.y_m);
    img.fill_circle(x, y, m.radius_px + 1, colors::kWhite);
    img.fill_circle(x, y, m.radius_px, m.color);
  }

  // Colour bar: lo at the bottom, hi at the top, ticks in metres.
  const int bar_h = std::max(f.h, 120);
  for (int y = 0; y < bar_h; ++y) {
    const double t = 1.0 - static_cast<double>(y) / std::max(1, bar_h - 1);
    img.fill_rect(bar_x, f.y0 + y, bar_w, 1, viridis(t));
  }
  img.draw_rect(bar_x - 1, f.y0 - 1, bar_w + 2, bar_h + 2, kInk);
  for (double v : ct.values) {
    const int y = f.y0 + bar_h - 1 - static_cast<int>(std::lround((v - lo) / span_h * (bar_h - 1)));
    img.fill_rect(bar_x + bar_w, y, 5, 1, kInk);
    draw_text(img, bar_x + bar_w + 9, y, format_tick(v, ct), kInk, kTickScale, HAlign::kLeft, VAlign::kMiddle);
  }
  draw_text(img, bar_x + bar_w / 2, f.y0 - 8, "z [m]", kInk, kTickScale, HAlign::kCenter, VAlign::kBottom);

  if (!legend.empty()) draw_swatch_legend(img, f.x0, img.height - legend_h, legend, true);
  if (frame) *frame = f;
  return img;
}

Image plot_timeline(const std::vector<std::string>& row_labels, const std::vector<std::vector<std::uint8_t>>& rows,
                    double fps, const std::string& title) {
  if (row_labels.size() != rows.size())
    throw std::invalid_argument("plot_timeline: " + std::to_string(row_labels.size()) + " labels for " +
                                std::to_string(rows.size()) + " rows");
  if (!(fps > 0)) throw std::invalid_argument("plot_timeline: fps must be positive");
  const std::size_t frames = rows.empty() ? 0 : rows.front().size();
  for (const auto& r : rows)
    if (r.size() != frames) throw std::invalid_argument("plot_timeline: rows have different lengths");

  constexpr int kRowH = 24, kRowGap = 6;
  int label_w = 0;
  for (const auto& s : row_labels) label_w = std::max(label_w, text_width(s, kLabelScale));
  PlotFrame f;
  f.x0 = 10 + label_w + 12;
  f.y0 = 10 + text_height(kTitleScale) + 14 + text_height(kLabelScale) + 16;  // title, legend
  f.w = 840;
  const int n_rows = static_cast<int>(rows.size());
  f.h = std::max(kRowH, n_rows * (kRowH + kRowGap) + kRowGap);
  f.xlo = 0.0;
  f.xhi = std::max(1.0, static_cast<double>(frames)) / fps;
  const Ticks xt = nice_ticks(f.xlo, f.xhi, 10);
  const int below = 8 + text_height(kTickScale) + 10 + text_height(kLabelScale) + 12;
  const int width = std::max(f.x0 + f.w + 30, text_width(title, kTitleScale) + 20);
  Image img(width, f.y0 + f.h + below, colors::kWhite);
  draw_title(img, title);

  const std::vector<std::pair<std::string, Rgb>> legend{{"terrain", colors::kTerrain}, {"object", colors::kObject}};
  draw_swatch_legend(img, f.x0 + f.w - swatch_legend_width(legend), 10 + text_height(kTitleScale) + 14, legend, false);

  for (double v : xt.values) img.fill_rect(f.px(v), f.y0, 1, f.h, kGrid);
  for (int r = 0; r < n_rows; ++r) {
    const int y = f.y0 + kRowGap + r * (kRowH + kRowGap);
    img.fill_rect(f.x0, y, f.w, kRowH, Rgb{244, 244, 244});
    draw_text(img, f.x0 - 12, y + kRowH / 2, row_labels[static_cast<std::size_t>(r)], kInk, kLabelScale, HAlign::kRight,
              VAlign::kMiddle);
    const auto& row = rows[static_cast<std::size_t>(r)];
    for (int px = 0; px < f.w && frames > 0; ++px) {
      // Frames whose [f, f+1) interval overlaps this pixel column.
      const double fa = static_cast<double>(px) / f.w * static_cast<double>(frames);
      const double fb = static_cast<double>(px + 1) / f.w * static_cast<double>(frames);
      const auto a = static_cast<std::size_t>(fa);
      const auto b = std::max(a + 1, static_cast<std::size_t>(std::ceil(fb)));
      // Strongest wins: object over other values over terrain over none.
      auto rank = [](int v) { return v == 0 ? 0 : v == 1 ? 1 : v == 2 ? 3 : 2; };
      int best = 0;
      for (std::size_t k = a; k < std::min(b, frames); ++k)
        if (rank(row[k]) > rank(best)) best = row[k];
      if (best == 0) continue;
      const Rgb c = best == 1 ? colors::kTerrain : best == 2 ? colors::kObject : colors::kGrey;
      img.fill_rect(f.x0 + px, y, 1, kRowH, c);
    }
  }
  img.draw_rect(f.x0 - 1, f.y0 - 1, f.w + 2, f.h + 2, kInk);
  for (double v : xt.values) {
    const int x = f.px(v);
    img.fill_rect(x, f.y0 + f.h, 1, 5, kInk);
    draw_text(img, x, f.y0 + f.h + 8, format_tick(v, xt), kInk, kTickScale, HAlign::kCenter);
  }
  draw_text(img, f.x0 + f.w / 2, f.y0 + f.h + 8 + text_height(kTickScale) + 10, "time [s]", kInk, kLabelScale,
            HAlign::kCenter);
  return img;
}

Image plot_curves(const std::vector<double>& x, const std::vector<Series>& series, const std::string& title,
                  const std::string& x_label, const std::string& y_label) {
  for (const auto& s : series)
    if (s.y.size() != x.size())
      throw std::invalid_argument("plot_curves: series '" + s.name + "' has " + std::to_string(s.y.size()) +
                                  " values for " + std::to_string(x.size()) + " x values");
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!std::isfinite(x[k])) continue;
    bool any = series.empty();
    for (const auto& s : series) {
      if (!std::isfinite(s.y[k])) continue;
      any = true;
      ylo = std::min(ylo, s.y[k]);
      yhi = std::max(yhi, s.y[k]);
    }
    if (!any) continue;
    xlo = std::min(xlo, x[k]);
    xhi = std::max(xhi, x[k]);
  }
  if (!std::isfinite(xlo)) xlo = 0, xhi = 1;
  if (!std::isfinite(ylo)) ylo = 0, yhi = 1;
  if (xhi - xlo <= 0) xlo -= 0.5, xhi += 0.5;
  if (yhi - ylo <= 0) {
    const double pad = std::max(1e-3, 0.1 * std::fabs(ylo));
    ylo -= pad;
    yhi += pad;
  } else {
    const double pad = 0.05 * (yhi - ylo);
    ylo -= pad;
    yhi += pad;
  }

  PlotFrame f;
  f.w = 720;
  f.h = 400;
  f.xlo = xlo;
  f.xhi = xhi;
  f.ylo = ylo;
  f.yhi = yhi;
  const Ticks xt = nice_ticks(xlo, xhi, 8);
  const Ticks yt = nice_ticks(ylo, yhi, 6);
  const int label_col = y_label.empty() ? 0 : text_height(kLabelScale) + 8;
  f.x0 = 10 + label_col + y_tick_width(yt) + 16;
  f.y0 = 10 + text_height(kTitleScale) + 20;

  // Legend on the right, one entry a line.
  const int sw = text_height(kLabelScale);
  int legend_w = 0;
  for (const auto& s : series) legend_w = std::max(legend_w, sw + 8 + text_width(s.name, kLabelScale));
  const int legend_x = f.x0 + f.w + 24;
  const int below = 8 + text_height(kTickScale) + (x_label.empty() ? 0 : 10 + text_height(kLabelScale)) + 14;
  const int width = std::max(legend_x + legend_w + 16, text_width(title, kTitleScale) + 20);
  const int legend_h = static_cast<int>(series.size()) * (sw + 10);
  Image img(width, f.y0 + std::max(f.h, legend_h) + below, colors::kWhite);
  draw_title(img, title);
  draw_axes(img, f, xt, yt, true, x_label, y_label);

  for (std::size_t si = 0; si < series.size(); ++si) {
    const Rgb c = palette(static_cast<int>(si));
    const auto& y = series[si].y;
    bool have_prev = false;
    int px0 = 0, py0 = 0;
    std::size_t run = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      if (!std::isfinite(x[k]) || !std::isfinite(y[k])) {
        if (have_prev && run == 1) img.fill_circle(px0, py0, 2, c);  // an isolated point
        have_prev = false;
        run = 0;
        continue;
      }
      const int px = f.px(x[k]), py = f.py(y[k]);
      if (have_prev) img.draw_line(px0, py0, px, py, c, 2);
      px0 = px;
      py0 = py;
      have_prev = true;
      ++run;
    }
    if (have_prev && run == 1) img.fill_circle(px0, py0, 2, c);
    const int ly = f.y0 + static_cast<int>(si) * (sw + 10);
    img.fill_rect(legend_x, ly + sw / 2 - 1, sw, 3, c);
    draw_text(img, legend_x + sw + 8, ly, series[si].name, kInk, kLabelScale);
  }
  return img;
}

}  // namespace scenebot::core
