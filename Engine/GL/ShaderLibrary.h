// DarkSheet GL engine: the shader programs, named by what they do, compiled and linked
// from the sources ShaderSources.h composes for this GL's variant. Uniform locations are
// looked up once per name and program, and a name no shader file mentions is an error (GL
// silently ignores a misspelled uniform).
#pragma once

#include "GLCapabilityProbe.h"
#include "ShaderSources.h"

#include <epoxy/gl.h>

#include <map>
#include <memory>
#include <string>
#include <tuple>

namespace darksheet
{

class ShaderProgram
{
public:
  ShaderProgram(GLuint name, std::string label);
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  GLuint Name() const { return this->Object; }
  const std::string& Label() const { return this->Text; }
  void Use() const { glUseProgram(this->Object); }
  /// The uniform's location (-1 where the program does not use it). Throws
  /// std::logic_error when no shader file declares `name` (a misspelling).
  GLint Uniform(const char* name) const;

private:
  GLuint Object = 0;
  std::string Text;
  mutable std::map<std::string, GLint> Locations;
};

class ShaderLibrary
{
public:
  /// Compiles and links every program the capabilities allow (the set-up and quad
  /// programs only with GLCapabilities::SetUpPrePass). The context must be current.
  bool Build(const GLCapabilities& caps, KBufferLock lock, std::string& error);
  /// Deletes every program (the context must be current).
  void Release();
  /// Forgets the programs without GL calls (the context is gone).
  void Abandon();
  /// `listSlots`: the build with the k-buffer list in registers (ComposeProgram), 0 for
  /// every program's own build.
  bool Has(ProgramKind kind, MeshKind mesh = MeshKind::Generic, int listSlots = 0) const;
  /// Builds the program now unless it is built (the on-demand kinds, which Build skips,
  /// and the register-list builds, one per K a frame asks for).
  bool Ensure(ProgramKind kind, MeshKind mesh, std::string& error, int listSlots = 0);
  const ShaderProgram& Get(
    ProgramKind kind, MeshKind mesh = MeshKind::Generic, int listSlots = 0) const;

private:
  using ProgramSlot = std::unique_ptr<ShaderProgram>;
  bool Add(ProgramKind kind, MeshKind mesh, int listSlots, std::string& error);
  bool RecordStrideMatches(std::string& error) const;
  const ProgramSlot* Find(ProgramKind kind, MeshKind mesh, int listSlots) const;
  ProgramSlot Programs[ProgramKindCount][2];
  /// The register-list builds, by (kind, mesh, list slots).
  std::map<std::tuple<int, int, int>, ProgramSlot> ListPrograms;
  ShaderVariant Variant;
};

} // namespace darksheet
