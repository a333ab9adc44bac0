#include "scenebot/sim/render.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace scenebot::sim {
namespace {

constexpr int kMaxGeoms = 2000;  // the G1 has ~100 visual geoms; the rest is room for markers

std::string egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    default: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "EGL error 0x%04x", static_cast<unsigned>(e));
      return buf;
    }
  }
}

[[noreturn]] void unavailable(const std::string& what) {
  throw std::runtime_error("offscreen rendering unavailable: " + what);
}

// MuJoCo reports errors through mju_error, whose default handler exits the process. While MuJoCo's
// GL code runs we install a handler that records the message and longjmps back to guarded(); only
// C frames (MuJoCo's) and a capture-less lambda lie between the two, so nothing with a destructor
// is skipped. mju_user_error is process-wide, hence the mutex; an error raised meanwhile by another
// thread goes to the handler that was there before (or, with none, MuJoCo's print-and-exit).
std::mutex g_guard_mutex;
std::jmp_buf* g_guard_jump = nullptr;
std::thread::id g_guard_thread;
void (*g_guard_previous)(const char*) = nullptr;
char g_guard_message[1024];

extern "C" void guard_handler(const char* msg) {
  if (g_guard_jump != nullptr && std::this_thread::get_id() == g_guard_thread) {
    std::snprintf(g_guard_message, sizeof g_guard_message, "%s", msg ? msg : "(no message)");
    std::longjmp(*g_guard_jump, 1);
  }
  if (g_guard_previous) {
    g_guard_previous(msg);
    return;
  }
  std::fprintf(stderr, "MuJoCo error: %s\n", msg ? msg : "(no message)");
  std::exit(EXIT_FAILURE);
}

// Runs fn(arg) with MuJoCo errors turned into a false return and the message in `error`.
bool guarded(void (*fn)(void*), void* arg, std::string& error) {
  std::lock_guard lock(g_guard_mutex);
  std::jmp_buf jump;
  g_guard_previous = mju_user_error;
  g_guard_thread = std::this_thread::get_id();
  g_guard_jump = &jump;
  mju_user_error = guard_handler;
  bool ok = true;
  if (setjmp(jump) == 0) {
    fn(arg);
  } else {
    ok = false;
  }
  mju_user_error = g_guard_previous;
  g_guard_jump = nullptr;
  if (!ok) error = g_guard_message;
  return ok;
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool starts = p == list || p[-1] == ' ';
    const bool ends = p[n] == '\0' || p[n] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

}  // namespace

RenderCamera RenderCamera::framing(const std::array<double, 3>& root, double height_m, double azimuth_deg,
                                   double elevation_deg) {
  RenderCamera c;
  c.lookat = {root[0], root[1], 0.5 * height_m};
  c.azimuth_deg = azimuth_deg;
  c.elevation_deg = elevation_deg;
  // Half the body plus 20% margin must fit in half of MuJoCo's default 45 degree vertical view.
  const double half_fov = 0.5 * 45.0 * 3.14159265358979323846 / 180.0;
  c.distance_m = 0.6 * height_m / std::tan(half_fov) + 0.3;
  return c;
}

struct OffscreenRenderer::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  mjvScene scene{};
  mjvOption option{};
  mjrContext gl{};
  bool gl_made = false;
  bool scene_made = false;
  std::vector<std::uint8_t> flipped, alpha, ghost_alpha;  // as OpenGL reads them: bottom row first
  // Two plain OpenGL calls of our own, for the coverage (alpha) of the resolved picture.
  void (*bind_framebuffer)(unsigned target, unsigned fbo) = nullptr;
  void (*read_pixels)(int x, int y, int w, int h, unsigned format, unsigned type, void* out) = nullptr;
  void (*pixel_store)(unsigned name, int value) = nullptr;

  void make_current() {
    if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE)
      throw std::runtime_error("eglMakeCurrent failed: " + egl_error_name(eglGetError()));
  }
  void release() { eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }

  ~Impl() {
    if (context != EGL_NO_CONTEXT && gl_made) {
      if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) == EGL_TRUE) mjr_freeContext(&gl);
      release();
    }
    if (scene_made) mjv_freeScene(&scene);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    // eglTerminate is left out on purpose: the display is shared by every renderer of the process
    // (EGL hands out one per platform), and terminating it would pull the rug from under the others.
  }
};

