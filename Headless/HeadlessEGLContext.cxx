#include "HeadlessEGLContext.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <sstream>
#include <utility>
#include <vector>

namespace darksheet
{
namespace
{

std::string EGLErrorName(EGLint code)
{
  switch (code)
  {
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
    default:
    {
      std::ostringstream s;
      s << "EGL error 0x" << std::hex << code;
      return s.str();
    }
  }
}

bool HasExtension(const char* list, const char* name)
{
  if (!list)
  {
    return false;
  }
  const std::size_t length = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += length)
  {
    const bool startOk = p == list || p[-1] == ' ';
    const bool endOk = p[length] == ' ' || p[length] == '\0';
    if (startOk && endOk)
    {
      return true;
    }
  }
  return false;
}

/// Initialises `display` and creates a context on it; on failure
/// and appends the reason to `log`.
bool TryDisplay(EGLDisplay display, const std::string& name,
  const HeadlessEGLContext::Options& options, EGLContext& context, int& major, int& minor,
  std::string& log)
{
  if (display == EGL_NO_DISPLAY)
  {
    log += name + ": no display; ";
    return false;
  }
  EGLint eglMajor = 0, eglMinor = 0;
  if (!eglInitialize(display, &eglMajor, &eglMinor))
  {
    log += name + ": eglInitialize failed (" + EGLErrorName(eglGetError()) + "); ";
    return false;
  }
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (!HasExtension(extensions, "EGL_KHR_surfaceless_context"))
  {
    log += name + ": EGL_KHR_surfaceless_context missing; ";
    // No eglTerminate: the display is shared with any other context on it.
    return false;
  }
  if (!eglBindAPI(options.OpenGLES ? EGL_OPENGL_ES_API : EGL_OPENGL_API))
  {
    log += name +
      (options.OpenGLES ? ": eglBindAPI(EGL_OPENGL_ES_API) failed; "
                        : ": eglBindAPI(EGL_OPENGL_API) failed, no desktop OpenGL; ");
    // No eglTerminate: the display is shared with any other context on it.
    return false;
  }
  // A config is only needed for surfaces; pick one anyway where the display has one
  // (older NVIDIA drivers lack EGL_KHR_no_config_context).
  EGLConfig config = nullptr;
  const EGLint configAttributes[] = { EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
    options.OpenGLES ? EGL_OPENGL_ES3_BIT : EGL_OPENGL_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8,
    EGL_BLUE_SIZE, 8, EGL_NONE };
  EGLint configCount = 0;
  if (!eglChooseConfig(display, configAttributes, &config, 1, &configCount) || configCount < 1)
  {
    config = nullptr;
    if (!HasExtension(extensions, "EGL_KHR_no_config_context"))
    {
      log += name + ": no OpenGL config and no EGL_KHR_no_config_context; ";
      // No eglTerminate: the display is shared with any other context on it.
      return false;
    }
  }
  std::vector<std::pair<int, int>> versions;
  if (options.Major > 0)
  {
    versions.emplace_back(options.Major, options.Minor);
  }
  else
  {
    versions = options.OpenGLES ? std::vector<std::pair<int, int>>{ { 3, 2 }, { 3, 1 }, { 3, 0 } }
                                : std::vector<std::pair<int, int>>{ { 4, 6 }, { 4, 5 }, { 4, 3 } };
  }
  for (const auto& version : versions)
  {
    std::vector<EGLint> attributes = { EGL_CONTEXT_MAJOR_VERSION, version.first,
      EGL_CONTEXT_MINOR_VERSION, version.second };
    if (!options.OpenGLES && (version.first > 3 || (version.first == 3 && version.second >= 2)))
    {
      attributes.push_back(EGL_CONTEXT_OPENGL_PROFILE_MASK);
      attributes.push_back(options.CoreProfile ? EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT
                                               : EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT);
    }
    if (options.Debug)
    {
      attributes.push_back(EGL_CONTEXT_OPENGL_DEBUG);
      attributes.push_back(EGL_TRUE);
    }
    attributes.push_back(EGL_NONE);
    context = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes.data());
    if (context != EGL_NO_CONTEXT)
    {
      if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context))
      {
        log += name + ": eglMakeCurrent(no surface) failed (" + EGLErrorName(eglGetError()) + "); ";
        eglDestroyContext(display, context);
        context = EGL_NO_CONTEXT;
        continue;
      }
      major = version.first;
      minor = version.second;
      return true;
    }
    std::ostringstream s;
    s << name << ": eglCreateContext(" << version.first << "." << version.second
      << (options.OpenGLES         ? " ES"
             : options.CoreProfile ? " core"
                                   : " compatibility")
      << ") failed (" << EGLErrorName(eglGetError()) << "); ";
    log += s.str();
  }
  // No eglTerminate: the display is shared with any other context on it.
  return false;
}

} // namespace

