/**
 * @class   vtkNBodySnapshotWriter
 * @brief   Writes particles as a GADGET format-2 or GADGET-4 HDF5 snapshot.
 *
 * Input: the particles (vtkPolyData, output 1 of vtkNBodySnapshotReader or
 * vtkZeldovichSource) or output 0, the phase-space mesh or the Lagrangian particle piece
 * (only its first points, the particles of the cells it owns per LagrangianBlock, are
 * written: not its ghost plane or periodic copies). Needs point data
 * `ParticleID`, optionally `Velocity` (peculiar km/s), and field data `BoxSize`,
 * `ParticleMass`, `ScaleFactor` (as the reader and source produce). Velocities are
 * written in GADGET's u = v / sqrt(a) convention. The files open in our reader and in yt.
 */
#ifndef vtkNBodySnapshotWriter_h
#define vtkNBodySnapshotWriter_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkWriter.h"

#include <string>

class DARKSHEETFILTERS_EXPORT vtkNBodySnapshotWriter : public vtkWriter
{
public:
  static vtkNBodySnapshotWriter* New();
  vtkTypeMacro(vtkNBodySnapshotWriter, vtkWriter);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum Formats
  {
    GadgetFormat2 = 0,       ///< legacy format 2, GADGET-2 256-byte header
    GadgetFormat2Native = 1, ///< legacy format 2, GADGET-4 192-byte header
    GadgetHDF5 = 2           ///< GADGET-4 HDF5 layout
  };

  ///@{
  /// Output file name.
  vtkSetStdStringFromCharMacro(FileName);
  vtkGetCharFromStdStringMacro(FileName);
  ///@}

  ///@{
  /// File format. Default GadgetHDF5.
  vtkSetClampMacro(Format, int, GadgetFormat2, GadgetHDF5);
  vtkGetMacro(Format, int);
  ///@}

  ///@{
  /// Particle type the particles are written as. Default 1.
  vtkSetClampMacro(ParticleType, int, 0, 5);
  vtkGetMacro(ParticleType, int);
  ///@}

protected:
  vtkNBodySnapshotWriter() = default;
  ~vtkNBodySnapshotWriter() override = default;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  void WriteData() override;

  std::string FileName;
  int Format = GadgetHDF5;
  int ParticleType = 1;

private:
  vtkNBodySnapshotWriter(const vtkNBodySnapshotWriter&) = delete;
  void operator=(const vtkNBodySnapshotWriter&) = delete;
};

#endif
