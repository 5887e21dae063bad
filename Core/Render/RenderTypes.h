// DarkSheet core: camera, transfer function and image types shared by the exact CPU
// reference renderer and (later) the GPU engine. No VTK types: the VTK adapters fill these
// from vtkCamera and vtkVolumeProperty.
#pragma once

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <vector>

namespace darksheet
{

/// A camera with vtkCamera's meaning of each field.
struct Camera
{
  glm::dvec3 Position{ 0.0, 0.0, 1.0 };
  glm::dvec3 FocalPoint{ 0.0, 0.0, 0.0 };
  glm::dvec3 ViewUp{ 0.0, 1.0, 0.0 };
  double ViewAngleDegrees = 30.0; ///< full vertical view angle (perspective)
  bool Parallel = false;
  double ParallelScale = 1.0;     ///< half the image height in world units (parallel)
};

/// The scalar a transfer function is applied to.
enum class ScalarScale
{
  Linear, ///< the summed multi-stream density rho
  Log10   ///< log10(rho)
};

/// A colour and a scalar-opacity transfer function sampled into equally spaced tables over
/// [RangeMin, RangeMax] of the scalar (rho or log10 rho), linearly interpolated between
/// entries and clamped outside the range, as VTK's GPU mappers do with their lookup tables.
///
/// Opacity has VTK's meaning: the opacity of a slab ScalarOpacityUnitDistance thick, so a
/// segment of length l at constant density has alpha = 1 - (1 - o)^(l / unitDistance).
struct TransferFunction
{
  double RangeMin = 0.0;
  double RangeMax = 1.0;
  ScalarScale Scale = ScalarScale::Log10;
  std::vector<glm::vec3> Colors;  ///< RGB in [0,1], at least 2 entries
  std::vector<float> Opacities;   ///< in [0,1], at least 2 entries
  double ScalarOpacityUnitDistance = 1.0;
};

/// What a render computes per pixel.
enum class RenderMode
{
  /// Front-to-back emission-absorption compositing of the exact multi-stream density.
  EmissionAbsorption,
  /// Column density: the integral of rho along the ray (a mass map). With a parallel
  /// camera each pixel holds the exact mass inside its square column divided by the
  /// pixel's area, so the image sums to the mass in view; with a perspective camera it is
  /// the integral along the ray through the pixel centre.
  ColumnDensity
};

/// A float image, rows bottom to top (VTK's order), Width*Height pixels.
struct Image
{
  int Width = 0;
  int Height = 0;
  /// Premultiplied colour and opacity (EmissionAbsorption mode; zero otherwise).
  std::vector<glm::vec4> RGBA;
  /// Column density in code mass / length^2 (both modes: in EmissionAbsorption mode it is
  /// the integral along the ray through the pixel centre).
  std::vector<float> ColumnDensity;
};

} // namespace darksheet
