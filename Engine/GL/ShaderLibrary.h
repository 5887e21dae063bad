// DarkSheet GL engine: the shader programs, named by what they do. Each program is
// compiled from the embedded files (shaders/) behind one preamble (version, extensions,
// the variant's #defines, EngineLayout's numbers, common.glsl); `#pragma darksheet include`
// splices slicemap.glsl and tetsetup.glsl in with #line mapping. Uniform locations are
// looked up once per name and program, and a name no shader file mentions is an error (GL
// silently ignores a misspelled uniform).
#pragma once

#include "GLCapabilityProbe.h"

#include <epoxy/gl.h>

#include <map>
#include <memory>
#include <string>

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
  SlabEnds,          ///< slabends.frag
  Resolve,           ///< resolve.frag onto the host's framebuffer
  ResolveWithColumn, ///< resolve.frag into the offscreen image and its column
  Magnify,           ///< magnify.frag
  // Built on demand (Ensure), for the floor calibration (Passes/FloorCalibration.h):
  QuadFloorRaster, ///< set-up records -> floor_raster.frag
  QuadFloorAdd,    ///< set-up records -> floor_add.frag
  QuadFloorInsert  ///< set-up records -> floor_insert.frag
};
constexpr int ProgramKindCount = static_cast<int>(ProgramKind::QuadFloorInsert) + 1;

/// Which tets a tet or set-up program builds (DS_LAGRANGIAN).
enum class MeshKind : int
{
  Generic = 0,
  Lagrangian = 1
};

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
  bool Has(ProgramKind kind, MeshKind mesh = MeshKind::Generic) const;
  /// Builds the program now unless it is built (the on-demand kinds, which Build skips).
  bool Ensure(ProgramKind kind, MeshKind mesh, std::string& error);
  const ShaderProgram& Get(ProgramKind kind, MeshKind mesh = MeshKind::Generic) const;

private:
  bool Add(ProgramKind kind, MeshKind mesh, std::string& error);
  bool RecordStrideMatches(std::string& error) const;
  std::unique_ptr<ShaderProgram> Programs[ProgramKindCount][2];
  GLCapabilities Caps;
  KBufferLock Lock = KBufferLock::SpinLock;
};

} // namespace darksheet
