// DarkSheet core: emission-absorption compositing of density events (see Compositing.h).
#include "Core/Render/Compositing.h"

#include <algorithm>
#include <cmath>

namespace darksheet
{
namespace
{

/// Compositing stops once the accumulated opacity exceeds this (see the header).
constexpr double OpaqueThreshold = 1.0 - 1e-6;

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
  const double segmentAlpha = o >= 1.0 ? 1.0
    : o <= 0.0                         ? 0.0
               : 1.0 - std::pow(1.0 - o, length / tf.ScalarOpacityUnitDistance);
  const double weight = (1.0 - alpha) * segmentAlpha;
  color += weight * c;
  alpha += weight;
}

bool IsOpaque(double alpha)
{
  return alpha > OpaqueThreshold;
}

glm::dvec4 CompositeEvents(std::vector<DensityEvent>& events, const TransferFunction& tf)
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
        CompositeInterval(length, rho, tf, color, alpha);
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

} // namespace darksheet
