#include "PhaseSpaceBoxDistribution.h"

#include "vtkCommunicator.h"
#include "vtkLagrangianBlockExchange.h"
#include "vtkMultiProcessController.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace
{

const char* Where = "Phase Space Volume (Lagrangian boxes)";

// What a rank says about its piece, all-gathered so that every rank takes the same
// decision from the same numbers: kind, dims (3), box size (3), particle mass, mean density.
constexpr int HeaderValues = 9;

std::array<double, HeaderValues> HeaderOf(const PhaseSpaceParticlePiece& piece)
{
  return { static_cast<double>(piece.Kind), static_cast<double>(piece.Grid.Dims[0]),
    static_cast<double>(piece.Grid.Dims[1]), static_cast<double>(piece.Grid.Dims[2]),
    piece.BoxSize[0], piece.BoxSize[1], piece.BoxSize[2], piece.ParticleMass, piece.MeanDensity };
}

/// The grid, box and masses every particle piece agrees on, or why the ranks disagree.
/// Deterministic from the gathered headers, so every rank decides the same without talking.
struct Agreement
{
  bool BoxMode = false;
  const double* First = nullptr; // the first particle piece's header
  std::string Problem;
};

Agreement Agree(const std::vector<double>& headers, int ranks)
{
  Agreement agreed;
  bool cellsOrOther = false;
  for (int r = 0; r < ranks; ++r)
  {
    const double* h = headers.data() + static_cast<std::size_t>(r) * HeaderValues;
    const auto kind = static_cast<PhaseSpaceParticlePiece::Kinds>(static_cast<int>(h[0]));
    if (kind == PhaseSpaceParticlePiece::Kinds::Cells || kind == PhaseSpaceParticlePiece::Kinds::Other)
    {
      cellsOrOther = true;
    }
    if (kind != PhaseSpaceParticlePiece::Kinds::Particles)
    {
      continue;
    }
    if (!agreed.First)
    {
      agreed.First = h;
    }
    else if (!std::equal(h + 1, h + HeaderValues, agreed.First + 1) && agreed.Problem.empty())
    {
      agreed.Problem = std::string(Where) + ": the particle pieces of ranks disagree on the "
                                            "Lagrangian grid, box size or particle mass (rank " +
        std::to_string(r) + " differs from the first)";
    }
  }
  agreed.BoxMode = agreed.First && !cellsOrOther;
  return agreed;
}

/// A set without boxes of the agreed grid and box size, with `tetMass` (BoxesOfBlock's).
darksheet::LagrangianBoxSet EmptySet(const double* header, double tetMass)
{
  darksheet::LagrangianBoxSet set;
  for (int a = 0; a < 3; ++a)
  {
    set.Grid.Dims[a] = static_cast<int>(header[1 + a]);
    set.BoxSize[a] = header[4 + a];
  }
  set.TetMass = tetMass;
  set.FirstPoint.assign(1, 0);
  set.FirstTet.assign(1, 0);
  return set;
}

/// The tet mass of the ranks that cut boxes (BoxesOfBlock computes it as the explicit mesh
/// does, to the last bit), for the ranks that cut none. 0 when no rank cut any.
double AgreedTetMass(vtkMultiProcessController* controller, const darksheet::LagrangianBoxSet& local)
{
  const double mine = local.Boxes.empty() ? 0.0 : local.TetMass;
  double agreed = 0.0;
  controller->AllReduce(&mine, &agreed, 1, vtkCommunicator::MAX_OP);
  return agreed;
}

/// Bytes AppendSerializedBox writes for box `b`, at most: reserving them first keeps the
/// buffers from being reallocated box after box.
std::size_t SerializedBytesBound(const darksheet::LagrangianBoxSet& set, std::size_t b)
{
  constexpr std::size_t headerBound = 64; // a tag and six 32-bit integers
  return headerBound + 3 * sizeof(float) * set.Boxes[b].PointCount();
}

/// The union over all ranks of their boxes' unwrapped bounds (invalid when no box).
darksheet::Bounds6 GlobalDomain(
  vtkMultiProcessController* controller, const darksheet::LagrangianBoxSet& local)
{
  const double inf = std::numeric_limits<double>::infinity();
  double low[3] = { inf, inf, inf }, high[3] = { -inf, -inf, -inf };
  for (std::size_t b = 0; b < local.Boxes.size(); ++b)
  {
    const darksheet::Bounds6 bounds = darksheet::UnwrappedBounds(local, b);
    for (int a = 0; a < 3; ++a)
    {
      low[a] = std::min(low[a], bounds[2 * a]);
      high[a] = std::max(high[a], bounds[2 * a + 1]);
    }
  }
  double globalLow[3], globalHigh[3];
  controller->AllReduce(low, globalLow, 3, vtkCommunicator::MIN_OP);
  controller->AllReduce(high, globalHigh, 3, vtkCommunicator::MAX_OP);
  return { globalLow[0], globalHigh[0], globalLow[1], globalHigh[1], globalLow[2], globalHigh[2] };
}

/// Every rank's box centres (of their unwrapped bounds) weighted by their tets, in rank
/// order: the same list on every rank.
std::vector<darksheet::WeightedPoint> GatherBoxCentres(
  vtkMultiProcessController* controller, const darksheet::LagrangianBoxSet& local)
{
  const int ranks = controller->GetNumberOfProcesses();
  std::vector<double> mine;
  mine.reserve(4 * local.Boxes.size());
  for (std::size_t b = 0; b < local.Boxes.size(); ++b)
  {
    const darksheet::Bounds6 bounds = darksheet::UnwrappedBounds(local, b);
    for (int a = 0; a < 3; ++a)
    {
      mine.push_back(0.5 * (bounds[2 * a] + bounds[2 * a + 1]));
    }
    mine.push_back(static_cast<double>(darksheet::TetsPerCell * local.Boxes[b].CellCount()));
  }
  vtkIdType length = static_cast<vtkIdType>(mine.size());
  std::vector<vtkIdType> lengths(ranks), offsets(ranks, 0);
  controller->AllGather(&length, lengths.data(), 1);
  for (int r = 1; r < ranks; ++r)
  {
    offsets[r] = offsets[r - 1] + lengths[r - 1];
  }
  std::vector<double> all(static_cast<std::size_t>(offsets.back() + lengths.back()));
  controller->AllGatherV(mine.data(), all.data(), length, lengths.data(), offsets.data());
  std::vector<darksheet::WeightedPoint> points(all.size() / 4);
  for (std::size_t p = 0; p < points.size(); ++p)
  {
    points[p].Position = { all[4 * p], all[4 * p + 1], all[4 * p + 2] };
    points[p].Weight = all[4 * p + 3];
  }
  return points;
}

} // namespace

