// DarkSheet core: the transfer function (colour and opacity tables over rho or log10 rho),
// its validation and its lookup, shared by the exact reference renderer, the CPU model of
// the overflow grid and the GPU engine (which samples the same tables in its shaders).
#pragma once

#include <glm/vec3.hpp>

#include <cstddef>
#include <vector>

namespace darksheet
{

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
  std::vector<glm::vec3> Colors; ///< RGB in [0,1], at least 2 entries
  std::vector<float> Opacities;  ///< in [0,1], at least 2 entries
  double ScalarOpacityUnitDistance = 1.0;
};

/// Checks the transfer function (>= 2 colours and opacities, RangeMax > RangeMin, unit
/// distance > 0, finite values); throws darksheet::Error otherwise.
void ValidateTransferFunction(const TransferFunction& transferFunction);

/// Colour and opacity for a (summed) density rho > 0: the scalar s = rho or log10(rho)
/// (TransferFunction::Scale) looked up in the colour and opacity tables (linear
/// interpolation between equally spaced entries over [RangeMin, RangeMax], clamped
/// outside).
void LookupTransferFunction(
  const TransferFunction& transferFunction, double density, glm::dvec3& color, double& opacity);

/// LookupTransferFunction in two steps, for batches: the scalars of densities (rho, or its
/// log10 through LaneLog10 of Core/Render/LaneMath.h, the same bits as one at a time), then
/// the tables at a scalar.
void TransferScalars(
  const TransferFunction& transferFunction, const double* density, double* scalar, std::size_t count);
void LookupTransferFunctionAt(
  const TransferFunction& transferFunction, double scalar, glm::dvec3& color, double& opacity);

/// A density below which LookupTransferFunction gives opacity exactly 0 (0 when there is
/// no such range): the scalar then falls where the opacity table's leading zeros meet, with
/// a margin far above the rounding of log10 and of the table coordinate. Compositing skips
/// such intervals without a lookup; they add exactly nothing.
double TransparentDensityBound(const TransferFunction& transferFunction);

} // namespace darksheet
