// Unit tests of the interactive-coarsening controller (Engine/Control), no GL: the engine's
// frame timings are made up here, with the lag the real engine has (a frame's GPU time is
// read a frame or two after it was drawn).
#include "InteractiveCoarsening.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <vector>

using darksheet::CoarseningLevels;
using darksheet::CoarseningSettings;
using darksheet::FrameTiming;
using darksheet::InteractiveCoarsening;

namespace
{

// 10 frames/s asked: the controller aims at 90 ms.
constexpr double Rate = 10.0;
constexpr double Target = 90.0;

FrameTiming NothingMeasured()
{
  return FrameTiming{};
}

/// The engine's timing after `frameNumber` frames, the last one read being `timedFrame`'s.
FrameTiming Measured(std::uint64_t timedFrame, double milliSeconds, std::uint64_t frameNumber = 0)
{
  FrameTiming timing;
  timing.FrameNumber = frameNumber != 0 ? frameNumber : timedFrame;
  timing.MilliSeconds = milliSeconds;
  timing.MilliSecondsFrameNumber = timedFrame;
  return timing;
}

FrameTiming Drawn(std::uint64_t frameNumber)
{
  FrameTiming timing;
  timing.FrameNumber = frameNumber;
  return timing;
}

CoarseningSettings Automatic()
{
  return CoarseningSettings{}; // InteractiveImageReduction 0, maximum 8, LOD 8 up to 256
}

CoarseningSettings Fixed(int reduction)
{
  CoarseningSettings settings;
  settings.InteractiveImageReduction = reduction;
  return settings;
}

/// Draws interactive frame `frameNumber` with what the controller chooses from `measured`.
CoarseningLevels Interactive(InteractiveCoarsening& controller, const CoarseningSettings& settings,
  const FrameTiming& measured, std::uint64_t frameNumber)
{
  const CoarseningLevels levels = controller.ChooseInteractive(settings, Rate, measured);
  controller.FrameRendered(Drawn(frameNumber));
  return levels;
}

/// A controller whose automatic c came from interactive frame 1 (drawn at c = 1, so c is
/// sqrt(ms / target) of it), with interactive frame 2 drawn at that c.
InteractiveCoarsening AdaptedOnce(double frameOneMilliSeconds)
{
  InteractiveCoarsening controller;
  Interactive(controller, Automatic(), NothingMeasured(), 1);
  Interactive(controller, Automatic(), Measured(1, frameOneMilliSeconds, 1), 2);
  return controller;
}

} // namespace

// --- Still frames and the fixed reduction -------------------------------------------------

TEST(InteractiveCoarsening, StillFramesAreFullResolutionAtTheStillLodError)
{
  InteractiveCoarsening controller = AdaptedOnce(16.0 * Target); // c = 4 for interactive ones
  CoarseningSettings settings = Automatic();
  settings.LodPixelError = 2.0;
  const CoarseningLevels still = controller.ChooseStill(settings);
  EXPECT_EQ(still.ImageReduction, 1);
  EXPECT_EQ(still.LodPixelError, 2.0);
  EXPECT_FALSE(still.Interactive);
  EXPECT_EQ(controller.GetLast().ImageReduction, 1);
  EXPECT_EQ(controller.GetLast().LodPixelError, 2.0);
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 4.0) << "a still frame leaves c alone";
}

TEST(InteractiveCoarsening, NothingChosenYetIsFullResolution)
{
  InteractiveCoarsening controller;
  EXPECT_EQ(controller.GetLast().ImageReduction, 1);
  EXPECT_EQ(controller.GetLast().LodPixelError, 0.0);
  EXPECT_EQ(controller.GetCoarsening(), 1.0);
}

