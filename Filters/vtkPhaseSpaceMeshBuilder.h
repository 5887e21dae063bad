/**
 * @class   vtkPhaseSpaceMeshBuilder
 * @brief   Turns a DarkSheet core particle set into the phase-space mesh and particle outputs.
 *
 * Shared by vtkNBodySnapshotReader and vtkZeldovichSource so that everything downstream
 * sees one layout. The mesh is a vtkUnstructuredGrid of tetrahedra, 6 per Lagrangian cube
 * (see Core/Mesh/PhaseSpaceMesh.h for the split, orientation and periodic handling), with
 *
 * - cell data `Density` (float, m_tet / |V| in code mass per code length cubed, e.g.
 *   1e10 Msun/h / (kpc/h)^3) and `StreamParity` (signed char, the sign of V: -1 where the
 *   tet is inverted by shell crossing);
 * - point data `Velocity` (float[3], peculiar km/s) and `ParticleID` (uint64);
 * - field data describing how to rebuild the mesh from the points alone:
 *   `LagrangianDimensions` (int[3]), `NumberOfLagrangianPoints` (the first points, in
 *   Lagrangian order (i * ny + j) * nz + k), `PeriodicCopySource` (uint32 per extra point:
 *   the Lagrangian point it copies), `BoxSize` (double[3]), `ParticleMass` (double, code
 *   units), `TetrahedronMass`, `MeanDensity`, `ScaleFactor`, `Redshift`, `OmegaMatter`,
 *   `OmegaLambda`, `HubbleParam`, string arrays `LengthUnit`, `MassUnit`, `VelocityUnit`,
 *   `DensityUnit`, `PointOrder`, `TetrahedronSplit`, `Source`.
 *
 * A piece of a distributed mesh (Core/Mesh/LagrangianBlock.h: an x slab of the Lagrangian
 * grid) holds the tets of its own cells only. Its points are its owned particles, then
 * the particles of its ghost plane (the next slab's first plane, which closes its last
 * cells), then the periodic copies; point data `vtkGhostType` flags DUPLICATEPOINT on the
 * ghost plane and its copies, which another piece owns. The field data keep the global
 * values (`NumberOfLagrangianPoints` is the whole grid's count) and add `LagrangianBlock`
 * (int[6]: i0 i1 j0 j1 k0 k1, half-open, the cells the piece owns), written for the whole
 * grid too. The mesh of the whole grid has no ghost array and is the serial mesh.
 *
 * Connectivity uses 32-bit storage when the point count fits.
 *
 * The *Lagrangian particle piece* (MeshKind ParticlePiece, what the reader and the
 * Zel'dovich source give with BuildMesh off) is the cheap form of the same piece, for
 * consumers that make the tets themselves (the Phase Space Volume representation's
 * Lagrangian boxes): a vtkUnstructuredGrid with no cells whose points are exactly the first
 * darksheet::BlockParticleCount points of the tet piece (the owned particles in block
 * order, then the ghost plane; no periodic copies), point data `Velocity`, `ParticleID`
 * and, as in the tet piece, `vtkGhostType` (DUPLICATEPOINT on the ghost plane), and the
 * tet piece's field data without `PeriodicCopySource`, `PointOrder` being
 * ParticlePiecePointOrder. About 33 bytes per particle instead of about 190. The particles
 * output of the same call then holds no second copy: its point arrays are the piece's
 * (whole grid) or views of its first points (a slab), and only its vertices are its own.
 *
 * BuildMesh Automatic (the reader and the source): output 0 is the particle piece unless a
 * consumer needs cells. The pipeline keys below decide it (see
 * vtkParticlePieceRequestKey for how, and when a source executes again).
 */
#ifndef vtkPhaseSpaceMeshBuilder_h
#define vtkPhaseSpaceMeshBuilder_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkObject.h"

#include <array>
#include <functional>
#include <string>

class vtkDataObject;
class vtkInformation;
class vtkInformationIntegerKey;
class vtkPolyData;
class vtkUnstructuredGrid;
namespace darksheet
{
struct ParticleSet;
struct LagrangianGrid;
struct LagrangianBlock;
}

