#include "StillFrameJob.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <mutex>
#include <thread>
#include <utility>

namespace darksheet
{

// ---------------------------------------------------------------------------------------
// StillFrameKey

StillFrameKey& StillFrameKey::Add(double value)
{
  std::uint64_t bits = 0;
  static_assert(sizeof(bits) == sizeof(value), "a double is 64 bits");
  std::memcpy(&bits, &value, sizeof(bits));
  this->Words.push_back(bits);
  return *this;
}

StillFrameKey& StillFrameKey::Add(std::uint64_t value)
{
  this->Words.push_back(value);
  return *this;
}

StillFrameKey& StillFrameKey::Add(const std::string& value)
{
  // The length first, so that ("ab", "c") and ("a", "bc") differ.
  this->Words.push_back(value.size());
  for (std::size_t i = 0; i < value.size(); i += 8)
  {
    std::uint64_t word = 0;
    std::memcpy(&word, value.data() + i, std::min<std::size_t>(8, value.size() - i));
    this->Words.push_back(word);
  }
  return *this;
}

StillFrameKey& StillFrameKey::Add(const double* values, int count)
{
  for (int i = 0; i < count; ++i)
  {
    this->Add(values[i]);
  }
  return *this;
}

namespace
{
// FNV-1a.
constexpr std::uint64_t HashStart = 1469598103934665603ull;
std::uint64_t HashBytes(std::uint64_t hash, const unsigned char* bytes, std::size_t size)
{
  for (std::size_t i = 0; i < size; ++i)
  {
    hash ^= bytes[i];
    hash *= 1099511628211ull;
  }
  return hash;
}
} // namespace

StillFrameKey& StillFrameKey::AddBytes(const void* data, std::size_t size)
{
  this->Words.push_back(size);
  this->Words.push_back(HashBytes(HashStart, static_cast<const unsigned char*>(data), size));
  return *this;
}

std::uint64_t StillFrameKey::Hash() const
{
  return HashBytes(HashStart, reinterpret_cast<const unsigned char*>(this->Words.data()),
    this->Words.size() * sizeof(std::uint64_t));
}

// ---------------------------------------------------------------------------------------
// The state one job's thread shares with the job, its control and the registry.

struct StillFrameControl::State
{
  StillFrameKey Key;
  // Set by a new key or Reset (the state is then dropped), or by CancelAllStillFrames (the
  // user: the state stays, Cancelled, so the same key is not restarted).
  std::atomic<bool> Cancel{ false };
  std::atomic<double> Progress{ 0.0 };

  mutable std::mutex Mutex; // guards the three below
  StillFrameJob::Status Status = StillFrameJob::Status::Running;
  std::shared_ptr<const void> Result;
  std::string Error;

  std::thread Thread; // touched by the owning job only
  /// Set last by the thread: joining it then does not wait.
  std::atomic<bool> Done{ false };
};

namespace
{

/// The jobs running in this process.
struct Registry
{
  std::mutex Mutex;
  std::vector<std::weak_ptr<StillFrameControl::State>> Running;
  std::atomic<std::uint64_t> Finished{ 0 };
  std::atomic<bool> Progressive{ false };

  void Add(const std::shared_ptr<StillFrameControl::State>& state)
  {
    std::lock_guard<std::mutex> lock(this->Mutex);
    this->Running.push_back(state);
  }

