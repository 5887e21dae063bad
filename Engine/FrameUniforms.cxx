// DarkSheet GL engine: see FrameUniforms.h.
#include "FrameUniforms.h"

#include "Core/Render/OverflowGridRules.h"
#include "EngineLayout.h"
#include "GL/ShaderLibrary.h"

#include <cmath>

namespace darksheet
{

void SetCameraUniforms(const ShaderProgram& program, const CameraFrame& f, const Tile& tile)
{
  glUniform2i(program.Uniform("uTileOrigin"), tile.X, tile.Y);
  glUniform2i(program.Uniform("uTileSize"), tile.Width, tile.Height);
  // Whole-image NDC -> the tile's: x_tile = x * W / w + (W - 2 x0 - w) / w (exactly 1 and 0
  // for the whole image).
  glUniform2f(program.Uniform("uNdcScale"), static_cast<float>(f.Width) / tile.Width,
    static_cast<float>(f.Height) / tile.Height);
  glUniform2f(program.Uniform("uNdcOffset"),
    static_cast<float>(f.Width - 2 * tile.X - tile.Width) / tile.Width,
    static_cast<float>(f.Height - 2 * tile.Y - tile.Height) / tile.Height);
  glUniform2i(program.Uniform("uImageSize"), f.Width, f.Height);
  glUniform2f(program.Uniform("uHalfExtent"), static_cast<float>(f.HalfWidth),
    static_cast<float>(f.HalfHeight));
  glUniform1i(program.Uniform("uParallel"), f.Parallel ? 1 : 0);
  glUniform3d(program.Uniform("uEye"), f.Eye.x, f.Eye.y, f.Eye.z);
  glUniform3d(program.Uniform("uRight"), f.Right.x, f.Right.y, f.Right.z);
  glUniform3d(program.Uniform("uUp"), f.Up.x, f.Up.y, f.Up.z);
  glUniform3d(program.Uniform("uForward"), f.Forward.x, f.Forward.y, f.Forward.z);
  glUniform1f(program.Uniform("uPixelSize"), static_cast<float>(2.0 * f.HalfHeight / f.Height));
}

void SetBrickUniforms(const ShaderProgram& program, const CameraFrame& frame, const RayBrick& brick)
{
  GLfloat planes[6][4] = {};
  int count = 0;
  if (brick.Enabled)
  {
    for (int a = 0; a < 3; ++a)
    {
      const glm::dvec3 normal(frame.Right[a], frame.Up[a], frame.Forward[a]);
      const double faces[2] = { brick.Max[a], brick.Min[a] };
      for (int side = 0; side < 2; ++side)
      {
        if (!std::isfinite(faces[side]))
        {
          continue; // an outer face: unbounded
        }
        const double sign = side == 0 ? 1.0 : -1.0; // x_a <= max, -x_a <= -min
        const double offset = sign * (faces[side] - frame.Eye[a]);
        for (int c = 0; c < 3; ++c)
        {
          planes[count][c] = static_cast<GLfloat>(sign * normal[c]);
        }
        planes[count][3] = static_cast<GLfloat>(offset);
        ++count;
      }
    }
  }
  glUniform1i(program.Uniform("uBrickPlanes"), count);
  glUniform4fv(program.Uniform("uBrickPlane"), 6, &planes[0][0]);
}

void SetSliceUniforms(
  const ShaderProgram& program, int slices, const CameraFrame& frame, const SliceScene& scene)
{
  double nearest = 0.0, farthest = 1.0;
  BoxDepthRange(frame, scene.Lo, scene.Hi, nearest, farthest);
  glUniform1i(program.Uniform("uSlices"), slices);
  glUniform1ui(
    program.Uniform("uSliceMapOffset"), static_cast<GLuint>(layout::SliceMapOffset(slices)));
  glUniform1ui(program.Uniform("uSliceFenceOffset"),
    static_cast<GLuint>(layout::SliceMapOffset(slices) + layout::SliceMapFloats(slices)));
  glUniform1i(program.Uniform("uSliceFenceLevels"), layout::SliceFenceLevels(slices));
  glUniform1ui(
    program.Uniform("uGridRecord"), static_cast<GLuint>(layout::GridFloatsPerPixel(slices)));
  glUniform1f(program.Uniform("uHistNear"), static_cast<float>(nearest));
  glUniform1f(program.Uniform("uHistFar"), static_cast<float>(farthest));
  glUniform1f(program.Uniform("uSliceAdapt"), static_cast<float>(overflow::SliceAdaptation));
  // depthrange.frag's fixed-point mass unit: 2^-16 of the typical density's column over
  // the depth range (a typical bin sums ~1000 units; sums wrap only far beyond any halo).
  const double unit = scene.TypicalDensity * (farthest - nearest) / 65536.0;
  glUniform1f(program.Uniform("uMassUnit"),
    static_cast<float>(std::isfinite(unit) && unit > 1e-30 ? unit : 1e-30));
}

} // namespace darksheet
