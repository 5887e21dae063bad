// DarkSheet GL engine: what the passes of one tile share: the frame's settings and
// camera, the tile, what the rasterizer draws in it and the scene the slices span.
#pragma once

#include "EngineTypes.h"
#include "FrameUniforms.h"
#include "TetRasterizer.h"

namespace darksheet
{

class TetGeometry;

struct PassFrame
{
  const GPURenderSettings& Settings;
  const CameraFrame& Camera;
  const Tile& Area;
  const TileDraw& Draw;
  const TetGeometry& Geometry;
  const TetRasterizer& Rasterizer;
  SliceScene Scene;
};

/// The uniforms of a tet pass (depth range, k-buffer): camera and tile, the Lagrangian
/// grid, the slices, K and the coverage rule.
void SetTetPassUniforms(const ShaderProgram& program, const PassFrame& frame);

} // namespace darksheet
