// Level of detail of the Lagrangian box path on the exact CPU engine (the mapper's
// SetLagrangianBoxes, as the Phase Space Volume representation feeds it with BuildMesh
// off): at LodPixelError > 0 each box is drawn at its own level (Core/Mesh/BoxLod.h), so the
// frame differs from full resolution, and it is as close to full resolution as the grid's
// LOD frame of the same particles is (PSNRs compared); interactive frames coarsen the boxes
// too; a progressive still frame's background frame is the synchronous LOD frame, bit for
// bit. Full resolution of the boxes is the tets' full resolution.
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPhaseSpaceStillFrames.h"
#include "vtkPhaseSpaceVolumeMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianGrid.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>

namespace
{

const std::string Snapshot1 = std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_001.hdf5";

double Field(vtkDataObject* data, const char* name)
{
  auto* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(0, 0) : std::nan("");
}

vtkSmartPointer<vtkUnstructuredGrid> ReadMesh()
{
  vtkNew<vtkNBodySnapshotReader> reader;
  reader->SetFileName(Snapshot1.c_str());
  reader->Update();
  return reader->GetOutput();
}

/// The whole grid of the same snapshot as one slab cut into boxes of `edge` cells (what one
/// rank of the box path holds).
std::shared_ptr<const darksheet::LagrangianBoxSet> ReadBoxes(int edge)
{
  darksheet::ParticleSet particles = darksheet::ReadSnapshot(Snapshot1);
  const darksheet::LagrangianGrid grid =
    darksheet::SortIntoLagrangianOrder(particles, { 0, 0, 0 }, "snapshot_001");
  return std::make_shared<const darksheet::LagrangianBoxSet>(darksheet::BoxesOfBlock(
    reinterpret_cast<const float*>(particles.Positions.data()), grid,
    darksheet::WholeGridBlock(grid), particles.BoxSize, particles.ParticleMass, edge));
}

struct Scene
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkVolume> Volume;
  vtkNew<vtkPhaseSpaceVolumeMapper> Mapper;
  vtkNew<vtkVolumeProperty> Property;
  vtkNew<vtkUnstructuredGrid> Empty; // the box path's input: a piece without cells

  /// The tets of `mesh`, or (boxes set) the boxes, with `mesh`'s transfer function.
  Scene(vtkUnstructuredGrid* mesh, std::shared_ptr<const darksheet::LagrangianBoxSet> boxes)
  {
    this->Window->SetSize(128, 112);
    this->Window->SetMultiSamples(0);
    this->Window->OffScreenRenderingOn();
    this->Window->AddRenderer(this->Renderer);
    this->Renderer->SetBackground(0.0, 0.0, 0.0);
    if (boxes)
    {
      this->Mapper->SetInputData(this->Empty);
      this->Mapper->SetLagrangianBoxes(boxes, Field(mesh, "MeanDensity"));
    }
    else
    {
      this->Mapper->SetInputData(mesh);
    }
    this->Mapper->SetEngineToCPUExact();
    vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(
      this->Property, Field(mesh, "MeanDensity"), Field(mesh, "BoxSize") / 32.0);
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(this->Property);
    this->Renderer->AddVolume(this->Volume);
    // The oblique camera of the mapper's LOD test.
    const double box = Field(mesh, "BoxSize"), c = 0.5 * box;
    vtkCamera* camera = this->Renderer->GetActiveCamera();
    camera->SetFocalPoint(c, c, c);
    camera->SetPosition(c + 2.1 * box * std::cos(0.4), c + 1.3 * box * std::sin(0.4), c + 1.1 * box);
    camera->SetViewUp(0.0, 0.0, 1.0);
    camera->SetViewAngle(30.0);
    this->Renderer->ResetCameraClippingRange();
  }

