// DarkSheet GL engine: see PassFrame.h.
#include "PassFrame.h"

#include "GL/ShaderLibrary.h"
#include "TetGeometry.h"

namespace darksheet
{

void SetTetPassUniforms(const ShaderProgram& program, const PassFrame& frame)
{
  SetCameraUniforms(program, frame.Camera, frame.Area);
  SetBrickUniforms(program, frame.Camera,
    frame.Settings.Mode == RenderMode::EmissionAbsorption ? frame.Settings.Brick : RayBrick());
  frame.Geometry.SetUniforms(program);
  SetSliceUniforms(program, frame.Settings.GridSlices, frame.Camera, frame.Scene);
  glUniform1i(program.Uniform("uK"), frame.Settings.K);
  glUniform1i(program.Uniform("uRectCoverage"), frame.Settings.RectangleCoverage ? 1 : 0);
}

} // namespace darksheet
