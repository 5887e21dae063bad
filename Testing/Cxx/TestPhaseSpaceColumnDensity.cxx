// The GPU mass map (vtkPhaseSpaceColumnDensity) against the exact CPU reference's
// column density for the same parallel view: total mass and per-pixel agreement.
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPhaseSpaceColumnDensity.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPointData.h"
#include "vtkUnstructuredGrid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace
{

double Field(vtkDataObject* data, const char* name, int index = 0)
{
  auto* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(index, 0) : std::nan("");
}

} // namespace

TEST(PhaseSpaceColumnDensity, MatchesReferenceAndConservesMass)
{
  vtkNew<vtkNBodySnapshotReader> reader;
  const std::string file = DARKSHEET_TEST_DATA_DIR "/gadget4-n32/hdf5/snapshot_003.hdf5";
  reader->SetFileName(file.c_str());
  reader->Update();
  vtkUnstructuredGrid* mesh = reader->GetOutput();
  const double totalMass = 32768 * Field(mesh, "ParticleMass");

  vtkNew<vtkPhaseSpaceColumnDensity> gpu;
  gpu->SetInputData(mesh);
  gpu->SetViewDirection(0.2, -0.3, -1.0);
  gpu->SetResolution(48, 40);
  gpu->Update();
  vtkImageData* map = gpu->GetOutput();
  ASSERT_EQ(map->GetNumberOfPoints(), 48 * 40);
  const double massInView = Field(map, "MassInView");
  std::printf("GPU mass map: mass in view / mesh mass - 1 = %.3e\n", massInView / totalMass - 1.0);
  EXPECT_NEAR(massInView / totalMass, 1.0, 1e-6);

  // The same view for the reference: the filter's frame from its field data.
  const double pixel = std::sqrt(Field(map, "PixelArea"));
  vtkNew<vtkCamera> camera;
  camera->ParallelProjectionOn();
  double centre[3], d[3], up[3];
  for (int a = 0; a < 3; ++a)
  {
    centre[a] = Field(map, "ImageCentre", a);
    d[a] = Field(map, "ViewDirection", a);
    up[a] = Field(map, "ImageUp", a);
  }
  camera->SetFocalPoint(centre);
  camera->SetPosition(centre[0] - 1e5 * d[0], centre[1] - 1e5 * d[1], centre[2] - 1e5 * d[2]);
  camera->SetViewUp(up);
  camera->SetParallelScale(0.5 * pixel * 40);
  vtkNew<vtkPhaseSpaceReferenceRenderer> reference;
  reference->SetInputData(mesh);
  reference->SetCamera(camera);
  reference->SetMode(vtkPhaseSpaceReferenceRenderer::ColumnDensity);
  reference->SetImageSize(48, 40);
  reference->Update();
  vtkDataArray* expected = reference->GetOutput()->GetPointData()->GetArray("ColumnDensity");
  vtkDataArray* got = map->GetPointData()->GetArray("ColumnDensity");
  double l2 = 0.0, norm = 0.0, peak = 0.0, worst = 0.0;
  for (vtkIdType p = 0; p < got->GetNumberOfTuples(); ++p)
  {
    const double e = expected->GetTuple1(p);
    l2 += (got->GetTuple1(p) - e) * (got->GetTuple1(p) - e);
    norm += e * e;
    peak = std::max(peak, std::abs(e));
    worst = std::max(worst, std::abs(got->GetTuple1(p) - e));
  }
  const double relativeL2 = std::sqrt(l2 / norm);
  std::printf("GPU mass map vs reference: relative L2 %.3e, per pixel max %.3e of the peak\n",
    relativeL2, worst / peak);
  EXPECT_LT(relativeL2, 1e-3);
  // Measured 1.4e-4 of the peak: the reference's frame is rebuilt here from the filter's
  // field data through vtkCamera, not the filter's own; with identical frames the engine's
  // pass agrees to float rounding (4e-8, Testing/Engine/GL/TestGLColumnMass.cxx).
  EXPECT_LT(worst / peak, 1e-3);
}
