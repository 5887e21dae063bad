// DarkSheet GL engine: GPU volume rendering of overlapping-tetrahedra phase-space meshes.
//
// Plain C++17 + OpenGL 4.3 core through libepoxy (works with whatever context is current:
// VTK's GLX window, a Qt widget, or an EGL pbuffer/surfaceless context) + GLM. No VTK
// types, so the same engine runs inside the ParaView mapper and in the headless EGL
// renderer.
//
// The method (see the .cxx for details and why each step is correct):
//  1. Depth-range pass: per pixel the nearest entry and farthest exit of any tet.
//  2. Single-pass k-buffer: every tet is rasterised (the rectangle of pixel centres it may
//     cover, built by a compute pre-pass from the particle buffer for Lagrangian meshes, or
//     by a geometry shader); each
//     fragment computes the exact ray/tet chord [t_in, t_out] and inserts the two events
//     (t_in, +rho), (t_out, -rho) into the pixel's sorted list of the k nearest events,
//     inside a per-pixel critical section (fragment-shader interlock where the GPU has
//     it, otherwise an atomic spin lock). Events that do not fit, or are evicted, go to
//     the pixel's column of a frustum-aligned voxel grid: S slices between the
//     pixel's depth range, each storing the net density change and the moment
//     sum(delta * (slice_far - t)), which together conserve the column density exactly,
//     and the same two sums of the tets' squared densities.
//  3. Resolve: front-to-back compositing, exact through the k-buffer intervals, then
//     slab by slab through the grid, each slab as background plus a dense part with the
//     slab's mean and second moment of density; early termination;
//     stops at the opaque depth; premultiplied output blended over the framebuffer.
//  ColumnDensity mode: every tet fragment adds rho * chord (perspective) or, for
//  parallel cameras, the exact mass of the tet inside the pixel's column / pixel area
//  (conservatively rasterised), so the image sums to the mass in view. RenderToImage
//  returns it; Render() shows it mapped through the transfer function (colour(s) with
//  alpha = opacity(s), s = column or log10 column), premultiplied.
//
// Usage: with the context current, Initialize(), then Set*() (they upload at once), then
// Render()/RenderToImage() as often as needed; ReleaseGraphicsResources() before the
// context goes away. Ray passes find a tet's pixels through its screen rectangle by
// default (GPURenderSettings::RectangleCoverage), the fragment's exact ray test deciding.
#pragma once

#include "Core/Render/RenderTypes.h"

