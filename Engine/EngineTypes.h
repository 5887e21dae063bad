// DarkSheet GL engine: the plain types of its interface (capabilities, frame settings,
// frame statistics). No GL, no VTK.
#pragma once

#include "Core/Render/RayBrick.h"
#include "Core/Render/RenderTypes.h"

#include <glm/mat4x4.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace darksheet
{

/// GL capabilities the engine found, for logging and tests.
/// How the k-buffer pass serialises one pixel's fragments (DS_INTERLOCK).
enum class KBufferLock : int
{
  SpinLock = 0,
  InterlockARB = 1,
  InterlockNV = 2
};

/// GPURenderSettings::DepthRange.
enum class DepthRangePath : int
{
  /// Walk where the GL is a software rasterizer (llvmpipe, 64^3 at 512^2: the pass 2.32 ->
  /// 1.52-1.58 s), rasterise elsewhere (on GPUs unmeasured so far: the GPU harness's
  /// still-walked-range row compares them).
  Automatic = 0,
  Walk = 1,
  Raster = 2
};

struct GLCapabilities
{
  int Major = 0;
  int Minor = 0;
  bool FragmentShaderInterlockARB = false;
  bool FragmentShaderInterlockNV = false;
  /// GL_NV_shader_atomic_float: the k-buffer's float sums by atomicAdd instead of a
  /// compare-and-swap loop (unless DARKSHEET_GL_NO_FLOAT_ATOMICS is set).
  bool ShaderAtomicFloatNV = false;
  std::string Renderer;
  std::string Version;
  /// GL_RENDERER names a software rasterizer (IsSoftwareRenderer: llvmpipe, softpipe,
  /// swrast, OSMesa).
  bool SoftwareRasterizer = false;
  /// "interlock (ARB)", "interlock (NV)" or "atomic spin lock"
  std::string KBufferSynchronisation;
  std::size_t MaxShaderStorageBlockSize = 0; ///< GL_MAX_SHADER_STORAGE_BLOCK_SIZE, bytes
  /// The set-up pre-pass can run (GPURenderSettings::SetUpPrePass): 10 storage-buffer
  /// bindings, storage blocks in the vertex and compute stages.
  bool SetUpPrePass = false;
  /// Storage buffers the particle positions of a Lagrangian mesh may be split across when
  /// they exceed MaxShaderStorageBlockSize (4, or 1 where the GL lacks the bindings).
  int PositionBuffers = 1;
  /// GL_SUBPIXEL_BITS: the rasteriser snaps vertices to 2^-bits pixel; the set-up
  /// pre-pass's coverage margin follows it (layout::CoverMargin).
  int SubPixelBits = 8;
};

struct GPURenderSettings
{
  int Width = 512;
  int Height = 512;
  RenderMode Mode = RenderMode::EmissionAbsorption;
  int K = 16;          ///< k-buffer depth in events (2 per tet chord); >= 1
  int GridSlices = 64; ///< depth slices of the overflow voxel grid; >= 1
  /// Optional GL depth texture of the opaque scene already drawn (window depth values in
  /// [0,1], same size as the image); 0 = none. Rays stop there.
  unsigned int OpaqueDepthTexture = 0;
  /// glm::mat4 projection * view of the camera that made OpaqueDepthTexture (to turn its
  /// window depths into ray distances); only read when OpaqueDepthTexture != 0.
  glm::dmat4 OpaqueViewProjection{ 1.0 };
  /// The rank's brick of a distributed render (Core/Render/RayBrick.h): the ray passes
  /// cut every chord at its faces, so only the part of each ray inside it is integrated
  /// (and the depth range, hence the overflow grid, spans that part only).
  /// EmissionAbsorption only; ignored in ColumnDensity mode. Default: disabled.
  RayBrick Brick;
  /// Viewport origin in the currently bound draw framebuffer (for Render()).
  int ViewportX = 0;
  int ViewportY = 0;
  /// Read back per-pixel event counts after the frame to fill GPUFrameStats'
  /// FragmentsTotal / EventsOverflowed / MaxEventsPerPixel (a W*H*4-byte read that
  /// stalls the pipeline). RenderToImage always collects them.
  bool CollectStatistics = false;
  /// EmissionAbsorption RenderToImage: take Image::ColumnDensity from the resolve's
  /// integral through the k-buffer intervals and grid slabs (exact for any K in exact
  /// arithmetic; its float event depths limit it to ~eps * t * rho per thin tet) instead of
  /// the per-fragment sum of rho * chord (the default, accurate to ~eps * tet size).
  /// With an opaque depth texture the integral is always used (it stops there).
  bool ColumnFromEvents = false;
  /// How the ray passes find a tet's pixels. true (default): one quad over the screen
  /// rectangle of pixel centres its projection may contain, the fragment's exact ray/tet
  /// test deciding (exact coverage; ~2x the fragments). false: the tet's front faces only
  /// (one fragment per covered pixel centre in exact arithmetic, but the rasteriser's
  /// sub-pixel snapping loses thin slivers: measured -2.8e-4 relative column mass on the
  /// z = 0 snapshot against -7e-5 with rectangles).
  bool RectangleCoverage = true;
  /// With RectangleCoverage, build the tets in a compute pre-pass (tetsetup.comp) that sets
  /// each one up once per batch of up to 2^19 tets (once per frame and tile, for both ray
  /// passes, when the memory budget holds every batch), drops those covering no pixel
  /// centre, and draws the rest as their coverage polygons (tetquad.vert: the projected
  /// corners' convex hull grown by layout::CoverMargin, 1/32 pixel at 8 sub-pixel bits,
  /// about half the rectangle's fragments; Documentation/engine.md, "Set-up pre-pass"):
  /// the same chords in the same order as the geometry shader's, so the same image,
  /// without the geometry stage's cost (one emitted primitive per tet and pass, the
  /// double-precision set-up run twice).
  /// false, or a GL without GLCapabilities::SetUpPrePass: the geometry shader.
  bool SetUpPrePass = true;
  /// Split the k-buffer pass by the depth test (kbuffer.frag, "Rejected by the depth
  /// test"): the tets that start beyond a pixel's bound (more than K chord events before
  /// it) go to the grid in a second draw without the list's code or lock. The list and the
  /// grid's sums are the same either way (the sums' float rounding follows the order of
  /// the adds). false: one draw, every tet through the list's code.
  bool DepthTestRejection = true;
  /// With DepthTestRejection and the set-up pre-pass: before the k-buffer pass's two draws,
  /// give each record whose fragments all lie on one side of its pixels' bounds to that
  /// draw alone (drawsplit.comp; GPUFrameStats::RecordsPerDrawClass), so the other draw
  /// does not rasterise it. The depth test still decides every fragment: the frame is the
  /// same bit for bit. false: both draws draw every record (for comparison).
  bool SplitRecordsBetweenDraws = true;
  /// The k-buffer pass's first draw keeps a pixel's list in registers while it inserts a
  /// chord's events (for K = 4, 8, 16, 32: layout::RegisterListSlots), one program per K.
  /// The list, the pended events and so the frame are the same bit for bit. false: the
  /// shifting insertion in the buffer, for every K (for comparison).
  bool RegisterList = true;
  /// With the set-up pre-pass: whether the depth-range pass walks the set-up records in a
  /// compute pass (depthrange.comp, recordwalk.glsl) or rasterises them (depthrange.frag):
  /// the same chords adding the same integer sums, so the same frame bit for bit.
  DepthRangePath DepthRange = DepthRangePath::Automatic;
  /// Full resolution (LodPixelError 0) on a Lagrangian grid: the grid is drawn as its fixed
  /// level-0 nodes (TetGeometry::FullResolutionItems, 2^3 cells and up), each tile those
  /// whose bounds may touch it, so a tile sets up, sorts and draws only their tets. Every
  /// tile and the whole image draw them in one order (tiled frames stay bit-identical to
  /// untiled ones). false: every tile draws every cell, in the grid's order (for
  /// comparison; the box path's frames are then the grid's bit for bit).
  bool CullFullResolutionPerTile = true;
  /// GPU memory the engine may hold for a frame (geometry, transfer function, the
  /// per-pixel buffers and targets, and set-up batches: one always, more in the room the
  /// rest leaves, GPUFrameStats::SetUpBatchesRun). When EstimateBytes() of the whole image
  /// exceeds it,
  /// the image is rendered in tiles (rectangles of whole pixels, each with the whole
  /// image's rays, so the result is the same) whose buffers fit; a frame whose geometry
  /// plus one pixel row does not fit fails with a message saying so.
  std::size_t MemoryBudgetBytes = 512ull << 20;
  /// View-dependent level of detail for Lagrangian meshes (SetLagrangianParticles): the
  /// grid is drawn in blocks, each at the coarsest level l (every 2^l-th particle per axis,
  /// tet mass 8^l times) whose largest cell projects to at most this many pixels; blocks
  /// outside the view are skipped. 0 (default): full resolution, the exact mesh. Lagrangian
  /// boxes (SetLagrangianBoxes) coarsen by the same rule, each box its own octree
  /// (Core/Mesh/BoxLod.h).
  double LodPixelError = 0.0;
  /// Render() only: draw the frame at 1/r of the resolution per axis (r x r output pixels
  /// per rendered pixel, same rays through their centres) and magnify it bilinearly over
  /// the viewport, for interactive frames: about r^2 fewer fragments. The LOD pixel error
  /// stays in output pixels. 1 (default): full resolution. RenderToImage ignores it, and
  /// so does a frame whose camera has a WindowCenter (a tile of a magnified screenshot).
  int ImageReduction = 1;
  /// RenderToImage, emission-absorption, set-up pre-pass: after each tile, run the floor
  /// calibration (Passes/FloorCalibration.h): the tile's fragments again through a bare
  /// raster pass, a bare additive pass and a bare K-slot insertion, timed like the passes
  /// (GPUFrameStats::FloorMilliSeconds). Not part of the frame's time or image.
  bool CalibrateFloor = false;
  /// A frame whose ray passes would draw exactly what the previous frame's drew (same
  /// geometry, camera, image, K, slices, LOD, brick; a transfer-function edit) runs the
  /// resolve alone for the tile whose rays that frame left in the buffers, its last: the
  /// whole frame when it is one tile (Engine/RayState.h; GPUFrameStats::ResolveOnly,
  /// TilesResolvedAlone), which gives the same image. Benchmarks and race checks turn it
  /// off so that every frame runs every pass.
  bool ReuseRayPasses = true;
};

/// Statistics of the last frame (for tests and benchmarks).
struct GPUFrameStats
{
  std::size_t FragmentsTotal = 0;    ///< tet chords rasterised (if counted)
  std::size_t EventsOverflowed = 0;  ///< events that went to the voxel grid
  std::size_t MaxEventsPerPixel = 0; ///< depth complexity: events (2 per chord), max pixel
  /// Chords the k-buffer's list draw took (the rest went past the list by the depth test:
  /// GPURenderSettings::DepthTestRejection); counted with FragmentsTotal.
  std::size_t ChordsThroughList = 0;
  /// Set-up records the k-buffer pass sorted between its draws (drawsplit.comp), summed over
  /// the tiles, by layout::DrawClass: [0] drawn by both draws, [1] by the first alone, [2] by
  /// the second alone; counted with FragmentsTotal, all 0 where it sorts none
  /// (GPURenderSettings::SplitRecordsBetweenDraws).
  std::size_t RecordsPerDrawClass[3] = { 0, 0, 0 };
  /// The k-buffer pass's first draw kept the list in registers, this many slots
  /// (layout::RegisterListSlots, GPURenderSettings::RegisterList); 0: the shifting insertion,
  /// or no k-buffer pass (column density).
  int KBufferListSlots = 0;
  /// The depth-range pass walked the set-up records in compute (GPURenderSettings::
  /// DepthRange) rather than rasterising them.
  bool DepthRangeWalked = false;
  std::size_t BytesAllocated = 0;    ///< GPU buffers and textures held by the engine
  int Tiles = 0;                     ///< tiles the frame was rendered in (1: whole image)
  /// Tiles that ran the resolve alone (RayState.h; 0 or 1): nothing the ray passes read
  /// changed since the previous frame (a transfer-function edit), whose last tile's rays
  /// the buffers still held.
  int TilesResolvedAlone = 0;
  /// Every tile ran the resolve alone (a frame of one tile): its depth-range and k-buffer
  /// times are then ~0 and its counts those of the previous frame.
  bool ResolveOnly() const { return this->Tiles > 0 && this->TilesResolvedAlone == this->Tiles; }
  /// Set-up pre-pass batches dispatched, all tiles and passes (the floor calibration's
  /// included): a batch per tile when the memory budget holds every batch's records, else
  /// a batch per tile and tet draw (0 without the pre-pass).
  std::size_t SetUpBatchesRun = 0;
  /// Tets submitted per level of detail ([0]: full resolution), summed over the tiles (a
  /// tet drawn in two tiles counts twice; a tile resolved alone submits none); without LOD
  /// all of them at level 0.
  std::vector<std::size_t> TetsDrawnPerLevel;
  /// GPU time of the frame (GL_TIMESTAMP queries). RenderToImage: this frame; Render():
  /// the previous frame's, once available (never stalls); -1 if unknown. A CalibrateFloor
  /// frame of several tiles: the sum of PassMilliSeconds (its stamps would enclose the
  /// calibration of the tiles before the last).
  double MilliSeconds = -1.0;
  /// Render() calls so far (this one included), and which of them MilliSeconds timed (0:
  /// none yet), so a caller adapting to the GPU time can tell a new measurement from an old.
  std::uint64_t FrameNumber = 0;
  std::uint64_t MilliSecondsFrameNumber = 0;
  /// RenderToImage only: GPU time of the passes, summed over the tiles: [0] depth range
  /// (0 in ColumnDensity mode), [1] k-buffer (or the column pass), [2] resolve.
  double PassMilliSeconds[3] = { -1.0, -1.0, -1.0 };
  /// With GPURenderSettings::CalibrateFloor, summed over the tiles (-1: not run): GPU time
  /// of [0] the raster floor (an atomic add per coverage fragment, no ray), [1] the
  /// additive floor (the chord test, an atomic add per hit), [2] the K-slot insertion floor
  /// (the chord test, both depths into K slots, lock free); the coverage's fragments and
  /// the hits the additive floor counted (equal to FragmentsTotal: the same chords).
  double FloorMilliSeconds[3] = { -1.0, -1.0, -1.0 };
  /// With CalibrateFloor: GPU time of the set-up pre-pass alone (-1: not run).
  double SetUpMilliSeconds = -1.0;
  std::size_t FloorRasterFragments = 0;
  std::size_t FloorHitFragments = 0;
  /// With CalibrateFloor: the compute walk (floor_walk.comp: the additive floor's chord test
  /// and atomic per hit, the rows of each record's polygon walked by a compute invocation,
  /// no rasteriser), its time summed over the tiles (-1: not run) and its hits (equal to
  /// FloorHitFragments: the same chords).
  double FloorWalkMilliSeconds = -1.0;
  std::size_t FloorWalkHits = 0;
};

} // namespace darksheet
