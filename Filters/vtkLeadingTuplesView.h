/**
 * @class   vtkLeadingTuplesView
 * @brief   An array that is the first tuples of another, sharing its memory.
 *
 * VTK arrays own their memory or borrow it without a lifetime; this makes an array whose
 * values are the first tuples of `owner` without copying them, and keeps `owner` alive for
 * as long as the view uses that memory (VTK calls the view's free function when the view
 * is deleted or reallocates). The reader's Particles output is such a view of the
 * Lagrangian particle piece's first points (its owned particles, before the ghost plane),
 * so that the particles are held once.
 */
#ifndef vtkLeadingTuplesView_h
#define vtkLeadingTuplesView_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkObject.h"
#include "vtkSmartPointer.h" // for the returned array

class vtkDataArray;

class DARKSHEETFILTERS_EXPORT vtkLeadingTuplesView : public vtkObject
{
public:
  static vtkLeadingTuplesView* New();
  vtkTypeMacro(vtkLeadingTuplesView, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * An array of `owner`'s type, name and components whose `tuples` tuples are `owner`'s
   * first ones, in `owner`'s memory (0 <= tuples <= owner's tuples). An array whose memory
   * is not one contiguous block of values (not vtkAOSDataArrayTemplate) is copied instead.
   */
  static vtkSmartPointer<vtkDataArray> Of(vtkDataArray* owner, vtkIdType tuples);

  /// How many owners views keep alive now (for tests: 0 once every view is gone).
  static std::size_t NumberOfHeldOwners();

protected:
  vtkLeadingTuplesView() = default;
  ~vtkLeadingTuplesView() override = default;

private:
  vtkLeadingTuplesView(const vtkLeadingTuplesView&) = delete;
  void operator=(const vtkLeadingTuplesView&) = delete;
};

#endif
