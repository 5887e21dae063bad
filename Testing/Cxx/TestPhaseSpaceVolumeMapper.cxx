// The GPU mapper (Engine = GPU) inside a real VTK render window (Xvfb + llvmpipe in CI), judged
// against the exact CPU reference renderer: real and synthetic meshes, several cameras, both the
// Lagrangian (particles-only) and the generic (connectivity) geometry path, an opaque
// object in front of the volume, repeated renders and resizes, and a regression image.
#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPNGWriter.h"
#include "vtkPhaseSpaceCoreBridge.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPhaseSpaceVolumeMapper.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlaneSource.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkTesting.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace
{

const std::string DataDir = DARKSHEET_TEST_DATA_DIR;
const std::string OutputDir = DARKSHEET_TEST_OUTPUT_DIR;

double Field(vtkDataObject* data, const char* name, int index = 0)
{
  auto* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(index, 0) : std::nan("");
}

vtkSmartPointer<vtkUnstructuredGrid> ReadSnapshot(int number)
{
  vtkNew<vtkNBodySnapshotReader> reader;
  const std::string file =
    DataDir + "/gadget4-n32/hdf5/snapshot_00" + std::to_string(number) + ".hdf5";
  reader->SetFileName(file.c_str());
  reader->Update();
  return reader->GetOutput();
}

// The same mesh without the Lagrangian field data, so the mapper must use the connectivity.
vtkSmartPointer<vtkUnstructuredGrid> WithoutLagrangianFieldData(vtkUnstructuredGrid* mesh)
{
  auto copy = vtkSmartPointer<vtkUnstructuredGrid>::New();
  copy->ShallowCopy(mesh);
  vtkNew<vtkFieldData> empty;
  copy->SetFieldData(empty);
  return copy;
}

struct Scene
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkVolume> Volume;
  vtkNew<vtkPhaseSpaceVolumeMapper> Mapper;
  vtkNew<vtkVolumeProperty> Property;

  // `look` supplies the transfer function's mean density and spacing (its field data).
  Scene(vtkUnstructuredGrid* mesh, int width, int height, vtkUnstructuredGrid* look = nullptr)
  {
    look = look ? look : mesh;
    this->Window->SetSize(width, height);
    this->Window->SetMultiSamples(0);
    this->Window->OffScreenRenderingOn();
    this->Window->AddRenderer(this->Renderer);
    this->Renderer->SetBackground(0.0, 0.0, 0.0);
    this->Mapper->SetInputData(mesh);
    // The tests are the GPU engine's but for the CPUEngine ones at the end, which set it:
    // Automatic would take the CPU engine on llvmpipe.
    this->Mapper->SetEngineToGPU();
    vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(
      this->Property, Field(look, "MeanDensity"), Field(look, "BoxSize") / 32.0);
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(this->Property);
    this->Renderer->AddVolume(this->Volume);
  }

  vtkSmartPointer<vtkImageData> Capture()
  {
    this->Window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(this->Window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkSmartPointer<vtkImageData> image = grab->GetOutput();
    return image;
  }
};

// The reference image for the scene's camera, as 8-bit RGB over a black background.
vtkSmartPointer<vtkImageData> ReferenceImage(Scene& scene, vtkUnstructuredGrid* mesh)
{
  vtkNew<vtkPhaseSpaceReferenceRenderer> reference;
  reference->SetInputData(mesh);
  reference->SetCamera(scene.Renderer->GetActiveCamera());
  reference->SetVolumeProperty(scene.Property);
  const int* size = scene.Window->GetSize();
  reference->SetImageSize(size[0], size[1]);
  reference->Update();
  vtkImageData* rgba = reference->GetOutput();
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(size[0], size[1], 1);
  image->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* out = static_cast<unsigned char*>(image->GetScalarPointer());
  vtkDataArray* in = rgba->GetPointData()->GetArray("RGBA");
  for (vtkIdType p = 0; p < in->GetNumberOfTuples(); ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      out[3 * p + c] = static_cast<unsigned char>(
        std::lround(255.0 * std::min(1.0, std::max(0.0, in->GetComponent(p, c)))));
    }
  }
  return image;
}

struct Difference
{
  double FractionWithin1 = 0.0; // pixels whose every channel is within 1/255
  int Worst = 0;
  double PSNR = 0.0;
};

Difference Compare(vtkImageData* a, vtkImageData* b)
{
  auto* pa = static_cast<unsigned char*>(a->GetScalarPointer());
  auto* pb = static_cast<unsigned char*>(b->GetScalarPointer());
  const vtkIdType pixels = a->GetNumberOfPoints();
  vtkIdType within = 0;
  double squared = 0.0;
  Difference d;
  for (vtkIdType p = 0; p < pixels; ++p)
  {
    int worst = 0;
    for (int c = 0; c < 3; ++c)
    {
      const int diff = std::abs(int(pa[3 * p + c]) - int(pb[3 * p + c]));
      worst = std::max(worst, diff);
      squared += diff * diff;
    }
    within += worst <= 1;
    d.Worst = std::max(d.Worst, worst);
  }
  d.FractionWithin1 = static_cast<double>(within) / pixels;
  const double mse = squared / (3.0 * pixels);
  d.PSNR = mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 99.0;
  return d;
}

