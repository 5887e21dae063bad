// Header-only reading of a snapshot (what ParaView's RequestInformation needs).
#include "SnapshotIO.h"

namespace darksheet
{

ParticleSet ReadSnapshotHeader(const std::string& path, const ReadOptions& options)
{
  // TODO(lead): read the header block alone; this reads everything then drops the data.
  ParticleSet set = ReadSnapshot(path, options);
  set.Positions = {};
  set.Velocities = {};
  set.IDs = {};
  set.Masses = {};
  return set;
}

} // namespace darksheet
