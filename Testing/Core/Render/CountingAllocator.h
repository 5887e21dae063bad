// Test helper: replaces the global operator new / delete with ones that count the bytes
// live and the peak, so that a test or benchmark can measure what a call holds at most.
// Include it in exactly one translation unit of an executable (it defines the replacement
// operators, which a program may have only once).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace countingallocator
{

inline std::atomic<std::size_t> Live{ 0 };
inline std::atomic<std::size_t> Peak{ 0 };

/// Bytes live now; and the peak since the last ResetPeak.
inline std::size_t LiveBytes()
{
  return Live.load();
}
inline std::size_t PeakBytes()
{
  return Peak.load();
}
inline void ResetPeak()
{
  Peak.store(Live.load());
}

// Each block carries its size in a header of max_align_t's size, so delete knows it.
constexpr std::size_t Header = alignof(std::max_align_t);

inline void* Allocate(std::size_t bytes)
{
  void* block = std::malloc(bytes + Header);
  if (!block)
  {
    throw std::bad_alloc();
  }
  *static_cast<std::size_t*>(block) = bytes;
  const std::size_t live = Live.fetch_add(bytes) + bytes;
  std::size_t peak = Peak.load();
  while (live > peak && !Peak.compare_exchange_weak(peak, live))
  {
  }
  return static_cast<char*>(block) + Header;
}

inline void Release(void* pointer)
{
  if (!pointer)
  {
    return;
  }
  void* block = static_cast<char*>(pointer) - Header;
  Live.fetch_sub(*static_cast<std::size_t*>(block));
  std::free(block);
}

} // namespace countingallocator

void* operator new(std::size_t bytes)
{
  return countingallocator::Allocate(bytes);
}
void* operator new[](std::size_t bytes)
{
  return countingallocator::Allocate(bytes);
}
void operator delete(void* pointer) noexcept
{
  countingallocator::Release(pointer);
}
void operator delete[](void* pointer) noexcept
{
  countingallocator::Release(pointer);
}
void operator delete(void* pointer, std::size_t) noexcept
{
  countingallocator::Release(pointer);
}
void operator delete[](void* pointer, std::size_t) noexcept
{
  countingallocator::Release(pointer);
}