  vtkSmartPointer<vtkImageData> Capture()
  {
    this->Window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(this->Window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->ShouldRerenderOff();
    grab->Update();
    return grab->GetOutput();
  }

  /// Boxes (or grid blocks) the last LOD frame drew per level, "a, b, c, d, e"; and their sum
  /// and how many were coarse.
  std::string Levels(vtkIdType& total, vtkIdType& coarse) const
  {
    std::string text;
    total = coarse = 0;
    for (int l = 0; l <= 4; ++l)
    {
      const vtkIdType n = this->Mapper->GetLastLodLevelCount(l);
      text += (l ? ", " : "") + std::to_string(n);
      total += n;
      coarse += l > 0 ? n : 0;
    }
    return text;
  }
};

struct Difference
{
  int Worst = 0;
  double PSNR = 0.0;
};

Difference Compare(vtkImageData* a, vtkImageData* b)
{
  auto* pa = static_cast<unsigned char*>(a->GetScalarPointer());
  auto* pb = static_cast<unsigned char*>(b->GetScalarPointer());
  const vtkIdType values = 3 * a->GetNumberOfPoints();
  double squared = 0.0;
  Difference d;
  for (vtkIdType v = 0; v < values; ++v)
  {
    const int diff = std::abs(int(pa[v]) - int(pb[v]));
    d.Worst = std::max(d.Worst, diff);
    squared += diff * diff;
  }
  const double mse = squared / values;
  d.PSNR = mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 99.0;
  return d;
}

bool SamePixels(vtkImageData* a, vtkImageData* b)
{
  return a->GetNumberOfPoints() == b->GetNumberOfPoints() &&
    std::memcmp(a->GetScalarPointer(), b->GetScalarPointer(), 3 * a->GetNumberOfPoints()) == 0;
}

} // namespace

TEST(BoxLevelOfDetail, StillFramesCoarsenTheBoxesAsTheGridLodDoes)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadMesh();
  const auto boxes = ReadBoxes(8);
  Scene tets(mesh, nullptr);
  Scene box(mesh, boxes);

  vtkSmartPointer<vtkImageData> full = tets.Capture();
  vtkSmartPointer<vtkImageData> boxFull = box.Capture();
  const double fullMs = box.Mapper->GetLastCPUMilliSeconds();
  ASSERT_STREQ(box.Mapper->GetLastError(), "");
  vtkIdType total = 0, coarse = 0;
  box.Levels(total, coarse);
  EXPECT_EQ(total, 0) << "a full-resolution frame reports no LOD levels";
  const Difference fullDifference = Compare(boxFull, full);
  EXPECT_LE(fullDifference.Worst, 1) << "full resolution: the boxes draw the tets";

  tets.Mapper->SetLodPixelError(16.0);
  box.Mapper->SetLodPixelError(16.0);
  vtkSmartPointer<vtkImageData> gridLod = tets.Capture();
  const double gridLodMs = tets.Mapper->GetLastCPUMilliSeconds();
  vtkIdType gridTotal = 0, gridCoarse = 0;
  const std::string gridLevels = tets.Levels(gridTotal, gridCoarse);
  vtkSmartPointer<vtkImageData> boxLod = box.Capture();
  const double boxLodMs = box.Mapper->GetLastCPUMilliSeconds();
  ASSERT_STREQ(box.Mapper->GetLastError(), "");
  EXPECT_EQ(box.Mapper->GetLastLodPixelError(), 16.0);
  const std::string boxLevels = box.Levels(total, coarse);

  const Difference boxToFull = Compare(boxLod, full);
  const Difference gridToFull = Compare(gridLod, full);
  std::printf("snapshot_001 at 128x112, LodPixelError 16: box blocks per level 0..4 %s (%lld "
              "blocks of %zu boxes), grid blocks per level %s\n",
    boxLevels.c_str(), static_cast<long long>(total), boxes->Boxes.size(), gridLevels.c_str());
  std::printf("box LOD vs full resolution %.2f dB (worst %d/255), grid LOD vs full %.2f dB "
              "(worst %d/255); box full vs tet full worst %d/255\n",
    boxToFull.PSNR, boxToFull.Worst, gridToFull.PSNR, gridToFull.Worst, fullDifference.Worst);
  std::printf("CPU frame times: boxes full %.1f ms, boxes LOD %.1f ms (first LOD frame: tree "
              "and mesh built), grid LOD %.1f ms\n",
    fullMs, boxLodMs, gridLodMs);
  EXPECT_GE(total, static_cast<vtkIdType>(boxes->Boxes.size())) << "every box drawn";
  EXPECT_GT(coarse, 0) << "some boxes coarsened";
  EXPECT_GT(boxToFull.Worst, 1) << "the LOD frame must be coarser than full resolution";
  EXPECT_GE(boxToFull.PSNR, gridToFull.PSNR - 0.5) << "as close to full resolution as the "
                                                      "grid LOD";
  EXPECT_GT(boxToFull.PSNR, 25.0);

  // The same view again: the same selection, a cached image, the same pixels.
  box.Renderer->GetActiveCamera()->Azimuth(0.0);
  vtkSmartPointer<vtkImageData> again = box.Capture();
  EXPECT_TRUE(SamePixels(again, boxLod));
  // Timing of a LOD frame once the tree exists (a new view, so it renders).
  box.Renderer->GetActiveCamera()->Azimuth(1.0);
  box.Capture();
  const double boxLodWarmMs = box.Mapper->GetLastCPUMilliSeconds();
  box.Mapper->SetLodPixelError(0.0);
  box.Capture();
  const double fullWarmMs = box.Mapper->GetLastCPUMilliSeconds();
  std::printf("next view: boxes LOD %.1f ms, boxes full %.1f ms\n", boxLodWarmMs, fullWarmMs);

  // Boxes of the grid LOD's root size (16 cells) are its roots: the same selection, the
  // same tets (Core/Mesh/BoxLod.h), the same image bit for bit.
  Scene box16(mesh, ReadBoxes(16));
  box16.Mapper->SetLodPixelError(16.0);
  vtkSmartPointer<vtkImageData> box16Lod = box16.Capture();
  ASSERT_STREQ(box16.Mapper->GetLastError(), "");
  const std::string box16Levels = box16.Levels(total, coarse);
  std::printf("16^3 boxes: blocks per level %s\n", box16Levels.c_str());
  EXPECT_EQ(box16Levels, gridLevels);
  EXPECT_TRUE(SamePixels(box16Lod, gridLod)) << "16^3 boxes draw the grid LOD's frame";
}