int ChooseBoxEdge(const std::array<int, 3>& dims, int ranks)
{
  const int longest = std::max({ dims[0], dims[1], dims[2], 1 });
  if (ranks <= 1)
  {
    return std::clamp(longest, 4, 32);
  }
  // At least 8 boxes per rank over the whole grid: k boxes per axis with k^3 >= 8 P.
  int perAxis = 1;
  while (static_cast<double>(perAxis) * perAxis * perAxis < 8.0 * ranks)
  {
    ++perAxis;
  }
  const int balanced = (longest + perAxis - 1) / perAxis;
  const int duplication = static_cast<int>(std::lround(std::sqrt(0.5 * longest)));
  return std::clamp(std::min(balanced, duplication), 4, 32);
}

PhaseSpaceBoxDistribution DistributeBoxes(
  vtkMultiProcessController* controller, const PhaseSpaceParticlePiece& piece, int edgeCells)
{
  PhaseSpaceBoxDistribution out;
  const int ranks = controller->GetNumberOfProcesses();

  const std::array<double, HeaderValues> header = HeaderOf(piece);
  std::vector<double> headers(static_cast<std::size_t>(ranks) * HeaderValues);
  controller->AllGather(header.data(), headers.data(), HeaderValues);
  const Agreement agreed = Agree(headers, ranks);
  if (!agreed.Problem.empty())
  {
    throw darksheet::Error(agreed.Problem); // the same on every rank: no collective skipped
  }
  if (!agreed.BoxMode)
  {
    return out;
  }
  out.BoxMode = true;
  out.MeanDensity = agreed.First[8];
  const std::array<int, 3> dims{ static_cast<int>(agreed.First[1]),
    static_cast<int>(agreed.First[2]), static_cast<int>(agreed.First[3]) };
  out.EdgeCells = edgeCells > 0 ? edgeCells : ChooseBoxEdge(dims, ranks);

  // This rank's slab cut into boxes (none for an empty block or rank).
  auto local = std::make_shared<darksheet::LagrangianBoxSet>();
  vtkLagrangianBlockExchange::RunAgreed(controller, Where,
    [&]
    {
      if (piece.Kind == PhaseSpaceParticlePiece::Kinds::Particles && !piece.Block.Empty())
      {
        *local = darksheet::BoxesOfBlock(piece.Positions, piece.Grid, piece.Block,
          piece.BoxSize.data(), piece.ParticleMass, out.EdgeCells);
      }
    });
  const double tetMass = AgreedTetMass(controller, *local);
  if (local->Boxes.empty())
  {
    *local = EmptySet(agreed.First, tetMass);
  }
  out.BoxesCut = local->Boxes.size();
  out.Domain = GlobalDomain(controller, *local);
  if (!(out.Domain[0] <= out.Domain[1]))
  {
    out.Bricks.assign(ranks, out.Domain); // no box anywhere: nothing to draw or order
    out.Boxes = local;
    return out;
  }
  if (ranks == 1)
  {
    out.Bricks.assign(1, out.Domain);
    out.Boxes = local;
    return out;
  }

  // The same bricks on every rank, from the same gathered centres and domain.
  const std::vector<darksheet::WeightedPoint> centres = GatherBoxCentres(controller, *local);
  vtkLagrangianBlockExchange::RunAgreed(
    controller, Where, [&] { out.Bricks = darksheet::KdBricks(centres, ranks, out.Domain); });

  // Every box to every rank whose closed brick its unwrapped bounds meet; the slab's own
  // boxes are released before the received ones are unpacked.
  std::vector<std::vector<char>> outgoing(ranks);
  vtkLagrangianBlockExchange::RunAgreed(controller, Where,
    [&]
    {
      std::vector<std::vector<int>> destinations(local->Boxes.size());
      std::vector<std::size_t> bytes(ranks, 0);
      for (std::size_t b = 0; b < local->Boxes.size(); ++b)
      {
        destinations[b] =
          darksheet::BricksMeeting(darksheet::UnwrappedBounds(*local, b), out.Bricks);
        for (int r : destinations[b])
        {
          bytes[r] += SerializedBytesBound(*local, b);
        }
      }
      for (int r = 0; r < ranks; ++r)
      {
        outgoing[r].reserve(bytes[r]);
      }
      for (std::size_t b = 0; b < local->Boxes.size(); ++b)
      {
        for (int r : destinations[b])
        {
          darksheet::AppendSerializedBox(*local, b, outgoing[r]);
        }
      }
    });
  for (int r = 0; r < ranks; ++r)
  {
    out.BytesSent += outgoing[r].size();
    out.BytesToOthers += r == controller->GetLocalProcessId() ? 0 : outgoing[r].size();
  }
  auto mine = std::make_shared<darksheet::LagrangianBoxSet>(EmptySet(agreed.First, tetMass));
  local.reset();
  std::vector<std::vector<char>> incoming =
    vtkLagrangianBlockExchange::ExchangeBytes(controller, outgoing);
  std::vector<std::vector<char>>().swap(outgoing);
  // The points are most of the bytes: reserving them all at once keeps the set from
  // growing by doubling (up to twice the memory held, for good).
  std::size_t incomingBytes = 0;
  for (const std::vector<char>& bytes : incoming)
  {
    incomingBytes += bytes.size();
  }
  mine->Points.reserve(incomingBytes / sizeof(float));
  vtkLagrangianBlockExchange::RunAgreed(controller, Where,
    [&]
    {
      for (std::vector<char>& bytes : incoming)
      {
        out.BytesReceived += bytes.size();
        darksheet::AppendDeserializedBoxes(bytes, *mine);
        std::vector<char>().swap(bytes);
      }
    });
  out.Boxes = mine;
  return out;
}