void WritePNG(vtkImageData* image, const std::string& name)
{
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputData(image);
  writer->SetFileName((OutputDir + "/" + name).c_str());
  writer->Write();
}

void SetObliqueCamera(vtkRenderer* renderer, double box, bool parallel, double turn)
{
  vtkCamera* camera = renderer->GetActiveCamera();
  const double c = 0.5 * box;
  camera->SetFocalPoint(c, c, c);
  camera->SetPosition(
    c + 2.1 * box * std::cos(turn), c + 1.3 * box * std::sin(turn), c + 1.1 * box);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetViewAngle(30.0);
  camera->SetParallelProjection(parallel);
  camera->SetParallelScale(0.75 * box);
  renderer->ResetCameraClippingRange();
}

} // namespace

// Depth complexity (events per pixel, measured by the GL engine's tests): snapshot_001
// (z = 3) up to 392, snapshot_003 (z = 0) up to 2446. K is set above that, so every event
// is in the k-buffer; the image size keeps the k-buffer under llvmpipe's 128 MiB limit
// for one storage buffer.
TEST(PhaseSpaceVolumeMapper, MatchesReferenceWhenKCoversDepthComplexity)
{
  struct Case
  {
    int Snapshot, K, Width, Height;
  };
  for (const Case& c : { Case{ 1, 512, 128, 112 }, Case{ 3, 3072, 64, 56 } })
  {
    const int snapshot = c.Snapshot;
    vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(snapshot);
    for (bool generic : { false, true })
    {
      vtkSmartPointer<vtkUnstructuredGrid> input =
        generic ? WithoutLagrangianFieldData(mesh) : mesh;
      Scene scene(input, c.Width, c.Height, mesh);
      scene.Mapper->SetK(c.K);
      int view = 0;
      for (bool parallel : { false, true })
      {
        SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), parallel, 0.4 + view);
        vtkSmartPointer<vtkImageData> gpu = scene.Capture();
        ASSERT_STREQ(scene.Mapper->GetLastError(), "");
        vtkSmartPointer<vtkImageData> cpu = ReferenceImage(scene, mesh);
        const Difference d = Compare(gpu, cpu);
        std::printf("snapshot %d %s %s: %.4f of pixels within 1/255, worst %d, PSNR %.1f dB\n",
          snapshot, generic ? "generic" : "lagrangian", parallel ? "parallel" : "perspective",
          d.FractionWithin1, d.Worst, d.PSNR);
        const std::string tag =
          std::to_string(snapshot) + (generic ? "g" : "l") + (parallel ? "p" : "s");
        WritePNG(gpu, "mapper-gpu-" + tag + ".png");
        WritePNG(cpu, "mapper-cpu-" + tag + ".png");
        EXPECT_GE(d.FractionWithin1, 0.999) << tag;
        ++view;
      }
    }
  }
}

TEST(PhaseSpaceVolumeMapper, OpaqueObjectInFrontHidesTheVolume)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(3);
  const double box = Field(mesh, "BoxSize");
  Scene scene(mesh, 120, 100);
  scene.Mapper->SetK(16);
  SetObliqueCamera(scene.Renderer, box, true, 0.0);
  vtkSmartPointer<vtkImageData> volumeOnly = scene.Capture();
  // An opaque white plane between the camera and the box, covering the left half of the view.
  vtkCamera* camera = scene.Renderer->GetActiveCamera();
  double position[3], focal[3], up[3], right[3], direction[3];
  camera->GetPosition(position);
  camera->GetFocalPoint(focal);
  camera->GetViewUp(up);
  for (int a = 0; a < 3; ++a)
  {
    direction[a] = focal[a] - position[a];
  }
  vtkMath::Normalize(direction);
  vtkMath::Cross(direction, up, right);
  vtkMath::Normalize(right);
  double center[3], p1[3], p2[3], origin[3];
  for (int a = 0; a < 3; ++a)
  {
    center[a] = position[a] +
      0.5 * direction[a] * std::sqrt(vtkMath::Distance2BetweenPoints(position, focal));
    origin[a] = center[a] - 2.0 * box * right[a] - 2.0 * box * up[a];
    p1[a] = center[a] - 2.0 * box * up[a]; // right edge at the view's centre line
    p2[a] = origin[a] + 4.0 * box * up[a];
  }
  vtkNew<vtkPlaneSource> plane;
  plane->SetOrigin(origin);
  plane->SetPoint1(p1);
  plane->SetPoint2(p2);
  vtkNew<vtkPolyDataMapper> planeMapper;
  planeMapper->SetInputConnection(plane->GetOutputPort());
  vtkNew<vtkActor> planeActor;
  planeActor->SetMapper(planeMapper);
  planeActor->GetProperty()->SetColor(1.0, 1.0, 1.0);
  planeActor->GetProperty()->LightingOff();
  scene.Renderer->AddActor(planeActor);
  vtkSmartPointer<vtkImageData> withPlane = scene.Capture();
  WritePNG(withPlane, "mapper-opaque-plane.png");
  auto* a = static_cast<unsigned char*>(volumeOnly->GetScalarPointer());
  auto* b = static_cast<unsigned char*>(withPlane->GetScalarPointer());
  int dims[3];
  withPlane->GetDimensions(dims);
  vtkIdType leftWrong = 0, rightWrong = 0, leftPixels = 0, rightPixels = 0;
  for (int y = 0; y < dims[1]; ++y)
  {
    for (int x = 0; x < dims[0]; ++x)
    {
      const vtkIdType p = 3 * (static_cast<vtkIdType>(y) * dims[0] + x);
      if (x < dims[0] / 2 - 1)
      {
        ++leftPixels;
        leftWrong += !(b[p] == 255 && b[p + 1] == 255 && b[p + 2] == 255);
      }
      else if (x > dims[0] / 2 + 1)
      {
        ++rightPixels;
        rightWrong +=
          std::abs(a[p] - b[p]) + std::abs(a[p + 1] - b[p + 1]) + std::abs(a[p + 2] - b[p + 2]) > 0;
      }
    }
  }
  // Behind the plane nothing of the volume may show; beside it the image is unchanged.
  EXPECT_EQ(leftWrong, 0) << "of " << leftPixels;
  EXPECT_EQ(rightWrong, 0) << "of " << rightPixels;
}

