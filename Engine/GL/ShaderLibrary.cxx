// DarkSheet GL engine: see ShaderLibrary.h.
#include "ShaderLibrary.h"

#include "EngineLayout.h"
#include "EngineShaders.h"
#include "GLDebug.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <stdexcept>
#include <vector>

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
    { "tetsetup.glsl", shaders::tetsetup_glsl, 4 },
    { "columnfixed.glsl", shaders::columnfixed_glsl, 5 } };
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

const char* StageName(GLenum stage)
{
  switch (stage)
  {
    case GL_VERTEX_SHADER:
      return " (vertex)";
    case GL_GEOMETRY_SHADER:
      return " (geometry)";
    case GL_COMPUTE_SHADER:
      return " (compute)";
    default:
      return " (fragment)";
  }
}

GLuint CompileShader(
  GLenum stage, const std::string& source, const std::string& name, std::string& error)
{
  GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok)
  {
    error = "PhaseSpaceGLEngine: compiling " + name +
      " failed (file numbers in #line: 1 "
      "common.glsl, 2 the stage's file, 3 slicemap.glsl, 4 tetsetup.glsl, 5 columnfixed.glsl):\n" +
      ShaderInfoLog(shader);
    glDeleteShader(shader);
    return 0;
  }
  return shader;
}

using Stages = std::vector<std::pair<GLenum, const char*>>;