#include <glm/mat4x4.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace darksheet
{

/// GL capabilities the engine found, for logging and tests.
struct GLCapabilities
{
  int Major = 0;
  int Minor = 0;
  bool FragmentShaderInterlockARB = false;
  bool FragmentShaderInterlockNV = false;
  bool ShaderAtomicFloatNV = false;
  std::string Renderer;
  std::string Version;
  /// "interlock (ARB)", "interlock (NV)" or "atomic spin lock"
  std::string KBufferSynchronisation;
  std::size_t MaxShaderStorageBlockSize = 0; ///< GL_MAX_SHADER_STORAGE_BLOCK_SIZE, bytes
  /// The set-up pre-pass can run (GPURenderSettings::SetUpPrePass): 10 storage-buffer
  /// bindings, storage blocks in the vertex and compute stages.
  bool SetUpPrePass = false;
  /// Storage buffers the particle positions of a Lagrangian mesh may be split across when
  /// they exceed MaxShaderStorageBlockSize (4, or 1 where the GL lacks the bindings).
  int PositionBuffers = 1;
};

struct GPURenderSettings
{
  int Width = 512;
  int Height = 512;
  RenderMode Mode = RenderMode::EmissionAbsorption;
  int K = 16;                 ///< k-buffer depth in events (2 per tet chord); >= 1
  int GridSlices = 64;        ///< depth slices of the overflow voxel grid; >= 1
  /// Optional GL depth texture of the opaque scene already drawn (window depth values in
  /// [0,1], same size as the image); 0 = none. Rays stop there.
  unsigned int OpaqueDepthTexture = 0;
  /// glm::mat4 projection * view of the camera that made OpaqueDepthTexture (to turn its
  /// window depths into ray distances); only read when OpaqueDepthTexture != 0.
  glm::dmat4 OpaqueViewProjection{ 1.0 };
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
  /// each one up once per batch of up to 2^19 tets (once per frame and tile when the draw
  /// fits one batch, for both ray passes), drops those covering no pixel centre, and draws
  /// the rest as plain rectangles (tetquad.vert): the same fragments in the same order as
  /// the geometry shader's, so the same image, without the geometry stage's cost (one
  /// emitted primitive per tet and pass, the double-precision set-up run twice).
  /// false, or a GL without GLCapabilities::SetUpPrePass: the geometry shader.
  bool SetUpPrePass = true;
  /// GPU memory the engine may hold for a frame (geometry, transfer function and the
  /// per-pixel buffers and targets). When EstimateBytes() of the whole image exceeds it,
  /// the image is rendered in tiles (rectangles of whole pixels, each with the whole
  /// image's rays, so the result is the same) whose buffers fit; a frame whose geometry
  /// plus one pixel row does not fit fails with a message saying so.
  std::size_t MemoryBudgetBytes = 512ull << 20;
  /// View-dependent level of detail for Lagrangian meshes (SetLagrangianParticles): the
  /// grid is drawn in blocks, each at the coarsest level l (every 2^l-th particle per axis,
  /// tet mass 8^l times) whose largest cell projects to at most this many pixels; blocks
  /// outside the view are skipped. 0 (default): full resolution, the exact mesh.
  double LodPixelError = 0.0;
  /// Render() only: draw the frame at 1/r of the resolution per axis (r x r output pixels
  /// per rendered pixel, same rays through their centres) and magnify it bilinearly over
  /// the viewport, for interactive frames: about r^2 fewer fragments. The LOD pixel error
  /// stays in output pixels. 1 (default): full resolution. RenderToImage ignores it.
  int ImageReduction = 1;
};

/// Statistics of the last frame (for tests and benchmarks).
struct GPUFrameStats
{
  std::size_t FragmentsTotal = 0;      ///< tet chords rasterised (if counted)
  std::size_t EventsOverflowed = 0;    ///< events that went to the voxel grid
  std::size_t MaxEventsPerPixel = 0;   ///< depth complexity: events (2 per chord), max pixel
  std::size_t BytesAllocated = 0;      ///< GPU buffers and textures held by the engine
  int Tiles = 0;                       ///< tiles the frame was rendered in (1: whole image)
  /// Tets submitted per level of detail ([0]: full resolution), summed over the tiles (a
  /// tet drawn in two tiles counts twice); without LOD all of them at level 0.
  std::vector<std::size_t> TetsDrawnPerLevel;
  /// GPU time of the frame (GL_TIMESTAMP queries). RenderToImage: this frame; Render():
  /// the previous frame's, once available (never stalls); -1 if unknown.
  double MilliSeconds = -1.0;
  /// Render() calls so far (this one included), and which of them MilliSeconds timed (0:
  /// none yet), so a caller adapting to the GPU time can tell a new measurement from an old.
  std::uint64_t FrameNumber = 0;
  std::uint64_t MilliSecondsFrameNumber = 0;
  /// RenderToImage only: GPU time of the passes, summed over the tiles: [0] depth range
  /// (0 in ColumnDensity mode), [1] k-buffer (or the column pass), [2] resolve.
  double PassMilliSeconds[3] = { -1.0, -1.0, -1.0 };
};

class PhaseSpaceGLEngine
{
public:
  PhaseSpaceGLEngine();
  ~PhaseSpaceGLEngine(); ///< does NOT need a current context; call ReleaseGraphicsResources first
  PhaseSpaceGLEngine(const PhaseSpaceGLEngine&) = delete;
  PhaseSpaceGLEngine& operator=(const PhaseSpaceGLEngine&) = delete;

  /// With the target context current: checks GL >= 4.3 core, SSBOs, image load/store,
  /// atomics, geometry shaders; compiles the shaders. Returns false and sets `error` to a
  /// message naming each missing feature (e.g. "OpenGL 4.3 required, context is 3.3";
  /// "GL_ARB_shader_storage_buffer_object missing"). Safe to call again (no-op once ok).
  bool Initialize(std::string& error);
  /// Use the atomic spin lock even where fragment-shader interlock exists (tests, and a
  /// workaround for drivers whose interlock is broken). Call before Initialize(). The
  /// environment variable DARKSHEET_GL_SPINLOCK=1 does the same.
  void SetForceSpinLock(bool force);
  /// Caps the size of any one storage buffer the engine makes (0, the default: the GL's
  /// GL_MAX_SHADER_STORAGE_BLOCK_SIZE). Positions over it are split across buffers, and
  /// tiles and set-up batches get smaller; tests use it to exercise those paths on small
  /// meshes. Call before setting the geometry.
  void SetMaximumStorageBufferBytes(std::size_t bytes);
  /// The shaders index tets and particles with 32-bit unsigned arithmetic: a frame may
  /// draw at most 2^32 tets of a Lagrangian mesh with the set-up pre-pass (6 per cell),
  /// 2^31 with the geometry shader (a signed first vertex), 2^30 of a generic mesh (4
  /// indices per tet), from at most 2^32 particles; a frame over that fails with a message
  /// saying so. Tests replace 2^32 by a small `range` to reach these limits with small
  /// meshes (0 restores 2^32).
  void SetIndexRangeForTesting(std::uint64_t range);
  const GLCapabilities& GetCapabilities() const;

  /// Geometry (both forms): needs Initialize() first; an upload failure (too big, out of
  /// memory) is reported by the next Render()/RenderToImage().
  /// Geometry, Lagrangian form: positions (xyz floats) of the n = dims product particles
  /// in Lagrangian order, index (i*ny + j)*nz + k; tets are rebuilt on the GPU exactly as
  /// Core/PhaseSpaceMesh.h does (Freudenthal split, periodic unwrapping relative to each
  /// cube's corner 0, density = tetMass / |V|). Uploaded once; call again when they change.
  void SetLagrangianParticles(const float* positions, const int dims[3], const double boxSize[3],
    double tetMass);

  /// Geometry, generic form: any tetrahedral mesh with a density per tet.
  void SetTetrahedra(const float* points, std::size_t numberOfPoints,
    const std::uint32_t* connectivity, const float* density, std::size_t numberOfTets);

  void SetTransferFunction(const TransferFunction& transferFunction);
  void SetCamera(const Camera& camera);

  /// Renders into the currently bound draw framebuffer at the settings' viewport, blending
  /// premultiplied colour over what is there (glBlendFunc(ONE, ONE_MINUS_SRC_ALPHA)).
  /// Leaves GL state as it found it except for the bindings it documents in the .cxx
  /// (the VTK mapper then resets VTK's state cache). Returns false with `error` set if it
  /// could not render (not initialised, over the memory budget, GL error).
  bool Render(const GPURenderSettings& settings, std::string& error);

  /// Reads the last Render() frame's GPU time into GetLastFrameStats().MilliSeconds if the
  /// GPU has finished it (never waits; Render() does this first too). True if it did. Lets
  /// a caller adapt the next frame to the one just drawn. Needs the context current.
  bool PollFrameTime();

  /// Renders offscreen into the engine's own framebuffer and reads back: RGBA
  /// (premultiplied, EmissionAbsorption) or ColumnDensity, rows bottom to top.
  bool RenderToImage(const GPURenderSettings& settings, Image& image, std::string& error);

  const GPUFrameStats& GetLastFrameStats() const;

  /// The bounds of every tet corner of the mesh set last (Lagrangian: the unwrapped cells
  /// of every level), whose depth range the slice placement's bins span (BoxDepthRange);
  /// for the CPU model of the overflow grid (OverflowGridModel.h).
  void GetMeshBounds(double lo[3], double hi[3]) const;

  /// Bytes RenderToImage/Render would hold for these settings (geometry, transfer
  /// function, k-buffer W*H*K*8, grid W*H*(5S+max(S,64))*4, counts, depth range, lock, targets).
  std::size_t EstimateBytes(const GPURenderSettings& settings, bool offscreenImage) const;

  /// Frees every GL object (the owning context must be current). Initialize() again
  /// before the next render.
  void ReleaseGraphicsResources();

private:
  struct Internals;
  std::unique_ptr<Internals> Impl;
};

} // namespace darksheet