TEST(PhaseSpaceVolumeMapper, SmallKStaysClose)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(3);
  Scene scene(mesh, 128, 128);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.7);
  vtkSmartPointer<vtkImageData> cpu;
  for (int k : { 4, 8, 16, 32 })
  {
    scene.Mapper->SetK(k);
    vtkSmartPointer<vtkImageData> gpu = scene.Capture();
    if (!cpu)
    {
      cpu = ReferenceImage(scene, mesh);
    }
    const Difference d = Compare(gpu, cpu);
    std::printf("K = %2d: %.4f of pixels within 1/255, worst %d, PSNR %.1f dB\n", k,
      d.FractionWithin1, d.Worst, d.PSNR);
    // The voxel grid keeps mass exactly but averages density within a slice; the default
    // transfer function's opacity is smooth in log density, so the error stays small.
    EXPECT_GT(d.PSNR, 30.0) << "K = " << k;
  }
}

TEST(PhaseSpaceVolumeMapper, SurvivesResizesAndRepeatedRenders)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(2);
  Scene scene(mesh, 64, 64);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 1.0);
  vtkSmartPointer<vtkImageData> first = scene.Capture();
  for (int size : { 96, 50, 64 })
  {
    scene.Window->SetSize(size, size + 7);
    scene.Capture();
  }
  scene.Window->SetSize(64, 64);
  vtkSmartPointer<vtkImageData> again = scene.Capture();
  EXPECT_EQ(Compare(first, again).Worst, 0);
}

// The mapper frees every GL object it holds and rebuilds them on the next render. (The
// whole window's vtkRenderWindow::ReleaseGraphicsResources is not used here: with this VTK
// (ParaView 5.11's 9.2) an offscreen window renders garbage after it even for a plain
// sphere and no DarkSheet code, its framebuffer textures failing in glTexImage2D.)
TEST(PhaseSpaceVolumeMapper, RendersAgainAfterReleasingItsGraphicsResources)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(2);
  Scene scene(mesh, 64, 64);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 1.0);
  vtkSmartPointer<vtkImageData> first = scene.Capture();
  scene.Window->MakeCurrent();
  scene.Mapper->ReleaseGraphicsResources(scene.Window);
  vtkSmartPointer<vtkImageData> afterRelease = scene.Capture();
  WritePNG(first, "mapper-release-before.png");
  WritePNG(afterRelease, "mapper-release-after.png");
  EXPECT_EQ(Compare(first, afterRelease).Worst, 0);
}

// Regression image of the GPU mapper (K = 16, the default) on the real z = 0 snapshot.
// The baseline was compared with the CPU reference (PSNR printed above) and looked at.
// Threshold 10 (vtkTesting's summed excess over its per-pixel tolerance): llvmpipe is
// deterministic, real GPUs differ only by float rounding in a few edge pixels.
TEST(PhaseSpaceVolumeMapper, RegressionImage)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(3);
  Scene scene(mesh, 200, 200);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.3);
  vtkSmartPointer<vtkImageData> gpu = scene.Capture();
  const Difference d = Compare(gpu, ReferenceImage(scene, mesh));
  std::printf("regression view, K = 16 vs reference: %.4f of pixels within 1/255, PSNR %.1f dB\n",
    d.FractionWithin1, d.PSNR);
  EXPECT_GT(d.PSNR, 30.0);
  vtkNew<vtkTesting> testing;
  testing->AddArgument("-T");
  testing->AddArgument(OutputDir.c_str());
  testing->AddArgument("-V");
  const std::string baseline = DataDir + "/Baseline/PhaseSpaceVolumeMapper.RegressionImage.png";
  testing->AddArgument(baseline.c_str());
  testing->SetRenderWindow(scene.Window);
  EXPECT_EQ(testing->RegressionTest(10.0), vtkTesting::PASSED);
}

