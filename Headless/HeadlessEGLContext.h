// DarkSheet GL engine: a headless desktop-OpenGL context through EGL, no window, no X.
//
// Plain C++ (no VTK, no EGL types in this header). Used by the GL tests and meant for the
// headless renderer. Create() tries, in order:
//  1. the EGL device platform (EGL_EXT_device_enumeration + EGL_EXT_platform_device):
//     each device eglQueryDevicesEXT lists, first to initialise wins (NVIDIA GPU servers;
//     Mesa lists its devices here too);
//  2. Mesa's surfaceless platform (EGL_MESA_platform_surfaceless; llvmpipe on CI);
//  3. EGL_DEFAULT_DISPLAY, as a last resort.
// On the display it binds EGL_OPENGL_API and creates a core-profile context of the
// requested version (or the first of 4.6, 4.5, 4.3 that works), made current with no
// surface (EGL_KHR_surfaceless_context). Render into your own framebuffer objects.
#pragma once

#include <string>

namespace darksheet
{

class HeadlessEGLContext
{
public:
  struct Options
  {
    /// Requested GL version; Major = 0 tries 4.6, 4.5 then 4.3 and takes the first.
    int Major = 0;
    int Minor = 0;
    bool CoreProfile = true;
    bool Debug = false; ///< EGL_CONTEXT_OPENGL_DEBUG
    /// An OpenGL ES context instead (eglBindAPI(EGL_OPENGL_ES_API); Major = 0 tries 3.2,
    /// 3.1, 3.0). Mostly for tests of what a GL-4.3 engine says on a context it cannot use.
    bool OpenGLES = false;
    bool TryDevicePlatform = true;
    bool TrySurfacelessPlatform = true;
  };

  HeadlessEGLContext() = default;
  ~HeadlessEGLContext(); ///< destroys the context (the EGLDisplay stays initialised: it is shared)
  HeadlessEGLContext(const HeadlessEGLContext&) = delete;
  HeadlessEGLContext& operator=(const HeadlessEGLContext&) = delete;

  /// Creates the context and makes it current on this thread. Returns false with `error`
  /// listing what each platform said (e.g. "surfaceless: eglCreateContext(3.3 core) failed
  /// (EGL_BAD_MATCH)").
  bool Create(const Options& options, std::string& error);
  bool Create(std::string& error) { return this->Create(Options(), error); }

  bool MakeCurrent();    ///< on the calling thread (binds this context's client API first)
  void ReleaseCurrent(); ///< leaves no context current on the calling thread
  void Destroy();
  bool IsValid() const { return this->Context != nullptr; }

  /// e.g. "EGL device 0 (EGL_EXT_platform_device)" or "Mesa surfaceless".
  const std::string& GetPlatformDescription() const { return this->Platform; }
  int GetMajor() const { return this->Major; }
  int GetMinor() const { return this->Minor; }

private:
  void* Display = nullptr; // EGLDisplay
  void* Context = nullptr; // EGLContext
  std::string Platform;
  int Major = 0;
  int Minor = 0;
  bool ES = false;
};

} // namespace darksheet
