// DarkSheet GL engine (see PhaseSpaceGLEngine.h for the method in brief).
//
// Frame, EmissionAbsorption mode (the tet passes draw into the engine's own
// attachment-less framebuffer of W x H; by default a compute pre-pass builds the tets and
// they are drawn as rectangles, see "Set-up pre-pass"; otherwise one GL_POINT per tet, the
// geometry shader building it):
//  0. Clear: depth range (tmin = +inf bits, tmax = 0), event counts, overflow grid.
//  1. Depth range (depthrange.frag): atomicMin/atomicMax of the chord ends per pixel, and
//     atomic counts of the events per depth bin. Order independent and race free
//     (atomics). glMemoryBarrier(SHADER_STORAGE). Then the slab-ends pass (slabends.frag):
//     per pixel, the slice boundaries from those counts (see the grid rule below).
//  2. K-buffer (kbuffer.frag): events inserted inside a per-pixel critical section
//     (interlock or spin lock; the design and the proof that the kept list is the K nearest
//     events and that every overflowed event lies beyond the final K-th depth are in the
//     shader). glMemoryBarrier(SHADER_STORAGE).
//  3. Resolve (resolve.frag): one full-screen triangle at the output viewport, blended
//     with (ONE, ONE_MINUS_SRC_ALPHA) over the bound framebuffer.
// ColumnDensity mode: one additive pass (column.frag) into an R32F texture; RenderToImage
// reads it back, Render() maps it through the transfer function (resolve uMode 1).
//
// Rules (what the passes agree on, so that the GPU matches the CPU reference):
//  - Rays: through pixel centres, the CPU's CameraFrame/RayThrough, in eye-relative
//    camera coordinates (the eye is subtracted in double when the tet is built,
//    tetsetup.glsl, so float precision follows the distance to the eye, not the
//    coordinates' magnitude).
//  - A tet is rasterised through the rectangle of pixel centres its projection may contain
//    (default, GPURenderSettings::RectangleCoverage) or through its front faces only
//    (tet.geom): one fragment per pixel whose centre ray may enter it, the fragment's exact
//    ray test deciding. Degenerate rays lying in a face plane are treated as missing the
//    tet (the CPU breaks that tie differently; tests avoid such views).
//  - The voxel grid's slice s of a pixel is [end(s-1), end(s)), end(-1) = tmin, the last
//    slice ending exactly at tmax, with the ends placed at equal shares of a mix (90 : 10)
//    of the pixel's mass distribution (rho times chord length in DS_HIST_BINS = 64 depth
//    bins over the mesh's depth range, fixed point, common.glsl) and the uniform one, so
//    halos and caustics get thin slabs: measured (with one mean density per slab, see
//    below, and placed by the events' count), 64 placed slices are as accurate as 128
//    uniform ones (37.1 dB against the reference on Zel'dovich 64^3, z = 1, K = 16), 128
//    as 256 (40.3 dB); by mass rather than count gains 0.4 to 1.4 dB more up to a few
//    thousand events per pixel (64^3, 128^3, the snapshots), nothing at 256^3. It stores S0 = sum(delta), M = sum(delta (b-t))
//    (b the slice's far end), N = sum(sign delta), and the same two sums S2, M2 of
//    delta |delta| (the tets' squared densities). For a slab [a, b] of slice s with
//    every event of the slice at t >= a, the exact integral of the density is
//    rho_in (b - a) + M, rho_in the density entering the slab; so the column density
//    (mass) is exact for any K, even for thin tets inside one slice. The slab is
//    composited as a two-density slab (resolve.frag, SlabSegments): background plus a
//    dense part from the two-point distribution with the slab's mean and mean of sum
//    rho_i^2 (scaled by the stream factor rho^2 / sum rho_i^2 at the slab's ends, since
//    sum rho_i^2 undercounts rho^2 where streams overlap), so a caustic inside a slab
//    keeps its density instead of being smeared to the mean (measured, K = 16 and 64
//    slices against the reference at 256^2, one mean -> two densities -> stream factor ->
//    placed by mass: 64^3 37.1 -> 43.7 -> 44.6 -> 45.4 dB; README). The slab holding t_K starts at
//    t_K (all overflow events are at t >= t_K). N lets the resolve reset the running
//    density to exactly 0 where no tet is open (float residue would otherwise give empty
//    space a tiny density), as the CPU does with its open count.
//  - Transfer function: the CPU's tables and lookup (equally spaced entries, linear
//    interpolation, clamped), uploaded as an SSBO and interpolated in the shader.
//  - Tiles: when the whole image's buffers exceed GPURenderSettings::MemoryBudgetBytes, the
//    frame runs once per tile (PlanTiles: the fewest rectangles whose buffers fit). Every
//    pass's raster, per-pixel buffers and targets then cover only the tile; the camera
//    uniforms stay the whole image's and the shaders add uTileOrigin to the raster's pixel
//    (ImageFragCoord), so each pixel keeps its ray and its tets' screen rectangles, and the
//    tile's pixels come out as in the untiled image (bit-identical where the per-pixel
//    fragment order is, e.g. interlock or llvmpipe). The geometry shader drops tets whose
//    rectangle misses the tile before emitting anything. Offscreen images are read back
//    tile by tile into the caller's image; Render() resolves each tile into its rectangle
//    of the host's viewport.
//  - Level of detail (Lagrangian meshes, GPURenderSettings::LodPixelError > 0). Level l is
//    the mesh of every 2^l-th particle along each Lagrangian axis: grid dims n / 2^l, the
//    same Freudenthal split and periodic unwrapping rule with the spacing 2^l box / n, tet
//    mass 8^l times (so a coarse cell carries exactly the mass of the 8^l fine cells it
//    replaces), no resampling of positions. SetLagrangianParticles builds an octree of
//    Lagrangian blocks (LagrangianLod.h: roots of LodRootCells^3 cells halved down to 2^3
//    leaves) with, per node and level, the largest cell extent and the AABB. Per frame
//    SelectLod picks, from the camera only, each node's coarsest level whose largest cell
//    projects to <= LodPixelError pixels (extent / nearest depth * pixels per unit depth;
//    parallel: extent / pixel size), descending where children can go coarser. Per tile
//    the nodes whose AABB misses the tile are dropped and the rest go to the GPU as one
//    draw list (LodDrawBuffer); one draw call covers them all, the geometry shader finding
//    each tet's node by binary search over the list's first-tet offsets.
//    Where neighbouring nodes use different levels they share the particles on the node
//    boundary (multiples of 2^l for every level used), so the nodes' outer corners meet,
//    but the faces in between differ (a coarse face is one flat triangle pair where the
//    fine side has a folded surface of many), leaving small cracks and overlaps along
//    such boundaries. Mass is still conserved: every node, at any level, carries exactly
//    its full-resolution tets' mass (6 (C/2^l)^3 tets of 8^l times the mass), so the
//    mesh's total mass is unchanged; only where it sits moves by up to a coarse cell. Tets
//    whose volume is below the minimum (mass clamped) and flat tets (dropped) make the
//    conservation approximate, as at full resolution. LodPixelError 0 takes the
//    full-resolution path unchanged (bit-identical images).
//  - Reduced resolution (Render() with GPURenderSettings::ImageReduction r > 1): the frame
//    is rendered at ceil(W/r) x ceil(H/r) into ReducedTarget with the camera's view widened
//    by the overhang (RenderReduced), so each reduced pixel's ray is the full image's ray
//    through its r x r block's centre, then magnified bilinearly (magnify.frag). Opaque
//    depths are read at those centres.
//  - Opaque depth: window depth d -> NDC (x, y, 2d - 1) -> eye-relative world point through
//    inverse(OpaqueViewProjection) (composed with the eye translation in double) -> t along
//    the pixel ray. d = 1 (cleared depth) means no opaque surface. Assumes glDepthRange(0,1).
//
// GL state. Render() and RenderToImage() save and restore everything they change:
//   enables GL_BLEND, GL_DEPTH_TEST, GL_CULL_FACE, GL_SCISSOR_TEST, GL_STENCIL_TEST,
//   GL_RASTERIZER_DISCARD, GL_DEPTH_CLAMP, GL_CLIP_DISTANCE0..7; glBlendFuncSeparate,
//   glBlendEquationSeparate, glDepthMask, glColorMask, glPolygonMode (front and back),
//   glViewport, the current program, the VAO, the draw and read framebuffers, the generic
//   GL_SHADER_STORAGE_BUFFER binding and indexed bindings 0..7 (with their ranges), image
//   unit 0, the active texture unit and the GL_TEXTURE_2D bindings of units 0 and 1,
//   GL_PIXEL_PACK_BUFFER binding, GL_PACK_ALIGNMENT and (RenderToImage) the read buffer of
//   the engine's own framebuffer. The scissor test is off for the whole frame (the resolve
//   only covers the settings' viewport anyway); the host's scissor box is not changed.
//   Not touched: depth range, sRGB, multisample state, sampler objects, clear values
//   (the engine clears its own targets with glClearBuffer*), uniform buffer bindings.
//   Side effect: pending glGetError flags of the host are consumed (read before the frame
//   so that the engine's own error checks are meaningful).
#include "PhaseSpaceGLEngine.h"

#include "LagrangianLod.h"

#include "EngineShaders.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/Camera.h"
#include "Core/Render/TransferFunction.h"

#include <epoxy/gl.h>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_inverse.hpp>
#include <glm/mat4x4.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <sstream>

namespace darksheet
{
namespace
{

constexpr int PassDepthRange = 0;
constexpr int PassKBuffer = 1;
constexpr int PassColumnRay = 2;
constexpr int PassColumnParallel = 3;

constexpr GLuint BindingPositions = 0;
constexpr GLuint BindingConnectivity = 1;
constexpr GLuint BindingDensity = 2;
constexpr GLuint BindingRange = 3;
constexpr GLuint BindingCounts = 4;
constexpr GLuint BindingEvents = 5;
constexpr GLuint BindingGrid = 6;
constexpr GLuint BindingTransfer = 7;
// The LOD draw list shares the connectivity's binding: only Lagrangian meshes use it, and
// they have no connectivity (GL 4.3 guarantees 8 bindings only).
constexpr GLuint BindingLodDraws = BindingConnectivity;
// The set-up pre-pass's records and draw commands (DS_BINDING_RECORDS/COMMANDS).
constexpr GLuint BindingRecords = 8;
constexpr GLuint BindingCommands = 9;
// Particle positions past one storage buffer's limit: parts 1..3 (part 0 is
// BindingPositions), DS_BINDING_POSITIONS_1.. in tetsetup.glsl.
constexpr GLuint BindingPositionParts = 10;
constexpr int MaxPositionParts = 4;
constexpr int SavedBindings = 13;
/// Set-up pre-pass (see "Set-up pre-pass"): tets per work group (DS_SETUP_GROUP), bytes per
/// record (TetRecord in common.glsl), and the most tets one batch sets up (records for a
/// batch are held whatever the frame: 48 MiB).
constexpr std::size_t SetUpGroup = 256;
constexpr std::size_t SetUpRecordBytes = 96;
constexpr std::size_t SetUpCommandBytes = 16;
constexpr std::size_t MaxSetUpBatch = std::size_t(1) << 19;
constexpr int GridFloatsPerSlice = 5; // DS_SLICE_FLOATS (common.glsl)
/// Depth bins of the slice placement (DS_HIST_BINS in common.glsl), stored per pixel after
/// its slices.
constexpr int SliceHistogramBins = 64;
/// Share of the events' distribution in the slice placement (uSliceAdapt, common.glsl).
constexpr float SliceAdaptation = 0.9f;

/// Floats per pixel in the grid buffer: the slices, then the depth bins / slab ends.
std::size_t GridFloatsPerPixel(int slices)
{
  const std::size_t s = static_cast<std::size_t>(std::max(slices, 0));
  return GridFloatsPerSlice * s + std::max<std::size_t>(s, SliceHistogramBins);
}
/// Level-of-detail roots: full-resolution cells per axis (2^MaxLodLevels).
constexpr int LodRootCells = 16;

const char* GLErrorName(GLenum code)
{
  switch (code)
  {
    case GL_NO_ERROR: return "GL_NO_ERROR";
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "unknown GL error";
  }
}

void DrainErrors()
{
  for (int i = 0; i < 64 && glGetError() != GL_NO_ERROR; ++i)
  {
  }
}

std::string MiB(std::size_t bytes)
{
  std::ostringstream s;
  s.precision(3);
  s << static_cast<double>(bytes) / (1024.0 * 1024.0) << " MiB";
  return s.str();
}

/// A rectangle of whole pixels of the image (the whole image when not tiling).
struct Tile
{
  int X = 0;
  int Y = 0;
  int Width = 0;
  int Height = 0;
  /// Size the buffers and targets are allocated for: the frame's largest tile, so that the
  /// smaller edge tiles reuse them (indexed with the tile's own width).
  int BufferWidth = 0;
  int BufferHeight = 0;

  std::size_t Pixels() const { return static_cast<std::size_t>(this->Width) * this->Height; }
};

/// Everything Render()/RenderToImage() change, restored by the destructor.
struct SavedGLState
{
  GLboolean Blend, DepthTest, CullFace, Scissor, Stencil, Discard, DepthClamp;
  GLboolean ClipDistance[8];
  GLint ClipDistances = 0;
  GLint BlendSrcRGB, BlendDstRGB, BlendSrcAlpha, BlendDstAlpha, BlendEqRGB, BlendEqAlpha;
  GLboolean DepthMask;
  GLboolean ColorMask[4];
  GLint PolygonMode[2];
  GLint Viewport[4];
  GLint Program, VAO, DrawFBO, ReadFBO;
  GLint GenericSSBO, DrawIndirect;
  GLint Bindings = SavedBindings; // those of 0..SavedBindings-1 the GL has
  GLint SSBO[SavedBindings];
  GLint64 SSBOStart[SavedBindings], SSBOSize[SavedBindings];
  GLint ImageName, ImageLevel, ImageLayered, ImageLayer, ImageAccess, ImageFormat;
  GLint ActiveTexture;
  GLint Texture2D[2];
  GLint PackBuffer, PackAlignment;