// Interactive renders (the window asks for >= 1 frame/s) use InteractiveK,
// InteractiveGridSlices and InteractiveLodPixelError; still renders the full settings. The
// interactive frame must equal a still frame rendered with those settings.
TEST(PhaseSpaceVolumeMapper, InteractiveRendersUseTheCheaperSettings)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(2);
  Scene scene(mesh, 64, 64);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.5);
  scene.Mapper->SetK(64);
  scene.Mapper->SetGridSlices(64);
  scene.Mapper->SetInteractiveImageReduction(1); // full resolution: compared pixel by pixel
  scene.Window->SetDesiredUpdateRate(15.0);
  vtkSmartPointer<vtkImageData> interactive = scene.Capture();
  scene.Window->SetDesiredUpdateRate(0.0001);
  vtkSmartPointer<vtkImageData> still = scene.Capture();
  scene.Mapper->SetK(scene.Mapper->GetInteractiveK());
  scene.Mapper->SetGridSlices(scene.Mapper->GetInteractiveGridSlices());
  scene.Mapper->SetLodPixelError(scene.Mapper->GetInteractiveLodPixelError());
  vtkSmartPointer<vtkImageData> cheap = scene.Capture();
  EXPECT_EQ(Compare(interactive, cheap).Worst, 0);
  EXPECT_GT(Compare(interactive, still).Worst, 0) << "K = 64 should differ from K = 4 here";
}

// The automatic interactive coarsening follows the GPU time of the previous interactive
// frame: asking for 1000 frames/s on llvmpipe drives the image reduction up to its maximum
// (frame by frame, at most doubling) and then the level of detail coarser (the LOD error
// growing past 2 r, up to its maximum); a relaxed rate keeps full resolution, and still
// renders are always full resolution at the still LOD error.
TEST(PhaseSpaceVolumeMapper, AutomaticInteractiveReductionFollowsTheFrameTime)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(2);
  Scene scene(mesh, 96, 96);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.5);
  scene.Mapper->SetMaximumInteractiveImageReduction(4);
  scene.Window->SetDesiredUpdateRate(1000.0);
  scene.Mapper->SetMaximumInteractiveLodPixelError(40.0);
  std::vector<int> reductions;
  std::vector<double> lods;
  for (int frame = 0; frame < 10; ++frame)
  {
    scene.Capture();
    reductions.push_back(scene.Mapper->GetLastImageReduction());
    lods.push_back(scene.Mapper->GetLastLodPixelError());
  }
  std::printf("1000 frames/s asked: reduction / LOD px");
  for (std::size_t i = 0; i < reductions.size(); ++i)
  {
    std::printf(" %d/%g", reductions[i], lods[i]);
  }
  std::printf("\n");
  EXPECT_EQ(lods.front(), 8.0); // InteractiveLodPixelError until r reaches its maximum
  EXPECT_EQ(lods.back(), 40.0) << "past the largest reduction the LOD coarsens, up to its maximum";
  for (std::size_t i = 1; i < lods.size(); ++i)
  {
    EXPECT_GE(lods[i], lods[i - 1]);
    EXPECT_GE(lods[i], 2.0 * reductions[i]);
    if (reductions[i] < 4)
    {
      EXPECT_EQ(lods[i], 8.0) << "the LOD only coarsens past the largest reduction";
    }
  }
  EXPECT_EQ(reductions.back(), 4);
  for (std::size_t i = 1; i < reductions.size(); ++i)
  {
    EXPECT_GE(reductions[i], reductions[i - 1]);
    EXPECT_LE(reductions[i], 4 * reductions[i - 1]); // at most x4 per measurement
  }
  scene.Window->SetDesiredUpdateRate(0.0001);
  scene.Capture();
  EXPECT_EQ(scene.Mapper->GetLastImageReduction(), 1) << "still renders are full resolution";
  EXPECT_EQ(scene.Mapper->GetLastLodPixelError(), 0.0) << "and use LodPixelError";
  EXPECT_STREQ(scene.Mapper->GetLastError(), "");

  // A relaxed rate on a small scene: no reduction needed.
  Scene relaxed(mesh, 32, 32);
  SetObliqueCamera(relaxed.Renderer, Field(mesh, "BoxSize"), false, 0.5);
  relaxed.Window->SetDesiredUpdateRate(1.0); // 1 s per frame
  for (int frame = 0; frame < 4; ++frame)
  {
    relaxed.Capture();
  }
  EXPECT_EQ(relaxed.Mapper->GetLastImageReduction(), 1);
}

