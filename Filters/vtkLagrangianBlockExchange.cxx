#include "vtkLagrangianBlockExchange.h"

#include "vtkCommunicator.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"

#include "Core/Common/Error.h"
#include "Core/IO/ParticleSet.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianGrid.h"

#include <algorithm>
#include <cstring>
#include <new>
#include <vector>

vtkStandardNewMacro(vtkLagrangianBlockExchange);

namespace
{

// One particle on the wire: position, velocity (float[3] each), ID, mass.
constexpr std::size_t PositionAt = 0, VelocityAt = 12, IdAt = 24, MassAt = 32;
constexpr std::size_t RecordBytes = 40;
// Records per pair and round: MPI's counts are int, so one ScatterV moves under 2 GiB.
constexpr vtkIdType RecordsPerRound = (vtkIdType(1) << 30) / RecordBytes;

struct Outgoing
{
  std::vector<vtkIdType> Counts; // records per destination piece
  std::vector<char> Bytes;       // grouped by destination, in the order of the read
};

// Packs every particle of `read` once per piece that needs it.
Outgoing Pack(const darksheet::ParticleSet& read, const darksheet::LagrangianGrid& grid,
  int pieces, const std::string& sourceName)
{
  const std::size_t plane = static_cast<std::size_t>(grid.Dims[1]) * grid.Dims[2];
  std::vector<darksheet::PlaneDestinations> to(read.Size());
  Outgoing out;
  out.Counts.assign(pieces, 0);
  for (std::size_t p = 0; p < read.Size(); ++p)
  {
    const auto i =
      static_cast<int>(darksheet::LagrangianIndexOfId(read.IDs[p], grid, sourceName) / plane);
    to[p] = darksheet::DestinationsOfPlane(i, grid.Dims[0], pieces);
    ++out.Counts[to[p].Owner];
    if (to[p].GhostOwner >= 0)
    {
      ++out.Counts[to[p].GhostOwner];
    }
  }
  std::vector<std::size_t> next(pieces, 0);
  for (int d = 1; d < pieces; ++d)
  {
    next[d] = next[d - 1] + static_cast<std::size_t>(out.Counts[d - 1]);
  }
  out.Bytes.resize(RecordBytes * (next.back() + static_cast<std::size_t>(out.Counts.back())));
  const glm::vec3 still(0.0f);
  for (std::size_t p = 0; p < read.Size(); ++p)
  {
    const float mass =
      read.Masses.empty() ? static_cast<float>(read.ParticleMass) : read.Masses[p];
    for (int d : { to[p].Owner, to[p].GhostOwner })
    {
      if (d < 0)
      {
        continue;
      }
      char* record = out.Bytes.data() + RecordBytes * next[d]++;
      std::memcpy(record + PositionAt, &read.Positions[p].x, 12);
      std::memcpy(record + VelocityAt, read.Velocities.empty() ? &still.x : &read.Velocities[p].x, 12);
      std::memcpy(record + IdAt, &read.IDs[p], 8);
      std::memcpy(record + MassAt, &mass, 4);
    }
  }
  return out;
}

void Unpack(const std::vector<char>& bytes, bool withMasses, darksheet::ParticleSet& into)
{
  const std::size_t n = bytes.size() / RecordBytes;
  into.Allocate(n, withMasses);
  for (std::size_t p = 0; p < n; ++p)
  {
    const char* record = bytes.data() + RecordBytes * p;
    std::memcpy(&into.Positions[p].x, record + PositionAt, 12);
    std::memcpy(&into.Velocities[p].x, record + VelocityAt, 12);
    std::memcpy(&into.IDs[p], record + IdAt, 8);
    if (withMasses)
    {
      std::memcpy(&into.Masses[p], record + MassAt, 4);
    }
  }
}

} // namespace

void vtkLagrangianBlockExchange::RunAgreed(vtkMultiProcessController* controller,
  const std::string& sourceName, const std::function<void()>& step)
{
  std::string error;
  try
  {
    step();
  }
  catch (const darksheet::Error& e)
  {
    error = e.what();
  }
  catch (const std::bad_alloc&)
  {
    error = sourceName + ": out of memory while reading and meshing";
  }
  const int processes = controller->GetNumberOfProcesses();
  const int rank = controller->GetLocalProcessId();
  const int mine = error.empty() ? processes : rank;
  int lowest = processes;
  controller->AllReduce(&mine, &lowest, 1, vtkCommunicator::MIN_OP);
  if (lowest == processes)
  {
    return;
  }
  vtkIdType length = rank == lowest ? static_cast<vtkIdType>(error.size()) : 0;
  controller->Broadcast(&length, 1, lowest);
  std::vector<char> text(static_cast<std::size_t>(length) + 1, '\0');
  if (rank == lowest)
  {
    std::copy(error.begin(), error.end(), text.begin());
  }
  controller->Broadcast(text.data(), length, lowest);
  throw darksheet::Error(std::string(text.data(), static_cast<std::size_t>(length)));
}