  SavedGLState()
  {
    this->Blend = glIsEnabled(GL_BLEND);
    this->DepthTest = glIsEnabled(GL_DEPTH_TEST);
    this->CullFace = glIsEnabled(GL_CULL_FACE);
    this->Scissor = glIsEnabled(GL_SCISSOR_TEST);
    this->Stencil = glIsEnabled(GL_STENCIL_TEST);
    this->Discard = glIsEnabled(GL_RASTERIZER_DISCARD);
    this->DepthClamp = glIsEnabled(GL_DEPTH_CLAMP);
    glGetIntegerv(GL_MAX_CLIP_DISTANCES, &this->ClipDistances);
    this->ClipDistances = std::min(this->ClipDistances, 8);
    for (int i = 0; i < this->ClipDistances; ++i)
    {
      this->ClipDistance[i] = glIsEnabled(GL_CLIP_DISTANCE0 + i);
    }
    glGetIntegerv(GL_BLEND_SRC_RGB, &this->BlendSrcRGB);
    glGetIntegerv(GL_BLEND_DST_RGB, &this->BlendDstRGB);
    glGetIntegerv(GL_BLEND_SRC_ALPHA, &this->BlendSrcAlpha);
    glGetIntegerv(GL_BLEND_DST_ALPHA, &this->BlendDstAlpha);
    glGetIntegerv(GL_BLEND_EQUATION_RGB, &this->BlendEqRGB);
    glGetIntegerv(GL_BLEND_EQUATION_ALPHA, &this->BlendEqAlpha);
    glGetBooleanv(GL_DEPTH_WRITEMASK, &this->DepthMask);
    glGetBooleanv(GL_COLOR_WRITEMASK, this->ColorMask);
    this->PolygonMode[0] = this->PolygonMode[1] = GL_FILL;
    glGetIntegerv(GL_POLYGON_MODE, this->PolygonMode);
    glGetIntegerv(GL_VIEWPORT, this->Viewport);
    glGetIntegerv(GL_CURRENT_PROGRAM, &this->Program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &this->VAO);
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &this->DrawFBO);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &this->ReadFBO);
    glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &this->GenericSSBO);
    glGetIntegerv(GL_DRAW_INDIRECT_BUFFER_BINDING, &this->DrawIndirect);
    GLint bindings = 0;
    glGetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &bindings);
    this->Bindings = std::min<GLint>(bindings, SavedBindings);
    for (GLint i = 0; i < this->Bindings; ++i)
    {
      glGetIntegeri_v(GL_SHADER_STORAGE_BUFFER_BINDING, i, &this->SSBO[i]);
      glGetInteger64i_v(GL_SHADER_STORAGE_BUFFER_START, i, &this->SSBOStart[i]);
      glGetInteger64i_v(GL_SHADER_STORAGE_BUFFER_SIZE, i, &this->SSBOSize[i]);
    }
    glGetIntegeri_v(GL_IMAGE_BINDING_NAME, 0, &this->ImageName);
    glGetIntegeri_v(GL_IMAGE_BINDING_LEVEL, 0, &this->ImageLevel);
    glGetIntegeri_v(GL_IMAGE_BINDING_LAYERED, 0, &this->ImageLayered);
    glGetIntegeri_v(GL_IMAGE_BINDING_LAYER, 0, &this->ImageLayer);
    glGetIntegeri_v(GL_IMAGE_BINDING_ACCESS, 0, &this->ImageAccess);
    glGetIntegeri_v(GL_IMAGE_BINDING_FORMAT, 0, &this->ImageFormat);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &this->ActiveTexture);
    for (int unit = 0; unit < 2; ++unit)
    {
      glActiveTexture(GL_TEXTURE0 + unit);
      glGetIntegerv(GL_TEXTURE_BINDING_2D, &this->Texture2D[unit]);
    }
    glActiveTexture(this->ActiveTexture);
    glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &this->PackBuffer);
    glGetIntegerv(GL_PACK_ALIGNMENT, &this->PackAlignment);
  }

  static void Set(GLenum cap, GLboolean on)
  {
    if (on)
    {
      glEnable(cap);
    }
    else
    {
      glDisable(cap);
    }
  }

  ~SavedGLState()
  {
    Set(GL_BLEND, this->Blend);
    Set(GL_DEPTH_TEST, this->DepthTest);
    Set(GL_CULL_FACE, this->CullFace);
    Set(GL_SCISSOR_TEST, this->Scissor);
    Set(GL_STENCIL_TEST, this->Stencil);
    Set(GL_RASTERIZER_DISCARD, this->Discard);
    Set(GL_DEPTH_CLAMP, this->DepthClamp);
    for (int i = 0; i < this->ClipDistances; ++i)
    {
      Set(GL_CLIP_DISTANCE0 + i, this->ClipDistance[i]);
    }
    glBlendFuncSeparate(this->BlendSrcRGB, this->BlendDstRGB, this->BlendSrcAlpha,
      this->BlendDstAlpha);
    glBlendEquationSeparate(this->BlendEqRGB, this->BlendEqAlpha);
    glDepthMask(this->DepthMask);
    glColorMask(this->ColorMask[0], this->ColorMask[1], this->ColorMask[2], this->ColorMask[3]);
    glPolygonMode(GL_FRONT_AND_BACK, this->PolygonMode[0]);
    glViewport(this->Viewport[0], this->Viewport[1], this->Viewport[2], this->Viewport[3]);
    glUseProgram(this->Program);
    glBindVertexArray(this->VAO);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->DrawFBO);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, this->ReadFBO);
    for (GLint i = 0; i < this->Bindings; ++i)
    {
      if (this->SSBO[i] != 0 && this->SSBOSize[i] > 0)
      {
        glBindBufferRange(GL_SHADER_STORAGE_BUFFER, i, this->SSBO[i], this->SSBOStart[i],
          this->SSBOSize[i]);
      }
      else
      {
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, i, this->SSBO[i]);
      }
    }
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->GenericSSBO);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, this->DrawIndirect);
    glBindImageTexture(0, this->ImageName, this->ImageLevel, this->ImageLayered ? GL_TRUE : GL_FALSE,
      this->ImageLayer, this->ImageAccess, this->ImageName ? this->ImageFormat : GL_R32UI);
    for (int unit = 0; unit < 2; ++unit)
    {
      glActiveTexture(GL_TEXTURE0 + unit);
      glBindTexture(GL_TEXTURE_2D, this->Texture2D[unit]);
    }
    glActiveTexture(this->ActiveTexture);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, this->PackBuffer);
    glPixelStorei(GL_PACK_ALIGNMENT, this->PackAlignment);
  }
};

/// The engine's state for its own passes.
void SetPassState()
{
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_STENCIL_TEST);
  glDisable(GL_RASTERIZER_DISCARD);
  glDisable(GL_DEPTH_CLAMP);
  GLint clipDistances = 0;
  glGetIntegerv(GL_MAX_CLIP_DISTANCES, &clipDistances);
  for (int i = 0; i < std::min(clipDistances, 8); ++i)
  {
    glDisable(GL_CLIP_DISTANCE0 + i);
  }
  glDepthMask(GL_FALSE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
}

/// The info log of a shader or program (glGetShaderiv + glGetShaderInfoLog, or the
/// program pair).
template <typename GetParameter, typename GetLog>
std::string InfoLog(GLuint object, GetParameter getParameter, GetLog getLog)
{
  GLint length = 0;
  getParameter(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  getLog(object, length, nullptr, &log[0]);
  return log;
}

/// GLSL has no #include: a line `#pragma darksheet include NAME` is replaced by that
/// embedded file (source string 3 for slicemap.glsl, 4 for tetsetup.glsl in compiler
/// messages), the line count of the including file (string 2) resuming after it.
std::string ExpandIncludes(std::string source)
{
  const struct
  {
    const char* Name;
    const char* Text;
    int SourceString;
  } includes[] = { { "slicemap.glsl", shaders::slicemap_glsl, 3 },
    { "tetsetup.glsl", shaders::tetsetup_glsl, 4 } };
  for (const auto& include : includes)
  {
    const std::string directive = std::string("#pragma darksheet include ") + include.Name;
    const std::size_t at = source.find(directive);
    if (at == std::string::npos)
    {
      continue;
    }
    // Lines of string 2 (the shader file, after the preamble's "#line 1 2") up to the
    // directive.
    const std::size_t fileStart = source.rfind("#line 1 2\n", at);
    const std::size_t from = fileStart == std::string::npos ? 0 : fileStart + 10;
    const int line =
      1 + static_cast<int>(std::count(source.begin() + from, source.begin() + at, '\n'));
    source = source.substr(0, at) + "#line 1 " + std::to_string(include.SourceString) + "\n" +
      include.Text + "\n#line " + std::to_string(line + 1) + " 2\n" +
      source.substr(at + directive.size());
  }
  return source;
}

bool CompileShader(GLenum stage, const std::string& source, const std::string& name,
  GLuint& shader, std::string& error)
{
  shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok)
  {
    const std::string log = InfoLog(shader, glGetShaderiv, glGetShaderInfoLog);
    error = "PhaseSpaceGLEngine: compiling " + name + " failed (file numbers in #line: 1 "
            "common.glsl, 2 the stage's file, 3 slicemap.glsl, 4 tetsetup.glsl):\n" + log;
    glDeleteShader(shader);
    shader = 0;
    return false;
  }
  return true;
}

/// A framebuffer with 1 or 2 float colour textures of one size (the column, offscreen and
/// reduced-resolution targets).
struct ColorTarget
{
  int Width = 0, Height = 0;
  GLuint FBO = 0;
  GLuint Textures[2] = { 0, 0 };
  std::size_t Bytes = 0;

  /// (Re)allocates when the size differs; formats: GL_RGBA32F, GL_RGBA16F or GL_R32F per
  /// attachment; linear: bilinear sampling (else nearest). `what` names it in errors.
  bool Ensure(int width, int height, std::initializer_list<GLenum> formats, bool linear,
    const char* what, std::string& error);
  void Release();
};

} // namespace

struct PhaseSpaceGLEngine::Internals
{
  bool Initialized = false;
  bool ForceSpinLock = false;
  GLCapabilities Caps;
  int Interlock = 0; // 0 spin lock, 1 ARB, 2 NV

  // Programs: [lagrangian][pass] for the tet passes.
  GLuint TetPrograms[2][4] = { { 0 } };
  GLuint ResolveProgram[2] = { 0, 0 }; // [writes column]
  GLuint MagnifyProgram = 0;
  GLuint SlabEndsProgram = 0;
  // Set-up pre-pass: [lagrangian] compute programs, and the quad programs of the ray
  // passes [depth range, k-buffer, column (ray)]; the records and draw commands of one
  // batch (allocated on first use, SetUpBytes).
  bool PrePassAvailable = false;
  GLuint SetUpPrograms[2] = { 0, 0 };
  GLuint QuadPrograms[3] = { 0, 0, 0 };
  GLuint SetUpRecords = 0, SetUpCommands = 0;
  std::size_t SetUpBytes = 0;
  // Where the resolve reads the opaque depth texture (RenderReduced): the full-resolution
  // pixel coordinate of a reduced pixel centre c is c * OpaqueScale - OpaqueOffset, of an
  // OpaqueSize image (0: the frame's own size).
  float OpaqueScale = 1.0f;
  glm::vec2 OpaqueOffset{ 0.0f };
  glm::ivec2 OpaqueSize{ 0 };
  GLuint EmptyVAO = 0;

  // Geometry.
  bool Lagrangian = false;
  std::string GeometryError; ///< why the last Set*() upload failed; empty when fine
  GLuint Positions = 0, Connectivity = 0, Density = 0;
  std::size_t PositionBytes = 0, ConnectivityBytes = 0, DensityBytes = 0;
  // Lagrangian positions over one storage buffer: parts 1..3 of PartParticles particles
  // each (Positions is part 0; PartParticles 0: one buffer holds them all). PositionParts
  // is how many the shaders can read (1 where the GL lacks the bindings).
  GLuint ExtraPositions[MaxPositionParts - 1] = { 0, 0, 0 };
  std::size_t ExtraPositionBytes[MaxPositionParts - 1] = { 0, 0, 0 };
  std::size_t PartParticles = 0;
  int PositionParts = 1;
  std::size_t StorageLimit = 0; ///< SetMaximumStorageBufferBytes (0: the GL's limit)
  std::uint64_t IndexRange = std::uint64_t(1) << 32; ///< SetIndexRangeForTesting
  std::size_t NumberOfTets = 0;
  int Dims[3] = { 0, 0, 0 };
  double Box[3] = { 0, 0, 0 };
  double TetMass = 0.0;
  double MinimumVolume = 0.0;
  /// The mesh's typical density, the scale of the slice placement's fixed-point masses
  /// (uMassUnit): Lagrangian, the mean (mass / box volume); tets, the geometric mean of
  /// their densities (no volumes needed, and a few caustic tets cannot dominate it).
  double TypicalDensity = 1.0;

  // Level of detail (Lagrangian only), see "Level of detail": the node tree, and the
  // tile's draw list (LodDrawBuffer: per item uvec4(origin, stride), uvec4(cells at the
  // level, first tet)).
  LodTree Lod;
  // Bounds of every tet corner (Lagrangian: the unwrapped cells of all levels), for the
  // scene's depth range (the slice placement's bins).
  glm::dvec3 MeshLo{ 0.0 }, MeshHi{ 0.0 };
  GLuint LodDrawBuffer = 0;
  std::size_t LodDrawBytes = 0;
  int LodDrawCount = 0;

  TransferFunction Transfer;
  bool HasTransfer = false;
  GLuint TransferBuffer = 0;
  std::size_t TransferBytes = 0;
  Camera Cam;
  bool HasCamera = false;

