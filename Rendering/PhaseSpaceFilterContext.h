// The GL context of a filter that runs DarkSheet's engine outside any view (the mass map,
// vtkPhaseSpaceColumnDensity): a private offscreen VTK render window where an X display
// answers, as ParaView's own windows are; else a headless EGL context (Mesa surfaceless or
// an EGL device: no X at all), so that a pvserver or pvbatch rank without a display still
// makes its part of the map. Why not always EGL: where X answers, the map keeps using a
// context of the same kind as the views' (GLX, made current and released by VTK as its
// windows are), so that nothing changes for the GUI and render views beside it; mixing an
// EGL desktop-GL context into a thread that VTK's GLX windows use is untried here. Why not
// always the window: VTK's X window aborts the process when the display does not answer
// ("bad X server connection. ... Aborting.").
#ifndef PhaseSpaceFilterContext_h
#define PhaseSpaceFilterContext_h

#include "vtkSmartPointer.h"

#include <memory>
#include <string>

class vtkOpenGLRenderWindow;

namespace darksheet
{
class HeadlessEGLContext;
}

class PhaseSpaceFilterContext
{
public:
  PhaseSpaceFilterContext();
  ~PhaseSpaceFilterContext();
  PhaseSpaceFilterContext(const PhaseSpaceFilterContext&) = delete;
  PhaseSpaceFilterContext& operator=(const PhaseSpaceFilterContext&) = delete;

  /// Creates the context on the first call, then makes it current. False with `error` (what
  /// each way said) when neither an X display nor EGL gives one.
  bool MakeCurrent(std::string& error);
  /// Whether it is the headless EGL one (no X display answered).
  bool IsHeadless() const { return this->Headless != nullptr; }
  /// "VTK offscreen window" or the EGL platform's description; empty before MakeCurrent.
  const std::string& Description() const { return this->What; }

private:
  bool Create(std::string& error);

  vtkSmartPointer<vtkOpenGLRenderWindow> Window;
  std::unique_ptr<darksheet::HeadlessEGLContext> Headless;
  std::string What;
};

#endif
