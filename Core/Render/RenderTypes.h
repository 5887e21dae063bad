// DarkSheet core: what a render computes (RenderMode) and produces (Image), shared by the
// exact CPU reference renderer and the GPU engine. It includes the two inputs of every
// render, the camera (Camera.h) and the transfer function (TransferFunction.h). No VTK
// types: the VTK adapters fill these from vtkCamera and vtkVolumeProperty.
#pragma once

#include "Core/Render/Camera.h"
#include "Core/Render/TransferFunction.h"

#include <glm/vec4.hpp>

#include <vector>

namespace darksheet
{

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
