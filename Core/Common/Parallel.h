// DarkSheet core: a minimal parallel-for the numerics use, replaceable by the host.
//
// The core has no threading library of its own beyond std::thread. The VTK adapters pass
// a vtkSMPTools-backed executor instead, so inside ParaView the meshing runs on VTK's
// thread pool and honours its settings.
#pragma once

#include <algorithm>
#include <cstddef>
#include <functional>
#include <thread>
#include <vector>

namespace darksheet
{

/// Runs body(begin, end) over disjoint chunks covering [0, count), possibly concurrently.
using ParallelFor =
  std::function<void(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)>;

/// The default executor: one contiguous chunk per hardware thread.
inline void StdThreadParallelFor(
  std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)
{
  const std::size_t threads =
    std::max<std::size_t>(1, std::min<std::size_t>(std::thread::hardware_concurrency(), count));
  if (threads <= 1)
  {
    body(0, count);
    return;
  }
  std::vector<std::thread> pool;
  const std::size_t chunk = (count + threads - 1) / threads;
  for (std::size_t begin = 0; begin < count; begin += chunk)
  {
    pool.emplace_back(body, begin, std::min(count, begin + chunk));
  }
  for (auto& t : pool)
  {
    t.join();
  }
}

} // namespace darksheet