  // Frame resources. EA: depth range, counts, events, grid, lock image, raster FBO.
  int EAWidth = 0, EAHeight = 0, EAK = 0, EASlices = 0;
  GLuint Range = 0, Counts = 0, Events = 0, Grid = 0, Lock = 0, RasterFBO = 0;
  std::size_t EABytes = 0;
  // Column texture (ColumnDensity mode).
  ColorTarget ColumnTarget;
  // Offscreen RGBA + column (RenderToImage, EA).
  ColorTarget ImageTarget;
  // The reduced-resolution frame of Render() (GPURenderSettings::ImageReduction > 1).
  ColorTarget ReducedTarget;

  GLuint Timers[2] = { 0, 0 };
  bool TimerPending = false;
  std::uint64_t TimerFrameNumber = 0; ///< the Render() call Timers belong to
  // Per-tile pass boundaries (RenderToImage reads them after each tile): start, after the
  // depth-range pass, after the k-buffer (or column) pass, after the resolve.
  GLuint PassTimers[4] = { 0, 0, 0, 0 };

  GPUFrameStats Stats;

  std::size_t Held() const
  {
    return this->PositionBytes + this->ExtraPositionBytes[0] + this->ExtraPositionBytes[1] +
      this->ExtraPositionBytes[2] + this->ConnectivityBytes + this->DensityBytes +
      this->TransferBytes + this->LodDrawBytes + this->EABytes + this->SetUpBytes +
      this->ColumnTarget.Bytes + this->ImageTarget.Bytes + this->ReducedTarget.Bytes;
  }

  bool BuildPrograms(std::string& error);
  bool BuildPrePassPrograms(std::string& error);
  GLuint Link(const std::vector<std::pair<GLenum, std::string>>& stages, const std::string& name,
    std::string& error);
  std::string Preamble(const std::string& defines) const;

  bool Upload(GLuint& buffer, std::size_t& held, const void* data, std::size_t bytes,
    const char* what, std::string& error);
  bool UploadPositions(const float* positions, std::size_t particles, std::string& error);
  void ReleaseExtraPositions();
  std::size_t BlockLimit() const
  {
    return this->StorageLimit > 0 && this->StorageLimit < this->Caps.MaxShaderStorageBlockSize
      ? this->StorageLimit
      : this->Caps.MaxShaderStorageBlockSize;
  }
  void ReleaseFrameResources();
  void ReleaseEA();
  bool EnsureEA(int width, int height, int k, int slices, std::string& error);

  void SetCameraUniforms(GLuint program, const CameraFrame& frame, const Tile& tile) const;
  void SetGeometryUniforms(GLuint program) const;
  bool IndicesFit(std::size_t tets, bool geometryShader, std::string& error) const;
  void SetSliceUniforms(GLuint program, const GPURenderSettings& settings,
    const CameraFrame& frame) const;
  void BindGeometry() const;
  void DrawTets() const;
  std::size_t PlanLod(const std::vector<LodDrawItem>& items, const CameraFrame& frame,
    const Tile& tile);
  void DrawLod(GLuint program, std::size_t tets) const;
  void DrawMesh(GLuint program, bool lod, std::size_t lodTets) const;
  std::size_t TetsPerSetUpItem() const;
  std::size_t SetUpBatchItems() const;
  void SetUpBatchBytes(std::size_t& records, std::size_t& commands) const;
  bool EnsureSetUp(std::string& error);
  void DrawSetUp(GLuint quadProgram, const CameraFrame& frame, const Tile& tile, bool lod,
    std::size_t tets, bool recordsReady) const;
  bool Validate(const GPURenderSettings& settings, std::string& error) const;
  std::size_t FixedBytes() const;
  std::size_t PixelBytes(const GPURenderSettings& settings, bool offscreen) const;
  std::size_t LargestPixelBuffer(const GPURenderSettings& settings) const;
  bool PlanTiles(const GPURenderSettings& settings, bool offscreen, std::vector<Tile>& tiles,
    std::string& error);
  void ReleaseUnneeded(const GPURenderSettings& settings, bool offscreen, const Tile& tile);
  std::vector<LodDrawItem> SelectLodItems(const GPURenderSettings& settings) const;
  bool RenderTiles(const GPURenderSettings& settings, GLuint output, std::string& error);
  bool RenderReduced(const GPURenderSettings& settings, GLuint output, std::string& error);
  bool RenderFrame(const GPURenderSettings& settings, const std::vector<LodDrawItem>& lodItems,
    const Tile& tile, GLuint outputFBO,
    int viewportX, int viewportY, bool offscreen, bool firstTile, std::string& error);
  void CollectStats(const GPURenderSettings& settings, const Tile& tile, bool accumulate);
  void AddPassTimes(bool firstTile);
  void ReadTile(bool emissionAbsorption, const Tile& tile, Image& image) const;
};

std::string PhaseSpaceGLEngine::Internals::Preamble(const std::string& defines) const
{
  std::string text = this->Caps.Major > 4 || (this->Caps.Major == 4 && this->Caps.Minor >= 5)
    ? "#version 450 core\n"
    : "#version 430 core\n";
  if (this->Interlock == 1)
  {
    text += "#extension GL_ARB_fragment_shader_interlock : require\n";
  }
  else if (this->Interlock == 2)
  {
    text += "#extension GL_NV_fragment_shader_interlock : require\n";
  }
  text += "#define DS_INTERLOCK " + std::to_string(this->Interlock) + "\n" +
    "#define DS_SETUP_GROUP " + std::to_string(SetUpGroup) + "\n" +
    "#define DS_POSITION_PARTS " + std::to_string(this->PositionParts) + "\n" + defines;
  text += "#line 1 1\n";
  text += shaders::common_glsl;
  text += "\n#line 1 2\n";
  return text;
}

GLuint PhaseSpaceGLEngine::Internals::Link(
  const std::vector<std::pair<GLenum, std::string>>& stages, const std::string& name,
  std::string& error)
{
  GLuint program = glCreateProgram();
  std::vector<GLuint> compiled;
  bool ok = true;
  for (std::size_t i = 0; i < stages.size() && ok; ++i)
  {
    GLuint shader = 0;
    const char* stageName = stages[i].first == GL_VERTEX_SHADER ? " (vertex)"
      : stages[i].first == GL_GEOMETRY_SHADER                   ? " (geometry)"
      : stages[i].first == GL_COMPUTE_SHADER                    ? " (compute)"
                                                                : " (fragment)";
    ok = CompileShader(stages[i].first, ExpandIncludes(stages[i].second), name + stageName, shader, error);
    if (ok)
    {
      glAttachShader(program, shader);
      compiled.push_back(shader);
    }
  }
  if (ok)
  {
    glLinkProgram(program);
    GLint linked = GL_FALSE;
    glGetProgramiv(program, GL_LINK_STATUS, &linked);
    if (!linked)
    {
      error = "PhaseSpaceGLEngine: linking " + name + " failed:\n" +
        InfoLog(program, glGetProgramiv, glGetProgramInfoLog);
      ok = false;
    }
  }
  for (GLuint shader : compiled)
  {
    glDetachShader(program, shader);
    glDeleteShader(shader);
  }
  if (!ok)
  {
    glDeleteProgram(program);
    return 0;
  }
  return program;
}

bool PhaseSpaceGLEngine::Internals::BuildPrograms(std::string& error)
{
  const char* passNames[4] = { "depth-range", "k-buffer", "column (ray)", "column (parallel)" };
  const char* fragments[4] = { shaders::depthrange_frag, shaders::kbuffer_frag,
    shaders::column_frag, shaders::column_frag };
  for (int lagrangian = 0; lagrangian < 2; ++lagrangian)
  {
    for (int pass = 0; pass < 4; ++pass)
    {
      const std::string defines = "#define DS_LAGRANGIAN " + std::to_string(lagrangian) +
        "\n#define DS_PASS " + std::to_string(pass) + "\n#define DS_WRITE_COLUMN 0\n";
      const std::string preamble = this->Preamble(defines);
      const std::string name = std::string(passNames[pass]) +
        (lagrangian ? " pass, Lagrangian mesh" : " pass, generic mesh");
      this->TetPrograms[lagrangian][pass] = this->Link(
        { { GL_VERTEX_SHADER, preamble + shaders::tet_vert },
          { GL_GEOMETRY_SHADER, preamble + shaders::tet_geom },
          { GL_FRAGMENT_SHADER, preamble + fragments[pass] } },
        name, error);
      if (!this->TetPrograms[lagrangian][pass])
      {
        return false;
      }
    }
  }
  for (int column = 0; column < 2; ++column)
  {
    const std::string preamble = this->Preamble("#define DS_LAGRANGIAN 0\n#define DS_PASS 0\n"
                                                "#define DS_WRITE_COLUMN " +
      std::to_string(column) + "\n");
    this->ResolveProgram[column] =
      this->Link({ { GL_VERTEX_SHADER, preamble + shaders::fullscreen_vert },
                   { GL_FRAGMENT_SHADER, preamble + shaders::resolve_frag } },
        "resolve pass", error);
    if (!this->ResolveProgram[column])
    {
      return false;
    }
  }
  if (this->PrePassAvailable && !this->BuildPrePassPrograms(error))
  {
    return false;
  }
  const std::string preamble =
    this->Preamble("#define DS_LAGRANGIAN 0\n#define DS_PASS 0\n#define DS_WRITE_COLUMN 0\n");
  this->MagnifyProgram = this->Link({ { GL_VERTEX_SHADER, preamble + shaders::fullscreen_vert },
                                      { GL_FRAGMENT_SHADER, preamble + shaders::magnify_frag } },
    "magnify pass", error);
  this->SlabEndsProgram = this->MagnifyProgram == 0 ? 0
    : this->Link({ { GL_VERTEX_SHADER, preamble + shaders::fullscreen_vert },
                   { GL_FRAGMENT_SHADER, preamble + shaders::slabends_frag } },
        "slab-ends pass", error);
  return this->SlabEndsProgram != 0;
}

/// The set-up pre-pass's compute programs (one per mesh kind) and the ray passes' quad
/// programs (tetquad.vert with the pass's fragment shader).
bool PhaseSpaceGLEngine::Internals::BuildPrePassPrograms(std::string& error)
{
  for (int lagrangian = 0; lagrangian < 2; ++lagrangian)
  {
    const std::string preamble = this->Preamble("#define DS_LAGRANGIAN " +
      std::to_string(lagrangian) + "\n#define DS_PASS 1\n#define DS_WRITE_COLUMN 0\n");
    this->SetUpPrograms[lagrangian] =
      this->Link({ { GL_COMPUTE_SHADER, preamble + shaders::tetsetup_comp } },
        lagrangian ? "set-up pre-pass, Lagrangian mesh" : "set-up pre-pass, generic mesh", error);
    if (!this->SetUpPrograms[lagrangian])
    {
      return false;
    }
  }
  const char* passNames[3] = { "depth-range", "k-buffer", "column (ray)" };
  const char* fragments[3] = { shaders::depthrange_frag, shaders::kbuffer_frag, shaders::column_frag };
  for (int pass = 0; pass < 3; ++pass)
  {
    const std::string preamble = this->Preamble("#define DS_LAGRANGIAN 0\n#define DS_PASS " +
      std::to_string(pass) + "\n#define DS_WRITE_COLUMN 0\n");
    this->QuadPrograms[pass] = this->Link({ { GL_VERTEX_SHADER, preamble + shaders::tetquad_vert },
                                            { GL_FRAGMENT_SHADER, preamble + fragments[pass] } },
      std::string(passNames[pass]) + " pass, set-up records", error);
    if (!this->QuadPrograms[pass])
    {
      return false;
    }
  }
  return true;
}

bool PhaseSpaceGLEngine::Internals::Upload(GLuint& buffer, std::size_t& held, const void* data,
  std::size_t bytes, const char* what, std::string& error)
{
  if (bytes > this->BlockLimit())
  {
    error = std::string("PhaseSpaceGLEngine: the ") + what + " need " + MiB(bytes) +
      ", more than GL_MAX_SHADER_STORAGE_BLOCK_SIZE (" +
      MiB(this->BlockLimit()) + ")";
    return false;
  }
  DrainErrors();
  if (!buffer)
  {
    glGenBuffers(1, &buffer);
  }
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffer);
  // Never a zero-sized buffer: binding one is an error on some drivers.
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(std::max<std::size_t>(bytes, 16)),
    bytes ? data : nullptr, GL_STATIC_DRAW);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, previous);
  const GLenum code = glGetError();
  if (code != GL_NO_ERROR)
  {
    glDeleteBuffers(1, &buffer);
    buffer = 0;
    held = 0;
    error = std::string("PhaseSpaceGLEngine: allocating the ") + what + " (" + MiB(bytes) +
      ") failed: " + GLErrorName(code);
    return false;
  }
  held = std::max<std::size_t>(bytes, 16);
  return true;
}

void PhaseSpaceGLEngine::Internals::ReleaseExtraPositions()
{
  glDeleteBuffers(MaxPositionParts - 1, this->ExtraPositions);
  for (int i = 0; i < MaxPositionParts - 1; ++i)
  {
    this->ExtraPositions[i] = 0;
    this->ExtraPositionBytes[i] = 0;
  }
  this->PartParticles = 0;
}

