// DarkSheet GL engine: GPU time stamps (GL_TIMESTAMP queries) of whole frames and of the
// passes of one tile.
#pragma once

#include <epoxy/gl.h>

#include <cstdint>

namespace darksheet
{

/// A pair of time stamps around one frame, read without stalling (Poll) or waiting (Wait).
class FrameTimer
{
public:
  void Create();
  void Release();
  void MarkStart() const { glQueryCounter(this->Queries[0], GL_TIMESTAMP); }
  void MarkEnd() const { glQueryCounter(this->Queries[1], GL_TIMESTAMP); }
  /// The frame's milliseconds if the GPU has finished it (and it was not read yet).
  bool Poll(double& milliSeconds);
  /// Waits for the frame and returns its milliseconds.
  double Wait();
  /// A frame was marked and not read yet: `frame` names it (the Render() call).
  void SetPending(bool pending, std::uint64_t frame);
  bool Pending() const { return this->IsPending; }
  std::uint64_t Frame() const { return this->PendingFrame; }

private:
  double Read() const;
  GLuint Queries[2] = { 0, 0 };
  bool IsPending = false;
  std::uint64_t PendingFrame = 0;
};

/// Time stamps at the boundaries of a tile's passes: start, after the depth-range pass,
/// after the k-buffer (or column) pass, after the resolve.
class PassTimers
{
public:
  static constexpr int Boundaries = 4;
  void Create();
  void Release();
  void Mark(int boundary) const { glQueryCounter(this->Queries[boundary], GL_TIMESTAMP); }
  /// Waits for the tile's stamps and adds its pass times to `milliSeconds` (reset first
  /// when `first`).
  void Accumulate(bool first, double (&milliSeconds)[Boundaries - 1]) const;

private:
  GLuint Queries[Boundaries] = { 0, 0, 0, 0 };
};

} // namespace darksheet
