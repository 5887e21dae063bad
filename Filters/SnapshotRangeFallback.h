// TEMPORARY FALLBACK, to be deleted when h-io's Core/IO/SnapshotIO.h is on main: the
// signatures the distributed reader is written against, implemented by reading the whole
// snapshot and slicing it. It gives the right particles and metadata but none of the
// memory or time savings of a partial read. When SnapshotIO.h declares these functions, the
// redeclaration below fails to compile, so this file cannot be forgotten.
#pragma once

#include "Core/Common/Error.h"
#include "Core/IO/SnapshotIO.h"

#include <algorithm>
#include <cstdint>
#include <string>

namespace darksheet
{

inline std::uint64_t ReadSnapshotParticleCount(const std::string& path, const ReadOptions& options)
{
  return ReadSnapshot(path, options).Size();
}

inline ParticleSet ReadSnapshotRange(
  const std::string& path, const ReadOptions& options, std::uint64_t begin, std::uint64_t count)
{
  ParticleSet all = ReadSnapshot(path, options);
  if (begin + count > all.Size())
  {
    throw Error(path + ": particle range past the end of the snapshot");
  }
  auto slice = [&](auto& values)
  {
    if (!values.empty())
    {
      values.erase(values.begin() + static_cast<std::ptrdiff_t>(begin + count), values.end());
      values.erase(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(begin));
    }
  };
  slice(all.Positions);
  slice(all.Velocities);
  slice(all.IDs);
  slice(all.Masses);
  return all;
}

} // namespace darksheet