  void Remove(const StillFrameControl::State* state)
  {
    std::lock_guard<std::mutex> lock(this->Mutex);
    this->Running.erase(std::remove_if(this->Running.begin(), this->Running.end(),
                          [state](const std::weak_ptr<StillFrameControl::State>& w)
                          {
                            auto s = w.lock();
                            return !s || s.get() == state;
                          }),
      this->Running.end());
  }
};

Registry& TheRegistry()
{
  static Registry registry;
  return registry;
}

/// The thread's body: runs the work, records its result or why it has none.
void RunJob(const std::shared_ptr<StillFrameControl::State>& state, const StillFrameJob::Work& work)
{
  std::shared_ptr<const void> result;
  std::string error;
  try
  {
    result = work(StillFrameControl(state));
  }
  catch (const std::exception& e)
  {
    error = e.what();
  }
  catch (...)
  {
    error = "unknown exception";
  }
  bool finished = false;
  {
    std::lock_guard<std::mutex> lock(state->Mutex);
    if (state->Cancel)
    {
      // Whatever the work returned, a cancelled frame is never shown.
      state->Status = StillFrameJob::Status::Cancelled;
    }
    else if (!error.empty() || !result)
    {
      state->Status = StillFrameJob::Status::Failed;
      state->Error = error.empty() ? "the still frame's render returned no image" : error;
    }
    else
    {
      state->Status = StillFrameJob::Status::Finished;
      state->Result = std::move(result);
      state->Progress = 1.0;
      finished = true;
    }
  }
  Registry& registry = TheRegistry();
  registry.Remove(state.get());
  if (finished)
  {
    ++registry.Finished;
    LogStillFrameEvent("finished", state->Key);
  }
  else if (state->Cancel)
  {
    LogStillFrameEvent("cancelled", state->Key);
  }
  state->Done = true;
}

} // namespace

// ---------------------------------------------------------------------------------------
// StillFrameControl

StillFrameControl::StillFrameControl(std::shared_ptr<State> state)
  : JobState(std::move(state))
{
}

bool StillFrameControl::IsCancelled() const
{
  return this->JobState->Cancel.load();
}

void StillFrameControl::SetProgress(double fraction) const
{
  this->JobState->Progress = std::min(1.0, std::max(0.0, fraction));
}

// ---------------------------------------------------------------------------------------
// StillFrameJob

StillFrameJob::StillFrameJob() = default;

StillFrameJob::~StillFrameJob()
{
  this->Reset();
  this->JoinRetired(true);
}

StillFrameJob::Status StillFrameJob::GetStatus(const StillFrameKey& key) const
{
  if (!this->Current || this->Current->Key != key)
  {
    return Status::Idle;
  }
  std::lock_guard<std::mutex> lock(this->Current->Mutex);
  return this->Current->Status;
}

bool StillFrameJob::Start(const StillFrameKey& key, Work work)
{
  if (this->Current && this->Current->Key == key)
  {
    // Running, done, failed, or cancelled by the user: each sticks until the key changes.
    return false;
  }
  this->Reset();
  auto state = std::make_shared<StillFrameControl::State>();
  state->Key = key;
  TheRegistry().Add(state);
  LogStillFrameEvent("started", key);
  state->Thread = std::thread(RunJob, state, std::move(work));
  this->Current = std::move(state);
  return true;
}

std::shared_ptr<const void> StillFrameJob::GetResultData(const StillFrameKey& key) const
{
  if (!this->Current || this->Current->Key != key)
  {
    return nullptr;
  }
  std::lock_guard<std::mutex> lock(this->Current->Mutex);
  return this->Current->Status == Status::Finished ? this->Current->Result : nullptr;
}

double StillFrameJob::GetProgress() const
{
  return this->Current ? this->Current->Progress.load() : 0.0;
}

std::string StillFrameJob::GetError() const
{
  if (!this->Current)
  {
    return std::string();
  }
  std::lock_guard<std::mutex> lock(this->Current->Mutex);
  return this->Current->Error;
}

void StillFrameJob::Reset()
{
  if (this->Current)
  {
    // Not waited for: the work stops at its next poll of IsCancelled, which may be a while
    // (a GUI's interaction must not wait for it). It no longer counts as running.
    this->Current->Cancel = true;
    TheRegistry().Remove(this->Current.get());
    this->Retired.push_back(std::move(this->Current));
    this->Current.reset();
  }
  this->JoinRetired(false);
}

void StillFrameJob::JoinRetired(bool wait)
{
  auto joinable = [wait](const std::shared_ptr<StillFrameControl::State>& state)
  { return wait || state->Done.load(); };
  for (const auto& state : this->Retired)
  {
    if (joinable(state) && state->Thread.joinable())
    {
      state->Thread.join();
    }
  }
  this->Retired.erase(std::remove_if(this->Retired.begin(), this->Retired.end(),
                        [](const std::shared_ptr<StillFrameControl::State>& state)
                        { return !state->Thread.joinable(); }),
    this->Retired.end());
}

// ---------------------------------------------------------------------------------------
// Process-wide

StillFrameActivity GetStillFrameActivity()
{
  Registry& registry = TheRegistry();
  StillFrameActivity activity;
  {
    std::lock_guard<std::mutex> lock(registry.Mutex);
    double progress = 0.0;
    for (const auto& weak : registry.Running)
    {
      if (auto state = weak.lock())
      {
        ++activity.Running;
        progress += state->Progress.load();
      }
    }
    activity.Progress = activity.Running > 0 ? progress / activity.Running : 0.0;
  }
  activity.Finished = registry.Finished.load();
  return activity;
}

void CancelAllStillFrames()
{
  Registry& registry = TheRegistry();
  std::lock_guard<std::mutex> lock(registry.Mutex);
  for (const auto& weak : registry.Running)
  {
    if (auto state = weak.lock())
    {
      state->Cancel = true;
    }
  }
}

void SetProgressiveStillFrames(bool progressive)
{
  TheRegistry().Progressive = progressive;
}

bool GetProgressiveStillFrames()
{
  return TheRegistry().Progressive.load();
}

void LogStillFrameEvent(const char* event, const StillFrameKey& key)
{
  static const char* const path = std::getenv("DARKSHEET_STILL_FRAME_LOG");
  if (!path || !*path)
  {
    return;
  }
  static std::mutex mutex;
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
    std::chrono::system_clock::now().time_since_epoch())
                    .count();
  std::lock_guard<std::mutex> lock(mutex);
  std::ofstream out(path, std::ios::app);
  out << ms << ' ' << event << ' ' << std::hex << key.Hash() << '\n';
}

} // namespace darksheet