TEST(InteractiveCoarsening, FixedReductionIsReturnedWhateverTheFrameTime)
{
  InteractiveCoarsening controller;
  EXPECT_TRUE(Automatic().IsAutomatic());
  EXPECT_FALSE(Fixed(1).IsAutomatic());
  for (const double milliSeconds : { -1.0, 1.0, 90.0, 1e5 })
  {
    const CoarseningLevels levels =
      controller.ChooseInteractive(Fixed(3), Rate, Measured(7, milliSeconds, 9));
    EXPECT_EQ(levels.ImageReduction, 3) << milliSeconds << " ms";
    EXPECT_EQ(levels.Coarsening, 3.0);
    EXPECT_EQ(levels.LodPixelError, 8.0) << "InteractiveLodPixelError, above 2 r = 6";
    EXPECT_TRUE(levels.Interactive);
  }
  EXPECT_EQ(controller.GetCoarsening(), 1.0) << "the automatic c is not touched";
}

TEST(InteractiveCoarsening, FixedReductionIgnoresTheMaximumAndKeepsTwoPixelsPerCell)
{
  InteractiveCoarsening controller;
  CoarseningSettings settings = Fixed(12);
  settings.MaximumInteractiveImageReduction = 4; // automatic mode's bound only
  const CoarseningLevels levels = controller.ChooseInteractive(settings, Rate, NothingMeasured());
  EXPECT_EQ(levels.ImageReduction, 12);
  EXPECT_EQ(levels.LodPixelError, 24.0) << "2 r: the reduced frame's 2 pixels";
  EXPECT_EQ(controller.GetLast().ImageReduction, 12);
}

TEST(InteractiveCoarsening, FixedReductionOneIsFullResolutionAtTheInteractiveLodError)
{
  InteractiveCoarsening controller;
  CoarseningSettings settings = Fixed(1);
  settings.InteractiveLodPixelError = 5.0;
  settings.LodPixelError = 1.0;
  const CoarseningLevels levels = controller.ChooseInteractive(settings, Rate, NothingMeasured());
  EXPECT_EQ(levels.ImageReduction, 1);
  EXPECT_EQ(levels.LodPixelError, 5.0);
}

// --- Automatic mode: where it starts --------------------------------------------------------

TEST(InteractiveCoarsening, AutomaticStartsAtFullResolutionWhenNothingWasMeasured)
{
  InteractiveCoarsening controller;
  for (const double milliSeconds : { -1.0, 0.0 })
  {
    const CoarseningLevels levels =
      controller.ChooseInteractive(Automatic(), Rate, Measured(3, milliSeconds, 3));
    EXPECT_EQ(levels.ImageReduction, 1);
    EXPECT_EQ(levels.Coarsening, 1.0);
    EXPECT_EQ(levels.LodPixelError, 8.0);
  }
}

TEST(InteractiveCoarsening, AutomaticStartsFromTheStillFrameTime)
{
  InteractiveCoarsening controller;
  controller.ChooseStill(Automatic());
  controller.FrameRendered(Drawn(1));
  controller.ChooseStill(Automatic());
  controller.FrameRendered(Drawn(2));
  // The still frame 1 took 4 times the target: taken as c = 1, so c = sqrt(4) = 2 at once.
  const CoarseningLevels levels =
    controller.ChooseInteractive(Automatic(), Rate, Measured(1, 4.0 * Target, 2));
  EXPECT_DOUBLE_EQ(levels.Coarsening, 2.0);
  EXPECT_EQ(levels.ImageReduction, 2);
}

TEST(InteractiveCoarsening, OnlyTheFirstMeasurementOfAStillFrameCounts)
{
  InteractiveCoarsening controller;
  controller.ChooseStill(Automatic());
  controller.FrameRendered(Drawn(1));
  Interactive(controller, Automatic(), Measured(1, 4.0 * Target, 1), 2); // c = 2
  controller.ChooseStill(Automatic());
  controller.FrameRendered(Drawn(3)); // not recorded: it is no interactive frame
  // Still frame 3 was slow, but only interactive frames move c once it has started.
  const CoarseningLevels levels =
    controller.ChooseInteractive(Automatic(), Rate, Measured(3, 100.0 * Target, 3));
  EXPECT_DOUBLE_EQ(levels.Coarsening, 2.0);
}

