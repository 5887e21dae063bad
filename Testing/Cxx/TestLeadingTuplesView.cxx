// vtkLeadingTuplesView: a view shares its owner's memory, keeps the owner alive exactly as
// long as it uses that memory (also past the owner's last other reference, and not after it
// reallocates), and copies arrays whose memory is not one block.
#include "vtkFloatArray.h"
#include "vtkLeadingTuplesView.h"
#include "vtkNew.h"
#include "vtkSOADataArrayTemplate.h"
#include "vtkSmartPointer.h"
#include "vtkTypeUInt64Array.h"

#include <gtest/gtest.h>

namespace
{

vtkSmartPointer<vtkFloatArray> Numbered(vtkIdType tuples)
{
  auto array = vtkSmartPointer<vtkFloatArray>::New();
  array->SetName("Points");
  array->SetNumberOfComponents(3);
  array->SetNumberOfTuples(tuples);
  for (vtkIdType v = 0; v < 3 * tuples; ++v)
  {
    array->SetValue(v, static_cast<float>(v) + 0.5f);
  }
  return array;
}

} // namespace

TEST(LeadingTuplesView, SharesTheMemoryAndOutlivesTheOwner)
{
  const std::size_t before = vtkLeadingTuplesView::NumberOfHeldOwners();
  auto owner = Numbered(10);
  const float* memory = owner->GetPointer(0);
  vtkSmartPointer<vtkDataArray> view = vtkLeadingTuplesView::Of(owner, 4);
  EXPECT_EQ(view->GetNumberOfTuples(), 4);
  EXPECT_EQ(view->GetNumberOfComponents(), 3);
  EXPECT_STREQ(view->GetName(), "Points");
  EXPECT_TRUE(vtkFloatArray::SafeDownCast(view) != nullptr);
  EXPECT_EQ(view->GetVoidPointer(0), memory);
  EXPECT_EQ(vtkLeadingTuplesView::NumberOfHeldOwners(), before + 1);
  owner = nullptr; // the view's reference keeps the memory
  for (vtkIdType v = 0; v < 12; ++v)
  {
    EXPECT_EQ(view->GetComponent(v / 3, v % 3), static_cast<float>(v) + 0.5f);
  }
  view = nullptr;
  EXPECT_EQ(vtkLeadingTuplesView::NumberOfHeldOwners(), before);
}

TEST(LeadingTuplesView, ReallocatingTheViewReleasesTheOwner)
{
  const std::size_t before = vtkLeadingTuplesView::NumberOfHeldOwners();
  auto owner = Numbered(10);
  vtkSmartPointer<vtkDataArray> view = vtkLeadingTuplesView::Of(owner, 4);
  view->Resize(1000); // memory of its own now: the owner is no longer needed
  EXPECT_NE(view->GetVoidPointer(0), owner->GetVoidPointer(0));
  EXPECT_EQ(vtkLeadingTuplesView::NumberOfHeldOwners(), before);
  EXPECT_EQ(view->GetComponent(3, 2), 11.5f) << "the values survive the reallocation";
  view->SetComponent(0, 0, -1.0f);
  EXPECT_EQ(owner->GetValue(0), 0.5f) << "the owner is not written through a reallocated view";
}

TEST(LeadingTuplesView, CopiesWhatIsNotOneBlockAndEmptyViews)
{
  const std::size_t before = vtkLeadingTuplesView::NumberOfHeldOwners();
  vtkNew<vtkSOADataArrayTemplate<float>> split;
  split->SetNumberOfComponents(2);
  split->SetNumberOfTuples(5);
  for (vtkIdType t = 0; t < 5; ++t)
  {
    split->SetTypedComponent(t, 0, static_cast<float>(t));
    split->SetTypedComponent(t, 1, static_cast<float>(-t));
  }
  vtkSmartPointer<vtkDataArray> copy = vtkLeadingTuplesView::Of(split, 3);
  ASSERT_EQ(copy->GetNumberOfTuples(), 3);
  EXPECT_EQ(copy->GetComponent(2, 0), 2.0f);
  EXPECT_EQ(copy->GetComponent(2, 1), -2.0f);
  vtkNew<vtkTypeUInt64Array> ids;
  ids->SetNumberOfTuples(3);
  EXPECT_EQ(vtkLeadingTuplesView::Of(ids, 0)->GetNumberOfTuples(), 0);
  EXPECT_EQ(vtkLeadingTuplesView::NumberOfHeldOwners(), before) << "copies hold no owner";
}