// The first interactive frames after still ones start from the still frames' GPU time
// (a still frame costs more than an interactive one), not from a full-resolution frame.
TEST(PhaseSpaceVolumeMapper, FirstInteractiveFrameStartsFromTheStillFrameTime)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(2);
  Scene scene(mesh, 96, 96);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.5);
  scene.Window->SetDesiredUpdateRate(0.0001);
  for (int frame = 0; frame < 3; ++frame)
  {
    scene.Capture(); // the engine reads a frame's GPU time a frame or two later
  }
  EXPECT_EQ(scene.Mapper->GetLastImageReduction(), 1);
  scene.Window->SetDesiredUpdateRate(1000.0);
  scene.Capture();
  std::printf("first interactive frame after still ones: reduction %d, LOD %g px\n",
    scene.Mapper->GetLastImageReduction(), scene.Mapper->GetLastLodPixelError());
  EXPECT_GT(scene.Mapper->GetLastImageReduction(), 1);
  EXPECT_STREQ(scene.Mapper->GetLastError(), "");
}

// ---- The exact CPU engine (Engine = CPUExact) behind the same mapper. ----

namespace
{

/// An opaque white plane through the box's centre, facing the camera at a slant, so that
/// it cuts the volume's rays at depths that vary across the view.
vtkSmartPointer<vtkActor> SlantedPlane(double box)
{
  vtkNew<vtkPlaneSource> plane;
  plane->SetOrigin(-0.2 * box, -0.2 * box, 0.1 * box);
  plane->SetPoint1(1.2 * box, -0.2 * box, 0.9 * box);
  plane->SetPoint2(-0.2 * box, 0.6 * box, 0.5 * box);
  vtkNew<vtkPolyDataMapper> planeMapper;
  planeMapper->SetInputConnection(plane->GetOutputPort());
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(planeMapper);
  actor->GetProperty()->SetColor(0.6, 0.6, 0.6);
  actor->GetProperty()->LightingOff();
  return actor;
}

double Seconds(const std::chrono::steady_clock::time_point& start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

} // namespace

// The CPU engine draws the reference's picture (8-bit rounding apart) for perspective and
// parallel cameras, for Lagrangian and generic meshes, and the GPU engine with K covering
// the depth complexity draws the same; one process times both on the same scene.
TEST(PhaseSpaceVolumeMapperCPUEngine, MatchesReferenceAndGPUEngine)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(1);
  for (bool generic : { false, true })
  {
    vtkSmartPointer<vtkUnstructuredGrid> input = generic ? WithoutLagrangianFieldData(mesh) : mesh;
    Scene scene(input, 128, 112, mesh);
    scene.Mapper->SetK(512);
    for (bool parallel : { false, true })
    {
      SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), parallel, 0.4);
      scene.Mapper->SetEngineToCPUExact();
      auto start = std::chrono::steady_clock::now();
      vtkSmartPointer<vtkImageData> cpu = scene.Capture();
      const double cpuSeconds = Seconds(start);
      ASSERT_STREQ(scene.Mapper->GetLastError(), "");
      EXPECT_EQ(scene.Mapper->GetLastEngine(), vtkPhaseSpaceVolumeMapper::CPUExact);
      EXPECT_STREQ(scene.Mapper->GetEngineInUse(), "CPU exact");
      scene.Mapper->SetEngineToGPU();
      start = std::chrono::steady_clock::now();
      vtkSmartPointer<vtkImageData> gpu = scene.Capture();
      const double gpuSeconds = Seconds(start);
      ASSERT_STREQ(scene.Mapper->GetLastError(), "");
      vtkSmartPointer<vtkImageData> reference = ReferenceImage(scene, mesh);
      const Difference toReference = Compare(cpu, reference);
      const Difference toGPU = Compare(cpu, gpu);
      std::printf("CPU engine, %s %s 128x112: vs reference PSNR %.1f dB (worst %d), vs GPU "
                  "engine (K = 512) PSNR %.1f dB; first frame CPU %.3f s, GPU %.3f s\n",
        generic ? "generic" : "lagrangian", parallel ? "parallel" : "perspective", toReference.PSNR,
        toReference.Worst, toGPU.PSNR, cpuSeconds, gpuSeconds);
      const std::string tag = std::string(generic ? "g" : "l") + (parallel ? "p" : "s");
      WritePNG(cpu, "mapper-cpuengine-" + tag + ".png");
      EXPECT_LE(toReference.Worst, 1) << tag; // the same exact renderer, 8-bit rounding
      EXPECT_GE(toGPU.FractionWithin1, 0.999) << tag;
    }
  }
}

