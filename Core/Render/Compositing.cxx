// DarkSheet core: emission-absorption compositing of density events (see Compositing.h).
#include "Core/Render/Compositing.h"

#include "Core/Render/LaneMath.h"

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

constexpr std::size_t MemoSize = std::size_t(1) << TransferFunctionMemo::MemoBits;

/// Running sum with Neumaier compensation: densities across caustics span many decades,
/// and a plain sum would lose a small stream after a huge one entered and left.
struct CompensatedSum
{
  double Sum = 0.0;
  double Compensation = 0.0;

  void Add(double value)
  {
    const double total = this->Sum + value;
    // Both candidates are computed and one is selected, without a branch: which operand is
    // larger is random along a ray, and a branch on it mispredicts.
    const double ifSumLarger = (this->Sum - total) + value;
    const double ifValueLarger = (value - total) + this->Sum;
    this->Compensation += std::abs(this->Sum) >= std::abs(value) ? ifSumLarger : ifValueLarger;
    this->Sum = total;
  }
  double Value() const { return this->Sum + this->Compensation; }
};

/// ln(1 - o) / unitDistance: a segment of length L has opacity 1 - (1 - o)^(L / unit) =
/// -expm1(L * this), VTK's opacity correction without a pow per segment (the factor is
/// per density, so the memo keeps it) and exact for faint segments, where 1 - pow(...)
/// cancels. -inf for o >= 1 (opaque at any length), 0 for o <= 0.
/// LogTransmittancePerLength given log1p(-o) (unused unless 0 < o < 1).
double LogTransmittanceOf(double o, double log1pOfMinusO, double unitDistance)
{
  return o >= 1.0 ? -std::numeric_limits<double>::infinity()
    : o <= 0.0    ? 0.0
                  : log1pOfMinusO / unitDistance;
}

double LogTransmittancePerLength(double o, double unitDistance)
{
  return LogTransmittanceOf(o, o > 0.0 && o < 1.0 ? LaneLog1p(-o) : 0.0, unitDistance);
}

/// Intervals composited per batch of look-ups and opacities (SortAndComposite).
constexpr std::size_t CompositingChunk = 32;

/// LookupTransferFunction and LogTransmittancePerLength for up to CompositingChunk
/// densities, with the same bits as one at a time (LaneMath.h): log10 and log1p two at a
/// time.
void LookUpBatch(const TransferFunction& tf, const double* rho, std::size_t count,
  glm::dvec3* color, double* logTransmittance)
{
  double scalar[CompositingChunk], opacity[CompositingChunk], minusOpacity[CompositingChunk],
    log1p[CompositingChunk];
  TransferScalars(tf, rho, scalar, count);
  for (std::size_t i = 0; i < count; ++i)
  {
    LookupTransferFunctionAt(tf, scalar[i], color[i], opacity[i]);
    // log1p is taken of every value, so that the batch has no branch; for o outside
    // (0, 1) it is unused (LogTransmittanceOf).
    minusOpacity[i] = opacity[i] > 0.0 && opacity[i] < 1.0 ? -opacity[i] : 0.0;
  }
  LaneLog1p(minusOpacity, log1p, count);
  for (std::size_t i = 0; i < count; ++i)
  {
    logTransmittance[i] = LogTransmittanceOf(opacity[i], log1p[i], tf.ScalarOpacityUnitDistance);
  }
}

/// One front-to-back step with the segment's opacity known.
void AddSegment(double segmentAlpha, const glm::dvec3& c, glm::dvec3& color, double& alpha)
{
  const double weight = (1.0 - alpha) * segmentAlpha;
  color += weight * c;
  alpha += weight;
}

/// CompositeInterval once the transfer function was looked up: colour c and
/// LogTransmittancePerLength at the density; length > 0.
void CompositeLookedUp(
  double length, const glm::dvec3& c, double logTransmittance, glm::dvec3& color, double& alpha)
{
  AddSegment(SegmentOpacity(length * logTransmittance), c, color, alpha);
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
  CompositeLookedUp(length, c, LogTransmittancePerLength(o, tf.ScalarOpacityUnitDistance), color, alpha);
}

bool IsOpaque(double alpha)
{
  return alpha > OpaqueThreshold;
}

