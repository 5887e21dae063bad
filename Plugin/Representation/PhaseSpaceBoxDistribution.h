// The collective step of the Phase Space Volume representation's box path: from each
// rank's Lagrangian particle piece to the Lagrangian boxes every rank renders, and the
// bricks that IceT orders the ranks by.
//
// Why: ParaView's own redistribution moves explicit tets (about 190 bytes per particle,
// held twice while it works). Boxes carry positions only (Core/Mesh/LagrangianBoxes.h),
// and moving them needs no kd tree of ParaView's: the representation computes its own
// bricks (Core/Mesh/BrickCuts.h) from the boxes' centres weighted by their tets, sends
// every box to every rank whose brick its unwrapped bounds meet, and reports the bricks
// as its geometry bounds (vtkPVRenderView::USE_BOUNDS_FOR_REDISTRIBUTION), so that the
// view's ordered-compositing cuts are these bricks and nothing else moves.
//
// Every function here is collective over the controller: every rank calls it, in the same
// order, also with an empty piece or after failing; a failure on any rank throws the same
// darksheet::Error on every rank (vtkLagrangianBlockExchange::RunAgreed).
#ifndef PhaseSpaceBoxDistribution_h
#define PhaseSpaceBoxDistribution_h

#include "PhaseSpaceParticlePiece.h"

#include "Core/Mesh/BrickCuts.h"
#include "Core/Mesh/LagrangianBoxes.h"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

class vtkMultiProcessController;

struct PhaseSpaceBoxDistribution
{
  /// True when every rank agreed that the input is a Lagrangian particle piece (no rank
  /// has cells or points it cannot place) and some rank has particles.
  bool BoxMode = false;
  /// True when the step failed (on some rank: every rank has the same error). Nothing is
  /// drawn then, and nothing of the input is handed to the view.
  bool Failed = false;
  /// This rank's boxes: every box whose unwrapped bounds meet its brick (all of them on
  /// one rank), in the order of the ranks that cut them.
  std::shared_ptr<const darksheet::LagrangianBoxSet> Boxes;
  /// Brick r for rank r: finite, tiling Domain (one brick, the domain, on one rank).
  std::vector<darksheet::Bounds6> Bricks;
  /// The union of every box's unwrapped bounds on all ranks: the data bounds of the
  /// explicit tet mesh of the same particles.
  darksheet::Bounds6 Domain{ 0, 0, 0, 0, 0, 0 };
  double MeanDensity = 0.0; ///< the pieces' field data MeanDensity
  int EdgeCells = 0;        ///< the boxes' edge in Lagrangian cells (ChooseBoxEdge)
  std::size_t BoxesCut = 0; ///< boxes cut from this rank's slab
  std::uint64_t BytesSent = 0, BytesReceived = 0; ///< box bytes, this rank, itself included
  std::uint64_t BytesToOthers = 0;                ///< of BytesSent, to the other ranks
};

/// The boxes' edge in cells for a grid of `dims` cut among `ranks` ranks. A box goes whole
/// to every brick its unwrapped bounds meet, and a box whose particles crossed a periodic
/// face spans the domain along that axis (each cell is unwrapped around its own base
/// corner, as the tet mesh is), so the duplication of tets grows with the edge e, about as
/// 1 + c e / n; the corner layer a box shares with its neighbours costs (e + 1)^3 / e^3
/// points per particle. Measured on Zel'dovich z = 0 (points held per particle, tets held
/// over tets, 2 ranks): 128^3 e = 6: 1.88, 1.19; e = 8: 1.77, 1.24; e = 11: 1.70, 1.31;
/// e = 16: 1.77, 1.48; e = 32: 2.17, 1.98 (4 ranks, e = 8: 2.18, 1.54; e = 32: 4.3, 3.9).
/// Hence e = sqrt(n / 2) (n the longest axis), which keeps both near their optimum,
/// clamped to [4, 32] and to at least 8 boxes per rank. One rank moves nothing: e = 32.
int ChooseBoxEdge(const std::array<int, 3>& dims, int ranks);

/// The collective step (see the file comment). `piece` is this rank's input
/// (ReadParticlePiece, run under RunAgreed by the caller). `edgeCells` > 0 overrides
/// ChooseBoxEdge (the same value on every rank).
PhaseSpaceBoxDistribution DistributeBoxes(
  vtkMultiProcessController* controller, const PhaseSpaceParticlePiece& piece, int edgeCells = 0);

#endif
