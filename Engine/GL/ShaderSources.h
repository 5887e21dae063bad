// DarkSheet GL engine: each program's GLSL text exactly as the engine compiles it, composed
// without GL: the embedded files (shaders/) behind one preamble (version, extensions, the
// variant's #defines, EngineLayout's numbers, common.glsl), `#pragma darksheet include`
// splicing slicemap.glsl, tetsetup.glsl and columnfixed.glsl in with #line mapping.
// ShaderLibrary compiles these texts; the shader-variant test hands those of the variants
// this machine's GL cannot build (interlock, no float atomics) to the reference compiler.
#pragma once

#include "GLCapabilityProbe.h"

#include <string>
#include <vector>

namespace darksheet
{

enum class ProgramKind : int
{
  TetDepthRange,     ///< geometry shader -> depthrange.frag
  TetKBuffer,        ///< geometry shader -> kbuffer.frag
  TetKBufferReject,  ///< geometry shader -> kbuffer.frag, its second draw (no list, no lock)
  TetColumnRay,      ///< geometry shader -> column.frag, perspective
  ColumnMass,        ///< columnmass.comp, the parallel column pass (exact pixel masses)
  ColumnFixed,       ///< columnfixed.frag, its fixed-point sums as the column image
  QuadDepthRange,    ///< set-up records (tetquad.vert) -> depthrange.frag
  QuadKBuffer,       ///< set-up records -> kbuffer.frag
  QuadKBufferReject, ///< set-up records -> kbuffer.frag, its second draw
  QuadColumnRay,     ///< set-up records -> column.frag
  SetUp,             ///< tetsetup.comp, the set-up pre-pass
  DrawSplit,         ///< drawsplit.comp, the set-up records between the k-buffer's draws
  DepthRangeWalk,    ///< depthrange.comp, the depth-range pass walking the set-up records
  SlabEnds,          ///< slabends.frag
  Resolve,           ///< resolve.frag onto the host's framebuffer
  ResolveWithColumn, ///< resolve.frag into the offscreen image and its column
  Magnify,           ///< magnify.frag
  // Built on demand (Ensure), for the floor calibration (Passes/FloorCalibration.h):
  QuadFloorRaster, ///< set-up records -> floor_raster.frag
  QuadFloorAdd,    ///< set-up records -> floor_add.frag
  QuadFloorInsert, ///< set-up records -> floor_insert.frag
  FloorWalk        ///< floor_walk.comp over the set-up records, no rasteriser
};
constexpr int ProgramKindCount = static_cast<int>(ProgramKind::FloorWalk) + 1;

/// Which tets a tet or set-up program builds (DS_LAGRANGIAN).
enum class MeshKind : int
{
  Generic = 0,
  Lagrangian = 1
};

/// What of the GL a program's text depends on.
struct ShaderVariant
{
  bool Glsl450 = true;                      ///< "#version 450 core", else 430
  KBufferLock Lock = KBufferLock::SpinLock; ///< DS_INTERLOCK and its extension
  bool FloatAtomics = false;                ///< GL_NV_shader_atomic_float (DS_FLOAT_ATOMICS)
  int PositionBuffers = 1;                  ///< DS_POSITION_PARTS
  int SubPixelBits = 8;                     ///< DS_COVER_MARGIN (layout::CoverMargin)

  /// The variant a GL with `caps` builds, its k-buffer serialised by `lock`.
  static ShaderVariant Of(const GLCapabilities& caps, KBufferLock lock);
};

enum class ShaderStage : int
{
  Vertex,
  Geometry,
  Fragment,
  Compute
};

struct StageSource
{
  ShaderStage Stage = ShaderStage::Fragment;
  std::string Text;
};

struct ProgramSource
{
  std::string Label; ///< the program's name in messages, e.g. "k-buffer pass, generic mesh"
  std::vector<StageSource> Stages;
};

/// The program's stages as the engine compiles them for `variant`; `listSlots`: the
/// k-buffer first draw's register list (DS_LIST_SLOTS, layout::RegisterListSlots; 0: the
/// shifting insertion, and every other program).
ProgramSource ComposeProgram(
  ProgramKind kind, MeshKind mesh, const ShaderVariant& variant, int listSlots = 0);
/// The program has builds with the k-buffer list in registers (DS_LIST_SLOTS > 0): the
/// k-buffer pass's first draw, whose critical section inserts into the list.
bool HasRegisterListBuilds(ProgramKind kind);

/// The program has a generic and a Lagrangian build (DS_LAGRANGIAN 0 and 1).
bool IsPerMeshProgram(ProgramKind kind);
/// The program draws or makes the set-up pre-pass's records (GLCapabilities::SetUpPrePass).
bool IsPrePassProgram(ProgramKind kind);
/// Programs compiled when first needed, not by Build: the floor calibration's, and the
/// walked depth-range pass (GPURenderSettings::DepthRange; on a GPU, Automatic rasterises).
bool IsOnDemandProgram(ProgramKind kind);

/// Every shader file's text, one after the other (a uniform none of them mentions is
/// misspelled).
const std::string& AllShaderText();

} // namespace darksheet