namespace
{

/// The order CompositeEvents composites in: by T, then by Delta.
bool EventBefore(const DensityEvent& a, const DensityEvent& b)
{
  return a.T < b.T || (a.T == b.T && a.Delta < b.Delta);
}

/// Lists up to this long are only insertion-sorted; longer ones radix-sorted first.
constexpr std::size_t InsertionSortLimit = 24;

/// Inserts `event` into the sorted list[0, n), which has room at n (a copy: it may be
/// list[n] itself).
void InsertIntoSorted(DensityEvent* list, std::size_t n, const DensityEvent event)
{
  std::size_t j = n;
  for (; j > 0 && EventBefore(event, list[j - 1]); --j)
  {
    list[j] = list[j - 1];
  }
  list[j] = event;
}

void InsertionSortEvents(DensityEvent* events, std::size_t count)
{
  for (std::size_t i = 1; i < count; ++i)
  {
    InsertIntoSorted(events, i, events[i]);
  }
}

/// T rounded to float, as an unsigned key in the same order: sorting by it sorts by T up
/// to ties among depths that round to the same float (both zeros give the same key, as
/// they compare equal).
std::uint32_t OrderedKey(double t)
{
  const float rounded = static_cast<float>(t) + 0.0f; // -0 -> +0
  std::uint32_t bits = 0;
  std::memcpy(&bits, &rounded, sizeof bits);
  return (bits >> 31) ? ~bits : bits | (std::uint32_t(1) << 31);
}

/// The radix sort's 24-bit key of an event, in EventBefore's order up to ties that the
/// insertion sort puts right: the top 23 bits of OrderedKey (a relative depth difference
/// below 2^-14 is left to the insertion sort), then the sign of Delta. Ties of T are
/// common, a tet's exit on the face it shares with the next tet's entry (about a third of
/// the events of a dense pixel), and EventBefore puts the exit first; the sign bit does
/// that here, so the insertion sort only meets the rarer ties.
std::uint32_t RadixKey(const DensityEvent& event)
{
  return ((OrderedKey(event.T) >> 9) << 1) | std::uint32_t(!(event.Delta < 0.0));
}

/// Sorts by EventBefore: an LSD radix sort of (RadixKey, index) words (8 bits per pass,
/// passes where every key has the same digit skipped), then a gather of the events in that
/// order, insertion-sorted as they come, for what RadixKey leaves in disorder (few, and
/// adjacent).
/// A pixel has hundreds of events in dense regions, where this beats comparison sorting,
/// whose branches on random depths mispredict; the 8-byte words move a third of the bytes
/// of the events with their keys.
/// Events that compare equal are identical up to the sign of a zero T, so the composite is
/// that of any other sort by EventBefore.
void SortEvents(std::vector<DensityEvent>& events)
{
  const std::size_t count = events.size();
  if (count > InsertionSortLimit && count <= std::numeric_limits<std::uint32_t>::max())
  {
    struct Scratch
    {
      std::vector<std::uint64_t> Front, Back;
      std::vector<DensityEvent> Sorted;
    };
    thread_local Scratch scratch; // one thread-local look-up per call
    std::vector<std::uint64_t>& front = scratch.Front;
    std::vector<std::uint64_t>& back = scratch.Back;
    std::vector<DensityEvent>& sorted = scratch.Sorted;
    front.resize(count);
    back.resize(count);
    constexpr int Digits = 3;
    constexpr int FirstShift = 40; // the key sits in bits 40..63, the index below it
    std::uint32_t histogram[Digits][256] = {};
    for (std::size_t i = 0; i < count; ++i)
    {
      const std::uint64_t word = (std::uint64_t(RadixKey(events[i])) << FirstShift) | i;
      front[i] = word;
      for (int digit = 0; digit < Digits; ++digit)
      {
        ++histogram[digit][(word >> (FirstShift + 8 * digit)) & 255];
      }
    }
    std::uint64_t* source = front.data();
    std::uint64_t* target = back.data();
    for (int digit = 0; digit < Digits; ++digit)
    {
      std::uint32_t* buckets = histogram[digit];
      const int shift = FirstShift + 8 * digit;
      if (buckets[(source[0] >> shift) & 255] == count)
      {
        continue; // every key has this digit
      }
      std::uint32_t position = 0;
      for (int bucket = 0; bucket < 256; ++bucket)
      {
        const std::uint32_t size = buckets[bucket];
        buckets[bucket] = position;
        position += size;
      }
      for (std::size_t i = 0; i < count; ++i)
      {
        target[buckets[(source[i] >> shift) & 255]++] = source[i];
      }
      std::swap(source, target);
    }
    // The gather in the radix order, insertion-sorted as it goes: the insertion sort of
    // the gathered list, step for step, without a second pass over it.
    sorted.resize(count);
    for (std::size_t i = 0; i < count; ++i)
    {
      InsertIntoSorted(sorted.data(), i, events[source[i] & 0xffffffffu]);
    }
    events.swap(sorted);
    return;
  }
  InsertionSortEvents(events.data(), count);
}

/// A visible interval of a ray (SortAndComposite).
struct Interval
{
  double Length;
  double Rho;
  bool Single; ///< inside exactly one tet, whose density recurs over its pixels
};

/// Sorts and composites (file comment); lookup(intervals, n, c, logTransmittance) is the
/// transfer function (colour and LogTransmittancePerLength) of n intervals' densities.
/// Intervals below `transparentBelow` (TransparentDensityBound) are skipped unlooked-up:
/// their opacity is 0, so they would add -0 to colour and alpha, which changes no bit.
template <typename Lookup>
glm::dvec4 SortAndComposite(
  std::vector<DensityEvent>& events, double transparentBelow, Lookup&& lookup)
{
  SortEvents(events);
  // Two passes, so that neither branches on the data: the first finds the visible
  // intervals (length > 0, density above the transparent bound) and packs them, the
  // second composites them in order. Each interval is composited with the same
  // operations as in one pass, so the result is the same bits.
  thread_local std::vector<Interval> visible;
  visible.resize(events.size());
  std::size_t count = 0;
  CompensatedSum density;
  int open = 0; // tets the ray is inside: at zero the sum is reset to exactly zero
  for (std::size_t k = 0; k < events.size(); ++k)
  {
    if (k > 0 && open > 0)
    {
      const double length = events[k].T - events[k - 1].T;
      const double rho = std::max(density.Value(), 0.0); // clamp rounding residue
      visible[count] = { length, rho, open == 1 };
      count += length > 0.0 && rho > 0.0 && !(rho < transparentBelow);
    }
    open += int(events[k].Delta > 0.0) - int(events[k].Delta < 0.0); // no branch on the sign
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
  // In chunks: the look-ups, then the chunk's segment opacities in one batch
  // (SegmentOpacities, the bits of CompositeLookedUp's), then front to back; so early
  // termination wastes at most a chunk.
  glm::dvec3 color(0.0);
  double alpha = 0.0;
  for (std::size_t first = 0; first < count; first += CompositingChunk)
  {
    const std::size_t n = std::min(CompositingChunk, count - first);
    glm::dvec3 c[CompositingChunk];
    double logTransmittance[CompositingChunk], opticalDepth[CompositingChunk],
      segmentAlpha[CompositingChunk];
    lookup(visible.data() + first, n, c, logTransmittance);
    for (std::size_t i = 0; i < n; ++i)
    {
      opticalDepth[i] = visible[first + i].Length * logTransmittance[i];
    }
    SegmentOpacities(opticalDepth, segmentAlpha, n);
    for (std::size_t i = 0; i < n; ++i)
    {
      AddSegment(segmentAlpha[i], c[i], color, alpha);
      if (alpha > OpaqueThreshold)
      {
        return { color, alpha };
      }
    }
  }
  return { color, alpha };
}

} // namespace

glm::dvec4 CompositeEvents(std::vector<DensityEvent>& events, const TransferFunction& tf)
{
  return SortAndComposite(events, TransparentDensityBound(tf),
    [&](const Interval* intervals, std::size_t n, glm::dvec3* c, double* logTransmittance)
    {
      double rho[CompositingChunk];
      for (std::size_t i = 0; i < n; ++i)
      {
        rho[i] = intervals[i].Rho;
      }
      LookUpBatch(tf, rho, n, c, logTransmittance);
    });
}

glm::dvec4 CompositeEvents(std::vector<DensityEvent>& events, TransferFunctionMemo& memo)
{
  // Only one tet's density goes through the memo: a multi-stream sum would almost always
  // miss, and evict the recurring ones. The sums are looked up in one batch. The memo and
  // the batch give the lookup's bits either way.
  return SortAndComposite(events, memo.TransparentBelow(),
    [&](const Interval* intervals, std::size_t n, glm::dvec3* c, double* logTransmittance)
    {
      double rho[CompositingChunk], batchLog[CompositingChunk];
      glm::dvec3 batchColor[CompositingChunk];
      std::size_t at[CompositingChunk];
      std::size_t sums = 0;
      for (std::size_t i = 0; i < n; ++i)
      {
        if (intervals[i].Single)
        {
          memo.LookupForCompositing(intervals[i].Rho, c[i], logTransmittance[i]);
          continue;
        }
        rho[sums] = intervals[i].Rho;
        at[sums++] = i;
      }
      LookUpBatch(memo.Transfer(), rho, sums, batchColor, batchLog);
      for (std::size_t j = 0; j < sums; ++j)
      {
        c[at[j]] = batchColor[j];
        logTransmittance[at[j]] = batchLog[j];
      }
    });
}

void TransferFunctionMemo::Reset(const TransferFunction& transferFunction)
{
  this->Function = &transferFunction;
  this->Bound = TransparentDensityBound(transferFunction);
  const Entry empty{ std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, glm::dvec3(0.0) };
  this->Entries.assign(MemoSize, empty); // NaN never equals a density: every slot misses
}

void TransferFunctionMemo::Fill(Entry& entry, double density)
{
  entry.Density = density;
  LookupTransferFunction(*this->Function, density, entry.Color, entry.Opacity);
  entry.LogTransmittance =
    LogTransmittancePerLength(entry.Opacity, this->Function->ScalarOpacityUnitDistance);
}

void TransferFunctionMemo::Lookup(double density, glm::dvec3& color, double& opacity)
{
  const Entry& entry = this->EntryOf(density);
  color = entry.Color;
  opacity = entry.Opacity;
}

} // namespace darksheet
