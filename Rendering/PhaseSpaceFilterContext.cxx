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
/// Whether VTK's render window can open its display here: the test ParaView makes before
/// it trusts a rank's OpenGL (vtkPVRenderingCapabilitiesInformation), since VTK's X window
/// aborts instead of failing when the display does not answer.
bool WindowSystemAnswers(std::string& why)
{
#if defined(VTK_USE_X)
  Display* display = XOpenDisplay(nullptr);
  if (!display)
  {
    const char* name = std::getenv("DISPLAY");
    why = std::string("no X display answers (DISPLAY=") + (name ? name : "") + ")";
    return false;
  }
  XCloseDisplay(display);
#else
  (void)why;
#endif
  return true;
}
} // namespace

PhaseSpaceFilterContext::PhaseSpaceFilterContext() = default;

PhaseSpaceFilterContext::~PhaseSpaceFilterContext() = default;

bool PhaseSpaceFilterContext::Exists() const
{
  return this->Window || this->Headless;
}

bool PhaseSpaceFilterContext::MakeCurrent(std::string& error)
{
  if (!this->Exists() && !this->Create(error))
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
  if (WindowSystemAnswers(why))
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