// A pixel error no coarse cell meets keeps every block at full resolution: the frame draws
// the boxes themselves (no explicit LOD mesh), the full-resolution image bit for bit.
TEST(BoxLevelOfDetail, NoCoarseBlockDrawsTheBoxes)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadMesh();
  const auto boxes = ReadBoxes(8);
  Scene box(mesh, boxes);
  vtkSmartPointer<vtkImageData> full = box.Capture();
  box.Mapper->SetLodPixelError(0.01);
  vtkSmartPointer<vtkImageData> fine = box.Capture();
  ASSERT_STREQ(box.Mapper->GetLastError(), "");
  vtkIdType total = 0, coarse = 0;
  const std::string levels = box.Levels(total, coarse);
  std::printf("LodPixelError 0.01: blocks per level %s\n", levels.c_str());
  EXPECT_GT(total, 0);
  EXPECT_EQ(coarse, 0);
  EXPECT_TRUE(SamePixels(fine, full));
}

// Interactive frames (a high DesiredUpdateRate) use InteractiveLodPixelError: the boxes
// coarsen without any still LodPixelError.
TEST(BoxLevelOfDetail, InteractiveFramesCoarsenTheBoxes)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadMesh();
  Scene box(mesh, ReadBoxes(8));
  box.Mapper->SetInteractiveImageReduction(1);
  box.Mapper->SetInteractiveLodPixelError(16.0);
  box.Window->SetDesiredUpdateRate(15.0);
  box.Capture();
  ASSERT_STREQ(box.Mapper->GetLastError(), "");
  EXPECT_EQ(box.Mapper->GetLastLodPixelError(), 16.0);
  vtkIdType total = 0, coarse = 0;
  const std::string levels = box.Levels(total, coarse);
  std::printf("interactive frame: boxes per level %s\n", levels.c_str());
  EXPECT_GT(coarse, 0);
  box.Window->SetDesiredUpdateRate(0.0001);
  box.Capture();
  box.Levels(total, coarse);
  EXPECT_EQ(total, 0) << "the still frame is full resolution again";
}

// A progressive still frame with box LOD: the coarse picture at once, then the background
// frame, which is the synchronous LOD frame bit for bit.
TEST(BoxLevelOfDetail, ProgressiveStillFrameEqualsTheSynchronousLodFrame)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadMesh();
  const auto boxes = ReadBoxes(8);
  Scene synchronous(mesh, boxes);
  synchronous.Mapper->SetLodPixelError(16.0);
  vtkSmartPointer<vtkImageData> expected = synchronous.Capture();

  vtkPhaseSpaceStillFrames::SetProgressive(true);
  Scene progressive(mesh, boxes);
  progressive.Mapper->SetLodPixelError(16.0);
  const vtkTypeUInt64 before = vtkPhaseSpaceStillFrames::GetFinishedCount();
  progressive.Capture();
  EXPECT_FALSE(progressive.Mapper->GetLastFrameFinal());
  bool finished = false;
  for (int i = 0; i < 12000 && !finished; ++i)
  {
    finished = vtkPhaseSpaceStillFrames::GetFinishedCount() > before;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(finished) << "the background frame never finished";
  vtkSmartPointer<vtkImageData> shown = progressive.Capture();
  EXPECT_TRUE(progressive.Mapper->GetLastFrameFinal());
  EXPECT_TRUE(SamePixels(shown, expected));
  EXPECT_STREQ(progressive.Mapper->GetLastError(), "");
  vtkPhaseSpaceStillFrames::SetProgressive(false);
}
