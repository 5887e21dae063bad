// Unit tests of the background still-frame job (Engine/Control/StillFrameJob), no GL: the
// render functions here are made up and gated by the test, so every ordering is forced,
// never timed.
#include "StillFrameJob.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

using darksheet::StillFrameActivity;
using darksheet::StillFrameControl;
using darksheet::StillFrameJob;
using darksheet::StillFrameKey;
using Status = darksheet::StillFrameJob::Status;

namespace
{

/// A gate the test opens; the work waits on it (and gives up when its job is cancelled).
class Gate
{
public:
  void Open()
  {
    std::lock_guard<std::mutex> lock(this->Mutex);
    this->IsOpen = true;
    this->Changed.notify_all();
  }
  bool IsOpenNow()
  {
    std::lock_guard<std::mutex> lock(this->Mutex);
    return this->IsOpen;
  }
  /// False when the job was cancelled before the gate opened.
  bool Wait(const StillFrameControl& control)
  {
    std::unique_lock<std::mutex> lock(this->Mutex);
    while (!this->IsOpen)
    {
      if (control.IsCancelled())
      {
        return false;
      }
      this->Changed.wait_for(lock, std::chrono::milliseconds(1));
    }
    return true;
  }

private:
  std::mutex Mutex;
  std::condition_variable Changed;
  bool IsOpen = false;
};

StillFrameKey KeyOf(double value)
{
  StillFrameKey key;
  key.Add(std::string("camera")).Add(value);
  return key;
}

/// Polls until the job leaves Running (the work was released by the test).
Status WaitWhileRunning(const StillFrameJob& job, const StillFrameKey& key)
{
  for (int i = 0; i < 20000 && job.GetStatus(key) == Status::Running; ++i)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return job.GetStatus(key);
}

StillFrameJob::Work GatedWork(Gate& gate, int value, std::atomic<int>* calls = nullptr)
{
  return [&gate, value, calls](const StillFrameControl& control) -> std::shared_ptr<const void>
  {
    if (calls)
    {
      ++*calls;
    }
    if (!gate.Wait(control))
    {
      throw std::runtime_error("cancelled");
    }
    return std::make_shared<const int>(value);
  };
}

} // namespace

TEST(StillFrameKey, EqualOnlyForIdenticalValues)
{
  EXPECT_EQ(KeyOf(1.0), KeyOf(1.0));
  EXPECT_NE(KeyOf(1.0), KeyOf(std::nextafter(1.0, 2.0)));
  EXPECT_EQ(KeyOf(1.0).Hash(), KeyOf(1.0).Hash());
  StillFrameKey ab, a;
  ab.Add(std::string("ab")).Add(std::string("c"));
  a.Add(std::string("a")).Add(std::string("bc"));
  EXPECT_NE(ab, a);
  EXPECT_TRUE(StillFrameKey().IsEmpty());
}

TEST(StillFrameJob, SameKeyRunsOnceAndKeepsItsResult)
{
  Gate gate;
  std::atomic<int> calls{ 0 };
  StillFrameJob job;
  EXPECT_EQ(job.GetStatus(KeyOf(1)), Status::Idle);
  EXPECT_TRUE(job.Start(KeyOf(1), GatedWork(gate, 7, &calls)));
  EXPECT_EQ(job.GetStatus(KeyOf(1)), Status::Running);
  EXPECT_EQ(job.GetResult<int>(KeyOf(1)), nullptr);
  EXPECT_FALSE(job.Start(KeyOf(1), GatedWork(gate, 8, &calls))); // no restart, no second job
  gate.Open();
  ASSERT_EQ(WaitWhileRunning(job, KeyOf(1)), Status::Finished);
  ASSERT_NE(job.GetResult<int>(KeyOf(1)), nullptr);
  EXPECT_EQ(*job.GetResult<int>(KeyOf(1)), 7);
  EXPECT_EQ(job.GetResult<int>(KeyOf(2)), nullptr); // another key has no result
  EXPECT_EQ(job.GetStatus(KeyOf(2)), Status::Idle);
  EXPECT_FALSE(job.Start(KeyOf(1), GatedWork(gate, 9, &calls)));
  EXPECT_EQ(*job.GetResult<int>(KeyOf(1)), 7);
  EXPECT_EQ(calls.load(), 1);
  EXPECT_DOUBLE_EQ(job.GetProgress(), 1.0);
}

TEST(StillFrameJob, NewKeyCancelsTheRunningWork)
{
  Gate never, open;
  open.Open();
  std::atomic<bool> sawCancel{ false };
  StillFrameJob job;
  job.Start(KeyOf(1),
    [&](const StillFrameControl& control) -> std::shared_ptr<const void>
    {
      if (!never.Wait(control))
      {
        sawCancel = true;
        throw std::runtime_error("cancelled");
      }
      return std::make_shared<const int>(1);
    });
  EXPECT_TRUE(job.Start(KeyOf(2), GatedWork(open, 2)));
  EXPECT_EQ(job.GetStatus(KeyOf(1)), Status::Idle);
  for (int i = 0; i < 20000 && !sawCancel; ++i)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(sawCancel.load()); // the old work saw its cancel
  ASSERT_EQ(WaitWhileRunning(job, KeyOf(2)), Status::Finished);
  EXPECT_EQ(*job.GetResult<int>(KeyOf(2)), 2);
}

