// DarkSheet Rendering: the collectives of the image filters whose output is a sum over
// tets (vtkPhaseSpaceColumnDensity, vtkPhaseSpaceReferenceRenderer in ColumnDensity mode).
//
// Under MPI (pvbatch, pvserver) every rank holds a piece of the mesh; each tet belongs to
// exactly one rank (cells flagged DUPLICATECELL are another rank's ghosts; a Lagrangian
// particle piece's tets are its own slab's cells). A column mass is a sum over tets, so
// each rank deposits its own tets into an image of its own and the images are added up: no
// tet has to move. For that every rank must
//  - see the same view (the camera fitted to the bounds of the WHOLE mesh, UniteBounds),
//  - reach every collective in the same order, empty piece or failed step included
//    (Agree, then the sums), so that nothing hangs and every rank reports the same error.
// A null controller or one with a single process makes every call here local.
#ifndef PhaseSpaceRankSum_h
#define PhaseSpaceRankSum_h

#include "vtkSmartPointer.h"

#include <memory>
#include <string>
#include <vector>

class vtkMultiProcessController;
class vtkUnstructuredGrid;

namespace darksheet
{
struct LagrangianBoxSet;

namespace ranks
{

/// Number of processes taking part (1 without a controller) and this one's index.
int Count(vtkMultiProcessController* controller);
int Index(vtkMultiProcessController* controller);

/// The tets this rank owns: `input` itself when no cell is flagged DUPLICATECELL in its
/// ghost array, else a copy (points shared) without those cells. Null input: null.
vtkSmartPointer<vtkUnstructuredGrid> OwnedCells(vtkUnstructuredGrid* input);

/// The tets this rank owns, explicit or implicit. A mesh with cells: OwnedCells. A
/// Lagrangian particle piece (BuildMesh off: no cells, see PhaseSpaceParticlePiece.h): its
/// own slab's cells cut into Lagrangian boxes (darksheet::BoxesOfBlock), whose tets are
/// the explicit mesh's tets of those cells, bit for bit. Every Lagrangian cell lies in
/// exactly one rank's slab and the slab holds the ghost plane its last cells need, so the
/// ranks' boxes hold every tet once and nothing is exchanged.
struct OwnedTets
{
  vtkSmartPointer<vtkUnstructuredGrid> Cells;               ///< explicit tets, or null
  std::shared_ptr<const darksheet::LagrangianBoxSet> Boxes; ///< the slab's boxes, or null
  long long Count = 0;                                      ///< tets, explicit or in Boxes
  /// Why the input cannot be taken (a particle piece that its field data do not fit, named
  /// after `consumer`); empty when it can. Local: pass it on to Agree.
  std::string Error;
};
OwnedTets OwnTets(vtkUnstructuredGrid* input, const std::string& consumer);

/// Bounds of the owned tets' corners: CellBounds of the cells, or the union of the boxes'
/// unwrapped corners (the explicit mesh's points, so the same view); min > max when none.
void TetBounds(const OwnedTets& tets, double bounds[6]);

/// Bounds of the points that the cells use (points no cell uses do not widen the view);
/// min > max on every axis for a mesh without cells.
void CellBounds(vtkUnstructuredGrid* mesh, double bounds[6]);

/// What all ranks agreed on: the error (empty when no rank failed; else the first failing
/// rank's message, naming that rank and how many failed) and how the tets are spread.
struct Agreement
{
  std::string Error;
  long long Tets = 0;    ///< over all ranks
  int RanksWithTets = 0; ///< ranks whose piece is not empty
  /// The whole mesh's tet count from its field data (6 per Lagrangian cube), 0 if unknown:
  /// more tets than that on the ranks together means some tet is on several ranks.
  long long MeshTets = 0;
};

/// Collective: every rank passes its own error (empty: none) and tet count and gets the
/// same Agreement back.
Agreement Agree(vtkMultiProcessController* controller, const std::string& localError,
  long long localTets, vtkUnstructuredGrid* piece = nullptr);

/// The warning to give when the ranks hold more tets than the mesh has (empty: none).
std::string DuplicationWarning(const Agreement& agreed);

/// Collective: the union of every rank's bounds on every rank (min > max: empty).
void UniteBounds(vtkMultiProcessController* controller, double bounds[6]);

/// Collective: the element-wise sum of every rank's `values` (same length everywhere) left
/// in rank 0's `values`; the other ranks' `values` are left unchanged. Doubles, so that the
/// sum of a few float images is exact before its one rounding back to float.
void SumOntoRoot(vtkMultiProcessController* controller, std::vector<double>& values);

/// Collective: rank 0's `value` on every rank.
double FromRoot(vtkMultiProcessController* controller, double value);

} // namespace ranks
} // namespace darksheet

#endif