// --- Automatic mode: how it steps ------------------------------------------------------------

TEST(InteractiveCoarsening, AimsAtNinetyPercentOfTheDesiredFrameTime)
{
  // Interactive frame 2 drawn at c = 3; it took exactly 90 % of 1 / (10 frames/s).
  InteractiveCoarsening onTarget = AdaptedOnce(9.0 * Target);
  ASSERT_DOUBLE_EQ(onTarget.GetCoarsening(), 3.0);
  EXPECT_DOUBLE_EQ(
    onTarget.ChooseInteractive(Automatic(), Rate, Measured(2, Target, 2)).Coarsening, 3.0);

  // The full 100 ms is too slow: c grows.
  InteractiveCoarsening full = AdaptedOnce(9.0 * Target);
  EXPECT_DOUBLE_EQ(full.ChooseInteractive(Automatic(), Rate, Measured(2, 100.0, 2)).Coarsening,
    3.0 * std::sqrt(100.0 / 90.0));
}

TEST(InteractiveCoarsening, StepsBySquareRootOfTheTimeRatio)
{
  // t goes about as 1 / c^2 while the reduction acts: the square root lands on the target.
  InteractiveCoarsening controller = AdaptedOnce(2.25 * Target);
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 1.5);
  EXPECT_EQ(controller.GetLast().ImageReduction, 2) << "round(1.5)";
}

TEST(InteractiveCoarsening, StepsUpAtMostFourTimesPerMeasurement)
{
  InteractiveCoarsening controller;
  Interactive(controller, Automatic(), NothingMeasured(), 1);
  // 100 times too slow would be c = 10: at most x4.
  Interactive(controller, Automatic(), Measured(1, 100.0 * Target, 1), 2);
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 4.0);
  EXPECT_EQ(controller.GetLast().ImageReduction, 4);
  Interactive(controller, Automatic(), Measured(2, 100.0 * Target, 2), 3);
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 16.0);
}

TEST(InteractiveCoarsening, StepsDownAtMostByHalfAndNotBelowOne)
{
  InteractiveCoarsening controller = AdaptedOnce(16.0 * Target); // c = 4, frame 2 at 4
  Interactive(controller, Automatic(), Measured(2, 1e-3, 2), 3);
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 2.0);
  Interactive(controller, Automatic(), Measured(3, 1e-3, 3), 4);
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 1.0);
  Interactive(controller, Automatic(), Measured(4, 1e-3, 4), 5);
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 1.0) << "c >= 1";
  EXPECT_EQ(controller.GetLast().ImageReduction, 1);
}

TEST(InteractiveCoarsening, ClampsToTheMaximumCoarsening)
{
  CoarseningSettings settings = Automatic();
  settings.MaximumInteractiveImageReduction = 4;
  settings.MaximumInteractiveLodPixelError = 40.0;
  ASSERT_DOUBLE_EQ(InteractiveCoarsening::MaximumCoarsening(settings), 20.0); // 4 * 40 / 8
  InteractiveCoarsening controller;
  std::uint64_t frame = 1;
  controller.ChooseInteractive(settings, Rate, NothingMeasured());
  controller.FrameRendered(Drawn(frame));
  for (int step = 0; step < 5; ++step, ++frame)
  {
    controller.ChooseInteractive(settings, Rate, Measured(frame, 1e6, frame));
    controller.FrameRendered(Drawn(frame + 1));
  }
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 20.0);
  EXPECT_EQ(controller.GetLast().ImageReduction, 4);
  EXPECT_DOUBLE_EQ(controller.GetLast().LodPixelError, 40.0);
}