/// Lagrangian positions: one storage buffer, or (over the storage-buffer limit, which is
/// 128 MiB on llvmpipe and a few GiB on GPUs) up to MaxPositionParts buffers of equal
/// particle counts, the last one shorter.
bool PhaseSpaceGLEngine::Internals::UploadPositions(
  const float* positions, std::size_t particles, std::string& error)
{
  this->ReleaseExtraPositions();
  const std::size_t bytes = 12 * particles;
  const std::size_t limit = this->BlockLimit();
  if (bytes <= limit)
  {
    return this->Upload(this->Positions, this->PositionBytes, positions, bytes, "particle positions", error);
  }
  const std::size_t perPart = limit / 12;
  const std::size_t parts = perPart > 0 ? (particles + perPart - 1) / perPart : particles;
  if (perPart == 0 || parts > static_cast<std::size_t>(this->PositionParts))
  {
    error = "PhaseSpaceGLEngine: the particle positions need " + MiB(bytes) + ", more than " +
      std::to_string(this->PositionParts) + " storage buffer(s) of " + MiB(limit) +
      " (GL_MAX_SHADER_STORAGE_BLOCK_SIZE) can hold";
    return false;
  }
  for (std::size_t part = 0; part < parts; ++part)
  {
    const std::size_t count = std::min(perPart, particles - part * perPart);
    GLuint& buffer = part == 0 ? this->Positions : this->ExtraPositions[part - 1];
    std::size_t& held = part == 0 ? this->PositionBytes : this->ExtraPositionBytes[part - 1];
    if (!this->Upload(buffer, held, positions + 3 * part * perPart, 12 * count, "particle positions", error))
    {
      this->ReleaseExtraPositions();
      return false;
    }
  }
  this->PartParticles = perPart;
  return true;
}

void PhaseSpaceGLEngine::Internals::ReleaseEA()
{
  GLuint buffers[4] = { this->Range, this->Counts, this->Events, this->Grid };
  glDeleteBuffers(4, buffers);
  if (this->Lock)
  {
    glDeleteTextures(1, &this->Lock);
  }
  if (this->RasterFBO)
  {
    glDeleteFramebuffers(1, &this->RasterFBO);
  }
  this->Range = this->Counts = this->Events = this->Grid = this->Lock = this->RasterFBO = 0;
  this->EAWidth = this->EAHeight = this->EAK = this->EASlices = 0;
  this->EABytes = 0;
}

void PhaseSpaceGLEngine::Internals::ReleaseFrameResources()
{
  this->ReleaseEA();
  GLuint setUp[2] = { this->SetUpRecords, this->SetUpCommands };
  glDeleteBuffers(2, setUp);
  this->SetUpRecords = this->SetUpCommands = 0;
  this->SetUpBytes = 0;
  this->ColumnTarget.Release();
  this->ImageTarget.Release();
  this->ReducedTarget.Release();
}

namespace
{

/// Creates a W x H texture; returns the GL error (GL_NO_ERROR on success).
GLenum MakeTexture(GLuint& texture, GLenum internalFormat, GLenum format, GLenum type, int width,
  int height, const void* data)
{
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  glTexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(internalFormat), width, height, 0, format,
    type, data);
  return glGetError();
}

std::string FramebufferStatus(GLenum status)
{
  std::ostringstream s;
  s << "framebuffer incomplete (0x" << std::hex << status << ")";
  return s.str();
}

} // namespace

void ColorTarget::Release()
{
  glDeleteTextures(2, this->Textures);
  if (this->FBO)
  {
    glDeleteFramebuffers(1, &this->FBO);
  }
  this->FBO = this->Textures[0] = this->Textures[1] = 0;
  this->Width = this->Height = 0;
  this->Bytes = 0;
}

bool ColorTarget::Ensure(int width, int height, std::initializer_list<GLenum> formats,
  bool linear, const char* what, std::string& error)
{
  if (this->Width == width && this->Height == height && this->FBO)
  {
    return true;
  }
  this->Release();
  DrainErrors();
  GLenum attachments[2] = { GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1 };
  int count = 0;
  std::size_t bytes = 0;
  GLenum code = GL_NO_ERROR;
  for (GLenum format : formats)
  {
    const bool single = format == GL_R32F;
    code = MakeTexture(this->Textures[count], format, single ? GL_RED : GL_RGBA, GL_FLOAT, width,
      height, nullptr);
    if (linear)
    {
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    bytes += static_cast<std::size_t>(width) * height *
      (single ? 4 : format == GL_RGBA16F ? 8 : 16);
    ++count;
    if (code != GL_NO_ERROR)
    {
      break;
    }
  }
  if (code != GL_NO_ERROR)
  {
    this->Release();
    error = std::string("PhaseSpaceGLEngine: allocating the ") + what + " target failed: " +
      GLErrorName(code);
    return false;
  }
  glGenFramebuffers(1, &this->FBO);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->FBO);
  for (int i = 0; i < count; ++i)
  {
    glFramebufferTexture2D(GL_DRAW_FRAMEBUFFER, attachments[i], GL_TEXTURE_2D, this->Textures[i], 0);
  }
  glDrawBuffers(count, attachments);
  const GLenum status = glCheckFramebufferStatus(GL_DRAW_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
  {
    this->Release();
    error = std::string("PhaseSpaceGLEngine: ") + what + " " + FramebufferStatus(status);
    return false;
  }
  this->Width = width;
  this->Height = height;
  this->Bytes = bytes;
  return true;
}

bool PhaseSpaceGLEngine::Internals::EnsureEA(
  int width, int height, int k, int slices, std::string& error)
{
  if (this->EAWidth == width && this->EAHeight == height && this->EAK == k &&
    this->EASlices == slices && this->Range)
  {
    return true;
  }
  this->ReleaseEA();
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  const std::size_t sizes[4] = { pixels * 8, pixels * 8, pixels * k * 8,
    pixels * GridFloatsPerPixel(slices) * 4 };
  const char* names[4] = { "depth-range buffer", "event-count buffer", "k-buffer",
    "overflow grid" };
  for (int i = 0; i < 4; ++i)
  {
    if (sizes[i] > this->BlockLimit())
    {
      error = std::string("PhaseSpaceGLEngine: the ") + names[i] + " needs " + MiB(sizes[i]) +
        " for " + std::to_string(width) + " x " + std::to_string(height) + " pixels (K = " +
        std::to_string(k) + ", slices = " + std::to_string(slices) +
        "), more than GL_MAX_SHADER_STORAGE_BLOCK_SIZE (" +
        MiB(this->BlockLimit()) + "); lower K, GridSlices or the image size";
      return false;
    }
  }
  DrainErrors();
  GLuint* targets[4] = { &this->Range, &this->Counts, &this->Events, &this->Grid };
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  for (int i = 0; i < 4; ++i)
  {
    glGenBuffers(1, targets[i]);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, *targets[i]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(sizes[i]), nullptr,
      GL_DYNAMIC_COPY);
    const GLenum code = glGetError();
    if (code != GL_NO_ERROR)
    {
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, previous);
      this->ReleaseEA();
      error = std::string("PhaseSpaceGLEngine: allocating the ") + names[i] + " (" +
        MiB(sizes[i]) + ") failed: " + GLErrorName(code);
      return false;
    }
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, previous);
  // The lock image starts free (0); every frame releases each lock it takes.
  const std::vector<GLuint> zeros(this->Interlock == 0 ? pixels : 0, 0u);
  std::size_t lockBytes = 0;
  if (this->Interlock == 0)
  {
    const GLenum code = MakeTexture(this->Lock, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, width,
      height, zeros.data());
    if (code != GL_NO_ERROR)
    {
      this->ReleaseEA();
      error = std::string("PhaseSpaceGLEngine: allocating the lock image failed: ") +
        GLErrorName(code);
      return false;
    }
    lockBytes = pixels * 4;
  }
  glGenFramebuffers(1, &this->RasterFBO);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->RasterFBO);
  glFramebufferParameteri(GL_DRAW_FRAMEBUFFER, GL_FRAMEBUFFER_DEFAULT_WIDTH, width);
  glFramebufferParameteri(GL_DRAW_FRAMEBUFFER, GL_FRAMEBUFFER_DEFAULT_HEIGHT, height);
  const GLenum status = glCheckFramebufferStatus(GL_DRAW_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
  {
    this->ReleaseEA();
    error = "PhaseSpaceGLEngine: raster " + FramebufferStatus(status);
    return false;
  }
  this->EAWidth = width;
  this->EAHeight = height;
  this->EAK = k;
  this->EASlices = slices;
  this->EABytes = sizes[0] + sizes[1] + sizes[2] + sizes[3] + lockBytes;
  return true;
}

namespace
{
GLint Location(GLuint program, const char* name)
{
  return glGetUniformLocation(program, name);
}

/// exp(mean log rho) over the positive finite densities of at most 65536 tets spread
/// evenly over the mesh (a scale, so a sample does; a log per tet would slow the upload of
/// big meshes); 1 when there are none.
double GeometricMeanDensity(const float* density, std::size_t count)
{
  double sum = 0.0;
  std::size_t used = 0;
  const std::size_t stride = std::max<std::size_t>(count / 65536, 1);
  for (std::size_t i = 0; density && i < count; i += stride)
  {
    if (density[i] > 0.0f && std::isfinite(density[i]))
    {
      sum += std::log(static_cast<double>(density[i]));
      ++used;
    }
  }
  return used ? std::exp(sum / static_cast<double>(used)) : 1.0;
}
} // namespace

void PhaseSpaceGLEngine::Internals::SetCameraUniforms(
  GLuint program, const CameraFrame& f, const Tile& tile) const
{
  glUniform2i(Location(program, "uTileOrigin"), tile.X, tile.Y);
  glUniform2i(Location(program, "uTileSize"), tile.Width, tile.Height);
  // Whole-image NDC -> the tile's: x_tile = x * W / w + (W - 2 x0 - w) / w (exactly 1 and 0
  // for the whole image).
  glUniform2f(Location(program, "uNdcScale"), static_cast<float>(f.Width) / tile.Width,
    static_cast<float>(f.Height) / tile.Height);
  glUniform2f(Location(program, "uNdcOffset"),
    static_cast<float>(f.Width - 2 * tile.X - tile.Width) / tile.Width,
    static_cast<float>(f.Height - 2 * tile.Y - tile.Height) / tile.Height);
  glUniform2i(Location(program, "uImageSize"), f.Width, f.Height);
  glUniform2f(Location(program, "uHalfExtent"), static_cast<float>(f.HalfWidth),
    static_cast<float>(f.HalfHeight));
  glUniform1i(Location(program, "uParallel"), f.Parallel ? 1 : 0);
  glUniform3d(Location(program, "uEye"), f.Eye.x, f.Eye.y, f.Eye.z);
  glUniform3d(Location(program, "uRight"), f.Right.x, f.Right.y, f.Right.z);
  glUniform3d(Location(program, "uUp"), f.Up.x, f.Up.y, f.Up.z);
  glUniform3d(Location(program, "uForward"), f.Forward.x, f.Forward.y, f.Forward.z);
  glUniform1f(Location(program, "uPixelSize"), static_cast<float>(2.0 * f.HalfHeight / f.Height));
}

/// Slices and the slice placement's depth bins: the mesh bounds' range of ray parameters
/// (perspective: distance from the eye; parallel: depth from the camera plane).
void PhaseSpaceGLEngine::Internals::SetSliceUniforms(
  GLuint program, const GPURenderSettings& settings, const CameraFrame& frame) const
{
  double nearest = 0.0, farthest = 1.0;
  BoxDepthRange(frame, this->MeshLo, this->MeshHi, nearest, farthest);
  glUniform1i(Location(program, "uSlices"), settings.GridSlices);
  glUniform1f(Location(program, "uHistNear"), static_cast<float>(nearest));
  glUniform1f(Location(program, "uHistFar"), static_cast<float>(farthest));
  glUniform1f(Location(program, "uSliceAdapt"), SliceAdaptation);
  // depthrange.frag's fixed-point mass unit: 2^-16 of the typical density's column over
  // the depth range (a typical bin sums ~1000 units; sums wrap only far beyond any halo).
  const double unit = this->TypicalDensity * (farthest - nearest) / 65536.0;
  glUniform1f(Location(program, "uMassUnit"),
    static_cast<float>(std::isfinite(unit) && unit > 1e-30 ? unit : 1e-30));
}

void PhaseSpaceGLEngine::Internals::SetGeometryUniforms(GLuint program) const
{
  if (this->Lagrangian)
  {
    glUniform3i(Location(program, "uDims"), this->Dims[0], this->Dims[1], this->Dims[2]);
    glUniform3d(Location(program, "uBox"), this->Box[0], this->Box[1], this->Box[2]);
    glUniform1d(Location(program, "uTetMass"), this->TetMass);
    glUniform1d(Location(program, "uMinimumVolume"), this->MinimumVolume);
    glUniform1i(Location(program, "uLodBlocks"), 0);
    glUniform1ui(Location(program, "uPartParticles"),
      this->PartParticles > 0 ? static_cast<GLuint>(this->PartParticles) : 0xFFFFFFFFu);
  }
}

void PhaseSpaceGLEngine::Internals::BindGeometry() const
{
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingPositions, this->Positions);
  for (int part = 1; part < this->PositionParts; ++part)
  {
    // Parts the mesh does not have read nothing; part 0 keeps their bindings valid.
    const GLuint extra = this->ExtraPositions[part - 1];
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingPositionParts + part - 1, extra ? extra : this->Positions);
  }
  if (!this->Lagrangian)
  {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingConnectivity, this->Connectivity);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingDensity, this->Density);
  }
}

namespace
{

/// Draws points [0, count): gl_VertexID includes `first`, so big meshes go in chunks
/// without any offset uniform.
void DrawPoints(std::size_t count)
{
  const std::size_t chunk = std::size_t(1) << 28;
  for (std::size_t first = 0; first < count; first += chunk)
  {
    glDrawArrays(GL_POINTS, static_cast<GLint>(first), static_cast<GLsizei>(std::min(chunk, count - first)));
  }
}

} // namespace

void PhaseSpaceGLEngine::Internals::DrawTets() const
{
  DrawPoints(this->NumberOfTets);
}