HeadlessEGLContext::~HeadlessEGLContext()
{
  this->Destroy();
}

bool HeadlessEGLContext::Create(const Options& options, std::string& error)
{
  this->Destroy();
  this->ES = options.OpenGLES;
  std::string log;
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
    eglGetProcAddress("eglGetPlatformDisplayEXT"));
  EGLContext context = EGL_NO_CONTEXT;

  // 1. Device platform.
  if (options.TryDevicePlatform && getPlatformDisplay &&
    HasExtension(client, "EGL_EXT_device_enumeration") &&
    HasExtension(client, "EGL_EXT_platform_device"))
  {
    auto queryDevices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    EGLint count = 0;
    if (queryDevices && queryDevices(0, nullptr, &count) && count > 0)
    {
      std::vector<EGLDeviceEXT> devices(count);
      queryDevices(count, devices.data(), &count);
      for (EGLint d = 0; d < count; ++d)
      {
        const std::string name = "EGL device " + std::to_string(d) + " (EGL_EXT_platform_device)";
        EGLDisplay display = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[d], nullptr);
        if (TryDisplay(display, name, options, context, this->Major, this->Minor, log))
        {
          this->Display = display;
          this->Context = context;
          this->Platform = name;
          return true;
        }
      }
    }
    else
    {
      log += "device platform: no EGL devices; ";
    }
  }
  else if (options.TryDevicePlatform)
  {
    log += "device platform: EGL_EXT_device_enumeration/EGL_EXT_platform_device missing; ";
  }

  // 2. Mesa surfaceless.
  if (options.TrySurfacelessPlatform && getPlatformDisplay &&
    HasExtension(client, "EGL_MESA_platform_surfaceless"))
  {
    EGLDisplay display =
      getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (TryDisplay(display, "Mesa surfaceless", options, context, this->Major, this->Minor, log))
    {
      this->Display = display;
      this->Context = context;
      this->Platform = "Mesa surfaceless (EGL_MESA_platform_surfaceless)";
      return true;
    }
  }
  else if (options.TrySurfacelessPlatform)
  {
    log += "surfaceless: EGL_MESA_platform_surfaceless missing; ";
  }

  // 3. Default display (may need a window system; last resort).
  {
    EGLDisplay display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (TryDisplay(display, "EGL_DEFAULT_DISPLAY", options, context, this->Major, this->Minor, log))
    {
      this->Display = display;
      this->Context = context;
      this->Platform = "EGL_DEFAULT_DISPLAY";
      return true;
    }
  }
  error = "HeadlessEGLContext: no headless OpenGL context: " + log;
  return false;
}

bool HeadlessEGLContext::MakeCurrent()
{
  // eglMakeCurrent binds for the thread's current client API (EGL 1.4), so select ours.
  return this->Context && eglBindAPI(this->ES ? EGL_OPENGL_ES_API : EGL_OPENGL_API) &&
    eglMakeCurrent(this->Display, EGL_NO_SURFACE, EGL_NO_SURFACE, this->Context) == EGL_TRUE;
}

void HeadlessEGLContext::ReleaseCurrent()
{
  if (this->Display)
  {
    eglMakeCurrent(this->Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
}

void HeadlessEGLContext::Destroy()
{
  if (this->Context)
  {
    if (eglGetCurrentContext() == this->Context)
    {
      eglMakeCurrent(this->Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    eglDestroyContext(this->Display, this->Context);
  }
  // eglTerminate is reference-less: another HeadlessEGLContext on the same display (EGL
  // hands out one EGLDisplay per platform/device) would lose its context. Leave the
  // display initialised; EGL releases it at process exit.
  this->Context = nullptr;
  this->Display = nullptr;
  this->Platform.clear();
  this->Major = this->Minor = 0;
}

} // namespace darksheet
