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
 * ghost plane (darksheet::DestinationsOfPlane). vtkCommunicator has no all-to-all, so it
 * is one ScatterV per source process, in rounds of at most 1 GiB per pair (MPI counts are
 * 32-bit).
 */
#ifndef vtkLagrangianBlockExchange_h
#define vtkLagrangianBlockExchange_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkObject.h"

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
   * All-to-all of byte buffers: `outgoing[r]` goes to process r (the own one included) and
   * the result's [s] is what process s sent here. Collective; the rounds and size limits
   * of Exchange. (Used by Exchange, and by the representation to move Lagrangian boxes to
   * the ranks whose bricks they meet.)
   */
  static std::vector<std::vector<char>> ExchangeBytes(
    vtkMultiProcessController* controller, const std::vector<std::vector<char>>& outgoing);

protected:
  vtkLagrangianBlockExchange() = default;
  ~vtkLagrangianBlockExchange() override = default;

private:
  vtkLagrangianBlockExchange(const vtkLagrangianBlockExchange&) = delete;
  void operator=(const vtkLagrangianBlockExchange&) = delete;
};

#endif
