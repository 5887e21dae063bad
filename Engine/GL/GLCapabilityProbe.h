// DarkSheet GL engine: what the current GL context offers, found from its version,
// extensions and limits only (no shader is compiled), so asking whether the engine can run
// is cheap.
#pragma once

#include "EngineTypes.h"

#include <string>

namespace darksheet
{

/// With a context current: fills `caps` and the k-buffer's `lock` (the spin lock when
/// `forceSpinLock` or DARKSHEET_GL_SPINLOCK is set). Returns false with `error` naming
/// each missing feature (e.g. "OpenGL 4.3 required, context is 3.3";
/// "GL_ARB_shader_storage_buffer_object missing").
bool ProbeCapabilities(
  bool forceSpinLock, GLCapabilities& caps, KBufferLock& lock, std::string& error);

/// Whether a GL_RENDERER string names a software rasterizer (llvmpipe, softpipe, swrast,
/// OSMesa), where the GPU's work runs on the CPU.
bool IsSoftwareRenderer(std::string renderer);

/// "interlock (ARB)", "interlock (NV)" or "atomic spin lock"
/// (GLCapabilities::KBufferSynchronisation).
const char* KBufferLockName(KBufferLock lock);

/// The k-buffer's serialisation for a GL with `caps` (no GL call): ARB interlock, else NV
/// interlock, both with GLSL 4.50 only, else the spin lock (always when `forceSpinLock`).
KBufferLock ChooseKBufferLock(const GLCapabilities& caps, bool forceSpinLock);

} // namespace darksheet
