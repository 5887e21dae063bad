// The exact reference renderer through its VTK adapter, on real and synthetic meshes:
// mass conservation of the column-density image, the Zel'dovich pancake against its
// analytic multi-stream density, and a regression image of the real z = 0 snapshot.
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPNGReader.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPointData.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeProperty.h"
#include "vtkZeldovichSource.h"

#include "Core/ICs/ZeldovichGenerator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace
{

const std::string DataDir = DARKSHEET_TEST_DATA_DIR;

double Field(vtkDataObject* data, const char* name, int index = 0)
{
  auto* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(index, 0) : std::nan("");
}

double SumColumnMass(vtkImageData* image)
{
  vtkDataArray* column = image->GetPointData()->GetArray("ColumnDensity");
  double sum = 0.0;
  for (vtkIdType p = 0; p < column->GetNumberOfTuples(); ++p)
  {
    sum += column->GetTuple1(p);
  }
  return sum * Field(image, "PixelArea");
}

vtkSmartPointer<vtkUnstructuredGrid> ReadSnapshot(const std::string& relative)
{
  vtkNew<vtkNBodySnapshotReader> reader;
  reader->SetFileName((DataDir + "/" + relative).c_str());
  reader->Update();
  return reader->GetOutput();
}

} // namespace

TEST(ReferenceRendering, ColumnDensityConservesMassOfRealSnapshot)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot("gadget4-n32/hdf5/snapshot_003.hdf5");
  ASSERT_GT(mesh->GetNumberOfCells(), 0);
  const double totalMass = 32768 * Field(mesh, "ParticleMass");
  const double box = Field(mesh, "BoxSize");
  // Oblique parallel views that contain the whole mesh, at odd image sizes.
  const double directions[3][3] = { { 0.0, 0.0, 1.0 }, { 0.3, -0.5, 0.81 }, { -0.7, 0.2, -0.4 } };
  for (const auto& d : directions)
  {
    vtkNew<vtkCamera> camera;
    const double c = 0.5 * box;
    camera->SetFocalPoint(c, c, c);
    camera->SetPosition(c + 3 * box * d[0], c + 3 * box * d[1], c + 3 * box * d[2]);
    camera->SetViewUp(d[2] == 0.0 ? 0.0 : 1.0, 0.0, d[2] == 0.0 ? 1.0 : 0.0);
    camera->OrthogonalizeViewUp();
    camera->ParallelProjectionOn();
    camera->SetParallelScale(1.1 * box);
    vtkNew<vtkPhaseSpaceReferenceRenderer> renderer;
    renderer->SetInputData(mesh);
    renderer->SetCamera(camera);
    renderer->SetMode(vtkPhaseSpaceReferenceRenderer::ColumnDensity);
    renderer->SetImageSize(97, 83);
    renderer->Update();
    const double mass = SumColumnMass(renderer->GetOutput());
    EXPECT_NEAR(mass / totalMass, 1.0, 1e-5) << "direction " << d[0] << " " << d[1] << " " << d[2];
  }
}

// Column density of the plane-wave pancake seen along z, folded periodically in x, against
// the exact pixel average of the analytic multi-stream density. The mesh interpolates the
// Lagrangian map linearly, so the error should fall roughly as the square of the spacing.
double PancakeColumnError(int n, double amplitude)
{
  vtkNew<vtkZeldovichSource> source;
  source->SetMode(vtkZeldovichSource::Pancake);
  source->SetGridSize(n);
  source->SetBoxSize(1000.0);
  source->SetPancakeAmplitude(amplitude);
  source->Update();
  vtkUnstructuredGrid* mesh = source->GetOutput();
  const double L = 1000.0;
  const int pixelsPerBox = 64;
  const double s = L / pixelsPerBox;
  // x in [-L/4, 5L/4] (96 pixels) so every periodic copy is seen; y rows inside (0, L).
  vtkNew<vtkCamera> camera;
  camera->ParallelProjectionOn();
  camera->SetFocalPoint(0.5 * L, 0.5 * L, 0.5 * L);
  camera->SetPosition(0.5 * L, 0.5 * L, 2.5 * L);
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetParallelScale(8 * s);
  vtkNew<vtkPhaseSpaceReferenceRenderer> renderer;
  renderer->SetInputData(mesh);
  renderer->SetCamera(camera);
  renderer->SetMode(vtkPhaseSpaceReferenceRenderer::ColumnDensity);
  renderer->SetImageSize(96, 16);
  renderer->Update();
  vtkDataArray* column = renderer->GetOutput()->GetPointData()->GetArray("ColumnDensity");
  const double meanColumn = Field(mesh, "MeanDensity") * L;
  double errorSum = 0.0, norm = 0.0;
  for (int row = 0; row < 16; ++row)
  {
    std::vector<double> folded(pixelsPerBox, 0.0);
    for (int px = 0; px < 96; ++px)
    {
      folded[(px - 16 + pixelsPerBox) % pixelsPerBox] += column->GetTuple1(row * 96 + px);
    }
    for (int i = 0; i < pixelsPerBox; ++i)
    {
      const double exact =
        meanColumn * darksheet::PancakeMeanDensity(i * s, (i + 1) * s, amplitude, L);
      errorSum += std::abs(folded[i] - exact);
      norm += exact;
    }
  }
  return errorSum / norm;
}

