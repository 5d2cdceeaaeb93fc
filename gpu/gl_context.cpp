#include "gpu/gl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <vector>

namespace sp::gpu {
namespace {

std::string eglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error " + std::to_string(e);
  }
}

// Creates a 4.x core context on an initialised display, newest version first.
EGLContext createCoreContext(EGLDisplay dpy, std::string& why) {
  if (!epoxy_has_egl_extension(dpy, "EGL_KHR_no_config_context") &&
      !epoxy_has_egl_extension(dpy, "EGL_MESA_configless_context")) {
    why = "display lacks EGL_KHR_no_config_context";
    return EGL_NO_CONTEXT;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    why = "eglBindAPI(EGL_OPENGL_API) failed: " + eglErrorName(eglGetError());
    return EGL_NO_CONTEXT;
  }
  for (int minor : {6, 5, 4, 3}) {
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, minor,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (ctx != EGL_NO_CONTEXT) return ctx;
    why = "eglCreateContext(4." + std::to_string(minor) + " core) failed: " + eglErrorName(eglGetError());
  }
  return EGL_NO_CONTEXT;
}

bool isSoftwareRenderer(const std::string& renderer) {
  for (const char* name : {"llvmpipe", "softpipe", "swrast", "Software Rasterizer"})
    if (renderer.find(name) != std::string::npos) return true;
  return false;
}

}  // namespace

std::unique_ptr<GlContext> GlContext::createHeadless(std::string& error) {
  error.clear();
  if (!epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_base")) {
    error = "no EGL client extension EGL_EXT_platform_base (is libEGL installed with a vendor driver?)";
    return nullptr;
  }
  struct Candidate {
    EGLenum platform;
    void* native;
    std::string name;
  };
  std::vector<Candidate> candidates;
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless"))
    candidates.push_back({EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "EGL surfaceless"});
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device") &&
      epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (eglQueryDevicesEXT(16, devices, &count))
      for (EGLint i = 0; i < count; ++i)
        candidates.push_back({EGL_PLATFORM_DEVICE_EXT, devices[i], "EGL device " + std::to_string(i)});
  }
  if (candidates.empty()) {
    error = "no headless EGL platform: neither EGL_MESA_platform_surfaceless nor EGL_EXT_platform_device is offered";
    return nullptr;
  }
  std::string tried;
  std::unique_ptr<GlContext> software;
  for (const Candidate& c : candidates) {
    EGLDisplay dpy = eglGetPlatformDisplayEXT(c.platform, c.native, nullptr);
    if (dpy == EGL_NO_DISPLAY) {
      tried += "\n  " + c.name + ": eglGetPlatformDisplayEXT failed: " + eglErrorName(eglGetError());
      continue;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy, &major, &minor)) {
      tried += "\n  " + c.name + ": eglInitialize failed: " + eglErrorName(eglGetError());
      continue;
    }
    std::string why;
    EGLContext ctx = createCoreContext(dpy, why);
    if (ctx == EGL_NO_CONTEXT) {
      tried += "\n  " + c.name + ": " + why;
      eglTerminate(dpy);
      continue;
    }
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
      tried += "\n  " + c.name + ": eglMakeCurrent(no surface) failed: " + eglErrorName(eglGetError());
      eglDestroyContext(dpy, ctx);
      eglTerminate(dpy);
      continue;
    }
    std::unique_ptr<GlContext> gl(new GlContext());
    gl->eglDisplay_ = dpy;
    gl->eglContext_ = ctx;
    gl->terminateDisplay_ = true;
    gl->platform_ = c.name;
    if (!gl->queryCurrent(why)) {
      tried += "\n  " + c.name + ": " + why;
      continue;  // the destructor releases context and display
    }
    // A machine with a GPU may also offer Mesa's software rasteriser (often
    // as the surfaceless display): keep looking for hardware, fall back to it.
    if (!isSoftwareRenderer(gl->renderer())) return gl;
    if (!software) software = std::move(gl);
  }
  if (software) {
    if (software->makeCurrent()) return software;
    tried += "\n  " + software->platform() + ": could not be made current again";
  }
  error = "no usable headless OpenGL 4.3 context; tried:" + tried;
  return nullptr;
}

bool GlContext::anyEglDisplay(std::string& why) {
  why.clear();
  std::vector<EGLDisplay> displays;
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless"))
    displays.push_back(eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr));
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device") &&
      epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (eglQueryDevicesEXT(16, devices, &count))
      for (EGLint i = 0; i < count; ++i) displays.push_back(eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr));
  }
  displays.push_back(eglGetDisplay(EGL_DEFAULT_DISPLAY));
  for (EGLDisplay dpy : displays) {
    if (dpy == EGL_NO_DISPLAY) continue;
    EGLint major = 0, minor = 0;
    if (eglInitialize(dpy, &major, &minor)) {
      eglTerminate(dpy);
      return true;
    }
  }
  why = "no EGL display can be opened (no surfaceless, device or default display initialises)";
  return false;
}

std::unique_ptr<GlContext> GlContext::wrapCurrent(std::string& error) {
  error.clear();
  std::unique_ptr<GlContext> gl(new GlContext());
  gl->platform_ = "current context";
  EGLContext cur = eglGetCurrentContext();
  if (cur != EGL_NO_CONTEXT) gl->eglDisplay_ = eglGetCurrentDisplay();
  if (!gl->queryCurrent(error)) return nullptr;
  return gl;
}

bool GlContext::queryCurrent(std::string& error) {
  // Without a current context glGetString answers null (GLX or EGL alike).
  const GLubyte* r = glGetString(GL_RENDERER);
  const GLubyte* v = glGetString(GL_VERSION);
  if (!r || !v) {
    error = "no OpenGL context is current (glGetString returned null)";
    return false;
  }
  renderer_ = reinterpret_cast<const char*>(r);
  version_ = reinterpret_cast<const char*>(v);
  glVersion_ = epoxy_gl_version();
  if (epoxy_is_desktop_gl() == false) {
    error = "the context is OpenGL ES (" + version_ + "); the solver needs desktop OpenGL 4.3 compute shaders";
    return false;
  }
  if (glVersion_ < 43 && !epoxy_has_gl_extension("GL_ARB_compute_shader")) {
    error = "OpenGL " + version_ + " on " + renderer_ + " has no compute shaders (needs OpenGL 4.3 or GL_ARB_compute_shader)";
    return false;
  }
  if (glVersion_ < 43) {
    error = "OpenGL " + version_ + " on " + renderer_ + " is older than 4.3 (the kernels use GLSL 4.30 and shader storage buffers)";
    return false;
  }
  return true;
}

bool GlContext::makeCurrent() const {
  if (!eglContext_) return true;
  return eglMakeCurrent(static_cast<EGLDisplay>(eglDisplay_), EGL_NO_SURFACE, EGL_NO_SURFACE,
                        static_cast<EGLContext>(eglContext_)) == EGL_TRUE;
}

GlContext::~GlContext() {
  if (eglContext_) {
    EGLDisplay dpy = static_cast<EGLDisplay>(eglDisplay_);
    if (eglGetCurrentContext() == static_cast<EGLContext>(eglContext_))
      eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(dpy, static_cast<EGLContext>(eglContext_));
  }
  if (terminateDisplay_ && eglDisplay_) eglTerminate(static_cast<EGLDisplay>(eglDisplay_));
}

}  // namespace sp::gpu
