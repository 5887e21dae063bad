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

// Packs every particle of `read` once per piece that needs it: [d] holds piece d's records,
// in the order of the read.
std::vector<std::vector<char>> Pack(const darksheet::ParticleSet& read,
  const darksheet::LagrangianGrid& grid, int pieces, const std::string& sourceName)
{
  const std::size_t plane = static_cast<std::size_t>(grid.Dims[1]) * grid.Dims[2];
  std::vector<darksheet::PlaneDestinations> to(read.Size());
  std::vector<std::size_t> counts(pieces, 0);
  for (std::size_t p = 0; p < read.Size(); ++p)
  {
    const auto i =
      static_cast<int>(darksheet::LagrangianIndexOfId(read.IDs[p], grid, sourceName) / plane);
    to[p] = darksheet::DestinationsOfPlane(i, grid.Dims[0], pieces);
    ++counts[to[p].Owner];
    if (to[p].GhostOwner >= 0)
    {
      ++counts[to[p].GhostOwner];
    }
  }
  std::vector<std::vector<char>> out(pieces);
  for (int d = 0; d < pieces; ++d)
  {
    out[d].resize(RecordBytes * counts[d]);
  }
  std::vector<std::size_t> next(pieces, 0);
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
      char* record = out[d].data() + RecordBytes * next[d]++;
      std::memcpy(record + PositionAt, &read.Positions[p].x, 12);
      std::memcpy(record + VelocityAt, read.Velocities.empty() ? &still.x : &read.Velocities[p].x, 12);
      std::memcpy(record + IdAt, &read.IDs[p], 8);
      std::memcpy(record + MassAt, &mass, 4);
    }
  }
  return out;
}

// One ScatterV of an ExchangeBytes: what its source sends to each process (bytes from
// `First[d]` of the source's buffer for d), at most a limit in all.
struct ScatterStep
{
  std::vector<vtkIdType> First, Lengths;
  vtkIdType Total = 0;
};

// The ScatterVs that move row `source` of `counts` (bytes per destination; the source's
// own part is not sent), each of at most `limit` bytes, destinations in order. Every
// process computes the same steps from the same counts, so all take part in each.
std::vector<ScatterStep> ScheduleOfSource(
  const std::vector<vtkIdType>& counts, int source, int processes, vtkIdType limit)
{
  std::vector<ScatterStep> steps;
  std::vector<vtkIdType> sent(processes, 0);
  int d = 0;
  for (;;)
  {
    while (d < processes && (d == source || sent[d] == counts[source * processes + d]))
    {
      ++d;
    }
    if (d == processes)
    {
      return steps;
    }
    ScatterStep step;
    step.First = sent;
    step.Lengths.assign(processes, 0);
    for (int e = d; e < processes && step.Total < limit; ++e)
    {
      if (e != source)
      {
        const vtkIdType take =
          std::min(counts[source * processes + e] - sent[e], limit - step.Total);
        step.Lengths[e] = take;
        sent[e] += take;
        step.Total += take;
      }
    }
    steps.push_back(std::move(step));
  }
}

