// DarkSheet engine control: a full-quality still frame computed in the background (no GL,
// no VTK), so that a GUI shows a coarse frame at once and the exact one when it is done.
//
// A StillFrameJob runs one render function on its own std::thread. The function is keyed
// by what the frame depends on (StillFrameKey: data, camera, transfer function, size...):
// asking for the same key again neither restarts nor duplicates the work, a different key
// cancels the running work (the function polls StillFrameControl::IsCancelled between its
// work items) and starts the new one at once: the cancelled thread is joined once it has
// stopped (or by the job's destructor), never waited for by the caller of Start. The
// finished result stays until the key changes.
//
// Process-wide, the jobs of all mappers are counted (GetStillFrameActivity) so that a GUI
// can show their progress, re-render its views when one finishes, and cancel them all
// (CancelAllStillFrames: ParaView's abort button). Progressive still frames are off unless
// a GUI turns them on (SetProgressiveStillFrames): batch clients (pvpython, pvbatch) keep
// one synchronous full-quality frame per render, which is what a screenshot must be.
//
// With DARKSHEET_STILL_FRAME_LOG set to a file name, each event (a coarse frame drawn, a
// job started, finished, shown, cancelled) is appended to it as one line
// "<unix time in ms> <event> <key hash>", so a GUI test can order and time them.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace darksheet
{

/// What a still frame depends on, as exact values (two keys are equal only when every
/// value is bit-identical). Add() the same things in the same order for every frame.
class StillFrameKey
{
public:
  StillFrameKey& Add(double value);
  StillFrameKey& Add(std::uint64_t value);
  StillFrameKey& Add(const std::string& value);
  StillFrameKey& Add(const double* values, int count);
  /// A large buffer (a depth image): its size and a 64-bit hash of its bytes.
  StillFrameKey& AddBytes(const void* data, std::size_t size);

  bool operator==(const StillFrameKey& other) const { return this->Words == other.Words; }
  bool operator!=(const StillFrameKey& other) const { return !(*this == other); }
  bool IsEmpty() const { return this->Words.empty(); }
  /// A 64-bit hash of the values (for logs; equality uses the values themselves).
  std::uint64_t Hash() const;

private:
  std::vector<std::uint64_t> Words;
};

/// What the render function sees of its job.
class StillFrameControl
{
public:
  /// True once the job is cancelled: the function should return (or throw) soon.
  bool IsCancelled() const;
  /// The fraction of the work done, in [0, 1] (shown as the job's progress).
  void SetProgress(double fraction) const;

  struct State;
  explicit StillFrameControl(std::shared_ptr<State> state);

private:
  std::shared_ptr<State> JobState;
};

class StillFrameJob
{
public:
  enum class Status
  {
    Idle,      // no work for the key asked
    Running,   // the work for the key is being computed
    Finished,  // the result for the key is ready
    Failed,    // the work for the key threw: GetError() says why
    Cancelled, // the work for the key was cancelled by CancelAllStillFrames (not restarted)
  };

  /// The render function: computes the frame and returns it (any type, behind a
  /// shared_ptr); may throw (the message is kept as the job's error).
  using Work = std::function<std::shared_ptr<const void>(const StillFrameControl&)>;

  StillFrameJob();
  /// Cancels the running work and waits for it and for any cancelled work still stopping.
  ~StillFrameJob();
  StillFrameJob(const StillFrameJob&) = delete;
  StillFrameJob& operator=(const StillFrameJob&) = delete;

  /// The status of the work for `key` (Idle when the job holds another key or none).
  Status GetStatus(const StillFrameKey& key) const;

  /// Makes sure the frame for `key` is being computed or done: nothing happens when the
  /// job already holds `key` (running, finished, failed or cancelled by the user);
  /// otherwise the running work is cancelled (not waited for) and `work` starts on a new
  /// thread. Returns true when it started `work`.
  bool Start(const StillFrameKey& key, Work work);

  /// The finished result for `key`, or null (not finished, or another key).
  template <class T>
  std::shared_ptr<const T> GetResult(const StillFrameKey& key) const
  {
    return std::static_pointer_cast<const T>(this->GetResultData(key));
  }

  /// The running work's progress in [0, 1] (1 when finished, 0 when idle).
  double GetProgress() const;
  /// Why the last work failed (empty unless Failed).
  std::string GetError() const;

  /// Cancels the running work (not waited for); forgets the key and the result.
  void Reset();

private:
  std::shared_ptr<const void> GetResultData(const StillFrameKey& key) const;
  /// Joins the cancelled threads that have stopped (all of them when `wait`).
  void JoinRetired(bool wait);

  std::shared_ptr<StillFrameControl::State> Current;
  std::vector<std::shared_ptr<StillFrameControl::State>> Retired;
};

/// All still-frame jobs of the process, for a GUI.
struct StillFrameActivity
{
  /// Jobs running now.
  int Running = 0;
  /// Their mean progress in [0, 1] (0 when none runs).
  double Progress = 0.0;
  /// Jobs finished so far in this process (a change means: re-render to show them).
  std::uint64_t Finished = 0;
};
StillFrameActivity GetStillFrameActivity();

/// Cancels every running job (they are not restarted for the same key).
void CancelAllStillFrames();

/// Whether mappers draw still frames progressively (coarse at once, exact in the
/// background). Off by default; a GUI turns it on.
void SetProgressiveStillFrames(bool progressive);
bool GetProgressiveStillFrames();

/// Appends "<unix ms> <event> <key hash>" to $DARKSHEET_STILL_FRAME_LOG, if set.
void LogStillFrameEvent(const char* event, const StillFrameKey& key);

} // namespace darksheet