TEST(StillFrameJob, ANewKeyDoesNotWaitForTheOldWorkToStop)
{
  // The old work ignores its cancel until the test opens the gate: Start must return
  // anyway, the old work must not count as running, and its late result is never shown.
  Gate stubborn, open;
  open.Open();
  std::atomic<bool> oldExited{ false };
  StillFrameJob job;
  job.Start(KeyOf(1),
    [&](const StillFrameControl&) -> std::shared_ptr<const void>
    {
      while (!stubborn.IsOpenNow())
      {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      oldExited = true;
      return std::make_shared<const int>(1);
    });
  EXPECT_TRUE(job.Start(KeyOf(2), GatedWork(open, 2)));
  EXPECT_FALSE(oldExited.load());
  ASSERT_EQ(WaitWhileRunning(job, KeyOf(2)), Status::Finished);
  EXPECT_EQ(*job.GetResult<int>(KeyOf(2)), 2);
  EXPECT_EQ(darksheet::GetStillFrameActivity().Running, 0); // the old one is cancelled
  stubborn.Open();
  for (int i = 0; i < 20000 && !oldExited; ++i)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(*job.GetResult<int>(KeyOf(2)), 2);
  EXPECT_EQ(job.GetResult<int>(KeyOf(1)), nullptr);
}

TEST(StillFrameJob, AFailureIsKeptWithItsMessageAndNotRetriedForTheSameKey)
{
  std::atomic<int> calls{ 0 };
  StillFrameJob::Work failing = [&](const StillFrameControl&) -> std::shared_ptr<const void>
  {
    ++calls;
    throw std::runtime_error("out of memory in the test");
  };
  StillFrameJob job;
  job.Start(KeyOf(1), failing);
  ASSERT_EQ(WaitWhileRunning(job, KeyOf(1)), Status::Failed);
  EXPECT_EQ(job.GetError(), "out of memory in the test");
  EXPECT_EQ(job.GetResult<int>(KeyOf(1)), nullptr);
  EXPECT_FALSE(job.Start(KeyOf(1), failing));
  EXPECT_EQ(calls.load(), 1);
}

TEST(StillFrameJob, WorkThatReturnsNothingFails)
{
  StillFrameJob job;
  job.Start(KeyOf(1), [](const StillFrameControl&) { return std::shared_ptr<const void>(); });
  ASSERT_EQ(WaitWhileRunning(job, KeyOf(1)), Status::Failed);
  EXPECT_FALSE(job.GetError().empty());
}

TEST(StillFrameJob, ActivityCountsRunningJobsAndCancelAllSticks)
{
  const StillFrameActivity before = darksheet::GetStillFrameActivity();
  EXPECT_EQ(before.Running, 0);
  Gate gate;
  StillFrameJob first, second;
  first.Start(KeyOf(1),
    [&](const StillFrameControl& control) -> std::shared_ptr<const void>
    {
      control.SetProgress(0.5);
      if (!gate.Wait(control))
      {
        throw std::runtime_error("cancelled");
      }
      return std::make_shared<const int>(1);
    });
  second.Start(KeyOf(2), GatedWork(gate, 2));
  for (int i = 0; i < 20000 && first.GetProgress() < 0.5; ++i)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const StillFrameActivity running = darksheet::GetStillFrameActivity();
  EXPECT_EQ(running.Running, 2);
  EXPECT_DOUBLE_EQ(running.Progress, 0.25); // (0.5 + 0) / 2
  EXPECT_EQ(running.Finished, before.Finished);

  darksheet::CancelAllStillFrames();
  EXPECT_EQ(WaitWhileRunning(first, KeyOf(1)), Status::Cancelled);
  EXPECT_EQ(WaitWhileRunning(second, KeyOf(2)), Status::Cancelled);
  EXPECT_FALSE(first.Start(KeyOf(1), GatedWork(gate, 3))); // the user's cancel sticks
  EXPECT_EQ(first.GetResult<int>(KeyOf(1)), nullptr);
  EXPECT_EQ(darksheet::GetStillFrameActivity().Running, 0);

  gate.Open();
  EXPECT_TRUE(first.Start(KeyOf(3), GatedWork(gate, 3))); // a new key runs again
  ASSERT_EQ(WaitWhileRunning(first, KeyOf(3)), Status::Finished);
  EXPECT_EQ(darksheet::GetStillFrameActivity().Finished, before.Finished + 1);
}

TEST(StillFrameJob, ProgressiveStillFramesAreOffUnlessTurnedOn)
{
  EXPECT_FALSE(darksheet::GetProgressiveStillFrames());
  darksheet::SetProgressiveStillFrames(true);
  EXPECT_TRUE(darksheet::GetProgressiveStillFrames());
  darksheet::SetProgressiveStillFrames(false);
}

TEST(StillFrameJob, DestroyingARunningJobCancelsAndWaits)
{
  std::atomic<bool> sawCancel{ false };
  Gate never;
  {
    StillFrameJob job;
    job.Start(KeyOf(1),
      [&](const StillFrameControl& control) -> std::shared_ptr<const void>
      {
        sawCancel = !never.Wait(control);
        return nullptr;
      });
  }
  EXPECT_TRUE(sawCancel.load());
  EXPECT_EQ(darksheet::GetStillFrameActivity().Running, 0);
}
