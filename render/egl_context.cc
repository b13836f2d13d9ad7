#include "render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>

#include <cstdio>
#include <cstring>
#include <vector>

namespace omnimerge::render {
namespace {

std::string EglErrorName(EGLint e) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", static_cast<unsigned>(e));
  return buf;
}

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

struct Candidate {
  std::string what;
  EGLenum platform;
  void* native;
  bool software;
};

// Initialises `display` and creates a current GLES 3 context; "" on success.
std::string TryDisplay(EGLDisplay display, EGLContext* out) {
  if (display == EGL_NO_DISPLAY) return "no display (" + EglErrorName(eglGetError()) + ")";
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) return "eglInitialize: " + EglErrorName(eglGetError());
  const char* ext = eglQueryString(display, EGL_EXTENSIONS);
  if (!HasExtension(ext, "EGL_KHR_surfaceless_context")) {
    eglTerminate(display);
    return "no EGL_KHR_surfaceless_context";
  }
  if (!eglBindAPI(EGL_OPENGL_ES_API)) {
    eglTerminate(display);
    return "eglBindAPI(GLES): " + EglErrorName(eglGetError());
  }
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_ES3_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(display, config_attribs, &config, 1, &n) || n < 1) {
    if (!HasExtension(ext, "EGL_KHR_no_config_context")) {
      eglTerminate(display);
      return "no GLES 3 config";
    }
    config = EGL_NO_CONFIG_KHR;
  }
  const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
  EGLContext ctx = eglCreateContext(display, config, EGL_NO_CONTEXT, ctx_attribs);
  if (ctx == EGL_NO_CONTEXT) {
    const std::string e = EglErrorName(eglGetError());
    eglTerminate(display);
    return "eglCreateContext(GLES 3.0): " + e;
  }
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
    const std::string e = EglErrorName(eglGetError());
    eglDestroyContext(display, ctx);
    eglTerminate(display);
    return "eglMakeCurrent: " + e;
  }
  *out = ctx;
  return "";
}

}  // namespace

Status EglOptions::Validate() const {
  if (kind != "auto" && kind != "gpu" && kind != "surfaceless" && kind != "software") {
    return InvalidArgument("egl.kind must be auto, gpu, surfaceless or software, got '" + kind + "'");
  }
  return Status::Ok();
}

Result<std::unique_ptr<EglContext>> EglContext::Create(const EglOptions& options) {
  OM_RETURN_IF_ERROR(options.Validate());
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (client_ext == nullptr || get_platform_display == nullptr) {
    return Unavailable("EGL: no client extensions / eglGetPlatformDisplayEXT (is libEGL from libglvnd or Mesa installed?)");
  }
  std::vector<Candidate> gpu, soft;
  if (HasExtension(client_ext, "EGL_EXT_device_enumeration") &&
      HasExtension(client_ext, "EGL_EXT_platform_device")) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (query_devices != nullptr && query_string != nullptr && query_devices(16, devices, &count)) {
      for (EGLint i = 0; i < count; ++i) {
        const bool sw = HasExtension(query_string(devices[i], EGL_EXTENSIONS), "EGL_MESA_device_software");
        (sw ? soft : gpu).push_back({(sw ? "software device " : "gpu device ") + std::to_string(i),
                                     EGL_PLATFORM_DEVICE_EXT, devices[i], sw});
      }
    }
  }
  std::vector<Candidate> order;
  const std::string& kind = options.kind;
  if (kind == "auto" || kind == "gpu") order.insert(order.end(), gpu.begin(), gpu.end());
  if ((kind == "auto" || kind == "surfaceless") && HasExtension(client_ext, "EGL_MESA_platform_surfaceless")) {
    order.push_back({"surfaceless", EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, true});
  }
  if (kind == "auto" || kind == "software") order.insert(order.end(), soft.begin(), soft.end());

  std::string tried;
  for (const Candidate& c : order) {
    EGLDisplay display = get_platform_display(c.platform, c.native, nullptr);
    EGLContext ctx = EGL_NO_CONTEXT;
    const std::string why = TryDisplay(display, &ctx);
    if (!why.empty()) {
      tried += (tried.empty() ? "" : "; ") + c.what + ": " + why;
      continue;
    }
    std::unique_ptr<EglContext> out(new EglContext());
    out->display_ = display;
    out->context_ = ctx;
    const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const char* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    out->renderer_ = r ? r : "unknown";
    out->version_ = v ? v : "unknown";
    out->platform_ = c.what;
    out->software_ = c.software || out->renderer_.find("llvmpipe") != std::string::npos ||
                     out->renderer_.find("softpipe") != std::string::npos;
    return out;
  }
  if (tried.empty()) tried = "no EGL device or surfaceless platform offered for kind '" + kind + "'";
  return Unavailable("no headless EGL context could be made (" + tried + ")");
}

EglContext::~EglContext() {
  if (display_ != nullptr) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != nullptr) eglDestroyContext(display_, context_);
    // No eglTerminate: the display is shared by every context of the process.
  }
}

Status EglContext::MakeCurrent() const {
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
    return Unavailable("eglMakeCurrent: " + EglErrorName(eglGetError()));
  }
  return Status::Ok();
}

}  // namespace omnimerge::render
