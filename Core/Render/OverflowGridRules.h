// DarkSheet: the overflow grid's numbers, shared by the GPU engine (which emits them into
// its shaders, Engine/EngineLayout.h) and the CPU model of the grid (OverflowGridModel.h),
// so the two follow the same rules by construction.
#pragma once

namespace darksheet
{
namespace overflow
{

/// Depth bins of the slice placement over the mesh's depth range (DS_HIST_BINS).
constexpr int DepthBins = 64;
/// Floats per slice and pixel: S0, M, N, S2, M2 (DS_SLICE_FLOATS).
constexpr int FloatsPerSlice = 5;
/// Share of the pixel's mass distribution in the slice placement, the rest uniform
/// (uSliceAdapt); Documentation/engine.md gives the measurements behind 0.9.
constexpr double SliceAdaptation = 0.9;

} // namespace overflow
} // namespace darksheet
