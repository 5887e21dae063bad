// Progressive still frames of the CPU engine (Engine = CPUExact) in a real VTK render
// window: with vtkPhaseSpaceStillFrames on (what DarkSheet's GUI part does), a still render
// shows a coarse picture at once, the full frame is computed in the background, and the
// next render shows it: bit-identical to the synchronous full frame of the same view.
// Interactive frames cancel the background frame. Off by default (pvpython, pvbatch).
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPhaseSpaceStillFrames.h"
#include "vtkPhaseSpaceVolumeMapper.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

namespace
{

vtkSmartPointer<vtkUnstructuredGrid> ReadSnapshot()
{
  vtkNew<vtkNBodySnapshotReader> reader;
  const std::string file =
    std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_003.hdf5";
  reader->SetFileName(file.c_str());
  reader->Update();
  return reader->GetOutput();
}

double Field(vtkDataObject* data, const char* name)
{
  auto* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(0, 0) : std::nan("");
}

struct Scene
{
  vtkNew<vtkRenderWindow> Window;
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkVolume> Volume;
  vtkNew<vtkPhaseSpaceVolumeMapper> Mapper;
  vtkNew<vtkVolumeProperty> Property;

  explicit Scene(vtkUnstructuredGrid* mesh)
  {
    this->Window->SetSize(160, 120);
    this->Window->SetMultiSamples(0);
    this->Window->OffScreenRenderingOn();
    this->Window->AddRenderer(this->Renderer);
    this->Renderer->SetBackground(0.0, 0.0, 0.0);
    this->Mapper->SetInputData(mesh);
    this->Mapper->SetEngineToCPUExact();
    vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(
      this->Property, Field(mesh, "MeanDensity"), Field(mesh, "BoxSize") / 32.0);
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(this->Property);
    this->Renderer->AddVolume(this->Volume);
    this->Renderer->ResetCamera();
    this->Renderer->GetActiveCamera()->Azimuth(25.0);
    this->Renderer->GetActiveCamera()->Elevation(15.0);
  }

  /// A still render, read back as RGB bytes.
  std::vector<unsigned char> Capture()
  {
    this->Window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(this->Window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->ShouldRerenderOff();
    grab->Update();
    auto* pixels =
      vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
    return std::vector<unsigned char>(
      pixels->GetPointer(0), pixels->GetPointer(0) + pixels->GetNumberOfValues());
  }
};

/// Waits (without rendering) until `count` full frames have finished in this process.
bool WaitForFinished(vtkTypeUInt64 count)
{
  for (int i = 0; i < 12000; ++i)
  {
    if (vtkPhaseSpaceStillFrames::GetFinishedCount() >= count)
    {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

int CountLit(const std::vector<unsigned char>& image)
{
  int lit = 0;
  for (unsigned char v : image)
  {
    lit += v > 8;
  }
  return lit;
}

} // namespace

TEST(CPUEngineProgressiveStillFrame, OffByDefault)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot();
  Scene scene(mesh);
  EXPECT_FALSE(vtkPhaseSpaceStillFrames::GetProgressive());
  scene.Capture();
  EXPECT_TRUE(scene.Mapper->GetLastFrameFinal());
  EXPECT_EQ(vtkPhaseSpaceStillFrames::GetNumberOfRunningFrames(), 0);
  EXPECT_STREQ(scene.Mapper->GetLastError(), "");
}

TEST(CPUEngineProgressiveStillFrame, CoarseAtOnceThenTheSynchronousFrameBitForBit)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot();
  Scene synchronous(mesh);
  const std::vector<unsigned char> full = synchronous.Capture();
  ASSERT_TRUE(synchronous.Mapper->GetLastFrameFinal());
  ASSERT_GT(CountLit(full), static_cast<int>(full.size() / 10)) << "nothing to compare";

  vtkPhaseSpaceStillFrames::SetProgressive(true);
  Scene progressive(mesh);
  const vtkTypeUInt64 finishedBefore = vtkPhaseSpaceStillFrames::GetFinishedCount();
  const std::vector<unsigned char> coarse = progressive.Capture();
  EXPECT_FALSE(progressive.Mapper->GetLastFrameFinal());
  EXPECT_EQ(progressive.Mapper->GetLastImageReduction(), 1); // a still frame, not interactive
  EXPECT_NE(coarse, full);
  EXPECT_GT(CountLit(coarse), CountLit(full) / 2) << "the coarse picture shows the volume";

  ASSERT_TRUE(WaitForFinished(finishedBefore + 1)) << "the full frame never finished";
  EXPECT_EQ(vtkPhaseSpaceStillFrames::GetNumberOfRunningFrames(), 0);
  const std::vector<unsigned char> shown = progressive.Capture();
  EXPECT_TRUE(progressive.Mapper->GetLastFrameFinal());
  EXPECT_EQ(shown, full); // the background frame is the synchronous one, bit for bit
  EXPECT_STREQ(progressive.Mapper->GetLastError(), "");
  vtkPhaseSpaceStillFrames::SetProgressive(false);
}

TEST(CPUEngineProgressiveStillFrame, AnInteractiveFrameOrANewCameraCancelsTheBackgroundFrame)
{
  vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadSnapshot();
  vtkPhaseSpaceStillFrames::SetProgressive(true);
  Scene scene(mesh);
  scene.Capture();
  ASSERT_FALSE(scene.Mapper->GetLastFrameFinal());
  if (vtkPhaseSpaceStillFrames::GetNumberOfRunningFrames() == 1)
  {
    // An interactive frame: the background frame is cancelled, and waited for.
    scene.Window->SetDesiredUpdateRate(10.0);
    scene.Capture();
    // Cancelled (its thread stops at its next poll, not waited for): no longer running.
    EXPECT_EQ(vtkPhaseSpaceStillFrames::GetNumberOfRunningFrames(), 0);
    scene.Window->SetDesiredUpdateRate(0.0001);
  }
  // A still frame of another view starts its own background frame, which shows.
  scene.Renderer->GetActiveCamera()->Azimuth(30.0);
  const vtkTypeUInt64 finishedBeforeMove = vtkPhaseSpaceStillFrames::GetFinishedCount();
  scene.Capture();
  EXPECT_FALSE(scene.Mapper->GetLastFrameFinal());
  ASSERT_TRUE(WaitForFinished(finishedBeforeMove + 1));
  scene.Capture();
  EXPECT_TRUE(scene.Mapper->GetLastFrameFinal());
  vtkPhaseSpaceStillFrames::SetProgressive(false);
}
