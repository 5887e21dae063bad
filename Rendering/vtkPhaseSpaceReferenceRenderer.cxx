#include "vtkPhaseSpaceReferenceRenderer.h"

#include "vtkCamera.h"
#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPNGWriter.h"
#include "vtkPhaseSpaceCoreBridge.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTypeInt32Array.h"
#include "vtkTypeInt64Array.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeProperty.h"

#include "Core/Common/Error.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"

#include <algorithm>
#include <cmath>
#include <vector>

vtkStandardNewMacro(vtkPhaseSpaceReferenceRenderer);
vtkCxxSetObjectMacro(vtkPhaseSpaceReferenceRenderer, Camera, vtkCamera);
vtkCxxSetObjectMacro(vtkPhaseSpaceReferenceRenderer, VolumeProperty, vtkVolumeProperty);

namespace
{

template <typename T>
vtkNew<vtkFloatArray> MakeImageArray(
  const char* name, int components, const std::vector<T>& values, vtkIdType pixels)
{
  vtkNew<vtkFloatArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(pixels);
  float* out = a->GetPointer(0);
  const float* in = reinterpret_cast<const float*>(values.data());
  std::copy(in, in + components * pixels, out);
  return a;
}

} // namespace

vtkPhaseSpaceReferenceRenderer::vtkPhaseSpaceReferenceRenderer()
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
}

vtkPhaseSpaceReferenceRenderer::~vtkPhaseSpaceReferenceRenderer()
{
  this->SetCamera(nullptr);
  this->SetVolumeProperty(nullptr);
}

vtkCamera* vtkPhaseSpaceReferenceRenderer::OwnCamera()
{
  if (!this->Camera)
  {
    vtkNew<vtkCamera> camera;
    this->SetCamera(camera);
  }
  return this->Camera;
}

vtkVolumeProperty* vtkPhaseSpaceReferenceRenderer::OwnVolumeProperty()
{
  if (!this->VolumeProperty)
  {
    vtkNew<vtkVolumeProperty> property;
    this->SetVolumeProperty(property);
  }
  return this->VolumeProperty;
}

void vtkPhaseSpaceReferenceRenderer::SetCameraPosition(double x, double y, double z)
{
  this->OwnCamera()->SetPosition(x, y, z);
}

void vtkPhaseSpaceReferenceRenderer::SetCameraFocalPoint(double x, double y, double z)
{
  this->OwnCamera()->SetFocalPoint(x, y, z);
}

void vtkPhaseSpaceReferenceRenderer::SetCameraViewUp(double x, double y, double z)
{
  this->OwnCamera()->SetViewUp(x, y, z);
}

void vtkPhaseSpaceReferenceRenderer::SetCameraViewAngle(double degrees)
{
  this->OwnCamera()->SetViewAngle(degrees);
}

void vtkPhaseSpaceReferenceRenderer::SetCameraParallelProjection(int parallel)
{
  this->OwnCamera()->SetParallelProjection(parallel);
}

void vtkPhaseSpaceReferenceRenderer::SetCameraParallelScale(double scale)
{
  this->OwnCamera()->SetParallelScale(scale);
}

void vtkPhaseSpaceReferenceRenderer::SetColorTransferFunction(vtkColorTransferFunction* color)
{
  this->OwnVolumeProperty()->SetColor(color);
}

void vtkPhaseSpaceReferenceRenderer::SetScalarOpacityFunction(vtkPiecewiseFunction* opacity)
{
  this->OwnVolumeProperty()->SetScalarOpacity(opacity);
}

void vtkPhaseSpaceReferenceRenderer::SetScalarOpacityUnitDistance(double distance)
{
  this->OwnVolumeProperty()->SetScalarOpacityUnitDistance(distance);
}

vtkMTimeType vtkPhaseSpaceReferenceRenderer::GetMTime()
{
  vtkMTimeType t = this->Superclass::GetMTime();
  if (this->Camera)
  {
    t = std::max(t, this->Camera->GetMTime());
  }
  if (this->VolumeProperty)
  {
    t = std::max(t, this->VolumeProperty->GetMTime());
    if (this->VolumeProperty->GetRGBTransferFunction(0))
    {
      t = std::max(t, this->VolumeProperty->GetRGBTransferFunction(0)->GetMTime());
    }
    if (this->VolumeProperty->GetScalarOpacity(0))
    {
      t = std::max(t, this->VolumeProperty->GetScalarOpacity(0)->GetMTime());
    }
  }
  return t;
}

int vtkPhaseSpaceReferenceRenderer::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkUnstructuredGrid");
  return 1;
}

int vtkPhaseSpaceReferenceRenderer::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  int extent[6] = { 0, this->ImageSize[0] - 1, 0, this->ImageSize[1] - 1, 0, 0 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_FLOAT, 4);
  return 1;
}