TEST(InteractiveCoarsening, MaximumCoarsening)
{
  CoarseningSettings settings = Automatic();
  // Defaults: r 8, LOD error there max(8, 16) = 16, up to 256: c up to 8 * 16.
  EXPECT_DOUBLE_EQ(InteractiveCoarsening::MaximumCoarsening(settings), 128.0);
  settings.MaximumInteractiveLodPixelError = 8.0; // below the error at r_max: no LOD step
  EXPECT_DOUBLE_EQ(InteractiveCoarsening::MaximumCoarsening(settings), 8.0);
  settings.InteractiveLodPixelError = 0.0; // no level of detail at all
  settings.MaximumInteractiveLodPixelError = 256.0;
  EXPECT_DOUBLE_EQ(InteractiveCoarsening::MaximumCoarsening(settings), 8.0);
  settings.InteractiveLodPixelError = 32.0; // above 2 r_max: c / r_max scales 32
  EXPECT_DOUBLE_EQ(InteractiveCoarsening::MaximumCoarsening(settings), 64.0);
}

TEST(InteractiveCoarsening, VerySlowRatesAimAtAThousandSecondsAtMost)
{
  // A rate of 0 (or less) is taken as 1e-3 frames/s: a 900 s target.
  InteractiveCoarsening controller;
  Interactive(controller, Automatic(), NothingMeasured(), 1);
  controller.ChooseInteractive(Automatic(), 0.0, Measured(1, 4.0 * 900000.0, 1));
  EXPECT_NEAR(controller.GetCoarsening(), 2.0, 1e-12);
}

// --- Automatic mode: which frame a measurement belongs to ------------------------------------

TEST(InteractiveCoarsening, AMeasurementIsUsedOnce)
{
  InteractiveCoarsening controller;
  Interactive(controller, Automatic(), NothingMeasured(), 1);
  Interactive(controller, Automatic(), Measured(1, 4.0 * Target, 1), 2);
  ASSERT_DOUBLE_EQ(controller.GetCoarsening(), 2.0);
  // The engine has not read frame 2 yet and reports frame 1 again: no second step, even
  // though frame 1's time is 4 x 4 times the new target (40 frames/s: 22.5 ms).
  controller.ChooseInteractive(Automatic(), 40.0, Measured(1, 4.0 * Target, 2));
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 2.0);
}

TEST(InteractiveCoarsening, WithoutAMeasurementCoarseningStaysWhereItIs)
{
  InteractiveCoarsening controller = AdaptedOnce(16.0 * Target); // c = 4
  const CoarseningLevels levels =
    controller.ChooseInteractive(Automatic(), Rate, NothingMeasured());
  EXPECT_DOUBLE_EQ(levels.Coarsening, 4.0);
  EXPECT_EQ(levels.ImageReduction, 4);
}

TEST(InteractiveCoarsening, AnOldFrameIsAttributedToTheCoarseningItUsed)
{
  InteractiveCoarsening controller;
  Interactive(controller, Automatic(), NothingMeasured(), 1);             // c = 1
  Interactive(controller, Automatic(), Measured(1, 16.0 * Target, 1), 2); // c = 4
  Interactive(controller, Automatic(), Measured(1, 16.0 * Target, 2), 3); // c = 4
  Interactive(controller, Automatic(), Measured(2, Target / 4.0, 3), 4);  // c = 2
  // Frame 3 (drawn at c = 4) took exactly the target: c goes back to 4, not to frame 4's 2.
  const CoarseningLevels levels =
    controller.ChooseInteractive(Automatic(), Rate, Measured(3, Target, 4));
  EXPECT_DOUBLE_EQ(levels.Coarsening, 4.0);
}