TEST(ReferenceRendering, PancakeMatchesAnalyticMultiStreamDensity)
{
  const double amplitude = 2.0; // three streams between the caustics
  double previous = 1.0;
  for (int n : { 16, 32, 64 })
  {
    const double error = PancakeColumnError(n, amplitude);
    std::printf("pancake A = %.1f, n = %3d: relative L1 error of the column density %.3e\n",
      amplitude, n, error);
    EXPECT_LT(error, 0.6 * previous) << "n = " << n << " did not converge";
    previous = error;
  }
  // Stated tolerance at n = 64: below 1 %.
  EXPECT_LT(previous, 0.01);
}

// The real z = 0 snapshot with DarkSheet's default log transfer function, compared with a
// baseline that was checked by eye. The renderer is deterministic (bit-identical for any
// thread count), so only compiler/libm rounding may differ between machines: at most 2
// levels of 255 on any channel, on all but 0.1 % of pixels.
TEST(ReferenceRendering, RegressionImageOfRealSnapshot)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot("gadget4-n32/hdf5/snapshot_003.hdf5");
  const double box = Field(mesh, "BoxSize");
  vtkNew<vtkCamera> camera;
  const double c = 0.5 * box;
  camera->SetFocalPoint(c, c, c);
  camera->SetPosition(c + 1.7 * box, c + 1.2 * box, c + 1.4 * box);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetViewAngle(30.0);
  vtkNew<vtkVolumeProperty> property;
  vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(
    property, Field(mesh, "MeanDensity"), box / 32.0);
  vtkNew<vtkPhaseSpaceReferenceRenderer> renderer;
  renderer->SetInputData(mesh);
  renderer->SetCamera(camera);
  renderer->SetVolumeProperty(property);
  renderer->SetImageSize(256, 256);
  renderer->Update();
  const std::string output =
    DARKSHEET_TEST_OUTPUT_DIR "/ReferenceRendering.RegressionImageOfRealSnapshot.png";
  ASSERT_TRUE(renderer->WritePNG(output.c_str()));
  const std::string baseline =
    DataDir + "/Baseline/ReferenceRendering.RegressionImageOfRealSnapshot.png";
  ASSERT_TRUE(std::filesystem::exists(baseline))
    << "no baseline; the test image is " << output << " (look at it before committing it)";
  vtkNew<vtkPNGReader> a, b;
  a->SetFileName(output.c_str());
  b->SetFileName(baseline.c_str());
  a->Update();
  b->Update();
  auto* pa = vtkUnsignedCharArray::SafeDownCast(a->GetOutput()->GetPointData()->GetScalars());
  auto* pb = vtkUnsignedCharArray::SafeDownCast(b->GetOutput()->GetPointData()->GetScalars());
  ASSERT_EQ(pa->GetNumberOfValues(), pb->GetNumberOfValues());
  vtkIdType bad = 0;
  int worst = 0;
  for (vtkIdType p = 0; p < pa->GetNumberOfTuples(); ++p)
  {
    int diff = 0;
    for (int ch = 0; ch < 3; ++ch)
    {
      diff =
        std::max(diff, std::abs(int(pa->GetValue(3 * p + ch)) - int(pb->GetValue(3 * p + ch))));
    }
    worst = std::max(worst, diff);
    bad += diff > 2;
  }
  std::printf("regression: worst channel difference %d/255, %lld pixels over 2/255\n", worst,
    static_cast<long long>(bad));
  EXPECT_LE(bad, pa->GetNumberOfTuples() / 1000);
}