void Unpack(const std::vector<std::vector<char>>& bySource, bool withMasses,
  darksheet::ParticleSet& into)
{
  std::size_t n = 0;
  for (const auto& bytes : bySource)
  {
    n += bytes.size() / RecordBytes;
  }
  into.Allocate(n, withMasses);
  std::size_t p = 0;
  for (const auto& bytes : bySource)
  {
    for (std::size_t r = 0; r < bytes.size() / RecordBytes; ++r, ++p)
    {
      const char* record = bytes.data() + RecordBytes * r;
      std::memcpy(&into.Positions[p].x, record + PositionAt, 12);
      std::memcpy(&into.Velocities[p].x, record + VelocityAt, 12);
      std::memcpy(&into.IDs[p], record + IdAt, 8);
      if (withMasses)
      {
        std::memcpy(&into.Masses[p], record + MassAt, 4);
      }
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
  std::vector<std::vector<char>> outgoing;
  RunAgreed(controller, sourceName, [&] { outgoing = Pack(read, grid, pieces, sourceName); });
  const int withMasses = read.Masses.empty() ? 0 : 1;
  int anyMasses = 0;
  controller->AllReduce(&withMasses, &anyMasses, 1, vtkCommunicator::MAX_OP);
  darksheet::ParticleSet received = darksheet::WithoutParticles(read);
  read = received; // the read particles are packed: release them before receiving
  std::vector<std::vector<char>> incoming;
  RunAgreed(controller, sourceName, [&] { incoming = ExchangeBytes(controller, outgoing); });
  outgoing = std::vector<std::vector<char>>();
  RunAgreed(controller, sourceName, [&] { Unpack(incoming, anyMasses != 0, received); });
  return received;
}

std::vector<std::vector<char>> vtkLagrangianBlockExchange::ExchangeBytes(
  vtkMultiProcessController* controller, const std::vector<std::vector<char>>& outgoing,
  std::size_t bytesPerScatter)
{
  const int processes = controller->GetNumberOfProcesses();
  const int me = controller->GetLocalProcessId();
  // counts[s * P + d]: bytes process s sends to process d, known to every process. A
  // missing `outgoing` entry sends nothing.
  std::vector<vtkIdType> mine(processes, 0);
  for (int d = 0; d < processes && d < static_cast<int>(outgoing.size()); ++d)
  {
    mine[d] = static_cast<vtkIdType>(outgoing[d].size());
  }
  std::vector<vtkIdType> counts(static_cast<std::size_t>(processes) * processes);
  controller->AllGather(mine.data(), counts.data(), processes);
  const vtkIdType limit =
    static_cast<vtkIdType>(std::clamp<std::size_t>(bytesPerScatter, 1, MaximumBytesPerScatter));
  std::vector<std::vector<ScatterStep>> schedule(processes);
  for (int s = 0; s < processes; ++s)
  {
    schedule[s] = ScheduleOfSource(counts, s, processes, limit);
  }

  // Every buffer is allocated before the first ScatterV, and a failure anywhere is agreed
  // on: a process that ran out of memory half-way would leave the others in a ScatterV.
  std::vector<std::vector<char>> incoming(processes);
  std::vector<char> staging;
  int failed = 0;
  try
  {
    for (int s = 0; s < processes; ++s)
    {
      incoming[s].resize(static_cast<std::size_t>(counts[static_cast<std::size_t>(s) * processes + me]));
    }
    vtkIdType largestStep = 0;
    for (const ScatterStep& step : schedule[me])
    {
      largestStep = std::max(largestStep, step.Total);
    }
    staging.resize(static_cast<std::size_t>(largestStep));
  }
  catch (const std::bad_alloc&)
  {
    failed = 1;
  }
  int anyFailed = 0;
  controller->AllReduce(&failed, &anyFailed, 1, vtkCommunicator::MAX_OP);
  if (anyFailed)
  {
    throw std::bad_alloc();
  }
  if (me < static_cast<int>(outgoing.size()))
  {
    incoming[me] = outgoing[me]; // the own part does not go through MPI
  }

  // vtkCommunicator has no all-to-all: one ScatterV per step of each source. A step's
  // parts are staged in one buffer so that its offsets stay below MPI's 32-bit limit.
  char unused = 0; // a valid buffer where nothing moves
  std::vector<vtkIdType> offsets(processes);
  for (int s = 0; s < processes; ++s)
  {
    for (ScatterStep& step : schedule[s]) // ScatterV takes non-const lengths
    {
      vtkIdType at = 0;
      for (int d = 0; d < processes; ++d)
      {
        offsets[d] = at;
        if (s == me && step.Lengths[d] > 0)
        {
          std::memcpy(staging.data() + at, outgoing[d].data() + step.First[d],
            static_cast<std::size_t>(step.Lengths[d]));
        }
        at += step.Lengths[d];
      }
      char* into = step.Lengths[me] > 0 ? incoming[s].data() + step.First[me] : &unused;
      const char* from = s == me ? staging.data() : &unused;
      controller->GetCommunicator()->ScatterV(
        from, into, step.Lengths.data(), offsets.data(), step.Lengths[me], s);
    }
  }
  return incoming;
}

void vtkLagrangianBlockExchange::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
