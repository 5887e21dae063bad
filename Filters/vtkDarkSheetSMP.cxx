#include "vtkDarkSheetSMP.h"

#include "vtkSMPTools.h"

#include "Core/Common/Parallel.h"

#include <string>

void vtkDarkSheetSMP::For(
  std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)
{
  if (std::string(vtkSMPTools::GetBackend()) == "Sequential")
  {
    darksheet::StdThreadParallelFor(count, body);
    return;
  }
  vtkSMPTools::For(
    0, static_cast<vtkIdType>(count), [&](vtkIdType begin, vtkIdType end) { body(begin, end); });
}
