// Unit tests of which picture a progressive still render shows (Engine/Control/
// ProgressiveStillFrame), no GL: the "images" are strings, the full frame's work is gated
// by the test, so the coarse-then-full order is forced, never timed.
#include "ProgressiveStillFrame.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

using darksheet::StillFrameControl;
using darksheet::StillFrameKey;
using Status = darksheet::StillFrameJob::Status;
using Progressive = darksheet::ProgressiveStillFrame<std::string>;

namespace
{

StillFrameKey KeyOf(double camera)
{
  StillFrameKey key;
  key.Add(camera);
  return key;
}

struct Frames
{
  std::atomic<int> CoarseDrawn{ 0 };
  std::atomic<int> FullStarted{ 0 };
  std::atomic<int> FullMade{ 0 };
  std::atomic<bool> Release{ false };

  std::function<Progressive::Frame()> Coarse(const std::string& name)
  {
    return [this, name]()
    {
      ++this->CoarseDrawn;
      return std::make_shared<const std::string>("coarse " + name);
    };
  }
  /// The factory of the full frame's work (counted: it is called only to start a job).
  std::function<Progressive::FullFrame()> Full(const std::string& name)
  {
    return [this, name]() -> Progressive::FullFrame
    {
      ++this->FullMade;
      return [this, name](const StillFrameControl& control)
      { return this->FullWork(name, control); };
    };
  }
  Progressive::Frame FullWork(const std::string& name, const StillFrameControl& control)
  {
    ++this->FullStarted;
    {
      while (!this->Release)
      {
        if (control.IsCancelled())
        {
          throw std::runtime_error("cancelled");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      return std::make_shared<const std::string>("full " + name);
    }
  }
};

void WaitUntilDone(const Progressive& progressive)
{
  for (int i = 0; i < 20000 && progressive.GetStatus() == Status::Running; ++i)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

} // namespace

TEST(ProgressiveStillFrame, CoarseAtOnceThenTheFullFrameForTheSameKey)
{
  Frames frames;
  Progressive progressive;
  auto first = progressive.Render(KeyOf(1), frames.Coarse("a"), frames.Full("a"));
  EXPECT_EQ(*first.Picture, "coarse a");
  EXPECT_FALSE(first.Final);
  EXPECT_TRUE(first.Drawn);
  EXPECT_EQ(progressive.GetStatus(), Status::Running);

  // Renders before the full frame is done show the cached coarse frame, drawn once.
  auto again = progressive.Render(KeyOf(1), frames.Coarse("a"), frames.Full("a"));
  EXPECT_EQ(*again.Picture, "coarse a");
  EXPECT_FALSE(again.Drawn);
  EXPECT_EQ(frames.CoarseDrawn.load(), 1);

  frames.Release = true;
  WaitUntilDone(progressive);
  auto done = progressive.Render(KeyOf(1), frames.Coarse("a"), frames.Full("a"));
  EXPECT_EQ(*done.Picture, "full a");
  EXPECT_TRUE(done.Final);
  EXPECT_EQ(frames.FullStarted.load(), 1);
  EXPECT_EQ(frames.FullMade.load(), 1); // the full frame's work was made once, not per render
  EXPECT_EQ(frames.CoarseDrawn.load(), 1);
}

TEST(ProgressiveStillFrame, ANewKeyCancelsAndStartsOver)
{
  Frames frames;
  Progressive progressive;
  progressive.Render(KeyOf(1), frames.Coarse("a"), frames.Full("a"));
  auto moved = progressive.Render(KeyOf(2), frames.Coarse("b"), frames.Full("b"));
  EXPECT_EQ(*moved.Picture, "coarse b");
  EXPECT_TRUE(moved.Drawn);
  frames.Release = true;
  WaitUntilDone(progressive);
  EXPECT_EQ(*progressive.Render(KeyOf(2), frames.Coarse("b"), frames.Full("b")).Picture, "full b");
  // Back to the first key: nothing of it was kept.
  frames.Release = false;
  auto back = progressive.Render(KeyOf(1), frames.Coarse("a"), frames.Full("a"));
  EXPECT_EQ(*back.Picture, "coarse a");
  EXPECT_EQ(frames.CoarseDrawn.load(), 3);
  frames.Release = true;
}

TEST(ProgressiveStillFrame, CancelForgetsTheFrames)
{
  Frames frames;
  frames.Release = true;
  Progressive progressive;
  progressive.Render(KeyOf(1), frames.Coarse("a"), frames.Full("a"));
  WaitUntilDone(progressive);
  progressive.Cancel(); // e.g. an interactive render in between
  EXPECT_EQ(progressive.GetStatus(), Status::Idle);
  auto after = progressive.Render(KeyOf(1), frames.Coarse("a"), frames.Full("a"));
  EXPECT_EQ(*after.Picture, "coarse a");
  EXPECT_EQ(frames.FullStarted.load() >= 1, true);
}

TEST(ProgressiveStillFrame, AFailedFullFrameKeepsTheCoarseOneAndSaysWhy)
{
  Frames frames;
  Progressive progressive;
  auto failing = []() -> Progressive::FullFrame
  {
    return [](const StillFrameControl&) -> Progressive::Frame
    { throw std::runtime_error("mesh index out of range"); };
  };
  progressive.Render(KeyOf(1), frames.Coarse("a"), failing);
  WaitUntilDone(progressive);
  EXPECT_EQ(progressive.GetStatus(), Status::Failed);
  EXPECT_EQ(progressive.GetError(), "mesh index out of range");
  auto shown = progressive.Render(KeyOf(1), frames.Coarse("a"), failing);
  EXPECT_EQ(*shown.Picture, "coarse a");
  EXPECT_FALSE(shown.Final);
}
