// DarkSheet core: emission-absorption compositing of a ray's density events, exact up to
// floating-point rounding (double precision throughout); the reference renderer composites
// every pixel this way, and the CPU model of the GPU's overflow grid builds on its steps.
//
// Each tet the ray crosses gives events (t_in, +rho) and (t_out, -rho). Sorted, their
// running sum is the exact piecewise-constant multi-stream density on each interval;
// intervals with density <= 0 are empty space. Per non-empty interval of length l and
// density rho, the colour c and opacity o come from the transfer function
// (LookupTransferFunction), alpha = 1 - (1 - o)^(l / ScalarOpacityUnitDistance), computed
// as -expm1(l ln(1 - o) / ScalarOpacityUnitDistance) (alpha = 1
// when o >= 1), composited front to back: C += (1 - A) c alpha, A += (1 - A) alpha.
// expm1, log1p and the look-up's log10 are taken in batches of intervals (LaneMath.h: the
// same bits as one at a time), and intervals whose density is below the transfer
// function's TransparentDensityBound (opacity exactly 0) are skipped.
// Compositing stops once A > 1 - 1e-6, where everything behind can change a channel by less
// than 1e-6. RGBA is premultiplied.
#pragma once

#include "Core/Render/TransferFunction.h"

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <cstdint>
#include <cstring>
#include <vector>

namespace darksheet
{

/// One end of a ray/tet chord: the density changes by Delta at parameter T.
struct DensityEvent
{
  double T;
  double Delta;
};

/// One front-to-back step (file comment): an interval of `length` at density `rho` over the
/// premultiplied (color, alpha) so far. Nothing for length <= 0 or rho <= 0.
void CompositeInterval(double length, double rho, const TransferFunction& transferFunction,
  glm::dvec3& color, double& alpha);

/// True once alpha is past the early-termination threshold (file comment).
bool IsOpaque(double alpha);

/// Sorts `events` in place and composites them front to back (file comment); returns the
/// premultiplied RGBA. The transfer function must be valid.
glm::dvec4 CompositeEvents(
  std::vector<DensityEvent>& events, const TransferFunction& transferFunction);

/// A memo of LookupTransferFunction for one transfer function, for renderers that
/// composite many pixels: a single-stream interval's density is one tet's, which recurs
/// over the pixels that tet covers. Gives exactly the lookup's results. Not thread-safe
/// (one per thread); the transfer function must outlive it and stay unchanged.
class TransferFunctionMemo
{
public:
  /// 2^MemoBits direct-mapped slots (56 KiB, within a core's L2).
  static constexpr int MemoBits = 10;

  /// Forgets every entry and binds the memo to `transferFunction`.
  void Reset(const TransferFunction& transferFunction);
  void Lookup(double density, glm::dvec3& color, double& opacity);
  /// The colour and ln(1 - opacity) / ScalarOpacityUnitDistance (what compositing a
  /// segment needs: its opacity is -expm1(length * that)).
  void LookupForCompositing(double density, glm::dvec3& color, double& logTransmittance)
  {
    const Entry& entry = this->EntryOf(density);
    color = entry.Color;
    logTransmittance = entry.LogTransmittance;
  }
  double UnitDistance() const { return this->Function->ScalarOpacityUnitDistance; }
  const TransferFunction& Transfer() const { return *this->Function; }
  /// TransparentDensityBound of the transfer function.
  double TransparentBelow() const { return this->Bound; }

private:
  struct Entry
  {
    double Density;
    double Opacity;
    double LogTransmittance;
    glm::dvec3 Color;
  };
  /// The entry of `density`, filled by a lookup on a miss. The hit is inline: compositing
  /// asks once per interval.
  Entry& EntryOf(double density)
  {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &density, sizeof bits);
    Entry& entry = this->Entries[(bits * 0x9E3779B97F4A7C15ull) >> (64 - MemoBits)];
    if (!(entry.Density == density))
    {
      this->Fill(entry, density);
    }
    return entry;
  }
  void Fill(Entry& entry, double density);
  const TransferFunction* Function = nullptr;
  double Bound = 0.0;
  std::vector<Entry> Entries; ///< direct-mapped by the density's bits
};

/// CompositeEvents with the lookups through `memo` (bound to the transfer function): the
/// same result, bit for bit.
glm::dvec4 CompositeEvents(std::vector<DensityEvent>& events, TransferFunctionMemo& memo);

} // namespace darksheet
