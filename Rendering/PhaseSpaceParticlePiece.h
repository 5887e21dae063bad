// What a consumer of the phase-space mesh sees in its input on one rank: a Lagrangian
// particle piece (the reader or the Zel'dovich source with BuildMesh off), a tet mesh, or
// nothing it can draw. Read by the Phase Space Volume representation and by the mass maps
// (vtkPhaseSpaceColumnDensity, vtkPhaseSpaceReferenceRenderer).
//
// Why: without cells the consumers make the tets themselves, as Lagrangian boxes with
// implicit tets (Core/Mesh/LagrangianBoxes.h), instead of holding explicit tets, about 190
// bytes per particle less. A particle piece is a vtkUnstructuredGrid with
// no cells whose points are its slab's particles in block order followed by its ghost
// plane (Core/Mesh/LagrangianBlock.h), float xyz, with the mesh's field data
// (LagrangianDimensions, LagrangianBlock, BoxSize, ParticleMass, MeanDensity).
#ifndef PhaseSpaceParticlePiece_h
#define PhaseSpaceParticlePiece_h

#include "DarkSheetRenderingModule.h" // for export macro

#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianGrid.h"

#include <array>
#include <string>

class vtkDataObject;

struct PhaseSpaceParticlePiece
{
  enum class Kinds
  {
    Empty = 0,     ///< no points and no cells (a rank that holds nothing; see ReadParticlePiece)
    Particles = 1, ///< a Lagrangian particle piece (possibly of an empty block)
    Cells = 2,     ///< a mesh with cells: the explicit tet path
    Other = 3      ///< points without cells or Lagrangian field data: nothing to draw
  };
  Kinds Kind = Kinds::Empty;
  darksheet::LagrangianGrid Grid;
  darksheet::LagrangianBlock Block;
  std::array<double, 3> BoxSize{ 0.0, 0.0, 0.0 };
  double ParticleMass = 0.0;
  double MeanDensity = 0.0;
  /// BlockParticleCount(Grid, Block) xyz triples, the input's own array (not copied).
  const float* Positions = nullptr;
};

/// How ReadParticlePiece takes a tet piece of vtkPhaseSpaceMeshBuilder (cells, with
/// LagrangianBlock and PeriodicCopySource): as Cells, or, when the caller knows that the
/// mesh is the source's own output (no filter changed its points or cells), as the particle
/// piece it starts with: its first BlockParticleCount points are that piece's points, in
/// the same order (vtkPhaseSpaceMeshBuilder.h). A tet piece whose point or cell counts do
/// not fit its LagrangianBlock stays Cells.
enum class TetPieces
{
  AreCells,
  AsParticles
};

/// What `input` is. Throws darksheet::Error naming `consumer` (the filter or representation
/// that reads it) and the problem when it has no cells and Lagrangian field data
/// (LagrangianBlock) that its points or arrays do not fit.
DARKSHEETRENDERING_EXPORT PhaseSpaceParticlePiece ReadParticlePiece(vtkDataObject* input,
  const std::string& consumer = "Phase Space Volume", TetPieces tetPieces = TetPieces::AreCells);

#endif
