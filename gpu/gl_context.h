#pragma once
// An OpenGL 4.3+ context for the compute kernels: either a headless EGL
// context of its own (Mesa surfaceless platform first, then the EGL device
// platform used by NVIDIA's driver), or a wrapper around a context that some
// other code (the Qt app) already made current. No GL state lives in globals:
// everything a solver needs is reached through this object.
#include <memory>
#include <string>

namespace sp::gpu {

class GlContext {
 public:
  /// A headless context, made current on the calling thread: the first
  /// hardware renderer among the surfaceless display and the EGL devices (in
  /// that order), else the first software one (llvmpipe). Returns null and
  /// sets `error` (what was tried and why each failed) when no EGL display
  /// can be opened or no context has OpenGL 4.3 compute shaders.
  static std::unique_ptr<GlContext> createHeadless(std::string& error);
  /// Wraps the context current on this thread (e.g. QOpenGLWidget's, after
  /// makeCurrent()). The wrapper never destroys it. Null + error when there is
  /// no current context or it lacks 4.3 compute.
  static std::unique_ptr<GlContext> wrapCurrent(std::string& error);

  /// True if any EGL display (surfaceless, device or default) can be
  /// initialised; `why` says what failed otherwise. Tests skip on false only.
  static bool anyEglDisplay(std::string& why);

  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  /// Makes the context current again (a no-op for a wrapped context, whose
  /// owner is responsible for that). False if EGL refused.
  bool makeCurrent() const;
  bool ownsContext() const { return eglContext_ != nullptr; }

  const std::string& renderer() const { return renderer_; }  // GL_RENDERER
  const std::string& version() const { return version_; }    // GL_VERSION
  const std::string& platform() const { return platform_; }  // "EGL surfaceless", "EGL device 0", "current context"
  /// "llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6"
  std::string description() const { return renderer_ + ", OpenGL " + version_; }
  int glVersion() const { return glVersion_; }  // 45 for 4.5

 private:
  GlContext() = default;
  /// Reads GL_RENDERER/GL_VERSION and checks for 4.3 compute.
  bool queryCurrent(std::string& error);

  void* eglDisplay_ = nullptr;  // EGLDisplay
  void* eglContext_ = nullptr;  // EGLContext; null when wrapping
  bool terminateDisplay_ = false;
  std::string renderer_, version_, platform_;
  int glVersion_ = 0;
};

}  // namespace sp::gpu