namespace
{

/// Smallest depth (distance along the view direction) of the box's corners, and whether
/// its screen rectangle (pixel units of the whole image) may touch the tile's pixel
/// centres. Corners behind the eye make it conservatively visible unless all are.
bool BoxVisible(const glm::dvec3& lo, const glm::dvec3& hi, const CameraFrame& f,
  int tileX, int tileY, int tileWidth, int tileHeight, double& nearest)
{
  glm::dvec2 pixelLo(1e300), pixelHi(-1e300);
  nearest = 1e300;
  int behind = 0;
  for (int c = 0; c < 8; ++c)
  {
    const glm::dvec3 corner((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
    const glm::dvec3 r = corner - f.Eye;
    const double w = glm::dot(r, f.Forward);
    nearest = std::min(nearest, w);
    if (!f.Parallel && w <= 0.0)
    {
      ++behind;
      continue;
    }
    const double scale = f.Parallel ? 1.0 : 1.0 / w;
    const glm::dvec2 ndc(glm::dot(r, f.Right) * scale / f.HalfWidth,
      glm::dot(r, f.Up) * scale / f.HalfHeight);
    const glm::dvec2 pixel = (ndc + 1.0) * 0.5 * glm::dvec2(f.Width, f.Height);
    pixelLo = glm::min(pixelLo, pixel);
    pixelHi = glm::max(pixelHi, pixel);
  }
  if (behind == 8)
  {
    return false;
  }
  if (behind > 0)
  {
    return true;
  }
  // Pixel centres of the tile: [x0 + 0.5, x0 + w - 0.5]; one pixel of margin.
  return pixelHi.x >= tileX - 0.5 && pixelLo.x <= tileX + tileWidth + 0.5 &&
    pixelHi.y >= tileY - 0.5 && pixelLo.y <= tileY + tileHeight + 0.5;
}

} // namespace

/// The camera-only choice of levels (SelectLod) culled to the tile: uploads the tile's draw
/// list to LodDrawBuffer and returns its number of tets.
std::size_t PhaseSpaceGLEngine::Internals::PlanLod(
  const std::vector<LodDrawItem>& items, const CameraFrame& frame, const Tile& tile)
{
  std::vector<std::uint32_t> list;
  std::size_t tets = 0;
  for (const LodDrawItem& item : items)
  {
    const LodNode& node = this->Lod.Nodes[item.Node];
    double nearest = 0.0;
    if (!BoxVisible(node.Lo, node.Hi, frame, tile.X, tile.Y, tile.Width, tile.Height, nearest))
    {
      continue;
    }
    const int stride = 1 << item.Level;
    const std::uint32_t cells[3] = { static_cast<std::uint32_t>(node.Cells[0] / stride),
      static_cast<std::uint32_t>(node.Cells[1] / stride),
      static_cast<std::uint32_t>(node.Cells[2] / stride) };
    list.insert(list.end(),
      { static_cast<std::uint32_t>(node.Origin[0]), static_cast<std::uint32_t>(node.Origin[1]),
        static_cast<std::uint32_t>(node.Origin[2]), static_cast<std::uint32_t>(stride), cells[0],
        cells[1], cells[2], static_cast<std::uint32_t>(tets) });
    const std::size_t count = TetsPerCell * cells[0] * cells[1] * cells[2];
    tets += count;
    this->Stats.TetsDrawnPerLevel[item.Level] += count;
  }
  if (tets > 0)
  {
    // Grows only (the list is small: 32 bytes per node drawn).
    const std::size_t bytes = list.size() * sizeof(std::uint32_t);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->LodDrawBuffer);
    if (bytes > this->LodDrawBytes)
    {
      glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(bytes), list.data(), GL_DYNAMIC_DRAW);
      this->LodDrawBytes = bytes;
    }
    else
    {
      glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(bytes), list.data());
    }
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  }
  this->LodDrawCount = static_cast<int>(list.size() / 8);
  return tets;
}

/// One draw over the tile's list; the geometry shader finds each tet's node by binary search.
void PhaseSpaceGLEngine::Internals::DrawLod(GLuint program, std::size_t tets) const
{
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingLodDraws, this->LodDrawBuffer);
  glUniform1i(Location(program, "uLodBlocks"), 1);
  glUniform1i(Location(program, "uLodDraws"), this->LodDrawCount);
  DrawPoints(tets);
  glUniform1i(Location(program, "uLodBlocks"), 0);
}

void PhaseSpaceGLEngine::Internals::DrawMesh(GLuint program, bool lod, std::size_t lodTets) const
{
  if (lod)
  {
    this->DrawLod(program, lodTets);
  }
  else
  {
    this->DrawTets();
  }
}

// Set-up pre-pass (GPURenderSettings::SetUpPrePass). The ray passes' tets go through the
// GPU in batches of SetUpBatchItems() items (cells of a Lagrangian mesh, tets otherwise):
// per batch, one compute dispatch (tetsetup.comp) builds and sets up each tet exactly as
// the geometry shader would (the same functions, tetsetup.glsl; a cell's six tets share
// its corners), packs the tets that cover a pixel centre of the tile into records, in tet
// order within each work group, and writes one draw command per group; then one
// glMultiDrawArraysIndirect draws a rectangle per record (tetquad.vert), groups in order.
// So the fragments, and their order per pixel, are the geometry shader's: the images are
// the same (bit-identical where the per-pixel fragment order is, e.g. llvmpipe). When the
// tile's tets fit one batch the records of the depth-range pass serve the k-buffer pass
// too. A memory barrier after each draw keeps the next batch's set-up from overwriting
// records a draw still reads.

/// Tets one set-up item covers: a cell of a Lagrangian mesh, or a tet.
std::size_t PhaseSpaceGLEngine::Internals::TetsPerSetUpItem() const
{
  return this->Lagrangian ? TetsPerCell : 1;
}

/// Items per set-up batch: the whole mesh rounded up to work groups, at most MaxSetUpBatch
/// tets and what one storage buffer of records may hold.
std::size_t PhaseSpaceGLEngine::Internals::SetUpBatchItems() const
{
  const std::size_t perItem = this->TetsPerSetUpItem();
  const std::size_t limit =
    std::min(MaxSetUpBatch, this->BlockLimit() / SetUpRecordBytes);
  const std::size_t cap = std::max<std::size_t>(1, limit / (perItem * SetUpGroup)) * SetUpGroup;
  const std::size_t items = this->NumberOfTets / perItem;
  const std::size_t whole = std::max<std::size_t>(1, (items + SetUpGroup - 1) / SetUpGroup) * SetUpGroup;
  return std::min(cap, whole);
}

/// Bytes of one batch's records and of its draw commands.
/// The shaders' 32-bit index arithmetic (SetIndexRangeForTesting): tetsetup.glsl's 6 * cell
/// and 4 * tet, Position's particle index, and the geometry-shader path's signed first
/// vertex (DrawPoints).
bool PhaseSpaceGLEngine::Internals::IndicesFit(
  std::size_t tets, bool geometryShader, std::string& error) const
{
  const std::uint64_t range = this->IndexRange;
  const std::uint64_t particles =
    static_cast<std::uint64_t>(this->Dims[0]) * this->Dims[1] * this->Dims[2];
  const std::uint64_t tetLimit = !this->Lagrangian ? range / 4 : geometryShader ? range / 2 : range;
  std::ostringstream message;
  if (this->Lagrangian && particles > range)
  {
    message << "PhaseSpaceGLEngine: " << particles << " particles are more than the " << range
            << " the GPU's 32-bit particle indices address";
  }
  else if (static_cast<std::uint64_t>(tets) > tetLimit)
  {
    message << "PhaseSpaceGLEngine: the frame draws " << tets << " tets, more than the "
            << tetLimit << " that "
            << (!this->Lagrangian ? "a generic mesh's 32-bit connectivity indices"
                 : geometryShader ? "the geometry shader's 32-bit (signed) vertex ids"
                                  : "the set-up pre-pass's 32-bit tet indices")
            << " address; "
            << (this->Lagrangian ? "a level of detail (LodPixelError > 0) draws fewer"
                                 : "split the mesh");
  }
  else
  {
    return true;
  }
  error = message.str();
  return false;
}

void PhaseSpaceGLEngine::Internals::SetUpBatchBytes(std::size_t& records, std::size_t& commands) const
{
  const std::size_t items = this->SetUpBatchItems();
  records = items * this->TetsPerSetUpItem() * SetUpRecordBytes;
  commands = items / SetUpGroup * SetUpCommandBytes;
}

bool PhaseSpaceGLEngine::Internals::EnsureSetUp(std::string& error)
{
  std::size_t records = 0, commands = 0;
  this->SetUpBatchBytes(records, commands);
  if (this->SetUpRecords && this->SetUpBytes == records + commands)
  {
    return true;
  }
  std::size_t heldRecords = 0, heldCommands = 0;
  const bool ok =
    this->Upload(this->SetUpRecords, heldRecords, nullptr, records, "set-up pre-pass records", error) &&
    this->Upload(this->SetUpCommands, heldCommands, nullptr, commands, "set-up pre-pass draw commands", error);
  this->SetUpBytes = heldRecords + heldCommands;
  return ok;
}

/// Draws the tile's `tets` (the whole mesh, or the LOD draw list) through the set-up
/// pre-pass with `quadProgram` (current, its uniforms set). recordsReady: the records of
/// the previous pass are still those of this tile and all its tets (one batch).
void PhaseSpaceGLEngine::Internals::DrawSetUp(GLuint quadProgram, const CameraFrame& frame,
  const Tile& tile, bool lod, std::size_t tets, bool recordsReady) const
{
  const std::size_t perItem = this->TetsPerSetUpItem();
  const std::size_t batch = this->SetUpBatchItems();
  const std::size_t items = tets / perItem; // Lagrangian draws are whole cells
  const GLuint setUp = this->SetUpPrograms[this->Lagrangian ? 1 : 0];
  const bool setUpAgain = !(recordsReady && items <= batch);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingRecords, this->SetUpRecords);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingCommands, this->SetUpCommands);
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, this->SetUpCommands);
  if (setUpAgain)
  {
    // The frame's uniforms, once; the batches differ only in their range.
    glUseProgram(setUp);
    this->SetCameraUniforms(setUp, frame, tile);
    this->SetGeometryUniforms(setUp);
    if (lod)
    {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingLodDraws, this->LodDrawBuffer);
      glUniform1i(Location(setUp, "uLodBlocks"), 1);
      glUniform1i(Location(setUp, "uLodDraws"), this->LodDrawCount);
    }
    glUseProgram(quadProgram);
  }
  for (std::size_t first = 0; first < items; first += batch)
  {
    const std::size_t count = std::min(batch, items - first);
    const GLsizei groups = static_cast<GLsizei>((count + SetUpGroup - 1) / SetUpGroup);
    if (setUpAgain)
    {
      glUseProgram(setUp);
      glUniform1ui(Location(setUp, "uBatchFirst"), static_cast<GLuint>(first));
      glUniform1ui(Location(setUp, "uBatchCount"), static_cast<GLuint>(count));
      glDispatchCompute(static_cast<GLuint>(groups), 1, 1);
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_COMMAND_BARRIER_BIT);
      glUseProgram(quadProgram);
    }
    glMultiDrawArraysIndirect(GL_TRIANGLES, nullptr, groups, 0);
    // The next batch's set-up must not overwrite records this draw still reads.
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  }
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
}

bool PhaseSpaceGLEngine::Internals::Validate(
  const GPURenderSettings& settings, std::string& error) const
{
  if (!this->Initialized)
  {
    error = "PhaseSpaceGLEngine: not initialised (call Initialize with a current context)";
    return false;
  }
  if (settings.Width <= 0 || settings.Height <= 0 || settings.K < 1 || settings.GridSlices < 1)
  {
    error = "PhaseSpaceGLEngine: need Width, Height, K, GridSlices >= 1";
    return false;
  }
  if (settings.ImageReduction < 1)
  {
    error = "PhaseSpaceGLEngine: need ImageReduction >= 1 (1: full resolution)";
    return false;
  }
  if (!this->HasCamera)
  {
    error = "PhaseSpaceGLEngine: no camera set";
    return false;
  }
  if (!this->HasTransfer && settings.Mode == RenderMode::EmissionAbsorption)
  {
    error = "PhaseSpaceGLEngine: no transfer function set";
    return false;
  }
  if (!this->GeometryError.empty())
  {
    error = this->GeometryError;
    return false;
  }
  return true;
}

/// The frame's levels of detail (camera only, so every tile draws the same levels); empty
/// without LOD.
std::vector<LodDrawItem> PhaseSpaceGLEngine::Internals::SelectLodItems(
  const GPURenderSettings& settings) const
{
  if (!this->Lagrangian || settings.LodPixelError <= 0.0 || this->Lod.Nodes.empty())
  {
    return {};
  }
  CameraFrame frame;
  try
  {
    frame = CameraFrame::Make(this->Cam, settings.Width, settings.Height);
  }
  catch (const std::exception&)
  {
    return {}; // RenderFrame reports the camera's error
  }
  LodProjection projection;
  projection.Eye = frame.Eye;
  projection.Forward = frame.Forward;
  projection.Parallel = frame.Parallel;
  projection.PixelsPerUnit = frame.Height / (2.0 * frame.HalfHeight);
  return SelectLod(this->Lod, projection, settings.LodPixelError);
}

