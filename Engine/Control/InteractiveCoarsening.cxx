#include "InteractiveCoarsening.h"

#include <algorithm>
#include <cmath>

namespace darksheet
{

namespace
{

/// The largest reduction an interactive frame may use: the fixed one, else the maximum.
/// (std::clamp needs it >= 1; the mapper's property already is.)
int LargestReduction(const CoarseningSettings& settings)
{
  return settings.IsAutomatic() ? std::max(1, settings.MaximumInteractiveImageReduction)
                                : settings.InteractiveImageReduction;
}

/// The GPU time aimed at: 90 % of the frame time asked for, so that frame-to-frame
/// variation stays within it.
double TargetMilliSeconds(double desiredUpdateRate)
{
  return 0.9 * 1000.0 / std::max(desiredUpdateRate, 1e-3);
}

} // namespace

CoarseningLevels InteractiveCoarsening::ChooseStill(const CoarseningSettings& settings)
{
  this->Last = CoarseningLevels{};
  this->Last.LodPixelError = settings.LodPixelError;
  return this->Last;
}

CoarseningLevels InteractiveCoarsening::ChooseInteractive(
  const CoarseningSettings& settings, double desiredUpdateRate, const FrameTiming& measured)
{
  // A fixed InteractiveImageReduction is c = r.
  const double coarsening = settings.IsAutomatic()
    ? this->AutomaticCoarsening(settings, desiredUpdateRate, measured)
    : settings.InteractiveImageReduction;
  this->Last = InteractiveLevels(settings, coarsening);
  return this->Last;
}

void InteractiveCoarsening::FrameRendered(const FrameTiming& drawn)
{
  if (!this->Last.Interactive)
  {
    return; // a still frame's GPU time can only be the start (AutomaticCoarsening)
  }
  this->RecentInteractive.emplace_back(drawn.FrameNumber, this->Last.Coarsening);
  if (this->RecentInteractive.size() > RecentFrames)
  {
    this->RecentInteractive.pop_front();
  }
}

void InteractiveCoarsening::Restart()
{
  this->RecentInteractive.clear();
  this->AdaptedToFrame = 0;
  this->Coarsening = 1.0;
}

// Automatic coarsening c >= 1: each new GPU time t of an interactive frame rendered at c'
// moves c to c' sqrt(t / target), at most halving it or multiplying it by 4 per measurement
// (t goes about as 1 / c^2 while the reduction acts, less steeply through the level of
// detail, so the square root damps the step), between 1 and MaximumCoarsening. Before any
// interactive frame is measured, the first interactive frames start from the last measured
// frame (usually a still one, which costs more: a safe start) as if it had c = 1, instead
// of spending a full-resolution frame to find out.
double InteractiveCoarsening::AutomaticCoarsening(
  const CoarseningSettings& settings, double desiredUpdateRate, const FrameTiming& measured)
{
  if (measured.MilliSeconds <= 0.0)
  {
    return this->Coarsening; // nothing measured yet
  }
  const double target = TargetMilliSeconds(desiredUpdateRate);
  if (this->AdaptedToFrame == 0 && !this->IsRecent(measured.MilliSecondsFrameNumber))
  {
    this->AdaptTo(settings, target, measured, 1.0); // a still frame: the start
  }
  // The measurement may be of a frame before the last one: adapt from the c that frame
  // used, and only once per measurement (the engine reports the same one until the next).
  for (const auto& [frame, coarsening] : this->RecentInteractive)
  {
    if (frame == measured.MilliSecondsFrameNumber && frame > this->AdaptedToFrame)
    {
      this->AdaptTo(settings, target, measured, coarsening);
    }
  }
  return this->Coarsening;
}

bool InteractiveCoarsening::IsRecent(std::uint64_t frame) const
{
  return std::any_of(this->RecentInteractive.begin(), this->RecentInteractive.end(),
    [frame](const auto& recent) { return recent.first == frame; });
}

void InteractiveCoarsening::AdaptTo(const CoarseningSettings& settings, double targetMilliSeconds,
  const FrameTiming& measured, double coarseningOfTimedFrame)
{
  const double scale = std::clamp(std::sqrt(measured.MilliSeconds / targetMilliSeconds), 0.5, 4.0);
  this->Coarsening = std::clamp(coarseningOfTimedFrame * scale, 1.0, MaximumCoarsening(settings));
  this->AdaptedToFrame = measured.MilliSecondsFrameNumber;
}

// Past the largest reduction only the level of detail coarsens: c / r_max times the error
// at r_max, up to MaximumInteractiveLodPixelError.
double InteractiveCoarsening::MaximumCoarsening(const CoarseningSettings& settings)
{
  const double reduction = std::max(1, settings.MaximumInteractiveImageReduction);
  if (settings.InteractiveLodPixelError <= 0.0)
  {
    return reduction; // no level of detail to coarsen
  }
  const double atMaximum = std::max(settings.InteractiveLodPixelError, 2.0 * reduction);
  return reduction * std::max(1.0, settings.MaximumInteractiveLodPixelError / atMaximum);
}

// Coarsening c -> reduction r = min(round(c), r_max) and LOD error: a reduced frame cannot
// show cells under 2 of its own pixels anyway, so the error is at least 2 r; beyond r_max
// (automatic mode) it grows as c / r_max.
CoarseningLevels InteractiveCoarsening::InteractiveLevels(
  const CoarseningSettings& settings, double coarsening)
{
  const int maximum = LargestReduction(settings);
  CoarseningLevels levels;
  levels.Interactive = true;
  levels.Coarsening = coarsening;
  levels.ImageReduction = std::clamp(static_cast<int>(std::lround(coarsening)), 1, maximum);
  levels.LodPixelError = 0.0; // InteractiveLodPixelError 0 keeps full resolution
  if (settings.InteractiveLodPixelError > 0.0)
  {
    const double beyond = std::max(1.0, coarsening / maximum);
    levels.LodPixelError =
      std::min(std::max(settings.InteractiveLodPixelError, 2.0 * levels.ImageReduction) * beyond,
        std::max(settings.MaximumInteractiveLodPixelError, settings.InteractiveLodPixelError));
  }
  return levels;
}

} // namespace darksheet