// A log-scale colour map with a node at density 0 (ParaView lets a script set one): VTK's
// piecewise function gives NaN between that node and the next, where its colour function
// interpolates linearly. The table takes the linear opacity there too, so that both engines
// draw the same finite function (the GPU engine drew a NaN opaque, the CPU engine clear).
TEST(PhaseSpaceVolumeMapperCPUEngine, LogScaleNodeAtZeroDrawsTheSameInBothEngines)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(3);
  Scene scene(mesh, 96, 96);
  vtkColorTransferFunction* color = scene.Property->GetRGBTransferFunction(0);
  color->RemoveAllPoints();
  color->SetScaleToLog10();
  // Nodes at 0, 10 and 1000 mean densities: the first segment covers the sheets and halos.
  const double knee = 10.0 * Field(mesh, "MeanDensity");
  color->AddRGBPoint(0.0, 0.0, 0.0, 1.0);
  color->AddRGBPoint(knee, 0.0, 1.0, 0.0);
  color->AddRGBPoint(100.0 * knee, 1.0, 0.0, 0.0);
  vtkPiecewiseFunction* opacity = scene.Property->GetScalarOpacity(0);
  opacity->RemoveAllPoints();
  opacity->SetUseLogScale(true);
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(knee, 0.5);
  opacity->AddPoint(100.0 * knee, 0.5);
  ASSERT_TRUE(std::isnan(opacity->GetValue(0.5 * knee))); // VTK's behaviour this test is about

  const darksheet::TransferFunction table =
    vtkPhaseSpaceCoreBridge::ConvertTransferFunction(scene.Property, darksheet::ScalarScale::Log10);
  for (std::size_t i = 0; i < table.Opacities.size(); ++i)
  {
    const double x = std::pow(
      10.0, table.RangeMin + (table.RangeMax - table.RangeMin) * i / (table.Opacities.size() - 1));
    const double expected = x < knee ? 0.5 * x / knee : opacity->GetValue(x); // linear below
    ASSERT_NEAR(table.Opacities[i], expected, 1e-6) << "entry " << i << ", density " << x;
  }

  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.4);
  scene.Mapper->SetEngineToCPUExact();
  vtkSmartPointer<vtkImageData> cpu = scene.Capture();
  ASSERT_STREQ(scene.Mapper->GetLastError(), "");
  scene.Mapper->SetEngineToGPU();
  // K covers every pixel's events here (with K = 512 some pixels' far events go to the
  // overflow grid, which this map, showing the voids behind them, makes visible: 63.4 dB).
  scene.Mapper->SetK(2048);
  vtkSmartPointer<vtkImageData> gpu = scene.Capture();
  ASSERT_STREQ(scene.Mapper->GetLastError(), "");
  WritePNG(cpu, "mapper-lognode0-cpu.png");
  WritePNG(gpu, "mapper-lognode0-gpu.png");
  const Difference difference = Compare(cpu, gpu);
  std::printf("log-scale node at 0: CPU against GPU engine %.1f dB, %.4f within 1\n",
    difference.PSNR, difference.FractionWithin1);
  // Measured: 84.1 dB, every pixel within 1/255. Before the fix: an opaque square against
  // an empty image.
  EXPECT_GE(difference.PSNR, 80.0);
  EXPECT_GE(difference.FractionWithin1, 0.999);
  auto* rgb = vtkUnsignedCharArray::SafeDownCast(cpu->GetPointData()->GetScalars());
  vtkIdType lit = 0;
  for (vtkIdType p = 0; p < rgb->GetNumberOfTuples(); ++p)
  {
    lit += rgb->GetComponent(p, 0) + rgb->GetComponent(p, 1) + rgb->GetComponent(p, 2) > 0 ? 1 : 0;
  }
  EXPECT_GT(lit, rgb->GetNumberOfTuples() / 10) << "the volume shows";
  EXPECT_LT(lit, rgb->GetNumberOfTuples()) << "not an opaque square";
}

// Opaque geometry cutting through the volume stops the CPU engine's rays where VTK drew
// it, as the GPU engine's (tested against the reference above): same image as the GPU
// engine, and not the image without the plane.
TEST(PhaseSpaceVolumeMapperCPUEngine, OpaqueGeometryCutsTheRays)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(1);
  const double box = Field(mesh, "BoxSize");
  for (bool parallel : { false, true })
  {
    Scene scene(mesh, 120, 100);
    scene.Mapper->SetK(512);
    scene.Renderer->AddActor(SlantedPlane(box));
    SetObliqueCamera(scene.Renderer, box, parallel, 0.9);
    scene.Mapper->SetEngineToCPUExact();
    vtkSmartPointer<vtkImageData> cpu = scene.Capture();
    ASSERT_STREQ(scene.Mapper->GetLastError(), "");
    scene.Mapper->SetEngineToGPU();
    vtkSmartPointer<vtkImageData> gpu = scene.Capture();
    scene.Renderer->RemoveAllViewProps();
    scene.Renderer->AddVolume(scene.Volume);
    scene.Mapper->SetEngineToCPUExact();
    vtkSmartPointer<vtkImageData> noPlane = scene.Capture();
    const Difference d = Compare(cpu, gpu);
    const Difference without = Compare(cpu, noPlane);
    std::printf("opaque plane, %s: CPU vs GPU engine PSNR %.1f dB, %.4f within 1/255; CPU with "
                "vs without the plane PSNR %.1f dB\n",
      parallel ? "parallel" : "perspective", d.PSNR, d.FractionWithin1, without.PSNR);
    WritePNG(cpu, std::string("mapper-cpuengine-plane-") + (parallel ? "p" : "s") + ".png");
    EXPECT_GE(d.FractionWithin1, 0.995);
    EXPECT_GT(d.PSNR, 40.0);
    EXPECT_LT(without.PSNR, 25.0) << "the plane must show";
  }
}

