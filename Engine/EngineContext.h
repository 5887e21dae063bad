// DarkSheet GL engine: what every part of the engine shares for one GL context: the
// capabilities found, the k-buffer's lock, the storage-buffer limit, the shader programs
// and the registry of GL objects (whose bytes the memory budget sums).
#pragma once

#include "EngineLayout.h"
#include "EngineTypes.h"
#include "GL/GLCapabilityProbe.h"
#include "GL/GLResources.h"
#include "GL/ShaderLibrary.h"

#include <cstddef>
#include <cstdint>

namespace darksheet
{

struct EngineContext
{
  bool Initialized = false; ///< Initialize() succeeded (capabilities probed, programs built)
  GLCapabilities Caps;
  KBufferLock Lock = KBufferLock::SpinLock;
  std::size_t StorageLimit = 0; ///< SetMaximumStorageBufferBytes (0: the GL's limit)
  std::uint64_t IndexRange = std::uint64_t(1) << 32; ///< SetIndexRangeForTesting
  GLResourceRegistry Registry;
  ShaderLibrary Shaders;

  /// The largest storage buffer the engine makes.
  std::size_t BlockLimit() const
  {
    return this->StorageLimit > 0 && this->StorageLimit < this->Caps.MaxShaderStorageBlockSize
      ? this->StorageLimit
      : this->Caps.MaxShaderStorageBlockSize;
  }
  bool SpinLock() const { return this->Lock == KBufferLock::SpinLock; }
};

} // namespace darksheet
