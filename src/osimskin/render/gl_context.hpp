// A headless OpenGL 3.3 core context through EGL, with no window system: Mesa's surfaceless
// platform (llvmpipe, the software rasterizer, on a machine without a GPU), else an EGL device
// (a GPU driver), else the default display. The renderer draws into its own framebuffer objects
// (renderer.hpp), so the same drawing code serves the viewer's window (app/cmd_view.cpp), whose
// context GLFW makes.
//
// One context per thread; create() makes it current on the calling thread.
#pragma once

#include <memory>
#include <string>

namespace osimskin::render {

class GlContext {
 public:
  // InputError (exit 2) when no EGL display or no OpenGL 3.3 core context can be had, saying
  // what was tried and which Debian packages provide the software renderer.
  static std::unique_ptr<GlContext> create_headless();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  void make_current();
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER, e.g. "llvmpipe (LLVM 15...)"
  const std::string& version() const { return version_; }    // GL_VERSION
  const std::string& platform() const { return platform_; }  // "surfaceless", "device", "default"
  int max_samples() const { return max_samples_; }

 private:
  GlContext() = default;
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string renderer_, version_, platform_;
  int max_samples_ = 0;
};

}  // namespace osimskin::render