TEST(InteractiveCoarsening, MeasurementsOfForgottenFramesAreIgnored)
{
  InteractiveCoarsening controller;
  Interactive(controller, Automatic(), NothingMeasured(), 1);
  Interactive(controller, Automatic(), Measured(1, 16.0 * Target, 1), 2); // c = 4
  for (std::uint64_t frame = 3; frame <= 2 + InteractiveCoarsening::RecentFrames; ++frame)
  {
    Interactive(controller, Automatic(), Measured(1, 16.0 * Target, frame - 1), frame);
  }
  // Frame 2 is out of the last RecentFrames: its (fast) time says nothing about c.
  controller.ChooseInteractive(Automatic(), Rate, Measured(2, Target / 4.0, 6));
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 4.0);
  // Frame 3 is still remembered.
  controller.ChooseInteractive(Automatic(), Rate, Measured(3, Target / 4.0, 6));
  EXPECT_DOUBLE_EQ(controller.GetCoarsening(), 2.0);
}

TEST(InteractiveCoarsening, FixedFramesGiveAutomaticModeItsStart)
{
  // Frames drawn at a fixed reduction are recorded with c = r.
  InteractiveCoarsening controller;
  Interactive(controller, Fixed(3), NothingMeasured(), 1);
  Interactive(controller, Fixed(5), NothingMeasured(), 2);
  const CoarseningLevels levels =
    controller.ChooseInteractive(Automatic(), Rate, Measured(1, Target, 2));
  EXPECT_DOUBLE_EQ(levels.Coarsening, 3.0) << "frame 1's r, not 1 (a still start) or 5";
}

TEST(InteractiveCoarsening, RestartForgetsFramesButNotTheLastLevels)
{
  InteractiveCoarsening controller = AdaptedOnce(16.0 * Target); // c = 4, frame 2 at 4
  controller.Restart();
  EXPECT_EQ(controller.GetCoarsening(), 1.0);
  EXPECT_EQ(controller.GetLast().ImageReduction, 4) << "what the last render used";
  // The new engine's frame 2 is no frame drawn at c = 4: a fresh start from c = 1.
  const CoarseningLevels levels =
    controller.ChooseInteractive(Automatic(), Rate, Measured(2, 4.0 * Target, 2));
  EXPECT_DOUBLE_EQ(levels.Coarsening, 2.0);
}

// --- Reduction and LOD pixel error of a coarsening -------------------------------------------

TEST(InteractiveCoarsening, ReductionIsTheRoundedCoarseningUpToItsMaximum)
{
  CoarseningSettings settings = Automatic();
  settings.MaximumInteractiveImageReduction = 4;
  const double coarsenings[] = { 0.2, 1.0, 1.49, 1.5, 2.4, 3.6, 4.0, 4.6, 50.0 };
  const int reductions[] = { 1, 1, 1, 2, 2, 4, 4, 4, 4 };
  for (std::size_t i = 0; i < std::size(coarsenings); ++i)
  {
    EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, coarsenings[i]).ImageReduction,
      reductions[i])
      << "c = " << coarsenings[i];
  }
}

TEST(InteractiveCoarsening, LodErrorIsAtLeastTwoReducedPixels)
{
  CoarseningSettings settings = Automatic(); // InteractiveLodPixelError 8, r up to 8
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 3.0).LodPixelError, 8.0);
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 4.0).LodPixelError, 8.0);
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 6.0).LodPixelError, 12.0);
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 8.0).LodPixelError, 16.0);
  settings.InteractiveLodPixelError = 0.0; // full resolution, whatever the reduction
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 6.0).LodPixelError, 0.0);
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 100.0).LodPixelError, 0.0);
}

