/**
 * @class   vtkNBodySnapshotReader
 * @brief   Reads GADGET / AREPO / SWIFT snapshots into the Lagrangian phase-space mesh.
 *
 * Formats: GADGET legacy binary format 1 and 2 (GADGET-2's 256-byte and GADGET-4's
 * 192-byte header, either byte order, 32/64-bit IDs, float/double), and HDF5 snapshots as
 * GADGET-4, AREPO and SWIFT write them; multi-file snapshots (`snap.0`, `snap.0.hdf5`...).
 *
 * Output port 0 is the phase-space mesh: 6 tetrahedra per Lagrangian cube with cell
 * `Density` and `StreamParity`, point `Velocity` (peculiar km/s) and `ParticleID`, and
 * field data to rebuild the mesh from the points alone (see vtkPhaseSpaceMeshBuilder).
 * Output port 1 is the particles as vtkPolyData. With BuildMesh off, output port 0 is the
 * Lagrangian particle piece instead of the tets: the same piece's particles (owned, then
 * its ghost plane) as the points of a vtkUnstructuredGrid without cells, with the same
 * point and field data (vtkPhaseSpaceMeshBuilder says exactly what it holds).
 *
 * The Lagrangian grid position of a particle comes from its ID by N-GenIC's rule,
 * ID - offset = (i * ny + j) * nz + k, the offset being the smallest ID. IDs that do not
 * form a complete grid are an error. The reader reports one time step, the scale factor,
 * so that a numbered series of snapshots becomes a time series in ParaView.
 *
 * Bad input (truncated or malformed files, duplicate or missing IDs, NaNs) is reported
 * with vtkErrorMacro naming the file and the problem; both outputs are then empty.
 *
 * Pieces (CAN_HANDLE_PIECE_REQUEST): piece r of P is the x slab of the Lagrangian grid
 * that darksheet::SlabOfPiece gives (Core/Mesh/LagrangianBlock.h), with the tets of its
 * own cells, its particles, the ghost plane that closes its last cells (flagged in
 * vtkGhostType) and their periodic copies; see vtkPhaseSpaceMeshBuilder for the layout.
 * When the controller's processes are the pieces (pvserver, pvbatch under MPI), each
 * process reads about 1/P of the particles and vtkLagrangianBlockExchange routes them to
 * the pieces owning them; a failure on any process is then reported on every process, with
 * the message of the lowest failing one, and every output is empty. Otherwise (one process
 * asked for several pieces) the piece is cut from the whole snapshot. Output 1 holds the
 * piece's own particles. One piece is the serial mesh.
 */
#ifndef vtkNBodySnapshotReader_h
#define vtkNBodySnapshotReader_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkUnstructuredGridAlgorithm.h"

#include <array>
#include <string>
#include <vector>

class vtkMultiProcessController;
class vtkPolyData;
namespace darksheet
{
struct ParticleSet;
struct LagrangianGrid;
struct LagrangianBlock;
struct ReadOptions;
}

class DARKSHEETFILTERS_EXPORT vtkNBodySnapshotReader : public vtkUnstructuredGridAlgorithm
{
public:
  static vtkNBodySnapshotReader* New();
  vtkTypeMacro(vtkNBodySnapshotReader, vtkUnstructuredGridAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// The snapshot file: a single file, the first file of a multi-file snapshot, or its
  /// base name. Setting it replaces the file list with this one file.
  void SetFileName(const char* fileName);
  const char* GetFileName() const;
  ///@}

  ///@{
  /// A time series: one snapshot per entry. The time of each is its scale factor; the
  /// list is ordered by it. (The reader handles series itself rather than through
  /// ParaView's file-series wrapper, which would hide the particles output.)
  void AddFileName(const char* fileName);
  void RemoveAllFileNames();
  int GetNumberOfFileNames() const { return static_cast<int>(this->FileNames.size()); }
  ///@}

  /// The file the last RequestData read.
  const char* GetCurrentFileName() const { return this->CurrentFileName.c_str(); }

  ///@{
  /// GADGET particle type to read, 0..5. Default 1 (dark matter).
  vtkSetClampMacro(ParticleType, int, 0, 5);
  vtkGetMacro(ParticleType, int);
  ///@}

  ///@{
  /// Lagrangian grid dimensions. Default 0 0 0: a cubic grid n^3 from the particle count.
  vtkSetVector3Macro(LagrangianDimensions, int);
  vtkGetVector3Macro(LagrangianDimensions, int);
  ///@}

  ///@{
  /// What output 0 is (vtkPhaseSpaceMeshBuilder::BuildMeshMode). 1 (On, the default): the
  /// tetrahedral mesh. 0 (Off): the Lagrangian particle piece (no cells: the tets stay
  /// implicit, for the Phase Space Volume representation's Lagrangian boxes), about 33
  /// instead of about 190 bytes per particle. 2 (Automatic): the particle piece unless a
  /// consumer asks for cells (any filter other than DarkSheet's Phase Space consumers), then
  /// the tets, made by executing again (see vtkParticlePieceRequestKey).
  vtkSetClampMacro(BuildMesh, int, 0, 2);
  vtkGetMacro(BuildMesh, int);
  vtkBooleanMacro(BuildMesh, int);
  ///@}

  /// Returns 1 when the file looks like a supported snapshot (by content, not name).
  virtual int CanReadFile(const char* fileName);

  /// The particles (output port 1).
  vtkPolyData* GetParticlesOutput();

  ///@{
  /// The controller over which a piece request is read in parallel; by default the global
  /// controller. Pieces are read in parallel when its processes are the pieces (process r
  /// asks for piece r of as many as there are processes).
  virtual void SetController(vtkMultiProcessController*);
  vtkGetObjectMacro(Controller, vtkMultiProcessController);
  ///@}

protected:
  vtkNBodySnapshotReader();
  ~vtkNBodySnapshotReader() override;

  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  std::vector<std::string> FileNames;
  int ParticleType = 1;
  int LagrangianDimensions[3] = { 0, 0, 0 };
  int BuildMesh = 1; // vtkPhaseSpaceMeshBuilder::BuildMeshMode
  vtkMultiProcessController* Controller = nullptr;

private:
  vtkNBodySnapshotReader(const vtkNBodySnapshotReader&) = delete;
  void operator=(const vtkNBodySnapshotReader&) = delete;

  // Scale factor of each file, from its header, in FileNames order (sorted by it).
  std::vector<double> ScaleFactors;
  vtkMTimeType ScaleFactorsTime = 0;
  vtkTimeStamp FileNamesTime;
  std::string CurrentFileName;

  void UpdateScaleFactors();
  std::size_t FileIndexForTime(double time) const;

  std::array<int, 3> Dimensions() const;

  /// Reads this process's piece in parallel with the controller's other processes (a
  /// collective): the block's particles in no particular order, the grid and the block.
  darksheet::ParticleSet ReadDistributedPiece(const std::string& fileName,
    const darksheet::ReadOptions& options, darksheet::LagrangianGrid& grid,
    darksheet::LagrangianBlock& block);
};

#endif