std::uint64_t vtkLagrangianBlockExchange::Sum(
  vtkMultiProcessController* controller, std::uint64_t value)
{
  unsigned long long mine = value, total = 0;
  controller->AllReduce(&mine, &total, 1, vtkCommunicator::SUM_OP);
  return total;
}

std::uint64_t vtkLagrangianBlockExchange::Minimum(
  vtkMultiProcessController* controller, std::uint64_t value)
{
  unsigned long long mine = value, smallest = 0;
  controller->AllReduce(&mine, &smallest, 1, vtkCommunicator::MIN_OP);
  return smallest;
}

darksheet::ParticleSet vtkLagrangianBlockExchange::Exchange(vtkMultiProcessController* controller,
  darksheet::ParticleSet& read, const darksheet::LagrangianGrid& grid,
  const std::string& sourceName)
{
  const int pieces = controller->GetNumberOfProcesses();
  const int me = controller->GetLocalProcessId();
  Outgoing out;
  RunAgreed(controller, sourceName, [&] { out = Pack(read, grid, pieces, sourceName); });
  const int withMasses = read.Masses.empty() ? 0 : 1;
  int anyMasses = 0;
  controller->AllReduce(&withMasses, &anyMasses, 1, vtkCommunicator::MAX_OP);
  darksheet::ParticleSet received = darksheet::WithoutParticles(read);
  read = received; // the read particles are packed: release them before receiving

  // counts[s * P + d]: records piece s sends to piece d, known to every piece.
  std::vector<vtkIdType> counts(static_cast<std::size_t>(pieces) * pieces);
  controller->AllGather(out.Counts.data(), counts.data(), pieces);
  auto count = [&](int s, int d) { return counts[static_cast<std::size_t>(s) * pieces + d]; };
  std::vector<vtkIdType> receiveAt(pieces + 1, 0); // in records, by source
  vtkIdType largestPair = 0;
  for (int s = 0; s < pieces; ++s)
  {
    receiveAt[s + 1] = receiveAt[s] + count(s, me);
    for (int d = 0; d < pieces; ++d)
    {
      largestPair = std::max(largestPair, count(s, d));
    }
  }
  // Allocations may fail on one process only: agreed on, like every step that can fail.
  std::vector<char> bytes;
  RunAgreed(controller, sourceName,
    [&] { bytes.resize(RecordBytes * static_cast<std::size_t>(receiveAt[pieces])); });
  char unused = 0; // a valid buffer where nothing moves
  const vtkIdType rounds = (largestPair + RecordsPerRound - 1) / RecordsPerRound;
  std::vector<vtkIdType> lengths(pieces), offsets(pieces);
  for (vtkIdType round = 0; round < rounds; ++round)
  {
    const vtkIdType first = round * RecordsPerRound;
    for (int s = 0; s < pieces; ++s)
    {
      vtkIdType sendAt = 0, total = 0;
      for (int d = 0; d < pieces; ++d)
      {
        const vtkIdType records = std::clamp<vtkIdType>(count(s, d) - first, 0, RecordsPerRound);
        lengths[d] = static_cast<vtkIdType>(RecordBytes) * records;
        offsets[d] = static_cast<vtkIdType>(RecordBytes) * (sendAt + first);
        sendAt += count(s, d);
        total += records;
      }
      if (total == 0)
      {
        continue; // every piece sees the same counts, so all skip this collective together
      }
      char* into = lengths[me] > 0
        ? bytes.data() + RecordBytes * static_cast<std::size_t>(receiveAt[s] + first)
        : &unused;
      const char* from = s == me && !out.Bytes.empty() ? out.Bytes.data() : &unused;
      controller->GetCommunicator()->ScatterV(
        from, into, lengths.data(), offsets.data(), lengths[me], s);
    }
  }
  out.Bytes = std::vector<char>();
  RunAgreed(controller, sourceName, [&] { Unpack(bytes, anyMasses != 0, received); });
  return received;
}

void vtkLagrangianBlockExchange::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
