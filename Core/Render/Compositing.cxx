// DarkSheet core: emission-absorption compositing of density events (see Compositing.h).
#include "Core/Render/Compositing.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace darksheet
{
namespace
{

/// Compositing stops once the accumulated opacity exceeds this (see the header).
constexpr double OpaqueThreshold = 1.0 - 1e-6;

/// TransferFunctionMemo: 2^MemoBits direct-mapped slots (48 KiB, within a core's L2).
constexpr int MemoBits = 10;
constexpr std::size_t MemoSize = std::size_t(1) << MemoBits;

/// Running sum with Neumaier compensation: densities across caustics span many decades,
/// and a plain sum would lose a small stream after a huge one entered and left.
struct CompensatedSum
{
  double Sum = 0.0;
  double Compensation = 0.0;

  void Add(double value)
  {
    const double total = this->Sum + value;
    if (std::abs(this->Sum) >= std::abs(value))
    {
      this->Compensation += (this->Sum - total) + value;
    }
    else
    {
      this->Compensation += (value - total) + this->Sum;
    }
    this->Sum = total;
  }
  double Value() const { return this->Sum + this->Compensation; }
};

/// CompositeInterval once the transfer function was looked up: (c, o) at the density.
void CompositeLookedUp(double length, const glm::dvec3& c, double o, double unitDistance,
  glm::dvec3& color, double& alpha)
{
  const double segmentAlpha = o >= 1.0 ? 1.0
    : o <= 0.0                         ? 0.0
                                       : 1.0 - std::pow(1.0 - o, length / unitDistance);
  const double weight = (1.0 - alpha) * segmentAlpha;
  color += weight * c;
  alpha += weight;
}

} // namespace

void CompositeInterval(
  double length, double rho, const TransferFunction& tf, glm::dvec3& color, double& alpha)
{
  if (!(length > 0.0) || !(rho > 0.0))
  {
    return;
  }
  glm::dvec3 c;
  double o = 0.0;
  LookupTransferFunction(tf, rho, c, o);
  CompositeLookedUp(length, c, o, tf.ScalarOpacityUnitDistance, color, alpha);
}

bool IsOpaque(double alpha)
{
  return alpha > OpaqueThreshold;
}

namespace
{

/// Sorts and composites (file comment); lookup(rho, c, o) is the transfer function.
template <typename Lookup>
glm::dvec4 SortAndComposite(std::vector<DensityEvent>& events, double unitDistance, Lookup&& lookup)
{
  std::sort(events.begin(), events.end(),
    [](const DensityEvent& a, const DensityEvent& b)
    { return a.T < b.T || (a.T == b.T && a.Delta < b.Delta); });
  glm::dvec3 color(0.0);
  double alpha = 0.0;
  CompensatedSum density;
  int open = 0; // tets the ray is inside: at zero the sum is reset to exactly zero
  for (std::size_t k = 0; k < events.size(); ++k)
  {
    if (k > 0 && open > 0)
    {
      const double length = events[k].T - events[k - 1].T;
      const double rho = std::max(density.Value(), 0.0); // clamp rounding residue
      if (length > 0.0 && rho > 0.0)
      {
        glm::dvec3 c;
        double o = 0.0;
        lookup(rho, c, o);
        CompositeLookedUp(length, c, o, unitDistance, color, alpha);
        if (alpha > OpaqueThreshold)
        {
          break;
        }
      }
    }
    open += events[k].Delta > 0.0 ? 1 : (events[k].Delta < 0.0 ? -1 : 0);
    if (open <= 0)
    {
      open = 0;
      density = CompensatedSum();
    }
    else
    {
      density.Add(events[k].Delta);
    }
  }
  return { color, alpha };
}

} // namespace

glm::dvec4 CompositeEvents(std::vector<DensityEvent>& events, const TransferFunction& tf)
{
  return SortAndComposite(events, tf.ScalarOpacityUnitDistance,
    [&](double rho, glm::dvec3& c, double& o) { LookupTransferFunction(tf, rho, c, o); });
}

glm::dvec4 CompositeEvents(std::vector<DensityEvent>& events, TransferFunctionMemo& memo)
{
  return SortAndComposite(events, memo.UnitDistance(),
    [&](double rho, glm::dvec3& c, double& o) { memo.Lookup(rho, c, o); });
}

void TransferFunctionMemo::Reset(const TransferFunction& transferFunction)
{
  this->Transfer = &transferFunction;
  const Entry empty{ std::numeric_limits<double>::quiet_NaN(), 0.0, glm::dvec3(0.0) };
  this->Entries.assign(MemoSize, empty); // NaN never equals a density: every slot misses
}

void TransferFunctionMemo::Lookup(double density, glm::dvec3& color, double& opacity)
{
  std::uint64_t bits = 0;
  std::memcpy(&bits, &density, sizeof bits);
  Entry& entry = this->Entries[(bits * 0x9E3779B97F4A7C15ull) >> (64 - MemoBits)];
  if (!(entry.Density == density))
  {
    entry.Density = density;
    LookupTransferFunction(*this->Transfer, density, entry.Color, entry.Opacity);
  }
  color = entry.Color;
  opacity = entry.Opacity;
}

} // namespace darksheet
