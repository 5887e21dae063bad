// DarkSheet GL engine: see ShaderSources.h.
#include "ShaderSources.h"

#include "EngineLayout.h"
#include "EngineShaders.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace darksheet
{
namespace
{

/// layout::CoverMargin as a GLSL float literal, to the last bit (a power of two).
std::string CoverMarginLiteral(int subPixelBits)
{
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", layout::CoverMargin(subPixelBits));
  return text;
}

/// GLSL has no #include: a line `#pragma darksheet include NAME` is replaced by that
/// embedded file (source string 3 for slicemap.glsl, 4 for tetsetup.glsl, 5 for
/// columnfixed.glsl, 6 for depthbins.glsl, 7 for recordwalk.glsl in compiler messages), the
/// line count of the including file (string 2) resuming after it.
std::string ExpandIncludes(std::string source)
{
  const struct
  {
    const char* Name;
    const char* Text;
    int SourceString;
  } includes[] = { { "slicemap.glsl", shaders::slicemap_glsl, 3 },
    { "tetsetup.glsl", shaders::tetsetup_glsl, 4 },
    { "columnfixed.glsl", shaders::columnfixed_glsl, 5 },
    { "depthbins.glsl", shaders::depthbins_glsl, 6 },
    { "recordwalk.glsl", shaders::recordwalk_glsl, 7 } };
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

using Stages = std::vector<std::pair<ShaderStage, const char*>>;

/// One program's recipe: its stages, what its fragment or compute stage is fed
/// (DS_PASS), whether the resolve writes the column, and its name in messages.
struct Recipe
{
  Stages StageFiles;
  int Pass = 0;
  bool WriteColumn = false;
  std::string Label;
  bool PerMesh = false; ///< built for both mesh kinds (DS_LAGRANGIAN 0 and 1)
  /// kbuffer.frag: the only file that uses the interlock and float-atomic extensions, so
  /// only its programs' fragment stage enables them (a GL whose interlock or float atomics
  /// fail then fails those programs alone: ShaderLibrary's fallback).
  bool KBuffer = false;
};

Recipe KBufferRecipe(Recipe recipe)
{
  recipe.KBuffer = true;
  return recipe;
}

Recipe RecipeFor(ProgramKind kind)
{
  using namespace shaders;
  const auto tet = [](const char* fragment, layout::TetPass pass, const char* label)
  {
    return Recipe{ { { ShaderStage::Vertex, tet_vert }, { ShaderStage::Geometry, tet_geom },
                     { ShaderStage::Fragment, fragment } },
      static_cast<int>(pass), false, std::string(label) + " pass", true };
  };
  const auto quad = [](const char* fragment, layout::TetPass pass, const char* label)
  {
    return Recipe{ { { ShaderStage::Vertex, tetquad_vert }, { ShaderStage::Fragment, fragment } },
      static_cast<int>(pass), false, std::string(label) + " pass, set-up records", false };
  };
  const auto screen = [](const char* fragment, bool column, const char* label)
  {
    return Recipe{ { { ShaderStage::Vertex, fullscreen_vert },
                     { ShaderStage::Fragment, fragment } },
      0, column, label, false };
  };
  switch (kind)
  {
    case ProgramKind::TetDepthRange:
      return tet(depthrange_frag, layout::TetPass::DepthRange, "depth-range");
    case ProgramKind::TetKBuffer:
      return KBufferRecipe(tet(kbuffer_frag, layout::TetPass::KBuffer, "k-buffer"));
    case ProgramKind::TetKBufferReject:
      return KBufferRecipe(
        tet(kbuffer_frag, layout::TetPass::KBufferReject, "k-buffer (rejected)"));
    case ProgramKind::TetColumnRay:
      return tet(column_frag, layout::TetPass::ColumnRay, "column (ray)");
    case ProgramKind::ColumnMass:
      return Recipe{ { { ShaderStage::Compute, columnmass_comp } },
        static_cast<int>(layout::TetPass::ColumnParallel), false, "column (parallel) pass", true };
    case ProgramKind::ColumnFixed:
      return screen(columnfixed_frag, false, "column fixed-point pass");
    case ProgramKind::QuadDepthRange:
      return quad(depthrange_frag, layout::TetPass::DepthRange, "depth-range");
    case ProgramKind::QuadKBuffer:
      return KBufferRecipe(quad(kbuffer_frag, layout::TetPass::KBuffer, "k-buffer"));
    case ProgramKind::QuadKBufferReject:
      return KBufferRecipe(
        quad(kbuffer_frag, layout::TetPass::KBufferReject, "k-buffer (rejected)"));
    case ProgramKind::QuadColumnRay:
      return quad(column_frag, layout::TetPass::ColumnRay, "column (ray)");
    case ProgramKind::SetUp:
      return Recipe{ { { ShaderStage::Compute, tetsetup_comp } },
        static_cast<int>(layout::TetPass::KBuffer), false, "set-up pre-pass", true };
    case ProgramKind::DepthRangeWalk:
      return Recipe{ { { ShaderStage::Compute, depthrange_comp } },
        static_cast<int>(layout::TetPass::DepthRange), false, "depth-range pass (walked)", false };
    case ProgramKind::DrawSplit:
      return Recipe{ { { ShaderStage::Compute, drawsplit_comp } },
        static_cast<int>(layout::TetPass::KBuffer), false, "k-buffer draw split", false };
    case ProgramKind::SlabEnds:
      return screen(slabends_frag, false, "slab-ends pass");
    case ProgramKind::Resolve:
      return screen(resolve_frag, false, "resolve pass");
    case ProgramKind::ResolveWithColumn:
      return screen(resolve_frag, true, "resolve pass");
    case ProgramKind::Magnify:
      return screen(magnify_frag, false, "magnify pass");
    case ProgramKind::QuadFloorRaster:
      return quad(floor_raster_frag, layout::TetPass::KBuffer, "floor calibration (raster)");
    case ProgramKind::QuadFloorAdd:
      return quad(floor_add_frag, layout::TetPass::KBuffer, "floor calibration (additive)");
    case ProgramKind::QuadFloorInsert:
      return quad(floor_insert_frag, layout::TetPass::KBuffer, "floor calibration (insertion)");
    case ProgramKind::FloorWalk:
      return Recipe{ { { ShaderStage::Compute, floor_walk_comp } },
        static_cast<int>(layout::TetPass::KBuffer), false, "floor calibration (compute walk)",
        false };
  }
  throw std::logic_error("PhaseSpaceGLEngine: unknown program kind");
}

/// Version, extensions, the variant's and the program's #defines, EngineLayout's numbers
/// and common.glsl (source string 1); the stage's file follows as string 2.
std::string Preamble(const Recipe& recipe, MeshKind mesh, ShaderStage stage,
  const ShaderVariant& variant, int listSlots)
{
  std::string preamble = variant.Glsl450 ? "#version 450 core\n" : "#version 430 core\n";
  const bool extensions = recipe.KBuffer && stage == ShaderStage::Fragment;
  if (extensions && variant.Lock == KBufferLock::InterlockARB)
  {
    preamble += "#extension GL_ARB_fragment_shader_interlock : require\n";
  }
  else if (extensions && variant.Lock == KBufferLock::InterlockNV)
  {
    preamble += "#extension GL_NV_fragment_shader_interlock : require\n";
  }
  if (extensions && variant.FloatAtomics)
  {
    preamble += "#extension GL_NV_shader_atomic_float : require\n";
  }
  preamble += "#define DS_FLOAT_ATOMICS " + std::string(variant.FloatAtomics ? "1" : "0") + "\n";
  preamble += "#define DS_INTERLOCK " + std::to_string(static_cast<int>(variant.Lock)) + "\n" +
    "#define DS_POSITION_PARTS " + std::to_string(variant.PositionBuffers) + "\n" +
    "#define DS_COVER_MARGIN " + CoverMarginLiteral(variant.SubPixelBits) + "\n" +
    layout::ShaderDefines() + "#define DS_LAGRANGIAN " + std::to_string(static_cast<int>(mesh)) +
    "\n#define DS_PASS " + std::to_string(recipe.Pass) + "\n#define DS_WRITE_COLUMN " +
    (recipe.WriteColumn ? "1" : "0") + "\n#define DS_LIST_SLOTS " + std::to_string(listSlots) +
    "\n";
  preamble += "#line 1 1\n";
  preamble += shaders::common_glsl;
  preamble += "\n#line 1 2\n";
  return preamble;
}

} // namespace

ShaderVariant ShaderVariant::Of(const GLCapabilities& caps, KBufferLock lock)
{
  ShaderVariant variant;
  variant.Glsl450 = caps.Major > 4 || (caps.Major == 4 && caps.Minor >= 5);
  variant.Lock = lock;
  variant.FloatAtomics = caps.ShaderAtomicFloatNV;
  variant.PositionBuffers = caps.PositionBuffers;
  variant.SubPixelBits = caps.SubPixelBits;
  return variant;
}

bool HasRegisterListBuilds(ProgramKind kind)
{
  return kind == ProgramKind::TetKBuffer || kind == ProgramKind::QuadKBuffer;
}

ProgramSource ComposeProgram(
  ProgramKind kind, MeshKind mesh, const ShaderVariant& variant, int listSlots)
{
  if (listSlots != 0 && (!HasRegisterListBuilds(kind) || layout::RegisterListSlots(listSlots) == 0))
  {
    throw std::logic_error("PhaseSpaceGLEngine: no register-list build of K = " +
      std::to_string(listSlots) + " for the " + RecipeFor(kind).Label + " pass");
  }
  const Recipe recipe = RecipeFor(kind);
  ProgramSource program;
  program.Label = recipe.Label +
    (!recipe.PerMesh                   ? ""
        : mesh == MeshKind::Lagrangian ? ", Lagrangian mesh"
                                       : ", generic mesh") +
    (listSlots > 0 ? ", list of " + std::to_string(listSlots) + " in registers" : "");
  for (const auto& [stage, text] : recipe.StageFiles)
  {
    program.Stages.push_back(
      { stage, ExpandIncludes(Preamble(recipe, mesh, stage, variant, listSlots) + text) });
  }
  return program;
}

bool IsPerMeshProgram(ProgramKind kind)
{
  return RecipeFor(kind).PerMesh;
}

bool IsPrePassProgram(ProgramKind kind)
{
  return kind == ProgramKind::SetUp || kind == ProgramKind::DrawSplit ||
    kind == ProgramKind::DepthRangeWalk || kind == ProgramKind::QuadDepthRange ||
    kind == ProgramKind::QuadKBuffer || kind == ProgramKind::QuadKBufferReject ||
    kind == ProgramKind::QuadColumnRay;
}

bool IsOnDemandProgram(ProgramKind kind)
{
  return kind == ProgramKind::QuadFloorRaster || kind == ProgramKind::QuadFloorAdd ||
    kind == ProgramKind::QuadFloorInsert || kind == ProgramKind::FloorWalk ||
    kind == ProgramKind::DepthRangeWalk;
}

const std::string& AllShaderText()
{
  static const std::string text = []
  {
    using namespace shaders;
    std::string all;
    for (const char* file : { common_glsl, tet_vert, tet_geom, depthrange_frag, kbuffer_frag,
           column_frag, fullscreen_vert, resolve_frag, magnify_frag, slabends_frag, slicemap_glsl,
           tetsetup_glsl, tetsetup_comp, tetquad_vert, drawsplit_comp, columnmass_comp,
           columnfixed_glsl, columnfixed_frag, floor_raster_frag, floor_add_frag, floor_insert_frag,
           floor_walk_comp, recordwalk_glsl, depthbins_glsl, depthrange_comp })
    {
      all += file;
      all += '\n';
    }
    return all;
  }();
  return text;
}

} // namespace darksheet