int vtkPhaseSpaceReferenceRenderer::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* input = vtkUnstructuredGrid::GetData(inputVector[0], 0);
  vtkImageData* output = vtkImageData::GetData(outputVector, 0);
  output->Initialize();
  try
  {
    if (!this->Camera)
    {
      throw darksheet::Error("no camera set");
    }
    if (this->Mode == EmissionAbsorption && !this->VolumeProperty)
    {
      throw darksheet::Error("no volume property (transfer functions) set");
    }
    std::vector<float> pointCopy;
    const darksheet::TetMeshView mesh =
      vtkPhaseSpaceCoreBridge::ViewTetMesh(input, this->DensityArrayName, pointCopy);
    darksheet::TransferFunction tf;
    if (this->VolumeProperty)
    {
      tf = vtkPhaseSpaceCoreBridge::ConvertTransferFunction(this->VolumeProperty,
        this->ScalarScale == Log10 ? darksheet::ScalarScale::Log10
                                   : darksheet::ScalarScale::Linear);
    }
    darksheet::ReferenceRenderSettings settings;
    settings.Width = this->ImageSize[0];
    settings.Height = this->ImageSize[1];
    settings.Mode = this->Mode == ColumnDensity ? darksheet::RenderMode::ColumnDensity
                                                : darksheet::RenderMode::EmissionAbsorption;
    settings.NumberOfThreads = this->NumberOfThreads;
    settings.Progress = [this](double f) { this->UpdateProgress(f); };
    const darksheet::Camera camera = vtkPhaseSpaceCoreBridge::ConvertCamera(
      this->Camera, static_cast<double>(settings.Width) / settings.Height);
    const darksheet::Image image = darksheet::RenderReference(mesh, camera, tf, settings);

    const vtkIdType pixels = static_cast<vtkIdType>(image.Width) * image.Height;
    output->SetDimensions(image.Width, image.Height, 1);
    auto rgba = MakeImageArray("RGBA", 4, image.RGBA, pixels);
    auto column = MakeImageArray("ColumnDensity", 1, image.ColumnDensity, pixels);
    output->GetPointData()->SetScalars(rgba);
    output->GetPointData()->AddArray(column);
    if (camera.Parallel)
    {
      // Square pixels: the image height is 2 * ParallelScale world units.
      const double pixel = 2.0 * camera.ParallelScale / image.Height;
      output->SetSpacing(pixel, pixel, 1.0);
      vtkNew<vtkDoubleArray> area;
      area->SetName("PixelArea");
      area->InsertNextValue(pixel * pixel);
      output->GetFieldData()->AddArray(area);
    }
  }
  catch (const darksheet::Error& e)
  {
    output->Initialize();
    vtkErrorMacro(<< e.what());
    return 0;
  }
  return 1;
}

bool vtkPhaseSpaceReferenceRenderer::WritePNG(const char* fileName, double r, double g, double b)
{
  vtkImageData* image = this->GetOutput();
  vtkFloatArray* rgba =
    image ? vtkFloatArray::SafeDownCast(image->GetPointData()->GetArray("RGBA")) : nullptr;
  if (!rgba || !fileName)
  {
    vtkErrorMacro("WritePNG: no rendered image (run Update first) or no file name");
    return false;
  }
  int dims[3];
  image->GetDimensions(dims);
  vtkNew<vtkImageData> bytes;
  bytes->SetDimensions(dims[0], dims[1], 1);
  bytes->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* out = static_cast<unsigned char*>(bytes->GetScalarPointer());
  const double background[3] = { r, g, b };
  const vtkIdType pixels = static_cast<vtkIdType>(dims[0]) * dims[1];
  for (vtkIdType p = 0; p < pixels; ++p)
  {
    const float* c = rgba->GetPointer(4 * p);
    for (int ch = 0; ch < 3; ++ch)
    {
      // Premultiplied colour over the background.
      const double v = c[ch] + (1.0 - c[3]) * background[ch];
      out[3 * p + ch] = static_cast<unsigned char>(std::lround(255.0 * std::clamp(v, 0.0, 1.0)));
    }
  }
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(fileName);
  writer->SetInputData(bytes);
  writer->Write();
  if (writer->GetErrorCode() != 0)
  {
    vtkErrorMacro("WritePNG: could not write " << fileName);
    return false;
  }
  return true;
}

void vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(
  vtkVolumeProperty* property, double meanDensity, double spacing)
{
  // The nodes are the core's "cosmic-web" preset, so every front end shows the same image.
  const double mean = std::log10(meanDensity);
  vtkNew<vtkColorTransferFunction> color;
  vtkNew<vtkPiecewiseFunction> opacity;
  for (const darksheet::PresetNode& node : darksheet::TransferFunctionPreset("cosmic-web"))
  {
    color->AddRGBPoint(mean + node.LogOverdensity, node.R, node.G, node.B);
    opacity->AddPoint(mean + node.LogOverdensity, node.Opacity);
  }
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(spacing);
  property->SetInterpolationTypeToLinear();
}

void vtkPhaseSpaceReferenceRenderer::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ImageSize: " << this->ImageSize[0] << " x " << this->ImageSize[1] << "\n";
  os << indent << "Mode: " << (this->Mode == ColumnDensity ? "ColumnDensity" : "EmissionAbsorption")
     << "\n";
  os << indent << "ScalarScale: " << (this->ScalarScale == Log10 ? "Log10" : "Linear") << "\n";
  os << indent << "DensityArrayName: " << this->DensityArrayName << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "Camera: " << this->Camera << "\n";
  os << indent << "VolumeProperty: " << this->VolumeProperty << "\n";
}
