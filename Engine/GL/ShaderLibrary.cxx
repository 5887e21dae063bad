// DarkSheet GL engine: see ShaderLibrary.h.
#include "ShaderLibrary.h"

#include "EngineLayout.h"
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

GLenum GLStage(ShaderStage stage)
{
  switch (stage)
  {
    case ShaderStage::Vertex:
      return GL_VERTEX_SHADER;
    case ShaderStage::Geometry:
      return GL_GEOMETRY_SHADER;
    case ShaderStage::Compute:
      return GL_COMPUTE_SHADER;
    default:
      return GL_FRAGMENT_SHADER;
  }
}

const char* StageName(ShaderStage stage)
{
  switch (stage)
  {
    case ShaderStage::Vertex:
      return " (vertex)";
    case ShaderStage::Geometry:
      return " (geometry)";
    case ShaderStage::Compute:
      return " (compute)";
    default:
      return " (fragment)";
  }
}

GLuint CompileShader(
  ShaderStage stage, const std::string& source, const std::string& name, std::string& error)
{
  GLuint shader = glCreateShader(GLStage(stage));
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

/// Links the program's stages; 0 with `error` set on failure.
GLuint Link(const ProgramSource& source, std::string& error)
{
  GLuint program = glCreateProgram();
  std::vector<GLuint> compiled;
  bool ok = true;
  for (const StageSource& stage : source.Stages)
  {
    const GLuint shader =
      CompileShader(stage.Stage, stage.Text, source.Label + StageName(stage.Stage), error);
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
      error =
        "PhaseSpaceGLEngine: linking " + source.Label + " failed:\n" + ProgramInfoLog(program);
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

bool ShaderLibrary::Add(ProgramKind kind, MeshKind mesh, int listSlots, std::string& error)
{
  const ProgramSource source = ComposeProgram(kind, mesh, this->Variant, listSlots);
  const GLuint program = Link(source, error);
  if (!program)
  {
    return false;
  }
  auto built = std::make_unique<ShaderProgram>(program, source.Label);
  if (listSlots == 0)
  {
    this->Programs[static_cast<int>(kind)][static_cast<int>(mesh)] = std::move(built);
  }
  else
  {
    this->ListPrograms[{ static_cast<int>(kind), static_cast<int>(mesh), listSlots }] =
      std::move(built);
  }
  return true;
}

bool ShaderLibrary::Build(const GLCapabilities& caps, KBufferLock lock, std::string& error)
{
  this->Release();
  this->Variant = ShaderVariant::Of(caps, lock);
  for (int k = 0; k < ProgramKindCount; ++k)
  {
    const ProgramKind kind = static_cast<ProgramKind>(k);
    if ((IsPrePassProgram(kind) && !caps.SetUpPrePass) || IsOnDemandProgram(kind))
    {
      continue;
    }
    const bool perMesh = IsPerMeshProgram(kind);
    for (MeshKind mesh : { MeshKind::Generic, MeshKind::Lagrangian })
    {
      if (mesh == MeshKind::Lagrangian && !perMesh)
      {
        continue;
      }
      if (!this->Add(kind, mesh, 0, error))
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
  const auto release = [](ProgramSlot& program)
  {
    if (program)
    {
      glDeleteProgram(program->Name());
    }
    program.reset();
  };
  for (auto& row : this->Programs)
  {
    for (auto& program : row)
    {
      release(program);
    }
  }
  for (auto& entry : this->ListPrograms)
  {
    release(entry.second);
  }
  this->ListPrograms.clear();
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
  this->ListPrograms.clear();
}

const ShaderLibrary::ProgramSlot* ShaderLibrary::Find(
  ProgramKind kind, MeshKind mesh, int listSlots) const
{
  if (listSlots == 0)
  {
    return &this->Programs[static_cast<int>(kind)][static_cast<int>(mesh)];
  }
  const auto found =
    this->ListPrograms.find({ static_cast<int>(kind), static_cast<int>(mesh), listSlots });
  return found == this->ListPrograms.end() ? nullptr : &found->second;
}

bool ShaderLibrary::Has(ProgramKind kind, MeshKind mesh, int listSlots) const
{
  const ProgramSlot* program = this->Find(kind, mesh, listSlots);
  return program && *program;
}

bool ShaderLibrary::Ensure(ProgramKind kind, MeshKind mesh, std::string& error, int listSlots)
{
  return this->Has(kind, mesh, listSlots) || this->Add(kind, mesh, listSlots, error);
}

const ShaderProgram& ShaderLibrary::Get(ProgramKind kind, MeshKind mesh, int listSlots) const
{
  const ProgramSlot* program = this->Find(kind, mesh, listSlots);
  if (!program || !*program)
  {
    throw std::logic_error("PhaseSpaceGLEngine: program not built: " +
      ComposeProgram(kind, mesh, this->Variant, listSlots).Label);
  }
  return **program;
}

} // namespace darksheet