OffscreenRenderer::OffscreenRenderer(const mjModel* model, int width, int height)
    : impl_(std::make_unique<Impl>()), model_(model), width_(width), height_(height) {
  if (model == nullptr) throw std::invalid_argument("OffscreenRenderer: null model");
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("OffscreenRenderer: bad size " + std::to_string(width) + "x" + std::to_string(height));
  if (width > model->vis.global.offwidth || height > model->vis.global.offheight)
    throw std::invalid_argument("OffscreenRenderer: " + std::to_string(width) + "x" + std::to_string(height) +
                                " exceeds the model's offscreen buffer " + std::to_string(model->vis.global.offwidth) +
                                "x" + std::to_string(model->vis.global.offheight) +
                                " (raise <visual><global offwidth offheight> in the MJCF)");

  Impl& p = *impl_;
  // --- EGL: surfaceless Mesa display, a desktop-OpenGL context, no surface at all ---
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client_ext, "EGL_MESA_platform_surfaceless"))
    unavailable(
        "EGL has no surfaceless platform (EGL_MESA_platform_surfaceless; install libegl-mesa0 and "
        "libgl1-mesa-dri)");
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr) unavailable("eglGetPlatformDisplayEXT not found");
  p.display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (p.display == EGL_NO_DISPLAY) unavailable("no surfaceless EGL display (" + egl_error_name(eglGetError()) + ")");
  EGLint major = 0, minor = 0;
  if (eglInitialize(p.display, &major, &minor) != EGL_TRUE)
    unavailable("eglInitialize failed (" + egl_error_name(eglGetError()) + ")");

  const EGLint config_attribs[] = {EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_ALPHA_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  if (eglChooseConfig(p.display, config_attribs, &config, 1, &num_configs) != EGL_TRUE || num_configs < 1)
    unavailable("no EGL config with RGBA8, depth 24 and desktop OpenGL (" + egl_error_name(eglGetError()) + ")");
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE)
    unavailable("eglBindAPI(EGL_OPENGL_API) failed (" + egl_error_name(eglGetError()) + ")");
  // No version attributes: a compatibility-profile context, which MuJoCo 2.2's fixed-function
  // renderer needs.
  p.context = eglCreateContext(p.display, config, EGL_NO_CONTEXT, nullptr);
  if (p.context == EGL_NO_CONTEXT) unavailable("eglCreateContext failed (" + egl_error_name(eglGetError()) + ")");
  if (eglMakeCurrent(p.display, EGL_NO_SURFACE, EGL_NO_SURFACE, p.context) != EGL_TRUE)
    unavailable("eglMakeCurrent without a surface failed (" + egl_error_name(eglGetError()) + ")");

  // --- MuJoCo: abstract scene, options, GPU context with its offscreen framebuffer ---
  mjv_defaultScene(&p.scene);
  mjv_makeScene(model, &p.scene, kMaxGeoms);
  p.scene_made = true;
  mjv_defaultOption(&p.option);
  mjr_defaultContext(&p.gl);
  struct Args {
    const mjModel* m;
    mjrContext* con;
  } args{model, &p.gl};
  std::string error;
  const bool ok = guarded(
      [](void* a) {
        auto* args_ = static_cast<Args*>(a);
        mjr_makeContext(args_->m, args_->con, mjFONTSCALE_100);
        mjr_setBuffer(mjFB_OFFSCREEN, args_->con);
      },
      &args, error);
  if (!ok) {
    mjr_freeContext(&p.gl);
    p.release();
    unavailable("MuJoCo could not set up its OpenGL context: " + error);
  }
  p.gl_made = true;
  p.bind_framebuffer = reinterpret_cast<void (*)(unsigned, unsigned)>(eglGetProcAddress("glBindFramebuffer"));
  p.read_pixels =
      reinterpret_cast<void (*)(int, int, int, int, unsigned, unsigned, void*)>(eglGetProcAddress("glReadPixels"));
  p.pixel_store = reinterpret_cast<void (*)(unsigned, int)>(eglGetProcAddress("glPixelStorei"));
  if (p.gl.currentBuffer != mjFB_OFFSCREEN) {
    p.release();
    unavailable("MuJoCo has no offscreen framebuffer in this OpenGL context");
  }
  p.release();
}

