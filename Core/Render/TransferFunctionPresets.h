// DarkSheet core: named transfer-function presets, shared by the VTK classes and the
// headless renderer so that every front end shows the same default image.
#pragma once

#include "Core/Render/TransferFunction.h"

#include <string>
#include <vector>

namespace darksheet
{

/// One node of a preset: position in log10(rho / mean density), colour and the opacity of
/// a slab one Lagrangian spacing thick.
struct PresetNode
{
  double LogOverdensity;
  double R, G, B;
  double Opacity;
};

/// "cosmic-web" (the default): voids clear, sheets purple, filaments orange, halo cores
/// near white; on log10 density from a little below the mean to 10^3.5 times it.
/// "column": grey ramp. Throws darksheet::Error for an unknown name.
const std::vector<PresetNode>& TransferFunctionPreset(const std::string& name);

/// The preset sampled into tables on log10(rho), for a mesh of mean density
/// `meanDensity` and Lagrangian spacing `spacing` (the opacity unit distance). Nodes are
/// interpolated linearly in RGB and opacity, as vtkColorTransferFunction and
/// vtkPiecewiseFunction do, so the VTK path and this one agree.
TransferFunction SampleTransferFunctionPreset(
  const std::string& name, double meanDensity, double spacing, int tableSize = 4096);

} // namespace darksheet
