/**
 * @class   vtkDarkSheetSMP
 * @brief   DarkSheet's core loops on VTK's SMP backend.
 *
 * The core (Core/Common/Parallel.h) takes a parallel-for from its host. Inside ParaView
 * this one runs it on vtkSMPTools, so that ParaView's thread settings apply. Debian's
 * ParaView starts with the Sequential backend unless VTK_SMP_BACKEND_IN_USE is set; then
 * the core's own std::thread executor keeps the loops parallel.
 */
#ifndef vtkDarkSheetSMP_h
#define vtkDarkSheetSMP_h

#include "DarkSheetFiltersModule.h" // for export macro

#include <cstddef>    // for std::size_t
#include <functional> // for std::function

struct DARKSHEETFILTERS_EXPORT vtkDarkSheetSMP
{
  /// Runs body(begin, end) over disjoint chunks covering [0, count), possibly concurrently
  /// (darksheet::ParallelFor).
  static void For(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body);
};

#endif