OffscreenRenderer::~OffscreenRenderer() = default;

mjvScene& OffscreenRenderer::scene() { return impl_->scene; }
mjvOption& OffscreenRenderer::options() { return impl_->option; }

void OffscreenRenderer::render(const mjData* data, const RenderCamera& camera, std::vector<std::uint8_t>& rgb) {
  render(data, camera, {}, rgb);
}

void OffscreenRenderer::render(const mjData* data, const RenderCamera& camera, const std::vector<Marker>& markers,
                               std::vector<std::uint8_t>& rgb) {
  render(data, camera, markers, Ghost{}, rgb);
}

void OffscreenRenderer::render(const mjData* data, const RenderCamera& camera, const std::vector<Marker>& markers,
                               const Ghost& ghost, std::vector<std::uint8_t>& rgb) {
  if (data == nullptr) throw std::invalid_argument("OffscreenRenderer::render: null data");
  Impl& p = *impl_;
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  for (int i = 0; i < 3; ++i) cam.lookat[i] = camera.lookat[static_cast<std::size_t>(i)];
  cam.azimuth = camera.azimuth_deg;
  cam.elevation = camera.elevation_deg;
  cam.distance = camera.distance_m;

  // mjv_updateScene takes a mutable mjData for its scratch stack; it leaves the state as it is.
  mjv_updateScene(model_, const_cast<mjData*>(data), &p.option, nullptr, &cam, mjCAT_ALL, &p.scene);
  // the ghost's moving geoms, only its tree's, tinted and translucent (added after a first pass, below)
  std::vector<mjvGeom> ghost_geoms;
  if (ghost.data != nullptr) {
    if (ghost.root_body < 0 || ghost.root_body >= model_->nbody)
      throw std::invalid_argument("OffscreenRenderer::render: ghost root body " + std::to_string(ghost.root_body) +
                                  " is not a body of the model");
    const int first = p.scene.ngeom;
    mjv_addGeoms(model_, const_cast<mjData*>(ghost.data), &p.option, nullptr, mjCAT_DYNAMIC, &p.scene);
    for (int i = first; i < p.scene.ngeom; ++i) {
      mjvGeom g = p.scene.geoms[i];
      if (g.objtype != mjOBJ_GEOM || g.objid < 0 ||
          model_->body_rootid[model_->geom_bodyid[g.objid]] != ghost.root_body)
        continue;
      for (int c = 0; c < 4; ++c) g.rgba[c] = ghost.rgba[static_cast<std::size_t>(c)];
      g.emission = 0.4f;
      g.specular = 0.0f;
      g.reflectance = 0.0f;
      g.texid = -1;
      g.transparent = ghost.rgba[3] < 1.0f;  // (mjv_addGeoms set it from the model's own colour)
      g.segid = -1;                          // absent from segmentation pictures
      ghost_geoms.push_back(g);
    }
    p.scene.ngeom = first;
  }
  for (const Marker& mk : markers) {
    if (p.scene.ngeom >= p.scene.maxgeom) break;
    mjvGeom* g = p.scene.geoms + p.scene.ngeom;
    const mjtNum size[3] = {mk.radius, mk.radius, mk.radius};
    const mjtNum pos[3] = {mk.pos[0], mk.pos[1], mk.pos[2]};
    mjv_initGeom(g, mjGEOM_SPHERE, size, pos, nullptr, mk.rgba.data());
    g->category = mjCAT_DECOR;
    g->emission = 0.6f;  // reads as its own colour in shadow too
    g->specular = 0.2f;
    ++p.scene.ngeom;
  }

  const std::size_t pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  p.flipped.resize(pixels * 3);
  p.alpha.resize(pixels);
  p.ghost_alpha.resize(ghost_geoms.empty() ? 0 : pixels);
  struct Args {
    mjvScene* scn;
    mjrContext* con;
    std::uint8_t* out;
    int w, h;
  } args{&p.scene, &p.gl, p.flipped.data(), width_, height_};
  const bool can_read_alpha = sky_background_ && p.bind_framebuffer && p.read_pixels && p.pixel_store;
  std::string error;
  // One pass: MuJoCo draws the scene, the (resolved) colours go to p.flipped and, if asked, the
  // alpha to `alpha`. MuJoCo clears to transparent black and draws opaque geometry with alpha 1,
  // so the resolved alpha is each pixel's coverage: what lets the sky go in behind antialiased edges.
  const auto pass = [&](std::uint8_t* alpha) {
    const bool drawn = guarded(
        [](void* a) {
          auto* r = static_cast<Args*>(a);
          const mjrRect viewport{0, 0, r->w, r->h};
          mjr_setBuffer(mjFB_OFFSCREEN, r->con);
          mjr_render(viewport, r->scn, r->con);
          mjr_readPixels(r->out, nullptr, viewport, r->con);
        },
        &args, error);
    if (drawn && alpha != nullptr) {
      p.pixel_store(0x0D05 /* GL_PACK_ALIGNMENT */, 1);  // rows of width_ bytes, no padding
      p.bind_framebuffer(0x8CA8 /* GL_READ_FRAMEBUFFER */, p.gl.offSamples ? p.gl.offFBO_r : p.gl.offFBO);
      p.read_pixels(0, 0, width_, height_, 0x1906 /* GL_ALPHA */, 0x1401 /* GL_UNSIGNED_BYTE */, alpha);
      mjr_restoreBuffer(&p.gl);
    }
    return drawn;
  };
  p.make_current();
  bool ok = true;
  const bool have_alpha = can_read_alpha;
  if (!ghost_geoms.empty()) {
    // Blending a translucent geom also blends the alpha channel (over the floor 1 becomes 0.77 at
    // alpha 0.35), which would let the sky in over the floor: the coverage comes from a pass
    // without the ghost; where the pass with it differs, the ghost covers the sky by its alpha.
    if (can_read_alpha) ok = pass(p.alpha.data());
    const int room = std::min(static_cast<int>(ghost_geoms.size()), p.scene.maxgeom - p.scene.ngeom);
    std::copy_n(ghost_geoms.begin(), room, p.scene.geoms + p.scene.ngeom);
    p.scene.ngeom += room;
    ok = ok && pass(can_read_alpha ? p.ghost_alpha.data() : nullptr);
  } else {
    ok = pass(can_read_alpha ? p.alpha.data() : nullptr);
  }
  p.release();
  if (!ok) throw std::runtime_error("OffscreenRenderer::render: MuJoCo: " + error);

  // OpenGL reads bottom row first; pictures want the top row first. Without a skybox MuJoCo leaves
  // the background black: a pale sky gradient goes in behind, weighted by coverage.
  const std::size_t row = static_cast<std::size_t>(width_) * 3;
  rgb.resize(pixels * 3);
  for (int y = 0; y < height_; ++y) {
    const std::size_t src = static_cast<std::size_t>(height_ - 1 - y);
    std::uint8_t* out = rgb.data() + static_cast<std::size_t>(y) * row;
    std::memcpy(out, p.flipped.data() + src * row, row);
    if (!have_alpha) continue;
    const double t = static_cast<double>(y) / std::max(1, height_ - 1);
    const std::array<double, 3> sky{170 + 62 * t, 196 + 42 * t, 226 + 18 * t};
    const std::uint8_t* a = p.alpha.data() + src * static_cast<std::size_t>(width_);
    const std::uint8_t* ga =
        p.ghost_alpha.empty() ? nullptr : p.ghost_alpha.data() + src * static_cast<std::size_t>(width_);
    for (int x = 0; x < width_; ++x) {
      double uncovered = 1.0 - a[x] / 255.0;
      if (ga != nullptr && std::abs(ga[x] - a[x]) > 2) uncovered *= 1.0 - ghost.rgba[3];  // seen through the ghost
      if (uncovered <= 0.0) continue;
      for (std::size_t c = 0; c < 3; ++c) {
        std::uint8_t& v = out[static_cast<std::size_t>(x) * 3 + c];
        v = static_cast<std::uint8_t>(std::min(255.0, v + uncovered * sky[c] + 0.5));
      }
    }
  }
}

}  // namespace scenebot::sim