bool PhaseSpaceGLEngine::Internals::RenderFrame(const GPURenderSettings& settings,
  const std::vector<LodDrawItem>& lodItems,
  const Tile& tile, GLuint outputFBO, int viewportX, int viewportY, bool offscreen,
  bool firstTile, std::string& error)
{
  CameraFrame frame;
  try
  {
    frame = CameraFrame::Make(this->Cam, settings.Width, settings.Height);
    if (settings.Mode == RenderMode::EmissionAbsorption || !offscreen)
    {
      if (this->HasTransfer)
      {
        ValidateTransferFunction(this->Transfer);
      }
    }
  }
  catch (const std::exception& e)
  {
    error = std::string("PhaseSpaceGLEngine: ") + e.what();
    return false;
  }
  // The raster, buffers and targets are the tile's; the camera stays the whole image's.
  const int width = tile.Width, height = tile.Height;
  const int lagrangian = this->Lagrangian ? 1 : 0;
  const bool lod = this->Lagrangian && settings.LodPixelError > 0.0 && !this->Lod.Nodes.empty();
  const std::size_t lodTets = lod ? this->PlanLod(lodItems, frame, tile) : 0;
  if (!lod)
  {
    this->Stats.TetsDrawnPerLevel[0] += this->NumberOfTets;
  }
  const std::size_t tets = lod ? lodTets : this->NumberOfTets;
  // The pre-pass needs one work group's records in a storage buffer (144 KiB for a
  // Lagrangian mesh); only an artificially small SetMaximumStorageBufferBytes prevents it.
  const bool groupFits =
    this->TetsPerSetUpItem() * SetUpGroup * SetUpRecordBytes <= this->BlockLimit();
  const bool prePass =
    this->PrePassAvailable && settings.SetUpPrePass && settings.RectangleCoverage && groupFits;
  const bool geometryShader =
    !prePass || (settings.Mode == RenderMode::ColumnDensity && frame.Parallel);
  if (!this->IndicesFit(tets, geometryShader, error))
  {
    return false;
  }
  if (prePass && !this->EnsureSetUp(error))
  {
    return false;
  }
  SetPassState();
  glBindVertexArray(this->EmptyVAO);
  this->BindGeometry();
  if (firstTile)
  {
    glQueryCounter(this->Timers[0], GL_TIMESTAMP);
  }
  glQueryCounter(this->PassTimers[0], GL_TIMESTAMP);

  if (settings.Mode == RenderMode::ColumnDensity)
  {
    if (!this->ColumnTarget.Ensure(tile.BufferWidth, tile.BufferHeight, { GL_R32F }, false,
          "column-density", error))
    {
      return false;
    }
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->ColumnTarget.FBO);
    glViewport(0, 0, width, height);
    const GLfloat zero[4] = { 0, 0, 0, 0 };
    glClearBufferfv(GL_COLOR, 0, zero);
    if (this->NumberOfTets > 0)
    {
      const bool quads = prePass && !frame.Parallel;
      const GLuint program = quads ? this->QuadPrograms[PassColumnRay]
        : this->TetPrograms[lagrangian][frame.Parallel ? PassColumnParallel : PassColumnRay];
      glUseProgram(program);
      this->SetCameraUniforms(program, frame, tile);
      this->SetGeometryUniforms(program);
      glUniform1i(Location(program, "uRectCoverage"), settings.RectangleCoverage ? 1 : 0);
      glEnable(GL_BLEND);
      glBlendEquation(GL_FUNC_ADD);
      glBlendFunc(GL_ONE, GL_ONE);
      if (quads)
      {
        this->DrawSetUp(program, frame, tile, lod, tets, false);
      }
      else
      {
        this->DrawMesh(program, lod, lodTets);
      }
      glDisable(GL_BLEND);
    }
    glQueryCounter(this->PassTimers[1], GL_TIMESTAMP);
    glQueryCounter(this->PassTimers[2], GL_TIMESTAMP);
    if (offscreen)
    {
      glQueryCounter(this->Timers[1], GL_TIMESTAMP);
      glQueryCounter(this->PassTimers[3], GL_TIMESTAMP);
      return true;
    }
    // On screen: map the column density through the transfer function.
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
  }
  else
  {
    if (!this->EnsureEA(
          tile.BufferWidth, tile.BufferHeight, settings.K, settings.GridSlices, error))
    {
      return false;
    }
    GLint previous = 0;
    glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
    const GLuint rangeInit[2] = { 0x7F800000u, 0u }; // +inf, 0
    const GLuint zero = 0;
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Range);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_RG32UI, GL_RG_INTEGER, GL_UNSIGNED_INT, rangeInit);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Counts);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Grid);
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, previous);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingRange, this->Range);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingCounts, this->Counts);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingEvents, this->Events);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingGrid, this->Grid);
    if (this->Interlock == 0)
    {
      glBindImageTexture(0, this->Lock, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
    }
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->RasterFBO);
    glViewport(0, 0, width, height);
    glQueryCounter(this->PassTimers[1], GL_TIMESTAMP);
    if (this->NumberOfTets > 0)
    {
      for (int pass : { PassDepthRange, PassKBuffer })
      {
        const GLuint program =
          prePass ? this->QuadPrograms[pass] : this->TetPrograms[lagrangian][pass];
        glUseProgram(program);
        this->SetCameraUniforms(program, frame, tile);
        this->SetGeometryUniforms(program);
        this->SetSliceUniforms(program, settings, frame);
        glUniform1i(Location(program, "uK"), settings.K);
        glUniform1i(Location(program, "uRectCoverage"), settings.RectangleCoverage ? 1 : 0);
        if (prePass)
        {
          // The k-buffer pass draws the depth-range pass's records when they are all of them.
          this->DrawSetUp(program, frame, tile, lod, tets, pass == PassKBuffer);
        }
        else
        {
          this->DrawMesh(program, lod, lodTets);
        }
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        if (pass == PassDepthRange)
        {
          // Depth-bin counts -> slice-map knots, per pixel (slabends.frag).
          glUseProgram(this->SlabEndsProgram);
          this->SetCameraUniforms(this->SlabEndsProgram, frame, tile);
          this->SetSliceUniforms(this->SlabEndsProgram, settings, frame);
          glDrawArrays(GL_TRIANGLES, 0, 3);
          glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
          glQueryCounter(this->PassTimers[1], GL_TIMESTAMP);
        }
      }
    }
    glQueryCounter(this->PassTimers[2], GL_TIMESTAMP);
  }

  // Resolve.
  const GLuint program = this->ResolveProgram[offscreen ? 1 : 0];
  glUseProgram(program);
  this->SetCameraUniforms(program, frame, tile);
  glUniform1i(Location(program, "uMode"), settings.Mode == RenderMode::ColumnDensity ? 1 : 0);
  glUniform1i(Location(program, "uColumnFromEvents"), settings.ColumnFromEvents ? 1 : 0);
  glUniform1i(Location(program, "uK"), settings.K);
  this->SetSliceUniforms(program, settings, frame);
  glUniform2i(Location(program, "uViewportOrigin"), viewportX, viewportY);
  const TransferFunction& tf = this->Transfer;
  glUniform1f(Location(program, "uRangeMin"), static_cast<float>(tf.RangeMin));
  glUniform1f(Location(program, "uRangeMax"), static_cast<float>(tf.RangeMax));
  glUniform1i(Location(program, "uLog10"), tf.Scale == ScalarScale::Log10 ? 1 : 0);
  glUniform1i(Location(program, "uNumColors"), static_cast<GLint>(tf.Colors.size()));
  glUniform1i(Location(program, "uNumOpacities"), static_cast<GLint>(tf.Opacities.size()));
  glUniform1f(Location(program, "uUnitDistance"), static_cast<float>(tf.ScalarOpacityUnitDistance));
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingTransfer, this->TransferBuffer);
  const glm::vec3 rightF(frame.Right), upF(frame.Up), forwardF(frame.Forward);
  glUniform3f(Location(program, "uRightF"), rightF.x, rightF.y, rightF.z);
  glUniform3f(Location(program, "uUpF"), upF.x, upF.y, upF.z);
  glUniform3f(Location(program, "uForwardF"), forwardF.x, forwardF.y, forwardF.z);
  const bool opaque = settings.OpaqueDepthTexture != 0 && settings.Mode == RenderMode::EmissionAbsorption;
  glUniform1i(Location(program, "uHasOpaque"), opaque ? 1 : 0);
  glUniform1f(Location(program, "uOpaqueScale"), this->OpaqueScale);
  glUniform2f(Location(program, "uOpaqueOffset"), this->OpaqueOffset.x, this->OpaqueOffset.y);
  glUniform2i(Location(program, "uOpaqueSize"), this->OpaqueSize.x > 0 ? this->OpaqueSize.x : settings.Width,
    this->OpaqueSize.y > 0 ? this->OpaqueSize.y : settings.Height);
  glUniform1i(Location(program, "uOpaqueDepth"), 0);
  glUniform1i(Location(program, "uColumnTexture"), 1);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, opaque ? settings.OpaqueDepthTexture : 0);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, settings.Mode == RenderMode::ColumnDensity ? this->ColumnTarget.Textures[0] : 0);
  glActiveTexture(GL_TEXTURE0);
  if (opaque)
  {
    // Eye-relative inverse, composed in double: inverse(VP) then translate by -eye.
    glm::dmat4 inverse = glm::inverse(settings.OpaqueViewProjection);
    glm::dmat4 translate(1.0);
    translate[3] = glm::dvec4(-frame.Eye, 1.0);
    const glm::mat4 relative(translate * inverse);
    glUniformMatrix4fv(Location(program, "uOpaqueInverse"), 1, GL_FALSE, &relative[0][0]);
  }
  if (settings.Mode == RenderMode::EmissionAbsorption)
  {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingCounts, this->Counts);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingEvents, this->Events);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BindingGrid, this->Grid);
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, outputFBO);
  glViewport(viewportX, viewportY, width, height);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glQueryCounter(this->Timers[1], GL_TIMESTAMP);
  glQueryCounter(this->PassTimers[3], GL_TIMESTAMP);
  return true;
}

/// Adds the tile's pass times (waits for them) to Stats.PassMilliSeconds.
void PhaseSpaceGLEngine::Internals::AddPassTimes(bool firstTile)
{
  GLuint64 t[4] = { 0, 0, 0, 0 };
  for (int i = 0; i < 4; ++i)
  {
    glGetQueryObjectui64v(this->PassTimers[i], GL_QUERY_RESULT, &t[i]);
  }
  for (int pass = 0; pass < 3; ++pass)
  {
    const double ms = static_cast<double>(t[pass + 1] - t[pass]) * 1e-6;
    this->Stats.PassMilliSeconds[pass] = (firstTile ? 0.0 : this->Stats.PassMilliSeconds[pass]) + ms;
  }
}

void PhaseSpaceGLEngine::Internals::CollectStats(
  const GPURenderSettings& settings, const Tile& tile, bool accumulate)
{
  if (!accumulate)
  {
    this->Stats.FragmentsTotal = 0;
    this->Stats.EventsOverflowed = 0;
    this->Stats.MaxEventsPerPixel = 0;
  }
  if (settings.Mode != RenderMode::EmissionAbsorption || !this->Counts)
  {
    return;
  }
  const std::size_t pixels = tile.Pixels();
  std::vector<GLuint> counts(2 * pixels);
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Counts);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(pixels * 8), counts.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, previous);
  std::size_t total = 0, overflow = 0, worst = 0;
  for (std::size_t p = 0; p < pixels; ++p)
  {
    const GLuint c = counts[2 * p];
    total += c;
    overflow += c > static_cast<GLuint>(settings.K) ? c - settings.K : 0;
    worst = std::max<std::size_t>(worst, c);
  }
  this->Stats.FragmentsTotal += total / 2;
  this->Stats.EventsOverflowed += overflow;
  this->Stats.MaxEventsPerPixel = std::max(this->Stats.MaxEventsPerPixel, worst);
}

/// Reads the tile's targets back into its rectangle of `image` (sized already). Through a
/// scratch copy rather than GL_PACK_ROW_LENGTH, which the host's state would then need
/// saving for.
void PhaseSpaceGLEngine::Internals::ReadTile(
  bool emissionAbsorption, const Tile& tile, Image& image) const
{
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  std::vector<glm::vec4> rgba(emissionAbsorption ? tile.Pixels() : 0);
  std::vector<float> column(tile.Pixels());
  if (emissionAbsorption)
  {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, this->ImageTarget.FBO);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, tile.Width, tile.Height, GL_RGBA, GL_FLOAT, rgba.data());
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, tile.Width, tile.Height, GL_RED, GL_FLOAT, column.data());
    glReadBuffer(GL_COLOR_ATTACHMENT0);
  }
  else
  {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, this->ColumnTarget.FBO);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, tile.Width, tile.Height, GL_RED, GL_FLOAT, column.data());
  }
  for (int y = 0; y < tile.Height; ++y)
  {
    const std::size_t from = static_cast<std::size_t>(y) * tile.Width;
    const std::size_t to = static_cast<std::size_t>(tile.Y + y) * image.Width + tile.X;
    if (emissionAbsorption)
    {
      std::copy(rgba.begin() + from, rgba.begin() + from + tile.Width, image.RGBA.begin() + to);
    }
    std::copy(column.begin() + from, column.begin() + from + tile.Width,
      image.ColumnDensity.begin() + to);
  }
}

// ---------------------------------------------------------------------------------------

PhaseSpaceGLEngine::PhaseSpaceGLEngine()
  : Impl(new Internals)
{
}

PhaseSpaceGLEngine::~PhaseSpaceGLEngine() = default;

void PhaseSpaceGLEngine::SetIndexRangeForTesting(std::uint64_t range)
{
  this->Impl->IndexRange = range > 0 ? range : std::uint64_t(1) << 32;
}

void PhaseSpaceGLEngine::SetMaximumStorageBufferBytes(std::size_t bytes)
{
  this->Impl->StorageLimit = bytes;
}

void PhaseSpaceGLEngine::SetForceSpinLock(bool force)
{
  this->Impl->ForceSpinLock = force;
}

