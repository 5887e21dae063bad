// DarkSheet engine control: which picture a progressive still render shows (no GL, no VTK).
//
// A still render with a key (StillFrameJob.h) shows the full-quality frame for that key
// when its background job has finished it; until then it shows a coarse frame, drawn once
// per key at once (the caller's interactive levels) and cached, while the full frame is
// computed by the job. A new key cancels the old job and drops the old frames.
//
// Used by vtkPhaseSpaceVolumeMapper's CPU engine when progressive still frames are on; it
// only sees images behind shared_ptrs, so it is unit-tested without GL (Testing/Engine).
#pragma once

#include "StillFrameJob.h"

#include <functional>
#include <memory>
#include <string>
#include <utility>

namespace darksheet
{

template <class Image>
class ProgressiveStillFrame
{
public:
  using Frame = std::shared_ptr<const Image>;

  struct Shown
  {
    Frame Picture;
    /// True when Picture is the full-quality frame.
    bool Final = false;
    /// True when Picture was drawn by this call (not taken from the cache or the job).
    bool Drawn = false;
  };

  using FullFrame = std::function<Frame(const StillFrameControl&)>;

  /// The picture for a still render of `key`. `coarse()` draws the coarse frame on the
  /// calling thread; `makeFull()`, called on the calling thread only when the job for `key`
  /// must start, returns the function that computes the full frame on the job's thread (it
  /// must only read what it captured by value, and poll control.IsCancelled()).
  Shown Render(const StillFrameKey& key, const std::function<Frame()>& coarse,
    const std::function<FullFrame()>& makeFull)
  {
    Shown shown;
    if (this->Key != key)
    {
      this->Cancel();
      this->Key = key;
    }
    if ((shown.Picture = this->Job.template GetResult<Image>(key)))
    {
      shown.Final = true;
      if (!this->ShownFinal)
      {
        this->ShownFinal = true;
        LogStillFrameEvent("shown", key);
      }
      return shown;
    }
    if (!this->Coarse)
    {
      this->Coarse = coarse();
      shown.Drawn = true;
      LogStillFrameEvent("coarse", key);
    }
    shown.Picture = this->Coarse;
    if (this->Job.GetStatus(key) == StillFrameJob::Status::Idle)
    {
      this->Job.Start(key,
        [full = makeFull()](const StillFrameControl& control) -> std::shared_ptr<const void>
        { return full(control); });
    }
    return shown;
  }

  /// For a render that is not progressive (interactive, a screenshot, another engine):
  /// cancels the background work and forgets the frames.
  void Cancel()
  {
    this->Job.Reset();
    this->Coarse.reset();
    this->Key = StillFrameKey();
    this->ShownFinal = false;
  }

  StillFrameJob::Status GetStatus() const { return this->Job.GetStatus(this->Key); }
  /// Why the last full frame failed (empty unless GetStatus() is Failed).
  std::string GetError() const { return this->Job.GetError(); }

private:
  StillFrameJob Job;
  StillFrameKey Key;
  Frame Coarse;
  bool ShownFinal = false;
};

} // namespace darksheet
