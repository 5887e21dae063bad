// DarkSheet engine control: how coarse the next interactive frame is drawn (no GL, no VTK).
//
// Interactive frames are drawn at 1/r of the window's resolution per axis (image reduction
// r) and at a level of detail whose cells project to at most a pixel error. Either r is
// fixed by the user, or it is automatic: a coarsening factor c >= 1 follows the GPU time
// the engine measured for earlier interactive frames, so that frames take about the time
// the render window asks for. r = c up to the largest reduction; beyond it the level of
// detail coarsens instead, up to the largest LOD pixel error. Still frames are always full
// resolution at the still LOD pixel error.
//
// The engine reads a frame's GPU time a frame or two after drawing it, so the controller
// remembers which coarsening each recent interactive frame used and adapts to a
// measurement from the coarsening of the frame it timed, not of the frame just drawn.
//
// Used by vtkPhaseSpaceVolumeMapper; it only sees plain numbers, so it is unit-tested
// without a GL context (Testing/Engine).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <utility>

namespace darksheet
{

/// The user's choices (vtkPhaseSpaceVolumeMapper's properties of the same names).
struct CoarseningSettings
{
  /// >= 1: interactive frames use this reduction. 0 (or less): automatic.
  int InteractiveImageReduction = 0;
  /// Automatic mode: the largest reduction (>= 1).
  int MaximumInteractiveImageReduction = 8;
  /// Interactive LOD pixel error (0: interactive frames keep full resolution).
  double InteractiveLodPixelError = 8.0;
  /// Automatic mode: how far the LOD error may grow past the largest reduction.
  double MaximumInteractiveLodPixelError = 256.0;
  /// Still frames' LOD pixel error.
  double LodPixelError = 0.0;

  bool IsAutomatic() const { return this->InteractiveImageReduction < 1; }
};

/// The engine's frame counters and GPU time, as darksheet::GPUFrameStats reports them.
struct FrameTiming
{
  /// Frames rendered so far (the last one included).
  std::uint64_t FrameNumber = 0;
  /// GPU time of frame MilliSecondsFrameNumber; <= 0: nothing measured yet.
  double MilliSeconds = -1.0;
  /// Which frame MilliSeconds timed (0: none).
  std::uint64_t MilliSecondsFrameNumber = 0;
};

/// What a frame is drawn with.
struct CoarseningLevels
{
  int ImageReduction = 1;
  double LodPixelError = 0.0;
  /// The coarsening factor the levels come from (1 for still frames, r when r is fixed).
  double Coarsening = 1.0;
  bool Interactive = false;
};

class InteractiveCoarsening
{
public:
  /// A still frame: full resolution at settings.LodPixelError.
  CoarseningLevels ChooseStill(const CoarseningSettings& settings);

  /// An interactive frame. `desiredUpdateRate` is the render window's, in frames per
  /// second. `measured` is the engine's latest timing (the caller polls the engine for the
  /// frame just drawn first); it is only read in automatic mode.
  CoarseningLevels ChooseInteractive(
    const CoarseningSettings& settings, double desiredUpdateRate, const FrameTiming& measured);

  /// After the engine drew the frame chosen last: `drawn.FrameNumber` is that frame's
  /// number. An interactive frame's coarsening is remembered so that its GPU time, read
  /// later, is attributed to it; still frames are not recorded.
  void FrameRendered(const FrameTiming& drawn);

  /// The levels chosen last (ImageReduction 1 and LodPixelError 0 before any).
  const CoarseningLevels& GetLast() const { return this->Last; }

  /// The current automatic coarsening factor c.
  double GetCoarsening() const { return this->Coarsening; }

  /// A new engine counts frames from 0 again: forget the recorded frames and the
  /// measurement adapted to, and start over from c = 1. GetLast() is kept.
  void Restart();

  /// The c at which both the largest reduction and the largest LOD error are reached.
  static double MaximumCoarsening(const CoarseningSettings& settings);

  /// The reduction and LOD pixel error of an interactive frame at coarsening c.
  static CoarseningLevels InteractiveLevels(const CoarseningSettings& settings, double coarsening);

  /// How many interactive frames are remembered (the engine's measurement lags by one or
  /// two).
  static constexpr std::size_t RecentFrames = 4;

private:
  double AutomaticCoarsening(
    const CoarseningSettings& settings, double desiredUpdateRate, const FrameTiming& measured);
  bool IsRecent(std::uint64_t frame) const;
  void AdaptTo(const CoarseningSettings& settings, double targetMilliSeconds,
    const FrameTiming& measured, double coarseningOfTimedFrame);

  double Coarsening = 1.0;
  /// (engine frame number, coarsening) of the last RecentFrames interactive frames.
  std::deque<std::pair<std::uint64_t, double>> RecentInteractive;
  /// The frame whose measurement c last adapted to (0: none yet).
  std::uint64_t AdaptedToFrame = 0;
  CoarseningLevels Last;
};

} // namespace darksheet