// A screenshot at twice the window's size (vtkWindowToImageFilter's tiles: WindowCenter and
// a shrunk view, the window's TileScale and TileViewport) equals the window of twice the
// size, for both engines, perspective and parallel, with opaque geometry in the scene.
TEST(PhaseSpaceVolumeMapperCPUEngine, MagnifiedScreenshotEqualsTheLargeWindow)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(1);
  const double box = Field(mesh, "BoxSize");
  for (int engine : { vtkPhaseSpaceVolumeMapper::CPUExact, vtkPhaseSpaceVolumeMapper::GPU })
  {
    for (bool parallel : { false, true })
    {
      Scene small(mesh, 60, 50);
      Scene large(mesh, 120, 100);
      for (Scene* scene : { &small, &large })
      {
        scene->Mapper->SetEngine(engine);
        scene->Mapper->SetK(512);
        scene->Renderer->AddActor(SlantedPlane(box));
        SetObliqueCamera(scene->Renderer, box, parallel, 0.2);
      }
      vtkSmartPointer<vtkImageData> direct = large.Capture();
      small.Window->Render();
      vtkNew<vtkWindowToImageFilter> grab;
      grab->SetInput(small.Window);
      grab->SetInputBufferTypeToRGB();
      grab->ReadFrontBufferOff();
      grab->SetScale(2, 2);
      grab->Update();
      vtkImageData* magnified = grab->GetOutput();
      int dims[3];
      magnified->GetDimensions(dims);
      ASSERT_EQ(dims[0], 120);
      ASSERT_EQ(dims[1], 100);
      const Difference d = Compare(magnified, direct);
      std::printf("magnified x2, %s %s: PSNR %.1f dB vs the 120x100 window, %.4f within 1/255\n",
        engine == vtkPhaseSpaceVolumeMapper::GPU ? "GPU" : "CPU exact",
        parallel ? "parallel" : "perspective", d.PSNR, d.FractionWithin1);
      WritePNG(magnified,
        std::string("mapper-magnified-") +
          (engine == vtkPhaseSpaceVolumeMapper::GPU ? "gpu" : "cpu") + (parallel ? "-p" : "-s") +
          ".png");
      EXPECT_GT(d.PSNR, 40.0);
      EXPECT_STREQ(small.Mapper->GetLastError(), "");
    }
  }
}

// Automatic takes the CPU engine on a software rasterizer (this machine's llvmpipe) and the
// GPU engine on hardware that has what it needs, and says which and why.
TEST(PhaseSpaceVolumeMapperCPUEngine, AutomaticChoosesByTheGLRenderer)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(1);
  Scene scene(mesh, 64, 56);
  scene.Mapper->SetEngineToAutomatic();
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.4);
  scene.Capture();
  const std::string capabilities = scene.Window->ReportCapabilities();
  const bool software = capabilities.find("llvmpipe") != std::string::npos ||
    capabilities.find("softpipe") != std::string::npos ||
    capabilities.find("swrast") != std::string::npos;
  std::printf(
    "Automatic chose %s: %s\n", scene.Mapper->GetEngineInUse(), scene.Mapper->GetEngineChoice());
  EXPECT_EQ(scene.Mapper->GetLastEngine(),
    software ? vtkPhaseSpaceVolumeMapper::CPUExact : vtkPhaseSpaceVolumeMapper::GPU);
  EXPECT_NE(std::string(scene.Mapper->GetEngineChoice()).find("GL renderer"), std::string::npos);
  EXPECT_STREQ(scene.Mapper->GetLastError(), "");
}

// Column-density mode: the CPU engine's column through the transfer function, as the GPU
// engine shows it on screen (parallel: the exact pixel-column mass on the CPU, the GPU's
// exact per-pixel clipping).
TEST(PhaseSpaceVolumeMapperCPUEngine, ColumnDensityMatchesTheGPUEngine)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(1);
  Scene scene(mesh, 48, 40);
  // Column densities are about box * mean density: a ramp on log10 of the column there.
  const double mean = std::log10(Field(mesh, "MeanDensity") * Field(mesh, "BoxSize"));
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(mean - 1.0, 0.1, 0.0, 0.4);
  color->AddRGBPoint(mean + 1.5, 1.0, 0.9, 0.3);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(mean - 1.0, 0.1);
  opacity->AddPoint(mean + 1.5, 1.0);
  scene.Property->SetColor(color);
  scene.Property->SetScalarOpacity(opacity);
  scene.Mapper->SetMode(vtkPhaseSpaceVolumeMapper::ColumnDensity);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), true, 0.4);
  scene.Mapper->SetEngineToCPUExact();
  vtkSmartPointer<vtkImageData> cpu = scene.Capture();
  ASSERT_STREQ(scene.Mapper->GetLastError(), "");
  scene.Mapper->SetEngineToGPU();
  vtkSmartPointer<vtkImageData> gpu = scene.Capture();
  ASSERT_STREQ(scene.Mapper->GetLastError(), "");
  const Difference d = Compare(cpu, gpu);
  vtkIdType lit = 0;
  auto* p = static_cast<unsigned char*>(cpu->GetScalarPointer());
  for (vtkIdType i = 0; i < cpu->GetNumberOfPoints(); ++i)
  {
    lit += std::max({ p[3 * i], p[3 * i + 1], p[3 * i + 2] }) > 8;
  }
  std::printf("column density, parallel: CPU vs GPU engine PSNR %.1f dB, %.4f within 1/255, "
              "%.2f of pixels lit\n",
    d.PSNR, d.FractionWithin1, double(lit) / cpu->GetNumberOfPoints());
  WritePNG(cpu, "mapper-cpuengine-column.png");
  EXPECT_GT(d.PSNR, 40.0);
  EXPECT_GT(lit, cpu->GetNumberOfPoints() / 5);
}

