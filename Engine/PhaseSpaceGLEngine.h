// DarkSheet GL engine: GPU volume rendering of overlapping-tetrahedra phase-space meshes.
//
// Plain C++17 + OpenGL 4.3 core through libepoxy (works with whatever context is current:
// VTK's GLX window, a Qt widget, or an EGL pbuffer/surfaceless context) + GLM. No VTK
// types, so the same engine runs inside the ParaView mapper and in the headless EGL
// renderer. Documentation/engine.md describes the method, the rules the passes share with
// the CPU reference, and where each part lives (one file per pass under Passes/).
//
// Usage: with the context current, Initialize(), then Set*() (they upload at once), then
// Render()/RenderToImage() as often as needed; ReleaseGraphicsResources() before the
// context goes away.
#pragma once

#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Render/RenderTypes.h"
#include "EngineTypes.h"

#include <cstdint>
#include <memory>
#include <string>

namespace darksheet
{

class PhaseSpaceGLEngine
{
public:
  PhaseSpaceGLEngine();
  /// Does NOT need a current context: GL objects still held are left to their context;
  /// call ReleaseGraphicsResources first.
  ~PhaseSpaceGLEngine();
  PhaseSpaceGLEngine(const PhaseSpaceGLEngine&) = delete;
  PhaseSpaceGLEngine& operator=(const PhaseSpaceGLEngine&) = delete;

  /// With the target context current: whether it has what the engine needs (GL >= 4.3
  /// core, SSBOs, image load/store, atomics, geometry shaders), from its version, extensions
  /// and limits alone (no shader is compiled: cheap). False with `error` naming each
  /// missing feature (e.g. "OpenGL 4.3 required, context is 3.3").
  static bool IsSupported(std::string& error);
  /// With the target context current: IsSupported's checks, then compiles the shaders.
  /// Returns false and sets `error` to a message naming each missing feature or the shader
  /// that failed. Safe to call again (no-op once ok).
  bool Initialize(std::string& error);
  /// Use the atomic spin lock even where fragment-shader interlock exists (tests, and a
  /// workaround for drivers whose interlock is broken). Call before Initialize(). The
  /// environment variable DARKSHEET_GL_SPINLOCK=1 does the same.
  void SetForceSpinLock(bool force);
  /// For tests: Initialize() tries `lock` first, whatever the GL offers (the fallback below
  /// runs when this GL cannot build it). A k-buffer program that fails to compile or link
  /// with interlock (a driver bug, or a GL that lacks it) is rebuilt with the spin lock,
  /// and GetCapabilities().KBufferSynchronisation says why.
  void SetKBufferLockForTesting(KBufferLock lock);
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

  /// Geometry (both forms): needs Initialize() first (geometry set before it, or an upload
  /// failure: too big, out of memory, is reported by the next Render()/RenderToImage()).
  /// Geometry, Lagrangian form: positions (xyz floats) of the n = dims product particles
  /// in Lagrangian order, index (i*ny + j)*nz + k; tets are rebuilt on the GPU exactly as
  /// Core/Mesh/PhaseSpaceMesh.h does (Freudenthal split, periodic unwrapping relative to each
  /// cube's corner 0, density = tetMass / |V|). Uploaded once; call again when they change.
  void SetLagrangianParticles(
    const float* positions, const int dims[3], const double boxSize[3], double tetMass);

  /// Geometry, Lagrangian boxes (Core/Mesh/LagrangianBoxes.h): the tets of the set's boxes,
  /// each built on the GPU from the box's points with the whole-grid form's rule (the
  /// serial mesh's periodic unwrapping relative to each cell's base corner, density
  /// tetMass / max(|V|, the volume floor)), so a box draws exactly the tets the whole grid
  /// draws for its cells; boxes may overlap the periodic boundary and each other (a tet
  /// held twice is drawn twice). What is kept: on the GPU the points (split across storage
  /// buffers like the grid's positions past GL_MAX_SHADER_STORAGE_BLOCK_SIZE; an error
  /// names the limit when even MaxPositionParts buffers cannot hold them) and, per tile,
  /// the list of the boxes that may touch it (32 bytes a box); on the host only a table of
  /// 88 bytes per box (cells, first point and tet, bounds of the unwrapped corners, for the
  /// per-tile culling and the depth range; about 0.12 byte per point for boxes of 8^3
  /// cells), and the octree of the boxes for their level of detail (Core/Mesh/BoxLod.h,
  /// about 144 bytes per node, 20 bytes per point for boxes of 8^3 cells). `boxes` may be
  /// freed once this returns. With GPURenderSettings::LodPixelError > 0 each box's octree
  /// nodes are drawn at their levels (the CPU engine's choice and tets). The frame's
  /// limits are the whole grid's (2^32 points and tets, 2^31 tets through the geometry
  /// shader). A malformed set (counts that disagree, a box outside the grid, a tet mass
  /// that is not positive) is reported by the next frame, naming the box.
  void SetLagrangianBoxes(const LagrangianBoxSet& boxes);

  /// Geometry, generic form: any tetrahedral mesh with a density per tet.
  void SetTetrahedra(const float* points, std::size_t numberOfPoints,
    const std::uint32_t* connectivity, const float* density, std::size_t numberOfTets);

  /// Kept, and uploaded when initialised (else by Initialize()); an upload failure is
  /// reported by the next frame.
  void SetTransferFunction(const TransferFunction& transferFunction);
  /// vtkCamera's meaning, WindowCenter included: an off-axis camera (each tile of a
  /// magnified VTK screenshot) is drawn as its rectangle of the larger on-axis image
  /// (UnfoldWindowCenter, Camera.h), so its pixels get exactly the rays VTK projects them by.
  void SetCamera(const Camera& camera);

  /// Renders into the currently bound draw framebuffer at the settings' viewport, blending
  /// premultiplied colour over what is there (glBlendFunc(ONE, ONE_MINUS_SRC_ALPHA)).
  /// Leaves GL state as it found it (GL/GLStateGuard.h; Documentation/engine.md lists what
  /// it saves; the VTK mapper then resets VTK's state cache). Returns false with `error` set if it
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
  /// of every level; boxes: of their cells), whose depth range the slice placement's bins span (BoxDepthRange);
  /// for the CPU model of the overflow grid (OverflowGridModel.h).
  void GetMeshBounds(double lo[3], double hi[3]) const;

  /// Bytes RenderToImage/Render would hold for these settings (geometry, transfer
  /// function, k-buffer W*H*K*8, grid W*H*(5S+max(S,64))*4, counts, depth range, lock,
  /// targets, the bound blocks, one set-up batch, the full-resolution draw list). The least the
  /// frame needs: room the budget leaves beyond it holds more set-up batches
  /// (GPUFrameStats::SetUpBatchesRun), up to the whole mesh's. A frame with levels of detail
  /// (LodPixelError > 0) holds 32 bytes more per node its camera chooses, which its tiles
  /// are planned with.
  std::size_t EstimateBytes(const GPURenderSettings& settings, bool offscreenImage) const;

  /// Frees every GL object (the owning context must be current). Initialize() again, and
  /// set the geometry again, before the next render.
  void ReleaseGraphicsResources();

private:
  struct Internals;
  std::unique_ptr<Internals> Impl;
};

} // namespace darksheet
