/**
 * @class   vtkZeldovichSource
 * @brief   A Zel'dovich-approximation cosmic web (or a plane-wave pancake) as a phase-space mesh.
 *
 * The embedded default of DarkSheet and its physics test bed. In CosmicWeb mode the
 * particles are displaced by a Gaussian random field with a flat-LCDM linear power
 * spectrum (Eisenstein & Hu 1998), normalised to Sigma8 and grown with D(a); in Pancake
 * mode by a single plane wave along x whose multi-stream density is known exactly.
 * Outputs and field data are those of vtkNBodySnapshotReader, so everything downstream
 * is shared. Lengths are kpc/h, masses 1e10 Msun/h, velocities km/s (GADGET units).
 *
 * Piece requests are answered as vtkNBodySnapshotReader answers them: piece r of P is the
 * r-th x slab of the Lagrangian grid with its ghost plane. Every process generates the
 * whole (deterministic) field and keeps its slab, so no communication is needed.
 *
 * With BuildMesh off, output 0 is the Lagrangian particle piece (see
 * vtkPhaseSpaceMeshBuilder) instead of the tets.
 */
#ifndef vtkZeldovichSource_h
#define vtkZeldovichSource_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkUnstructuredGridAlgorithm.h"

class vtkPolyData;

class DARKSHEETFILTERS_EXPORT vtkZeldovichSource : public vtkUnstructuredGridAlgorithm
{
public:
  static vtkZeldovichSource* New();
  vtkTypeMacro(vtkZeldovichSource, vtkUnstructuredGridAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum Modes
  {
    CosmicWeb = 0,
    Pancake = 1
  };

  ///@{
  /// CosmicWeb (default) or Pancake.
  vtkSetClampMacro(Mode, int, CosmicWeb, Pancake);
  vtkGetMacro(Mode, int);
  ///@}

  ///@{
  /// Particles per axis of the Lagrangian grid. Default 64.
  vtkSetClampMacro(GridSize, int, 2, 2048);
  vtkGetMacro(GridSize, int);
  ///@}

  ///@{
  /// Comoving box edge in kpc/h. Default 100000 (100 Mpc/h).
  vtkSetClampMacro(BoxSize, double, 1e-6, 1e12);
  vtkGetMacro(BoxSize, double);
  ///@}

  ///@{
  /// Random seed of the Gaussian field. Default 42.
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  ///@}

  ///@{
  /// Redshift of the output (CosmicWeb). Default 0.
  vtkSetClampMacro(Redshift, double, 0.0, 1e4);
  vtkGetMacro(Redshift, double);
  ///@}

  ///@{
  /// Cosmology (CosmicWeb): sigma8 at z = 0 (0.8), n_s (0.96), Omega_m (0.3), Omega_b
  /// (0.045, transfer-function shape only), h (0.7). Flat: Omega_Lambda = 1 - Omega_m.
  vtkSetClampMacro(Sigma8, double, 1e-6, 100.0);
  vtkGetMacro(Sigma8, double);
  vtkSetClampMacro(SpectralIndex, double, -5.0, 5.0);
  vtkGetMacro(SpectralIndex, double);
  vtkSetClampMacro(OmegaMatter, double, 1e-4, 1.0);
  vtkGetMacro(OmegaMatter, double);
  vtkSetClampMacro(OmegaBaryon, double, 0.0, 1.0);
  vtkGetMacro(OmegaBaryon, double);
  vtkSetClampMacro(HubbleParam, double, 1e-3, 10.0);
  vtkGetMacro(HubbleParam, double);
  ///@}

  ///@{
  /// Pancake amplitude A = D / D_crossing: shell crossing at 1, three streams above.
  /// Default 2.
  vtkSetClampMacro(PancakeAmplitude, double, 0.0, 1e3);
  vtkGetMacro(PancakeAmplitude, double);
  ///@}

  ///@{
  /// What output 0 is, as vtkNBodySnapshotReader's BuildMesh: 1 (On, the default) the tets,
  /// 0 (Off) the Lagrangian particle piece, 2 (Automatic) the particle piece unless a
  /// consumer asks for cells.
  vtkSetClampMacro(BuildMesh, int, 0, 2);
  vtkGetMacro(BuildMesh, int);
  vtkBooleanMacro(BuildMesh, int);
  ///@}

  /// The particles (output port 1).
  vtkPolyData* GetParticlesOutput();

protected:
  vtkZeldovichSource();
  ~vtkZeldovichSource() override = default;

  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int Mode = CosmicWeb;
  int GridSize = 64;
  double BoxSize = 100000.0;
  int Seed = 42;
  double Redshift = 0.0;
  double Sigma8 = 0.8;
  double SpectralIndex = 0.96;
  double OmegaMatter = 0.3;
  double OmegaBaryon = 0.045;
  double HubbleParam = 0.7;
  double PancakeAmplitude = 2.0;
  int BuildMesh = 1; // vtkPhaseSpaceMeshBuilder::BuildMeshMode

private:
  vtkZeldovichSource(const vtkZeldovichSource&) = delete;
  void operator=(const vtkZeldovichSource&) = delete;
};

#endif