// Interactive frames of the CPU engine: a fixed reduction r renders ceil(W / r) x ceil(H / r)
// pixels, magnified; the automatic reduction follows the CPU time; still frames are full
// resolution again, and a still frame of an unchanged view reuses its image.
TEST(PhaseSpaceVolumeMapperCPUEngine, InteractiveFramesCoarsen)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(3);
  Scene scene(mesh, 128, 128);
  scene.Mapper->SetEngineToCPUExact();
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.5);
  scene.Window->SetDesiredUpdateRate(0.0001);
  vtkSmartPointer<vtkImageData> still = scene.Capture();
  const double stillMs = scene.Mapper->GetLastCPUMilliSeconds();
  scene.Mapper->SetInteractiveImageReduction(4);
  scene.Window->SetDesiredUpdateRate(15.0);
  vtkSmartPointer<vtkImageData> reduced = scene.Capture();
  const double reducedMs = scene.Mapper->GetLastCPUMilliSeconds();
  EXPECT_EQ(scene.Mapper->GetLastImageReduction(), 4);
  const Difference d = Compare(reduced, still);
  std::printf("CPU engine 128x128: still %.1f ms, r = 4 %.1f ms, PSNR reduced vs still %.1f dB\n",
    stillMs, reducedMs, d.PSNR);
  EXPECT_GT(d.PSNR, 20.0) << "the magnified frame shows the same picture";
  EXPECT_GT(d.Worst, 0) << "but coarser";
  // Automatic: asking for 1000 frames/s drives r up.
  scene.Mapper->SetInteractiveImageReduction(0);
  scene.Mapper->SetMaximumInteractiveImageReduction(8);
  scene.Window->SetDesiredUpdateRate(1000.0);
  for (int frame = 0; frame < 6; ++frame)
  {
    vtkCamera* camera = scene.Renderer->GetActiveCamera();
    camera->Azimuth(1.0); // a new view each frame, as when interacting
    scene.Capture();
  }
  std::printf("CPU engine, 1000 frames/s asked: reduction %d, last frame %.1f ms\n",
    scene.Mapper->GetLastImageReduction(), scene.Mapper->GetLastCPUMilliSeconds());
  EXPECT_EQ(scene.Mapper->GetLastImageReduction(), 8);
  scene.Window->SetDesiredUpdateRate(0.0001);
  scene.Capture();
  EXPECT_EQ(scene.Mapper->GetLastImageReduction(), 1);
  EXPECT_STREQ(scene.Mapper->GetLastError(), "");
}

// Level of detail on the CPU engine: the GPU engine's blocks and levels, their tets built
// as the GPU builds them, rendered exactly: the same image as the GPU engine's LOD frame
// (K covering the depth complexity), coarser than full resolution.
TEST(PhaseSpaceVolumeMapperCPUEngine, LevelOfDetailMatchesTheGPUEngine)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot(1);
  Scene scene(mesh, 128, 112);
  scene.Mapper->SetK(512);
  SetObliqueCamera(scene.Renderer, Field(mesh, "BoxSize"), false, 0.4);
  scene.Mapper->SetEngineToCPUExact();
  vtkSmartPointer<vtkImageData> full = scene.Capture();
  scene.Mapper->SetLodPixelError(6.0);
  vtkSmartPointer<vtkImageData> cpu = scene.Capture();
  ASSERT_STREQ(scene.Mapper->GetLastError(), "");
  EXPECT_EQ(scene.Mapper->GetLastLodPixelError(), 6.0);
  scene.Mapper->SetEngineToGPU();
  vtkSmartPointer<vtkImageData> gpu = scene.Capture();
  ASSERT_STREQ(scene.Mapper->GetLastError(), "");
  const Difference d = Compare(cpu, gpu);
  const Difference coarse = Compare(cpu, full);
  std::printf("LOD 6 px: CPU vs GPU engine PSNR %.1f dB, %.4f within 1/255; CPU LOD vs full "
              "resolution PSNR %.1f dB\n",
    d.PSNR, d.FractionWithin1, coarse.PSNR);
  WritePNG(cpu, "mapper-cpuengine-lod.png");
  EXPECT_GE(d.FractionWithin1, 0.995);
  EXPECT_GT(coarse.Worst, 1) << "the LOD frame must be coarser";
  EXPECT_GT(coarse.PSNR, 25.0) << "but show the same picture";
}
