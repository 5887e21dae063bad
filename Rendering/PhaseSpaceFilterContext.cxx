#include "PhaseSpaceFilterContext.h"

#include "vtkOpenGLRenderWindow.h"
#include "vtkRenderWindow.h"
#include "vtkRenderingOpenGLConfigure.h"

#include "HeadlessEGLContext.h"

#include <cstdlib>

#if defined(VTK_USE_X)
#include <X11/Xlib.h>
#endif

namespace
{
/// A connection to the X display, held while VTK's window opens its own: an X server that
/// resets when its last client leaves (Xvfb without -noreset) refuses a connection made
/// meanwhile, and VTK's window aborts on that.
class DisplayProbe
{
public:
  /// Whether VTK's render window can open its display here: the test ParaView makes before
  /// it trusts a rank's OpenGL (vtkPVRenderingCapabilitiesInformation), since VTK's X
  /// window aborts instead of failing when the display does not answer.
  bool Answers(std::string& why)
  {
#if defined(VTK_USE_X)
    this->Connection = XOpenDisplay(nullptr);
    if (!this->Connection)
    {
      const char* name = std::getenv("DISPLAY");
      why = std::string("no X display answers (DISPLAY=") + (name ? name : "") + ")";
      return false;
    }
#else
    (void)why;
#endif
    return true;
  }

  ~DisplayProbe()
  {
#if defined(VTK_USE_X)
    if (this->Connection)
    {
      XCloseDisplay(this->Connection);
    }
#endif
  }

private:
#if defined(VTK_USE_X)
  Display* Connection = nullptr;
#endif
};
} // namespace

PhaseSpaceFilterContext::PhaseSpaceFilterContext() = default;

PhaseSpaceFilterContext::~PhaseSpaceFilterContext() = default;

bool PhaseSpaceFilterContext::MakeCurrent(std::string& error)
{
  if (!this->Window && !this->Headless && !this->Create(error))
  {
    return false;
  }
  if (this->Headless)
  {
    if (!this->Headless->MakeCurrent())
    {
      error = "eglMakeCurrent failed on the " + this->What + " context";
      return false;
    }
    return true;
  }
  this->Window->MakeCurrent();
  return true;
}

bool PhaseSpaceFilterContext::Create(std::string& error)
{
  std::string why;
  DisplayProbe probe; // closed once the window holds its own connection
  if (probe.Answers(why))
  {
    this->Window = vtkOpenGLRenderWindow::SafeDownCast(vtkSmartPointer<vtkRenderWindow>::New());
    if (!this->Window)
    {
      error = "no OpenGL render window is available in this process";
      return false;
    }
    this->Window->SetOffScreenRendering(1);
    this->Window->SetSize(1, 1);
    this->Window->Initialize();
    this->What = "VTK offscreen window";
    return true;
  }
  auto headless = std::make_unique<darksheet::HeadlessEGLContext>();
  std::string eglError;
  if (!headless->Create(eglError))
  {
    error = why + ", and no headless EGL context: " + eglError;
    return false;
  }
  this->What = headless->GetPlatformDescription() + " (headless EGL: " + why + ")";
  this->Headless = std::move(headless);
  return true;
}
