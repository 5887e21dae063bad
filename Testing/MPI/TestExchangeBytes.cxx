// vtkLagrangianBlockExchange::ExchangeBytes on the ranks of mpiexec: every process receives
// exactly what each process sent it, in order, for uneven sizes (zeros included), buffers
// split over many ScatterVs (limits down to 1 byte), nothing to send anywhere, and a
// shorter `outgoing` than there are processes. Each byte says who sent it to whom and where
// it was, so a part that arrives late, early, shifted or from the wrong source fails.
#include "vtkLagrangianBlockExchange.h"

#include "vtkMPIController.h"
#include "vtkNew.h"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace
{

char ByteOf(int source, int destination, std::size_t at)
{
  return static_cast<char>((source * 131 + destination * 31 + at * 7 + at / 251) & 0xff);
}

// Bytes process `source` sends to `destination` in a case (the same on every process).
using SizeRule = std::size_t (*)(int source, int destination, int processes);

std::size_t Uneven(int s, int d, int p)
{
  return static_cast<std::size_t>((s * 7 + d * 13 + p) % 11) * 5; // zeros included
}
std::size_t Nothing(int, int, int)
{
  return 0;
}
std::size_t OneSender(int s, int d, int p)
{
  return s == p / 2 ? 100000 + static_cast<std::size_t>(d) : 0; // many ScatterVs of one source
}
std::size_t ToOne(int, int d, int p)
{
  return d == p - 1 ? 3001 : 0;
}

// Runs one case; returns the number of wrong buffers here.
int RunCase(vtkMultiProcessController* controller, SizeRule sizes, std::size_t limit,
  bool shortOutgoing, const std::string& name)
{
  const int p = controller->GetNumberOfProcesses();
  const int me = controller->GetLocalProcessId();
  std::vector<std::vector<char>> outgoing(shortOutgoing ? (me % 2 ? 0 : p - 1) : p);
  for (int d = 0; d < static_cast<int>(outgoing.size()); ++d)
  {
    outgoing[d].resize(sizes(me, d, p));
    for (std::size_t i = 0; i < outgoing[d].size(); ++i)
    {
      outgoing[d][i] = ByteOf(me, d, i);
    }
  }
  const std::vector<std::vector<char>> incoming =
    vtkLagrangianBlockExchange::ExchangeBytes(controller, outgoing, limit);
  int wrong = 0;
  if (static_cast<int>(incoming.size()) != p)
  {
    std::printf("FAIL: %s: rank %d got %zu buffers, not %d\n", name.c_str(), me,
      incoming.size(), p);
    return 1;
  }
  for (int s = 0; s < p; ++s)
  {
    const bool sent = !shortOutgoing || (s % 2 == 0 && me < p - 1);
    const std::size_t expected = sent ? sizes(s, me, p) : 0;
    bool same = incoming[s].size() == expected;
    for (std::size_t i = 0; same && i < expected; ++i)
    {
      same = incoming[s][i] == ByteOf(s, me, i);
    }
    if (!same)
    {
      std::printf("FAIL: %s (limit %zu): rank %d from %d: %zu bytes, %zu expected or wrong "
                  "content\n",
        name.c_str(), limit, me, s, incoming[s].size(), expected);
      ++wrong;
    }
  }
  return wrong;
}

} // namespace

int main(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  int wrong = 0, cases = 0;
  const std::size_t byDefault = vtkLagrangianBlockExchange::DefaultBytesPerScatter;
  for (std::size_t limit : { std::size_t(1), std::size_t(3), std::size_t(64), byDefault })
  {
    wrong += RunCase(controller, Uneven, limit, false, "uneven sizes");
    wrong += RunCase(controller, Uneven, limit, true, "uneven sizes, short outgoing");
    wrong += RunCase(controller, Nothing, limit, false, "nothing to send");
    wrong += RunCase(controller, ToOne, limit, false, "all to the last rank");
    cases += 4;
  }
  for (std::size_t limit : { std::size_t(4096), std::size_t(99999), byDefault })
  {
    wrong += RunCase(controller, OneSender, limit, false, "one sender");
    ++cases;
  }
  int anyWrong = 0;
  controller->AllReduce(&wrong, &anyWrong, 1, vtkCommunicator::SUM_OP);
  if (controller->GetLocalProcessId() == 0 && anyWrong == 0)
  {
    std::printf("ExchangeBytes: %d cases on %d ranks, every buffer as sent\n", cases,
      controller->GetNumberOfProcesses());
  }
  controller->Finalize();
  return anyWrong == 0 ? 0 : 1;
}
