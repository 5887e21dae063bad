// DarkSheet core: the CPU model of the GPU's overflow grid (see OverflowGridModel.h). Each
// function mirrors one shader step, named in its comment.
#include "Core/Render/OverflowGridModel.h"

#include "Core/Common/Error.h"
#include "Core/Render/OverflowGridRules.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace darksheet
{
namespace
{

constexpr int Bins = overflow::DepthBins;
constexpr double SliceAdaptation = overflow::SliceAdaptation;

/// One slice's sums (kbuffer.frag, ToGrid).
struct SliceSums
{
  double S0 = 0.0; ///< sum delta
  double M = 0.0;  ///< sum delta (b - t)
  double N = 0.0;  ///< sum sign(delta)
  double S2 = 0.0; ///< sum delta |delta|
  double M2 = 0.0; ///< sum delta |delta| (b - t)
};

/// The running state of the front-to-back resolve (resolve.frag's gSum, gSquares, gOpen).
struct Running
{
  double Density = 0.0;
  double Squares = 0.0;
  int Open = 0;

  void Change(double delta, double squares, int opened)
  {
    this->Open += opened;
    if (this->Open <= 0)
    {
      *this = Running();
      return;
    }
    this->Density += delta;
    this->Squares += squares;
  }
};

/// resolve.frag's Segment: the column and the front-to-back colour.
struct Output
{
  const TransferFunction* Transfer = nullptr;
  glm::dvec3 Color{ 0.0 };
  double Alpha = 0.0;
  double Column = 0.0;

  void Segment(double length, double rho)
  {
    if (length > 0.0 && rho > 0.0)
    {
      this->Column += rho * length;
      if (!IsOpaque(this->Alpha))
      {
        CompositeInterval(length, rho, *this->Transfer, this->Color, this->Alpha);
      }
    }
  }

  OverflowGridPixel Pixel() const { return { glm::dvec4(this->Color, this->Alpha), this->Column }; }
};

/// Bin j's edges; the first and last bins reach out to -inf and +inf (HistogramBin clamps).
void BinEdges(const OverflowGridSettings& settings, int j, double& lo, double& hi)
{
  const double width = settings.HistogramFar - settings.HistogramNear;
  lo = j == 0 ? -HUGE_VAL : settings.HistogramNear + width * (double(j) / Bins);
  hi = j == Bins - 1 ? HUGE_VAL : settings.HistogramNear + width * (double(j + 1) / Bins);
}

/// common.glsl, HistogramBin.
int BinOf(const OverflowGridSettings& settings, double t)
{
  const double u = (t - settings.HistogramNear) /
    std::max(settings.HistogramFar - settings.HistogramNear, 1.0e-30) * Bins;
  return static_cast<int>(std::clamp(std::floor(u), 0.0, double(Bins - 1)));
}

/// slabends.frag, DepthRange: the pixel's range from the depth bins its events reach, the
/// near edge of the first to the far edge of the last (bin 0 from HistogramNear, the last
/// bin to HistogramFar).
void BinRange(
  const OverflowGridSettings& settings, double nearest, double farthest, double& tmin, double& tmax)
{
  const double width = settings.HistogramFar - settings.HistogramNear;
  const int first = BinOf(settings, nearest), last = BinOf(settings, farthest);
  tmin = settings.HistogramNear + width * (double(first) / Bins);
  tmax = last == Bins - 1 ? settings.HistogramFar
                          : settings.HistogramNear + width * (double(last + 1) / Bins);
}

/// depthrange.frag: the mass of the pixel's density in each depth bin.
std::array<double, Bins> BinMasses(
  const std::vector<DensityEvent>& events, const OverflowGridSettings& settings)
{
  std::array<double, Bins> mass{};
  Running running;
  for (std::size_t k = 0; k + 1 < events.size(); ++k)
  {
    running.Change(events[k].Delta, 0.0, events[k].Delta > 0.0 ? 1 : -1);
    const double a = events[k].T, b = events[k + 1].T;
    if (running.Open <= 0 || !(b > a))
    {
      continue;
    }
    for (int j = BinOf(settings, a), last = BinOf(settings, b); j <= last; ++j)
    {
      double lo, hi;
      BinEdges(settings, j, lo, hi);
      const double overlap = std::min(b, hi) - std::max(a, lo);
      if (overlap > 0.0)
      {
        mass[j] += running.Density * overlap;
      }
    }
  }
  return mass;
}

/// slabends.frag: the S slab ends over [tmin, tmax] from the bins' masses.
std::vector<double> SlabEnds(const std::array<double, Bins>& mass, double tmin, double tmax,
  const OverflowGridSettings& settings)
{
  const double binWidth = (settings.HistogramFar - settings.HistogramNear) / Bins;
  auto segment = [&](int j, double& lo, double& hi)
  {
    BinEdges(settings, j, lo, hi);
    lo = j == 0 ? tmin : std::clamp(lo, tmin, tmax);
    hi = j == Bins - 1 ? tmax : std::clamp(hi, tmin, tmax);
  };
  std::array<double, Bins> weight{}, share{};
  double total = 0.0;
  for (int j = 0; j < Bins; ++j)
  {
    double lo, hi;
    segment(j, lo, hi);
    share[j] = (hi - lo) / (tmax - tmin);
    weight[j] = mass[j] * std::min((hi - lo) / binWidth, 1.0);
    total += weight[j];
  }
  const double adapt = total > 0.0 ? SliceAdaptation : 0.0;
  std::array<double, Bins> knot{};
  double cumulative = 0.0;
  for (int j = 0; j < Bins; ++j)
  {
    cumulative += adapt * (total > 0.0 ? weight[j] / total : 0.0) + (1.0 - adapt) * share[j];
    knot[j] = j == Bins - 1 ? 1.0 : std::min(cumulative, 1.0);
  }
  std::vector<double> ends(settings.Slices, tmax);
  int j = 0;
  double previous = tmin;
  for (int s = 0; s + 1 < settings.Slices; ++s)
  {
    const double u = double(s + 1) / settings.Slices;
    while (j < Bins - 1 && knot[j] < u)
    {
      ++j;
    }
    double lo, hi;
    segment(j, lo, hi);
    const double c0 = j == 0 ? 0.0 : knot[j - 1];
    const double f = knot[j] > c0 ? std::clamp((u - c0) / (knot[j] - c0), 0.0, 1.0) : 1.0;
    ends[s] = std::clamp(lo + (hi - lo) * f, previous, tmax);
    previous = ends[s];
  }
  return ends;
}

/// slicemap.glsl, SliceOf: the first slice whose end lies beyond t (the last for t = tmax).
int SliceOf(const std::vector<double>& ends, double t)
{
  const int s = static_cast<int>(std::upper_bound(ends.begin(), ends.end(), t) - ends.begin());
  return std::min(s, static_cast<int>(ends.size()) - 1);
}

/// resolve.frag, StreamFactor.
double StreamFactor(double rho, double squares, int open)
{
  if (open <= 0 || !(squares > 0.0))
  {
    return 1.0;
  }
  return std::clamp(rho * rho / squares, 1.0, static_cast<double>(open));
}

/// resolve.frag, SlabSegments (a whole slab: the model has no opaque depth).
void TwoDensitySlab(Output& out, double width, double m, double q, double rhoIn, double rhoOut)
{
  const double rhoB = std::max(std::min(std::min(rhoIn, rhoOut), m), 0.0);
  const double excess = m - rhoB;
  const double rhoH = excess > 1.0e-6 * m ? (q - rhoB * rhoB) / excess - rhoB : 0.0;
  if (!(rhoH > m))
  {
    out.Segment(width, m);
    return;
  }
  const double f = std::clamp(excess / (rhoH - rhoB), 0.0, 1.0);
  const double side = 0.5 * (1.0 - f) * width;
  out.Segment(side, rhoB);
  out.Segment(f * width, rhoH);
  out.Segment(side, rhoB);
}

} // namespace

OverflowGridPixel CompositeWithOverflowGrid(const std::vector<DensityEvent>& events,
  const TransferFunction& transferFunction, const OverflowGridSettings& settings)
{
  if (settings.K < 1 || settings.Slices < 1)
  {
    throw Error("CompositeWithOverflowGrid: K and Slices must be >= 1");
  }
  Output out;
  out.Transfer = &transferFunction;
  // resolve.frag: the kept events, exactly.
  const std::size_t kept = std::min(events.size(), static_cast<std::size_t>(settings.K));
  Running running;
  double previous = 0.0;
  for (std::size_t i = 0; i < kept; ++i)
  {
    if (i > 0 && running.Open > 0)
    {
      out.Segment(events[i].T - previous, std::max(running.Density, 0.0));
    }
    const double delta = events[i].Delta;
    running.Change(delta, delta * std::abs(delta), delta > 0.0 ? 1 : -1);
    previous = events[i].T;
  }
  if (events.size() <= kept)
  {
    return out.Pixel();
  }
  double tmin = 0.0, tmax = 0.0;
  BinRange(settings, events.front().T, events.back().T, tmin, tmax);
  if (!(tmax > tmin))
  {
    return out.Pixel();
  }
  // kbuffer.frag: every later event into its slice.
  const std::vector<double> ends = SlabEnds(BinMasses(events, settings), tmin, tmax, settings);
  std::vector<SliceSums> slices(ends.size());
  for (std::size_t i = kept; i < events.size(); ++i)
  {
    const int s = SliceOf(ends, events[i].T);
    const double d = events[i].Delta, reach = ends[s] - events[i].T;
    SliceSums& sums = slices[s];
    sums.S0 += d;
    sums.M += d * reach;
    sums.N += d > 0.0 ? 1.0 : -1.0;
    sums.S2 += d * std::abs(d);
    sums.M2 += d * std::abs(d) * reach;
  }
  // resolve.frag: slab by slab from the K-th event.
  double a = previous;
  for (int s = SliceOf(ends, a); s < settings.Slices; ++s)
  {
    const double b = std::max(ends[s], a), width = b - a;
    const SliceSums& sums = slices[s];
    const double rhoIn = std::max(running.Density, 0.0);
    const double integral = rhoIn * width + sums.M;
    const double squares = std::max(running.Squares, 0.0) * width + sums.M2;
    if (width > 0.0 && integral > 0.0)
    {
      const double rhoOut = std::max(rhoIn + sums.S0, 0.0);
      const double factor = std::min(StreamFactor(rhoIn, running.Squares, running.Open),
        StreamFactor(rhoOut, running.Squares + sums.S2, running.Open + int(sums.N)));
      TwoDensitySlab(out, width, integral / width, factor * squares / width, rhoIn, rhoOut);
    }
    running.Change(sums.S0, sums.S2, int(sums.N));
    a = b;
  }
  return out.Pixel();
}

} // namespace darksheet