/// Links the stages (each behind `preamble`); 0 with `error` set on failure.
GLuint Link(
  const Stages& stages, const std::string& preamble, const std::string& name, std::string& error)
{
  GLuint program = glCreateProgram();
  std::vector<GLuint> compiled;
  bool ok = true;
  for (const auto& [stage, text] : stages)
  {
    const std::string source = ExpandIncludes(preamble + text);
    const GLuint shader = CompileShader(stage, source, name + StageName(stage), error);
    ok = shader != 0;
    if (!ok)
    {
      break;
    }
    glAttachShader(program, shader);
    compiled.push_back(shader);
  }
  if (ok)
  {
    glLinkProgram(program);
    GLint linked = GL_FALSE;
    glGetProgramiv(program, GL_LINK_STATUS, &linked);
    if (!linked)
    {
      error = "PhaseSpaceGLEngine: linking " + name + " failed:\n" + ProgramInfoLog(program);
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

/// One program's recipe: its stages, what its fragment or compute stage is fed
/// (DS_PASS), whether the resolve writes the column, and its name in messages.
struct Recipe
{
  Stages StageFiles;
  int Pass = 0;
  bool WriteColumn = false;
  std::string Label;
  bool PerMesh = false; ///< built for both mesh kinds (DS_LAGRANGIAN 0 and 1)
};

Recipe RecipeFor(ProgramKind kind)
{
  using namespace shaders;
  const auto tet = [](const char* fragment, layout::TetPass pass, const char* label)
  {
    return Recipe{ { { GL_VERTEX_SHADER, tet_vert }, { GL_GEOMETRY_SHADER, tet_geom },
                     { GL_FRAGMENT_SHADER, fragment } },
      static_cast<int>(pass), false, std::string(label) + " pass", true };
  };
  const auto quad = [](const char* fragment, layout::TetPass pass, const char* label)
  {
    return Recipe{ { { GL_VERTEX_SHADER, tetquad_vert }, { GL_FRAGMENT_SHADER, fragment } },
      static_cast<int>(pass), false, std::string(label) + " pass, set-up records", false };
  };
  const auto screen = [](const char* fragment, bool column, const char* label)
  {
    return Recipe{ { { GL_VERTEX_SHADER, fullscreen_vert }, { GL_FRAGMENT_SHADER, fragment } }, 0,
      column, label, false };
  };
  switch (kind)
  {
    case ProgramKind::TetDepthRange:
      return tet(depthrange_frag, layout::TetPass::DepthRange, "depth-range");
    case ProgramKind::TetKBuffer:
      return tet(kbuffer_frag, layout::TetPass::KBuffer, "k-buffer");
    case ProgramKind::TetKBufferReject:
      return tet(kbuffer_frag, layout::TetPass::KBufferReject, "k-buffer (rejected)");
    case ProgramKind::TetColumnRay:
      return tet(column_frag, layout::TetPass::ColumnRay, "column (ray)");
    case ProgramKind::ColumnMass:
      return Recipe{ { { GL_COMPUTE_SHADER, columnmass_comp } },
        static_cast<int>(layout::TetPass::ColumnParallel), false, "column (parallel) pass", true };
    case ProgramKind::ColumnFixed:
      return screen(columnfixed_frag, false, "column fixed-point pass");
    case ProgramKind::QuadDepthRange:
      return quad(depthrange_frag, layout::TetPass::DepthRange, "depth-range");
    case ProgramKind::QuadKBuffer:
      return quad(kbuffer_frag, layout::TetPass::KBuffer, "k-buffer");
    case ProgramKind::QuadKBufferReject:
      return quad(kbuffer_frag, layout::TetPass::KBufferReject, "k-buffer (rejected)");
    case ProgramKind::QuadColumnRay:
      return quad(column_frag, layout::TetPass::ColumnRay, "column (ray)");
    case ProgramKind::SetUp:
      return Recipe{ { { GL_COMPUTE_SHADER, tetsetup_comp } },
        static_cast<int>(layout::TetPass::KBuffer), false, "set-up pre-pass", true };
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
  }
  throw std::logic_error("PhaseSpaceGLEngine: unknown program kind");
}

bool IsPrePassProgram(ProgramKind kind)
{
  return kind == ProgramKind::SetUp || kind == ProgramKind::QuadDepthRange ||
    kind == ProgramKind::QuadKBuffer || kind == ProgramKind::QuadKBufferReject ||
    kind == ProgramKind::QuadColumnRay;
}

/// Programs only the floor calibration uses: compiled when it first runs, not by Build.
bool IsOnDemandProgram(ProgramKind kind)
{
  return kind == ProgramKind::QuadFloorRaster || kind == ProgramKind::QuadFloorAdd ||
    kind == ProgramKind::QuadFloorInsert;
}

/// `name` occurs in `text` as a whole identifier.
bool Mentions(const std::string& text, const std::string& name)
{
  const auto identifier = [](char c)
  { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (std::size_t at = text.find(name); at != std::string::npos; at = text.find(name, at + 1))
  {
    const bool startsWord = at == 0 || !identifier(text[at - 1]);
    const std::size_t end = at + name.size();
    if (startsWord && (end == text.size() || !identifier(text[end])))
    {
      return true;
    }
  }
  return false;
}

/// Every shader file's text: a uniform name none of them mentions is misspelled. (Each
/// program's own sources would be too strict: the passes set the camera's uniforms on
/// every program, and a program that does not declare some of them ignores them.)
const std::string& AllShaderText()
{
  static const std::string text = []
  {
    using namespace shaders;
    std::string all;
    for (const char* file :
      { common_glsl, tet_vert, tet_geom, depthrange_frag, kbuffer_frag, column_frag,
        fullscreen_vert, resolve_frag, magnify_frag, slabends_frag, slicemap_glsl, tetsetup_glsl,
        tetsetup_comp, tetquad_vert, columnmass_comp, columnfixed_glsl, columnfixed_frag,
        floor_raster_frag, floor_add_frag, floor_insert_frag })
    {
      all += file;
      all += '\n';
    }
    return all;
  }();
  return text;
}

} // namespace

ShaderProgram::ShaderProgram(GLuint name, std::string label)
  : Object(name)
  , Text(std::move(label))
{
}

ShaderProgram::~ShaderProgram() = default;

GLint ShaderProgram::Uniform(const char* name) const
{
  const auto found = this->Locations.find(name);
  if (found != this->Locations.end())
  {
    return found->second;
  }
  const GLint location = glGetUniformLocation(this->Object, name);
  if (location < 0 && !Mentions(AllShaderText(), name))
  {
    throw std::logic_error(std::string("PhaseSpaceGLEngine: the ") + this->Text +
      " program: no shader declares the uniform " + name);
  }
  this->Locations.emplace(name, location);
  return location;
}

bool ShaderLibrary::Add(ProgramKind kind, MeshKind mesh, std::string& error)
{
  const Recipe recipe = RecipeFor(kind);
  std::string preamble = this->Caps.Major > 4 || (this->Caps.Major == 4 && this->Caps.Minor >= 5)
    ? "#version 450 core\n"
    : "#version 430 core\n";
  if (this->Lock == KBufferLock::InterlockARB)
  {
    preamble += "#extension GL_ARB_fragment_shader_interlock : require\n";
  }
  else if (this->Lock == KBufferLock::InterlockNV)
  {
    preamble += "#extension GL_NV_fragment_shader_interlock : require\n";
  }
  const bool floatAtomics = this->Caps.ShaderAtomicFloatNV;
  if (floatAtomics)
  {
    preamble += "#extension GL_NV_shader_atomic_float : require\n";
  }
  preamble += "#define DS_FLOAT_ATOMICS " + std::string(floatAtomics ? "1" : "0") + "\n";
  preamble += "#define DS_INTERLOCK " + std::to_string(static_cast<int>(this->Lock)) + "\n" +
    "#define DS_POSITION_PARTS " + std::to_string(this->Caps.PositionBuffers) + "\n" +
    "#define DS_COVER_MARGIN " + CoverMarginLiteral(this->Caps.SubPixelBits) + "\n" +
    layout::ShaderDefines() + "#define DS_LAGRANGIAN " + std::to_string(static_cast<int>(mesh)) +
    "\n#define DS_PASS " + std::to_string(recipe.Pass) + "\n#define DS_WRITE_COLUMN " +
    (recipe.WriteColumn ? "1" : "0") + "\n";
  preamble += "#line 1 1\n";
  preamble += shaders::common_glsl;
  preamble += "\n#line 1 2\n";
  const std::string label = recipe.Label +
    (!recipe.PerMesh                   ? ""
        : mesh == MeshKind::Lagrangian ? ", Lagrangian mesh"
                                       : ", generic mesh");
  const GLuint program = Link(recipe.StageFiles, preamble, label, error);
  if (!program)
  {
    return false;
  }
  this->Programs[static_cast<int>(kind)][static_cast<int>(mesh)] =
    std::make_unique<ShaderProgram>(program, label);
  return true;
}

bool ShaderLibrary::Build(const GLCapabilities& caps, KBufferLock lock, std::string& error)
{
  this->Release();
  this->Caps = caps;
  this->Lock = lock;
  for (int k = 0; k < ProgramKindCount; ++k)
  {
    const ProgramKind kind = static_cast<ProgramKind>(k);
    if ((IsPrePassProgram(kind) && !caps.SetUpPrePass) || IsOnDemandProgram(kind))
    {
      continue;
    }
    const bool perMesh = RecipeFor(kind).PerMesh;
    for (MeshKind mesh : { MeshKind::Generic, MeshKind::Lagrangian })
    {
      if (mesh == MeshKind::Lagrangian && !perMesh)
      {
        continue;
      }
      if (!this->Add(kind, mesh, error))
      {
        this->Release();
        return false;
      }
    }
  }
  if (caps.SetUpPrePass && !this->RecordStrideMatches(error))
  {
    this->Release();
    return false;
  }
  return true;
}

/// The set-up records' stride as the compiler laid TetRecord out must be
/// layout::SetUpRecordBytes, which sizes the records' buffer.
bool ShaderLibrary::RecordStrideMatches(std::string& error) const
{
  const GLuint program = this->Get(ProgramKind::SetUp, MeshKind::Generic).Name();
  const GLuint index =
    glGetProgramResourceIndex(program, GL_BUFFER_VARIABLE, "records[0].plane[0]");
  if (index == GL_INVALID_INDEX)
  {
    return true; // a driver that names the variable otherwise: nothing to compare
  }
  const GLenum property = GL_TOP_LEVEL_ARRAY_STRIDE;
  GLint stride = 0;
  glGetProgramResourceiv(program, GL_BUFFER_VARIABLE, index, 1, &property, 1, nullptr, &stride);
  if (static_cast<std::size_t>(stride) != layout::SetUpRecordBytes)
  {
    error = "PhaseSpaceGLEngine: the set-up pre-pass's TetRecord is " + std::to_string(stride) +
      " bytes, EngineLayout.h says " + std::to_string(layout::SetUpRecordBytes);
    return false;
  }
  return true;
}

void ShaderLibrary::Release()
{
  for (auto& row : this->Programs)
  {
    for (auto& program : row)
    {
      if (program)
      {
        glDeleteProgram(program->Name());
      }
      program.reset();
    }
  }
}

void ShaderLibrary::Abandon()
{
  for (auto& row : this->Programs)
  {
    for (auto& program : row)
    {
      program.reset();
    }
  }
}

bool ShaderLibrary::Has(ProgramKind kind, MeshKind mesh) const
{
  return this->Programs[static_cast<int>(kind)][static_cast<int>(mesh)] != nullptr;
}

bool ShaderLibrary::Ensure(ProgramKind kind, MeshKind mesh, std::string& error)
{
  return this->Has(kind, mesh) || this->Add(kind, mesh, error);
}

const ShaderProgram& ShaderLibrary::Get(ProgramKind kind, MeshKind mesh) const
{
  const auto& program = this->Programs[static_cast<int>(kind)][static_cast<int>(mesh)];
  if (!program)
  {
    throw std::logic_error("PhaseSpaceGLEngine: program not built: " + RecipeFor(kind).Label);
  }
  return *program;
}

} // namespace darksheet
