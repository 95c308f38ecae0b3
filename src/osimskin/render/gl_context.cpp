#include "osimskin/render/gl_context.hpp"

#include <cstdlib>
#include <vector>

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <fmt/format.h>

#include "osimskin/core/error.hpp"

namespace osimskin::render {

namespace {

[[noreturn]] void no_opengl(const std::string& what) {
  throw InputError("", "OpenGL",
                   what +
                       ". osimskin renders headless through EGL: on a machine without a GPU it needs Mesa's "
                       "software renderer (Debian packages libegl1, libegl-mesa0, libgl1-mesa-dri; "
                       "scripts/install-deps.sh installs them), on a GPU its EGL driver");
}

struct Candidate {
  EGLDisplay display;
  const char* platform;
};

std::vector<Candidate> candidate_displays() {
  std::vector<Candidate> out;
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY) out.push_back({d, "surfaceless"});
  }
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device") &&
      epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration")) {
    EGLDeviceEXT devices[8];
    EGLint count = 0;
    if (eglQueryDevicesEXT(8, devices, &count)) {
      for (EGLint i = 0; i < count; ++i) {
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY) out.push_back({d, "device"});
      }
    }
  }
  EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (d != EGL_NO_DISPLAY) out.push_back({d, "default"});
  return out;
}

}  // namespace

std::unique_ptr<GlContext> GlContext::create_headless() {
  // Without a window system there is nothing to present to; Mesa picks its surfaceless
  // platform only when asked, so ask unless the user chose one.
  setenv("EGL_PLATFORM", "surfaceless", 0);
  std::vector<Candidate> candidates;
  try {
    candidates = candidate_displays();
  } catch (...) {
    no_opengl("libEGL could not be loaded");
  }
  if (candidates.empty()) no_opengl("no EGL display (no surfaceless platform, no EGL device, no default display)");
  std::string tried;
  for (const auto& c : candidates) {
    EGLint major = 0, minor = 0;
    if (!eglInitialize(c.display, &major, &minor)) {
      tried += fmt::format("{}: eglInitialize failed (0x{:x}); ", c.platform, eglGetError());
      continue;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      tried += fmt::format("{}: no desktop OpenGL API; ", c.platform);
      eglTerminate(c.display);
      continue;
    }
    const EGLint attributes[] = {
        EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!epoxy_has_egl_extension(c.display, "EGL_KHR_no_config_context") &&
        !epoxy_has_egl_extension(c.display, "EGL_MESA_configless_context")) {
      const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      EGLint n = 0;
      if (!eglChooseConfig(c.display, want, &config, 1, &n) || n < 1) {
        tried += fmt::format("{}: no OpenGL config; ", c.platform);
        eglTerminate(c.display);
        continue;
      }
    }
    EGLContext context = eglCreateContext(c.display, config, EGL_NO_CONTEXT, attributes);
    if (context == EGL_NO_CONTEXT) {
      tried += fmt::format("{}: no OpenGL 3.3 core context (0x{:x}); ", c.platform, eglGetError());
      eglTerminate(c.display);
      continue;
    }
    if (!eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      tried += fmt::format("{}: cannot make the context current without a surface; ", c.platform);
      eglDestroyContext(c.display, context);
      eglTerminate(c.display);
      continue;
    }
    std::unique_ptr<GlContext> gl(new GlContext);
    gl->display_ = c.display;
    gl->context_ = context;
    gl->platform_ = c.platform;
    gl->renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    gl->version_ = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    glGetIntegerv(GL_MAX_SAMPLES, &gl->max_samples_);
    return gl;
  }
  if (!tried.empty() && tried.size() > 2) tried.resize(tried.size() - 2);
  no_opengl("no usable OpenGL context (" + tried + ")");
}

GlContext::~GlContext() {
  if (display_ != nullptr) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != nullptr) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

void GlContext::make_current() { eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_); }

}  // namespace osimskin::render