TEST(InteractiveCoarsening, LodErrorGrowsOnlyPastTheLargestReduction)
{
  CoarseningSettings settings = Automatic();
  settings.MaximumInteractiveImageReduction = 4;
  settings.MaximumInteractiveLodPixelError = 40.0;
  double previous = 0.0;
  for (double c = 1.0; c <= 30.0; c += 0.25)
  {
    const CoarseningLevels levels = InteractiveCoarsening::InteractiveLevels(settings, c);
    EXPECT_GE(levels.LodPixelError, previous) << "c = " << c;
    EXPECT_GE(levels.LodPixelError, 2.0 * levels.ImageReduction) << "c = " << c;
    if (c <= 4.0)
    {
      EXPECT_EQ(levels.LodPixelError, 8.0) << "c = " << c;
    }
    previous = levels.LodPixelError;
  }
  // Beyond r_max = 4: c / 4 times the error at r_max (8), up to 40.
  EXPECT_DOUBLE_EQ(InteractiveCoarsening::InteractiveLevels(settings, 10.0).LodPixelError, 20.0);
  EXPECT_DOUBLE_EQ(InteractiveCoarsening::InteractiveLevels(settings, 20.0).LodPixelError, 40.0);
  EXPECT_DOUBLE_EQ(InteractiveCoarsening::InteractiveLevels(settings, 30.0).LodPixelError, 40.0);
}

TEST(InteractiveCoarsening, LodErrorNeverDropsBelowTheInteractiveOne)
{
  CoarseningSettings settings = Automatic();
  settings.InteractiveLodPixelError = 8.0;
  settings.MaximumInteractiveLodPixelError = 2.0; // below it: the interactive error caps
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 1.0).LodPixelError, 8.0);
  EXPECT_EQ(InteractiveCoarsening::InteractiveLevels(settings, 50.0).LodPixelError, 8.0);
}

// --- A whole interaction ---------------------------------------------------------------------

// A GPU whose frame time goes as 1 / r^2 and, past the largest reduction, as 1 / (LOD
// error)^2, each frame chosen knowing only the time of the frame before the last one (the
// engine's timer queries are often that late). Asked for
// far more than it can do, the controller climbs to the coarsest levels without ever
// stepping more than x4, the LOD error moving only once r is at its maximum; then a slow
// rate brings it back to full resolution.
TEST(InteractiveCoarsening, FollowsALaggingFrameTime)
{
  CoarseningSettings settings = Automatic();
  settings.MaximumInteractiveImageReduction = 4;
  settings.MaximumInteractiveLodPixelError = 40.0;
  const auto gpuTime = [](const CoarseningLevels& levels)
  {
    const double lod = std::max(levels.LodPixelError, 8.0) / 8.0;
    return 5000.0 / (levels.ImageReduction * levels.ImageReduction * lod * lod);
  };
  InteractiveCoarsening controller;
  std::vector<double> times(1, -1.0); // times[n]: frame n's GPU time (n >= 1)
  std::vector<CoarseningLevels> chosen;
  const auto run = [&](double rate, int frames)
  {
    for (int i = 0; i < frames; ++i)
    {
      const std::uint64_t drawn = times.size() - 1;
      FrameTiming measured;
      measured.FrameNumber = drawn;
      if (drawn >= 2)
      {
        measured.MilliSecondsFrameNumber = drawn - 1;
        measured.MilliSeconds = times[drawn - 1];
      }
      chosen.push_back(controller.ChooseInteractive(settings, rate, measured));
      times.push_back(gpuTime(chosen.back()));
      controller.FrameRendered(Drawn(drawn + 1));
    }
  };
  run(1000.0, 12);
  for (std::size_t i = 1; i < chosen.size(); ++i)
  {
    EXPECT_GE(chosen[i].Coarsening, chosen[i - 1].Coarsening);
    EXPECT_LE(chosen[i].Coarsening, 4.0 * chosen[i - 1].Coarsening);
    if (chosen[i].ImageReduction < 4)
    {
      EXPECT_EQ(chosen[i].LodPixelError, 8.0) << "frame " << i + 1;
    }
  }
  EXPECT_EQ(chosen.back().ImageReduction, 4);
  EXPECT_DOUBLE_EQ(chosen.back().LodPixelError, 40.0);

  run(0.01, 12); // 90 s per frame: no need to coarsen
  EXPECT_EQ(chosen.back().ImageReduction, 1);
  EXPECT_EQ(chosen.back().LodPixelError, 8.0);
  EXPECT_DOUBLE_EQ(chosen.back().Coarsening, 1.0);
}
