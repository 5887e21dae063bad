// DarkSheet GL engine: the uniforms every pass shares: the camera and tile, and the
// overflow grid's slices and depth bins.
#pragma once

#include "Core/Render/Camera.h"
#include "Core/Render/RayBrick.h"
#include "FramePlan.h"

#include <glm/vec3.hpp>

namespace darksheet
{

class ShaderProgram;

/// The whole image's camera (rays through its pixel centres) and the tile the raster
/// covers (Documentation/engine.md, "Tiles").
void SetCameraUniforms(const ShaderProgram& program, const CameraFrame& frame, const Tile& tile);

/// The brick's finite faces as view-space half-spaces (uBrickPlanes, uBrickPlane; none
/// when the brick is disabled): world x_a <= c is (Right_a, Up_a, Forward_a) . v <= c - Eye_a
/// for the eye-relative view-space point v, x_a >= c the same negated.
void SetBrickUniforms(const ShaderProgram& program, const CameraFrame& frame, const RayBrick& brick);

/// What the slice placement needs besides the slice count: the mesh bounds, whose depth
/// range the bins span, and its typical density, the fixed-point mass unit's scale.
struct SliceScene
{
  glm::dvec3 Lo{ 0.0 }, Hi{ 0.0 };
  double TypicalDensity = 1.0;
};

/// Slices and the slice placement's depth bins: the mesh bounds' range of ray parameters
/// (perspective: distance from the eye; parallel: depth from the camera plane).
void SetSliceUniforms(
  const ShaderProgram& program, int slices, const CameraFrame& frame, const SliceScene& scene);

} // namespace darksheet