bool PhaseSpaceGLEngine::Initialize(std::string& error)
{
  Internals& d = *this->Impl;
  if (d.Initialized)
  {
    return true;
  }
  GLCapabilities& caps = d.Caps;
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  if (!renderer || !version)
  {
    error = "PhaseSpaceGLEngine: no current OpenGL context";
    return false;
  }
  caps.Renderer = renderer;
  caps.Version = version;
  caps.Major = epoxy_gl_version() / 10;
  caps.Minor = epoxy_gl_version() % 10;
  std::vector<std::string> missing;
  if (epoxy_is_desktop_gl() == 0)
  {
    missing.push_back("desktop OpenGL (this is OpenGL ES)");
  }
  if (caps.Major < 4 || (caps.Major == 4 && caps.Minor < 3))
  {
    std::ostringstream s;
    s << "OpenGL 4.3 required, context is " << caps.Major << "." << caps.Minor << " (" << version
      << "); 4.3 brings GL_ARB_shader_storage_buffer_object, GL_ARB_compute_shader, "
         "GL_ARB_framebuffer_no_attachments";
    missing.push_back(s.str());
    // Name the individual features a 4.2-or-older context may still offer as extensions.
    const char* needed[] = { "GL_ARB_shader_storage_buffer_object",
      "GL_ARB_shader_image_load_store", "GL_ARB_framebuffer_no_attachments",
      "GL_ARB_clear_buffer_object", "GL_ARB_gpu_shader_fp64" };
    for (const char* extension : needed)
    {
      if (!epoxy_has_gl_extension(extension))
      {
        missing.push_back(std::string(extension) + " missing");
      }
    }
  }
  if (!missing.empty())
  {
    error = "PhaseSpaceGLEngine: the OpenGL context lacks what the engine needs: ";
    for (std::size_t i = 0; i < missing.size(); ++i)
    {
      error += (i ? "; " : "") + missing[i];
    }
    return false;
  }
  GLint blockSize = 0;
  glGetIntegerv(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &blockSize);
  caps.MaxShaderStorageBlockSize = static_cast<std::size_t>(static_cast<GLuint>(blockSize));
  GLint64 blockSize64 = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &blockSize64);
  if (blockSize64 > 0)
  {
    caps.MaxShaderStorageBlockSize = static_cast<std::size_t>(blockSize64);
  }
  GLint fragmentBlocks = 0, geometryBlocks = 0, imageUnits = 0;
  glGetIntegerv(GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS, &fragmentBlocks);
  glGetIntegerv(GL_MAX_GEOMETRY_SHADER_STORAGE_BLOCKS, &geometryBlocks);
  glGetIntegerv(GL_MAX_FRAGMENT_IMAGE_UNIFORMS, &imageUnits);
  if (fragmentBlocks < 5 || geometryBlocks < 3 || imageUnits < 1)
  {
    std::ostringstream s;
    s << "PhaseSpaceGLEngine: the GL lacks shader storage or image units: "
      << "GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS = " << fragmentBlocks << " (need 5), "
      << "GL_MAX_GEOMETRY_SHADER_STORAGE_BLOCKS = " << geometryBlocks << " (need 3), "
      << "GL_MAX_FRAGMENT_IMAGE_UNIFORMS = " << imageUnits << " (need 1)";
    error = s.str();
    return false;
  }
  // The set-up pre-pass needs bindings 8 and 9 and storage blocks in the vertex and compute
  // stages (GL 4.3 guarantees 8 bindings and none in the vertex stage); without them the
  // geometry shader builds the tets in every pass.
  GLint bindings = 0, vertexBlocks = 0, computeBlocks = 0;
  glGetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &bindings);
  glGetIntegerv(GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS, &vertexBlocks);
  glGetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &computeBlocks);
  caps.SetUpPrePass = bindings >= static_cast<GLint>(BindingCommands) + 1 && vertexBlocks >= 1 &&
    computeBlocks >= 5;
  d.PrePassAvailable = caps.SetUpPrePass;
  // Positions in up to 4 storage buffers where the bindings (10..12) and the geometry and
  // compute stages' block counts allow it.
  d.PositionParts = bindings >= static_cast<GLint>(BindingPositionParts) + MaxPositionParts - 1 &&
      geometryBlocks >= MaxPositionParts + 1 && (!caps.SetUpPrePass || computeBlocks >= MaxPositionParts + 3)
    ? MaxPositionParts
    : 1;
  caps.PositionBuffers = d.PositionParts;
  caps.FragmentShaderInterlockARB = epoxy_has_gl_extension("GL_ARB_fragment_shader_interlock");
  caps.FragmentShaderInterlockNV = epoxy_has_gl_extension("GL_NV_fragment_shader_interlock");
  caps.ShaderAtomicFloatNV = epoxy_has_gl_extension("GL_NV_shader_atomic_float");
  const char* env = std::getenv("DARKSHEET_GL_SPINLOCK");
  const bool spin = d.ForceSpinLock || (env && std::strcmp(env, "0") != 0 && env[0] != '\0');
  d.Interlock = spin ? 0 : caps.FragmentShaderInterlockARB ? 1 : caps.FragmentShaderInterlockNV ? 2 : 0;
  caps.KBufferSynchronisation = d.Interlock == 1 ? "interlock (ARB)"
    : d.Interlock == 2                          ? "interlock (NV)"
                                                : "atomic spin lock";
  if (!d.BuildPrograms(error))
  {
    this->ReleaseGraphicsResources();
    return false;
  }
  glGenVertexArrays(1, &d.EmptyVAO);
  glGenQueries(2, d.Timers);
  glGenQueries(4, d.PassTimers);
  glGenBuffers(1, &d.LodDrawBuffer);
  d.Initialized = true;
  // Geometry or a transfer function set before Initialize() is uploaded now.
  if (d.HasTransfer)
  {
    this->SetTransferFunction(TransferFunction(d.Transfer));
  }
  return true;
}

const GLCapabilities& PhaseSpaceGLEngine::GetCapabilities() const
{
  return this->Impl->Caps;
}

void PhaseSpaceGLEngine::SetLagrangianParticles(
  const float* positions, const int dims[3], const double boxSize[3], double tetMass)
{
  Internals& d = *this->Impl;
  std::string error;
  const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  d.Lagrangian = true;
  for (int a = 0; a < 3; ++a)
  {
    d.Dims[a] = dims[a];
    d.Box[a] = boxSize[a];
  }
  d.TetMass = tetMass;
  const double cellVolume = boxSize[0] * boxSize[1] * boxSize[2] / static_cast<double>(n);
  d.TypicalDensity = TetsPerCell * tetMass / cellVolume;
  d.MinimumVolume = MinimumRelativeTetVolume * cellVolume / TetsPerCell;
  if (d.Connectivity)
  {
    glDeleteBuffers(1, &d.Connectivity);
    d.Connectivity = 0;
    d.ConnectivityBytes = 0;
  }
  if (d.Density)
  {
    glDeleteBuffers(1, &d.Density);
    d.Density = 0;
    d.DensityBytes = 0;
  }
  const bool valid = dims[0] >= 2 && dims[1] >= 2 && dims[2] >= 2;
  d.NumberOfTets = valid ? TetsPerCell * n : 0;
  d.GeometryError.clear();
  if (!d.Initialized)
  {
    d.GeometryError = "PhaseSpaceGLEngine: geometry was set before Initialize()";
    d.NumberOfTets = 0;
    return;
  }
  if (!d.UploadPositions(positions, valid ? n : 0, error))
  {
    d.GeometryError = error;
    d.NumberOfTets = 0;
  }
  d.Lod = LodTree();
  if (valid && d.GeometryError.empty())
  {
    d.Lod = BuildLodTree(positions, d.Dims, d.Box, LodRootCells);
    d.MeshLo = glm::dvec3(1e300);
    d.MeshHi = glm::dvec3(-1e300);
    for (std::size_t r = 0; r < d.Lod.RootCount; ++r)
    {
      d.MeshLo = glm::min(d.MeshLo, d.Lod.Nodes[r].Lo);
      d.MeshHi = glm::max(d.MeshHi, d.Lod.Nodes[r].Hi);
    }
  }
}

void PhaseSpaceGLEngine::SetTetrahedra(const float* points, std::size_t numberOfPoints,
  const std::uint32_t* connectivity, const float* density, std::size_t numberOfTets)
{
  Internals& d = *this->Impl;
  std::string error;
  d.Lagrangian = false;
  d.Lod = LodTree();
  d.NumberOfTets = numberOfTets;
  d.MeshLo = glm::dvec3(1e300);
  d.MeshHi = glm::dvec3(-1e300);
  for (std::size_t p = 0; p < numberOfPoints; ++p)
  {
    const glm::dvec3 x(points[3 * p], points[3 * p + 1], points[3 * p + 2]);
    d.MeshLo = glm::min(d.MeshLo, x);
    d.MeshHi = glm::max(d.MeshHi, x);
  }
  d.TypicalDensity = GeometricMeanDensity(density, numberOfTets);
  d.GeometryError.clear();
  if (!d.Initialized)
  {
    d.GeometryError = "PhaseSpaceGLEngine: geometry was set before Initialize()";
    d.NumberOfTets = 0;
    return;
  }
  d.ReleaseExtraPositions();
  if (!d.Upload(d.Positions, d.PositionBytes, points, 12 * numberOfPoints, "mesh points", error) ||
    !d.Upload(d.Connectivity, d.ConnectivityBytes, connectivity, 16 * numberOfTets,
      "mesh connectivity", error) ||
    !d.Upload(d.Density, d.DensityBytes, density, 4 * numberOfTets, "tet densities", error))
  {
    d.GeometryError = error;
    d.NumberOfTets = 0;
  }
}

void PhaseSpaceGLEngine::SetTransferFunction(const TransferFunction& transferFunction)
{
  Internals& d = *this->Impl;
  d.Transfer = transferFunction;
  d.HasTransfer = true;
  if (!d.Initialized)
  {
    return;
  }
  std::vector<float> table;
  for (const glm::vec3& c : transferFunction.Colors)
  {
    table.insert(table.end(), { c.x, c.y, c.z });
  }
  table.insert(table.end(), transferFunction.Opacities.begin(), transferFunction.Opacities.end());
  std::string error;
  d.Upload(d.TransferBuffer, d.TransferBytes, table.data(), table.size() * 4,
    "transfer-function tables", error);
}

void PhaseSpaceGLEngine::SetCamera(const Camera& camera)
{
  this->Impl->Cam = camera;
  this->Impl->HasCamera = true;
}

std::size_t PhaseSpaceGLEngine::EstimateBytes(
  const GPURenderSettings& settings, bool offscreenImage) const
{
  const Internals& d = *this->Impl;
  const std::size_t pixels = static_cast<std::size_t>(std::max(settings.Width, 0)) *
    static_cast<std::size_t>(std::max(settings.Height, 0));
  return d.FixedBytes() + pixels * d.PixelBytes(settings, offscreenImage);
}

/// Bytes held whatever the image size: geometry, transfer function and (when the GL has it)
/// one batch of the set-up pre-pass.
std::size_t PhaseSpaceGLEngine::Internals::FixedBytes() const
{
  std::size_t records = 0, commands = 0;
  if (this->PrePassAvailable)
  {
    this->SetUpBatchBytes(records, commands);
  }
  return this->PositionBytes + this->ExtraPositionBytes[0] + this->ExtraPositionBytes[1] +
    this->ExtraPositionBytes[2] + this->ConnectivityBytes + this->DensityBytes +
    this->TransferBytes + records + commands;
}

/// Bytes per pixel of the frame's buffers and targets (Held() counts the same).
std::size_t PhaseSpaceGLEngine::Internals::PixelBytes(
  const GPURenderSettings& settings, bool offscreen) const
{
  if (settings.Mode != RenderMode::EmissionAbsorption)
  {
    return 4;
  }
  return 8 + 8 + 8 * static_cast<std::size_t>(std::max(settings.K, 0)) +
    4 * GridFloatsPerPixel(settings.GridSlices) +
    (this->Interlock == 0 ? 4 : 0) + (offscreen ? 20 : 0);
}

/// Bytes per pixel of the largest per-pixel storage buffer (k-buffer or grid; EA only).
std::size_t PhaseSpaceGLEngine::Internals::LargestPixelBuffer(const GPURenderSettings& settings) const
{
  if (settings.Mode != RenderMode::EmissionAbsorption)
  {
    return 0;
  }
  return std::max(8 * static_cast<std::size_t>(std::max(settings.K, 0)),
    4 * GridFloatsPerPixel(settings.GridSlices));
}

/// The whole image if it fits the budget and the storage-buffer limit; else the fewest tiles of equal size (the last row
/// and column smaller) whose buffers fit, nearest to square among those (fewer tets
/// straddle tile edges). Tiles are at least one pixel row wide (W x 1), so that rows are
/// never split across tiles when a row is all that fits.
bool PhaseSpaceGLEngine::Internals::PlanTiles(const GPURenderSettings& settings,
  bool offscreen, std::vector<Tile>& tiles, std::string& error)
{
  const int width = settings.Width, height = settings.Height;
  const std::size_t fixed = this->FixedBytes();
  const std::size_t perPixel = this->PixelBytes(settings, offscreen);
  const std::size_t budget = settings.MemoryBudgetBytes;
  tiles.clear();
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  // Each per-pixel storage buffer must also fit GL_MAX_SHADER_STORAGE_BLOCK_SIZE (128 MiB on
  // llvmpipe, 2 GiB or more on discrete GPUs): its largest per-pixel share caps a tile.
  const std::size_t largestBuffer = this->LargestPixelBuffer(settings);
  const std::size_t blockLimit = this->BlockLimit();
  const std::size_t blockPixels =
    blockLimit > 0 && largestBuffer > 0 ? blockLimit / largestBuffer : pixels;
  if (fixed + pixels * perPixel <= budget && pixels <= blockPixels)
  {
    tiles.push_back({ 0, 0, width, height, width, height });
    return true;
  }
  if (blockPixels < static_cast<std::size_t>(width))
  {
    std::ostringstream s;
    s << "PhaseSpaceGLEngine: one pixel row of " << width << " pixels needs a "
      << MiB(width * largestBuffer) << " storage buffer (" << largestBuffer
      << " B per pixel at K = " << settings.K << ", GridSlices = " << settings.GridSlices
      << "), over GL_MAX_SHADER_STORAGE_BLOCK_SIZE (" << MiB(blockLimit)
      << "); lower K, GridSlices or the width";
    error = s.str();
    return false;
  }
  const std::size_t room =
    std::min(budget > fixed ? (budget - fixed) / perPixel : 0, blockPixels);
  if (room < static_cast<std::size_t>(width))
  {
    std::ostringstream s;
    s << "PhaseSpaceGLEngine: GPURenderSettings::MemoryBudgetBytes (" << MiB(budget)
      << ") is too small: the geometry and transfer function take " << MiB(fixed)
      << " and one pixel row of " << width << " pixels needs " << MiB(width * perPixel)
      << " (" << perPixel << " B per pixel at K = " << settings.K << ", GridSlices = "
      << settings.GridSlices << "); raise the budget or lower K, GridSlices or the width";
    error = s.str();
    return false;
  }
  int bestColumns = 1, bestRows = height;
  std::size_t bestCount = static_cast<std::size_t>(-1);
  double bestAspect = 0.0;
  for (int columns = 1; columns <= width; ++columns)
  {
    const int tileWidth = (width + columns - 1) / columns;
    const int tileHeight = static_cast<int>(std::min<std::size_t>(room / tileWidth, height));
    if (tileHeight < 1 || (columns > 1 && tileHeight >= height))
    {
      continue; // too narrow, or a single row of tiles needs no more columns
    }
    const int rows = (height + tileHeight - 1) / tileHeight;
    const std::size_t count = static_cast<std::size_t>(columns) * rows;
    const double aspect = static_cast<double>(std::min(tileWidth, tileHeight)) /
      std::max(tileWidth, tileHeight);
    if (count < bestCount || (count == bestCount && aspect > bestAspect))
    {
      bestCount = count;
      bestColumns = columns;
      bestRows = rows;
      bestAspect = aspect;
    }
  }
  const int tileWidth = (width + bestColumns - 1) / bestColumns;
  const int tileHeight = (height + bestRows - 1) / bestRows;
  for (int y = 0; y < height; y += tileHeight)
  {
    for (int x = 0; x < width; x += tileWidth)
    {
      tiles.push_back({ x, y, std::min(tileWidth, width - x), std::min(tileHeight, height - y),
        tileWidth, tileHeight });
    }
  }
  return true;
}

