// A headless OpenGL ES 3 context through EGL: no X server, no DISPLAY.
//
// Chosen automatically, in this order (kind "auto"):
//   1. a hardware EGL device (EGL_EXT_platform_device, a device without
//      EGL_MESA_device_software, i.e. a GPU),
//   2. Mesa's surfaceless platform (EGL_MESA_platform_surfaceless; llvmpipe on
//      a CPU-only machine),
//   3. a software EGL device.
// The context renders into framebuffer objects only (EGL_KHR_surfaceless_context).
// When nothing works, Create returns Unavailable with every attempt and its
// EGL error, never crashes.
#pragma once

#include <memory>
#include <string>

#include "robot/status.h"

namespace omnimerge::render {

struct EglOptions {
  std::string kind = "auto";  // auto | gpu | surfaceless | software
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("kind", kind, "auto | gpu | surfaceless | software");
  }
};

class EglContext {
 public:
  static Result<std::unique_ptr<EglContext>> Create(const EglOptions& options = {});
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // Makes the context current on the calling thread (one thread at a time).
  Status MakeCurrent() const;

  const std::string& renderer() const { return renderer_; }  // GL_RENDERER, e.g. "llvmpipe (...)"
  const std::string& version() const { return version_; }    // GL_VERSION
  const std::string& platform() const { return platform_; }  // "gpu device", "surfaceless", "software device"
  bool is_software() const { return software_; }             // llvmpipe / softpipe

 private:
  EglContext() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  std::string renderer_, version_, platform_;
  bool software_ = false;
};

}  // namespace omnimerge::render
