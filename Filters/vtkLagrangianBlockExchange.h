/**
 * @class   vtkLagrangianBlockExchange
 * @brief   The collective steps of a distributed snapshot read: agreeing on failure,
 *          agreeing on the grid, and routing particles to the pieces that own their
 *          Lagrangian block.
 *
 * Every function here is collective over the controller: every process must call it, in
 * the same order, also when it has no particles or has failed. A step that throws on one
 * process is reported on all of them (RunAgreed), so that no process is left waiting in a
 * later collective. Pieces are the controller's processes: piece r of P is process r.
 *
 * The routing (Exchange) sends every particle to the piece owning its Lagrangian plane and,
 * when the plane is the first of its owner's slab, to the piece before it as that piece's
 * ghost plane (darksheet::DestinationsOfPlane), through ExchangeBytes.
 */
#ifndef vtkLagrangianBlockExchange_h
#define vtkLagrangianBlockExchange_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkObject.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

class vtkMultiProcessController;
namespace darksheet
{
struct ParticleSet;
struct LagrangianGrid;
}

class DARKSHEETFILTERS_EXPORT vtkLagrangianBlockExchange : public vtkObject
{
public:
  static vtkLagrangianBlockExchange* New();
  vtkTypeMacro(vtkLagrangianBlockExchange, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * Runs `step` here, then agrees with every process on whether it failed anywhere. When it
   * did, throws darksheet::Error on every process with the message of the lowest failing
   * process (a darksheet::Error's text, or "<sourceName>: out of memory ..." for
   * std::bad_alloc).
   */
  static void RunAgreed(vtkMultiProcessController* controller, const std::string& sourceName,
    const std::function<void()>& step);

  /// The sum and the minimum of a value over all processes.
  static std::uint64_t Sum(vtkMultiProcessController* controller, std::uint64_t value);
  static std::uint64_t Minimum(vtkMultiProcessController* controller, std::uint64_t value);

  /**
   * Routes the particles this process read to the pieces that need them and returns what
   * this piece received: exactly its block's particles when the snapshot is sound, with the
   * metadata of `read`. An ID outside `grid` anywhere fails on every process (RunAgreed).
   * `read`'s particle arrays are released on the way.
   */
  static darksheet::ParticleSet Exchange(vtkMultiProcessController* controller,
    darksheet::ParticleSet& read, const darksheet::LagrangianGrid& grid,
    const std::string& sourceName);

  /**
   * All-to-all of byte buffers: `outgoing[r]` goes to process r (the own one included; a
   * missing entry sends nothing) and the result's [s] is what process s sent here, in
   * order. Collective: every process calls it, also with nothing to send, and leaves it.
   * When a buffer cannot be allocated on some process, it throws std::bad_alloc on every
   * process before anything moves.
   *
   * vtkCommunicator has no all-to-all: the bytes move by ScatterVs from each process in
   * turn, each of at most `bytesPerScatter` bytes in all (clamped to
   * MaximumBytesPerScatter, since MPI's counts and offsets are 32-bit). The sender stages
   * one ScatterV's parts at a time, so the limit is also the extra memory it takes. (Used
   * by Exchange, and by the representation to move Lagrangian boxes to the ranks whose
   * bricks they meet.)
   */
  static std::vector<std::vector<char>> ExchangeBytes(vtkMultiProcessController* controller,
    const std::vector<std::vector<char>>& outgoing,
    std::size_t bytesPerScatter = DefaultBytesPerScatter);

  /// ExchangeBytes's bytes per ScatterV: by default 256 MiB, at most 1 GiB.
  static constexpr std::size_t DefaultBytesPerScatter = std::size_t(1) << 28;
  static constexpr std::size_t MaximumBytesPerScatter = std::size_t(1) << 30;

protected:
  vtkLagrangianBlockExchange() = default;
  ~vtkLagrangianBlockExchange() override = default;

private:
  vtkLagrangianBlockExchange(const vtkLagrangianBlockExchange&) = delete;
  void operator=(const vtkLagrangianBlockExchange&) = delete;
};

#endif