class DARKSHEETFILTERS_EXPORT vtkPhaseSpaceMeshBuilder : public vtkObject
{
public:
  static vtkPhaseSpaceMeshBuilder* New();
  vtkTypeMacro(vtkPhaseSpaceMeshBuilder, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// What Build and BuildBlock put into `mesh`: the tets, or the Lagrangian particle piece.
  enum MeshKind
  {
    TetrahedralMesh = 0,
    ParticlePiece = 1
  };

  /// BuildMesh of the reader and the Zel'dovich source.
  enum BuildMeshMode
  {
    BuildMeshOff = 0,      ///< output 0 is the particle piece
    BuildMeshOn = 1,       ///< output 0 is the tets
    BuildMeshAutomatic = 2 ///< the particle piece unless a consumer asks for cells
  };

  /**
   * The key of BuildMesh Automatic (a vtkParticlePieceRequestKey, which says how it
   * decides): 1 on a consumer's input port information says a Lagrangian particle piece
   * suffices it (AcceptParticlePiece); on a port's pipeline information it makes the
   * executive ask, before each update, whether the source must execute again.
   */
  static vtkInformationIntegerKey* PARTICLE_PIECE_SUFFICES();
  /// Data-object information key: what a source on BuildMesh Automatic made (its MeshKind:
  /// 1 the particle piece, 0 the tets); absent on any other output.
  static vtkInformationIntegerKey* AUTOMATIC_MESH_KIND();
  /// In a consumer's FillInputPortInformation: a particle piece suffices on that port.
  static void AcceptParticlePiece(vtkInformation* inputPortInfo);

  /// For a source's RequestInformation and RequestData (BuildMesh `mode`, output port
  /// pipeline information `outInfo`): puts the key on the port; says what to make (on
  /// Automatic, the tets when some consumer wants cells).
  static void AnnounceRequest(vtkInformation* outInfo);
  static MeshKind KindToBuild(int mode, vtkInformation* outInfo);
  /// After a successful RequestData: records in `output`'s information what was made.
  static void RecordKind(int mode, MeshKind kind, vtkDataObject* output);

  /// The tet mesh's cell array of m_tet / |V|.
  static constexpr const char* DensityArray = "Density";
  /// Field data of both outputs: the particles of the whole Lagrangian grid (one value).
  static constexpr const char* LagrangianPointsArray = "NumberOfLagrangianPoints";

  /// The mean Lagrangian spacing cbrt(volume of `bounds` / particles), for the bounds of
  /// particles that fill their periodic box (any snapshot's): the length DarkSheet's GUI
  /// part gives a particle piece's ScalarOpacityUnitDistance. ParaView's own default (the
  /// input's approximate cell length, diagonal / cbrt(cells)) gives a tet mesh about that
  /// (1.16 times it for the 32^3 snapshots, whose tets' periodic copies reach past the
  /// box), but a particle piece, which has no cells, the whole diagonal, which makes its
  /// colour-map-editor picture faint. 0 for empty bounds or no particles.
  static double LagrangianSpacing(const double bounds[6], double lagrangianPoints);

  /// `PointOrder` of a Lagrangian particle piece (field data, one string), exactly:
  static constexpr const char* ParticlePiecePointOrder =
    "Lagrangian particle piece: no cells; points 0..M-1 are the particles of Lagrangian "
    "planes i0 <= i < i1 (LagrangianBlock i0 i1 j0 j1 k0 k1) in block order, local index "
    "((i-i0)*ny + j)*nz + k, M = (i1-i0)*ny*nz; when the piece is not the whole grid and "
    "i0 < i1, points M..M+ny*nz-1 are the ghost plane i1 mod nx (another piece's particles, "
    "vtkGhostType DUPLICATEPOINT); no periodic copies; the tets are implicit, 6 per cell "
    "(TetrahedronSplit)";

  /**
   * Sorts `particles` into Lagrangian order (in place), tessellates them into `mesh` and
   * copies them into `points` (either output may be null). `dims` all zero means a cubic
   * grid from the particle count. `progress` gets fractions in [0,1]. Throws
   * darksheet::Error naming `sourceName` on bad input; the outputs are then untouched.
   * With `pieces` > 1, `particles` are all of them and only piece `piece`'s block is
   * built (darksheet::SlabOfPiece): how one process that has every particle answers a
   * piece request. `kind` says whether `mesh` gets the tets or the particle piece.
   */
  static void Build(darksheet::ParticleSet& particles, const std::array<int, 3>& dims,
    const std::string& sourceName, vtkUnstructuredGrid* mesh, vtkPolyData* points,
    const std::function<void(double)>& progress, int piece = 0, int pieces = 1,
    MeshKind kind = TetrahedralMesh);

  /**
   * The same for one block: `particles` are exactly the block's particles (owned planes and
   * ghost plane, see darksheet::ParticlesOfPiece), in any order, on the Lagrangian grid
   * `grid` of the whole snapshot. They are sorted into block order in place; `points` gets
   * the owned particles only. Build() is BuildBlock() of the whole grid.
   */
  static void BuildBlock(darksheet::ParticleSet& particles, const darksheet::LagrangianGrid& grid,
    const darksheet::LagrangianBlock& block, const std::string& sourceName,
    vtkUnstructuredGrid* mesh, vtkPolyData* points, const std::function<void(double)>& progress,
    MeshKind kind = TetrahedralMesh);

protected:
  vtkPhaseSpaceMeshBuilder() = default;
  ~vtkPhaseSpaceMeshBuilder() override = default;

private:
  vtkPhaseSpaceMeshBuilder(const vtkPhaseSpaceMeshBuilder&) = delete;
  void operator=(const vtkPhaseSpaceMeshBuilder&) = delete;
};

#endif