/// Frees the targets of the other mode / the offscreen image when keeping them would take
/// the frame over the budget (the engine otherwise keeps them for the next frame).
void PhaseSpaceGLEngine::Internals::ReleaseUnneeded(
  const GPURenderSettings& settings, bool offscreen, const Tile& tile)
{
  const bool ea = settings.Mode == RenderMode::EmissionAbsorption;
  const std::size_t needed = this->FixedBytes() +
    static_cast<std::size_t>(tile.BufferWidth) * tile.BufferHeight *
      this->PixelBytes(settings, offscreen);
  const std::size_t column = this->ColumnTarget.Bytes;
  const std::size_t image = this->ImageTarget.Bytes;
  const std::size_t unused = (ea ? column + (offscreen ? 0 : image) : this->EABytes + image);
  if (needed + unused <= settings.MemoryBudgetBytes)
  {
    return;
  }
  if (ea)
  {
    this->ColumnTarget.Release();
    if (!offscreen)
    {
      this->ImageTarget.Release();
    }
  }
  else
  {
    this->ReleaseEA();
    this->ImageTarget.Release();
  }
}

bool PhaseSpaceGLEngine::PollFrameTime()
{
  Internals& d = *this->Impl;
  if (!d.TimerPending)
  {
    return false;
  }
  GLint available = 0;
  glGetQueryObjectiv(d.Timers[1], GL_QUERY_RESULT_AVAILABLE, &available);
  if (!available)
  {
    return false;
  }
  GLuint64 t0 = 0, t1 = 0;
  glGetQueryObjectui64v(d.Timers[0], GL_QUERY_RESULT, &t0);
  glGetQueryObjectui64v(d.Timers[1], GL_QUERY_RESULT, &t1);
  d.Stats.MilliSeconds = static_cast<double>(t1 - t0) * 1e-6;
  d.Stats.MilliSecondsFrameNumber = d.TimerFrameNumber;
  d.TimerPending = false;
  return true;
}

bool PhaseSpaceGLEngine::Render(const GPURenderSettings& settings, std::string& error)
{
  Internals& d = *this->Impl;
  if (!d.Validate(settings, error))
  {
    return false;
  }
  if (!d.HasTransfer)
  {
    error = "PhaseSpaceGLEngine: no transfer function set";
    return false;
  }
  DrainErrors();
  this->PollFrameTime();
  ++d.Stats.FrameNumber;
  bool ok = true;
  {
    SavedGLState saved;
    const GLuint output = static_cast<GLuint>(saved.DrawFBO);
    ok = settings.ImageReduction > 1 ? d.RenderReduced(settings, output, error)
                                     : d.RenderTiles(settings, output, error);
    d.TimerPending = ok;
    d.TimerFrameNumber = d.Stats.FrameNumber;
  }
  const GLenum code = glGetError();
  d.Stats.BytesAllocated = d.Held();
  if (ok && code != GL_NO_ERROR)
  {
    error = std::string("PhaseSpaceGLEngine: GL error during the frame: ") + GLErrorName(code);
    return false;
  }
  return ok;
}

/// Render()'s frame at full resolution: tile by tile into `output` at the settings'
/// viewport.
bool PhaseSpaceGLEngine::Internals::RenderTiles(
  const GPURenderSettings& settings, GLuint output, std::string& error)
{
  std::vector<Tile> tiles;
  if (!this->PlanTiles(settings, false, tiles, error))
  {
    return false;
  }
  this->Stats.Tiles = static_cast<int>(tiles.size());
  this->Stats.TetsDrawnPerLevel.assign(this->Lagrangian ? this->Lod.MaxLevel + 1 : 1, 0);
  const std::vector<LodDrawItem> lodItems = this->SelectLodItems(settings);
  this->ReleaseUnneeded(settings, false, tiles[0]);
  for (std::size_t i = 0; i < tiles.size(); ++i)
  {
    const Tile& tile = tiles[i];
    if (!this->RenderFrame(settings, lodItems, tile, output, settings.ViewportX + tile.X,
          settings.ViewportY + tile.Y, false, i == 0, error))
    {
      return false;
    }
    if (settings.CollectStatistics)
    {
      this->CollectStats(settings, tile, i > 0);
    }
  }
  return true;
}

/// Render()'s frame at 1/r resolution (r = ImageReduction): the image of ceil(W/r) x
/// ceil(H/r) pixels of r x r output pixels each, centred on the viewport (its camera's view
/// is widened by the overhang, so every reduced pixel's ray is the output image's ray
/// through that pixel's centre), rendered into ReducedTarget and magnified bilinearly over
/// the output. The LOD pixel error stays in output pixels; opaque depths are read at each
/// reduced pixel's centre.
bool PhaseSpaceGLEngine::Internals::RenderReduced(
  const GPURenderSettings& settings, GLuint output, std::string& error)
{
  const int r = settings.ImageReduction;
  GPURenderSettings reduced = settings;
  reduced.ImageReduction = 1;
  reduced.Width = (settings.Width + r - 1) / r;
  reduced.Height = (settings.Height + r - 1) / r;
  reduced.ViewportX = reduced.ViewportY = 0;
  reduced.LodPixelError = settings.LodPixelError / r;
  const double grow = static_cast<double>(reduced.Height) * r / settings.Height;
  const Camera full = this->Cam;
  Camera widened = full;
  if (full.Parallel)
  {
    widened.ParallelScale *= grow;
  }
  else
  {
    const double halfAngle = 0.5 * glm::radians(full.ViewAngleDegrees);
    widened.ViewAngleDegrees = 2.0 * glm::degrees(std::atan(std::tan(halfAngle) * grow));
  }
  const glm::vec2 overhang(0.5f * static_cast<float>(reduced.Width * r - settings.Width),
    0.5f * static_cast<float>(reduced.Height * r - settings.Height));
  if (!this->ReducedTarget.Ensure(
        reduced.Width, reduced.Height, { GL_RGBA16F }, true, "reduced-resolution", error))
  {
    return false;
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->ReducedTarget.FBO);
  const GLfloat zero[4] = { 0, 0, 0, 0 };
  glClearBufferfv(GL_COLOR, 0, zero);
  this->Cam = widened;
  this->OpaqueScale = static_cast<float>(r);
  this->OpaqueOffset = overhang;
  this->OpaqueSize = glm::ivec2(settings.Width, settings.Height);
  const bool ok = this->RenderTiles(reduced, this->ReducedTarget.FBO, error);
  this->Cam = full;
  this->OpaqueScale = 1.0f;
  this->OpaqueOffset = glm::vec2(0.0f);
  this->OpaqueSize = glm::ivec2(0);
  if (!ok)
  {
    return false;
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, output);
  glViewport(settings.ViewportX, settings.ViewportY, settings.Width, settings.Height);
  glUseProgram(this->MagnifyProgram);
  glUniform1i(Location(this->MagnifyProgram, "uReduced"), 0);
  glUniform2i(Location(this->MagnifyProgram, "uViewportOrigin"), settings.ViewportX, settings.ViewportY);
  glUniform2f(Location(this->MagnifyProgram, "uOffset"), overhang.x, overhang.y);
  glUniform1f(Location(this->MagnifyProgram, "uReduction"), static_cast<float>(r));
  glUniform2i(Location(this->MagnifyProgram, "uReducedSize"), reduced.Width, reduced.Height);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, this->ReducedTarget.Textures[0]);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glQueryCounter(this->Timers[1], GL_TIMESTAMP);
  return true;
}

bool PhaseSpaceGLEngine::RenderToImage(
  const GPURenderSettings& settings, Image& image, std::string& error)
{
  Internals& d = *this->Impl;
  if (!d.Validate(settings, error))
  {
    return false;
  }
  DrainErrors();
  const int width = settings.Width, height = settings.Height;
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  std::vector<Tile> tiles;
  if (!d.PlanTiles(settings, true, tiles, error))
  {
    return false;
  }
  d.Stats.Tiles = static_cast<int>(tiles.size());
  d.Stats.TetsDrawnPerLevel.assign(d.Lagrangian ? d.Lod.MaxLevel + 1 : 1, 0);
  const std::vector<LodDrawItem> lodItems = d.SelectLodItems(settings);
  bool ok = true;
  {
    SavedGLState saved;
    const bool ea = settings.Mode == RenderMode::EmissionAbsorption;
    d.ReleaseUnneeded(settings, true, tiles[0]);
    image.Width = width;
    image.Height = height;
    image.RGBA.assign(pixels, glm::vec4(0.0f));
    image.ColumnDensity.assign(pixels, 0.0f);
    for (std::size_t i = 0; i < tiles.size() && ok; ++i)
    {
      const Tile& tile = tiles[i];
      ok = !ea ||
        d.ImageTarget.Ensure(tile.BufferWidth, tile.BufferHeight, { GL_RGBA32F, GL_R32F }, false,
          "offscreen image", error);
      if (ok && ea)
      {
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, d.ImageTarget.FBO);
        const GLfloat zero[4] = { 0, 0, 0, 0 };
        glClearBufferfv(GL_COLOR, 0, zero);
        glClearBufferfv(GL_COLOR, 1, zero);
      }
      ok = ok && d.RenderFrame(settings, lodItems, tile, d.ImageTarget.FBO, 0, 0, true, i == 0, error);
      if (ok)
      {
        d.ReadTile(ea, tile, image);
        d.CollectStats(settings, tile, i > 0);
        d.AddPassTimes(i == 0);
      }
    }
    if (ok)
    {
      GLuint64 t0 = 0, t1 = 0;
      glGetQueryObjectui64v(d.Timers[0], GL_QUERY_RESULT, &t0);
      glGetQueryObjectui64v(d.Timers[1], GL_QUERY_RESULT, &t1);
      d.Stats.MilliSeconds = static_cast<double>(t1 - t0) * 1e-6;
      d.TimerPending = false;
    }
  }
  const GLenum code = glGetError();
  d.Stats.BytesAllocated = d.Held();
  if (ok && code != GL_NO_ERROR)
  {
    error = std::string("PhaseSpaceGLEngine: GL error during the frame: ") + GLErrorName(code);
    return false;
  }
  return ok;
}

const GPUFrameStats& PhaseSpaceGLEngine::GetLastFrameStats() const
{
  return this->Impl->Stats;
}

void PhaseSpaceGLEngine::GetMeshBounds(double lo[3], double hi[3]) const
{
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = this->Impl->MeshLo[a];
    hi[a] = this->Impl->MeshHi[a];
  }
}

void PhaseSpaceGLEngine::ReleaseGraphicsResources()
{
  Internals& d = *this->Impl;
  d.ReleaseFrameResources();
  for (auto& row : d.TetPrograms)
  {
    for (GLuint& program : row)
    {
      if (program)
      {
        glDeleteProgram(program);
      }
      program = 0;
    }
  }
  for (GLuint& program : d.ResolveProgram)
  {
    if (program)
    {
      glDeleteProgram(program);
    }
    program = 0;
  }
  for (GLuint* program : { &d.MagnifyProgram, &d.SlabEndsProgram, &d.SetUpPrograms[0],
         &d.SetUpPrograms[1], &d.QuadPrograms[0], &d.QuadPrograms[1], &d.QuadPrograms[2] })
  {
    if (*program)
    {
      glDeleteProgram(*program);
    }
    *program = 0;
  }
  d.ReleaseExtraPositions();
  GLuint buffers[4] = { d.Positions, d.Connectivity, d.Density, d.TransferBuffer };
  for (GLuint b : buffers)
  {
    if (b)
    {
      glDeleteBuffers(1, &b);
    }
  }
  d.Positions = d.Connectivity = d.Density = d.TransferBuffer = 0;
  d.PositionBytes = d.ConnectivityBytes = d.DensityBytes = d.TransferBytes = 0;
  d.NumberOfTets = 0;
  if (d.EmptyVAO)
  {
    glDeleteVertexArrays(1, &d.EmptyVAO);
    d.EmptyVAO = 0;
  }
  if (d.Timers[0])
  {
    glDeleteQueries(2, d.Timers);
    glDeleteQueries(4, d.PassTimers);
    glDeleteBuffers(1, &d.LodDrawBuffer);
    d.LodDrawBuffer = 0;
    d.LodDrawBytes = 0;
    d.Timers[0] = d.Timers[1] = 0;
    d.PassTimers[0] = d.PassTimers[1] = d.PassTimers[2] = d.PassTimers[3] = 0;
  }
  d.TimerPending = false;
  d.Initialized = false;
  d.Stats = GPUFrameStats();
}

} // namespace darksheet
