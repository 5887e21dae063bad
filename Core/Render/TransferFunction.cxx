// DarkSheet core: transfer-function validation and lookup (see TransferFunction.h).
#include "Core/Render/TransferFunction.h"

#include "Core/Common/Error.h"
#include "Core/Render/LaneMath.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace darksheet
{
namespace
{

double Interpolate(const std::vector<float>& table, double x)
{
  const int last = static_cast<int>(table.size()) - 1;
  const int index = std::min(static_cast<int>(x), last - 1);
  const double fraction = x - index;
  return table[index] * (1.0 - fraction) + table[index + 1] * fraction;
}

glm::dvec3 Interpolate(const std::vector<glm::vec3>& table, double x)
{
  const int last = static_cast<int>(table.size()) - 1;
  const int index = std::min(static_cast<int>(x), last - 1);
  const double fraction = x - index;
  return glm::dvec3(table[index]) * (1.0 - fraction) + glm::dvec3(table[index + 1]) * fraction;
}

/// Maps scalar s to a clamped table coordinate in [0, size - 1].
double TableCoordinate(const TransferFunction& tf, double scalar, std::size_t size)
{
  const double unit = (scalar - tf.RangeMin) / (tf.RangeMax - tf.RangeMin);
  const double x = unit * static_cast<double>(size - 1);
  if (!(x > 0.0)) // also catches NaN and -inf (log10 of 0)
  {
    return 0.0;
  }
  return std::min(x, static_cast<double>(size - 1));
}

} // namespace

void ValidateTransferFunction(const TransferFunction& tf)
{
  if (tf.Colors.size() < 2 || tf.Opacities.size() < 2)
  {
    throw Error("RenderReference: the transfer function needs at least 2 colour and 2 opacity "
                "entries, got " +
      std::to_string(tf.Colors.size()) + " and " + std::to_string(tf.Opacities.size()));
  }
  if (!std::isfinite(tf.RangeMin) || !std::isfinite(tf.RangeMax) || !(tf.RangeMax > tf.RangeMin))
  {
    throw Error("RenderReference: the transfer function range must be finite with max > min, "
                "got [" +
      DescribeNumber(tf.RangeMin) + ", " + DescribeNumber(tf.RangeMax) + "]");
  }
  if (!(tf.ScalarOpacityUnitDistance > 0.0) || !std::isfinite(tf.ScalarOpacityUnitDistance))
  {
    throw Error("RenderReference: ScalarOpacityUnitDistance must be positive, got " +
      DescribeNumber(tf.ScalarOpacityUnitDistance));
  }
}

void LookupTransferFunction(
  const TransferFunction& tf, double density, glm::dvec3& color, double& opacity)
{
  const double scalar = tf.Scale == ScalarScale::Log10 ? LaneLog10(density) : density;
  LookupTransferFunctionAt(tf, scalar, color, opacity);
}

void TransferScalars(const TransferFunction& tf, const double* density, double* scalar, std::size_t count)
{
  if (tf.Scale == ScalarScale::Log10)
  {
    LaneLog10(density, scalar, count);
    return;
  }
  std::copy(density, density + count, scalar);
}

void LookupTransferFunctionAt(
  const TransferFunction& tf, double scalar, glm::dvec3& color, double& opacity)
{
  color = Interpolate(tf.Colors, TableCoordinate(tf, scalar, tf.Colors.size()));
  opacity = Interpolate(tf.Opacities, TableCoordinate(tf, scalar, tf.Opacities.size()));
}

double TransparentDensityBound(const TransferFunction& tf)
{
  const std::size_t size = tf.Opacities.size();
  std::size_t zeros = 0;
  while (zeros < size && tf.Opacities[zeros] == 0.0f)
  {
    ++zeros;
  }
  if (zeros == 0 || size < 2)
  {
    return 0.0;
  }
  // Table coordinates x < reach interpolate between two zero entries (or take entry 0,
  // where x clamps to 0): Interpolate reads entries floor(x) and floor(x) + 1 <= zeros - 1.
  const double reach = static_cast<double>(zeros - 1);
  const double scalar = tf.RangeMin + (tf.RangeMax - tf.RangeMin) * (reach / static_cast<double>(size - 1));
  // Margin 1e-9 of the range: log10, the subtraction and the scaling round by about 1e-16
  // relative, so a density below the bound has its coordinate strictly below `reach`.
  const double margin = 1e-9 * std::max(1.0, std::abs(tf.RangeMax) + std::abs(tf.RangeMin));
  const double bound = tf.Scale == ScalarScale::Log10 ? std::pow(10.0, scalar - margin) * (1.0 - 1e-12)
                                                      : scalar - margin;
  return std::isfinite(bound) && bound > 0.0 ? bound : 0.0;
}

} // namespace darksheet
