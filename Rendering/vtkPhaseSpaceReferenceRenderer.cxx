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
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTypeInt32Array.h"
#include "vtkTypeInt64Array.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeProperty.h"

#include "Error.h"
#include "ReferenceRenderer.h"

#include <algorithm>
#include <cmath>
#include <vector>

vtkStandardNewMacro(vtkPhaseSpaceReferenceRenderer);
vtkCxxSetObjectMacro(vtkPhaseSpaceReferenceRenderer, Camera, vtkCamera);
vtkCxxSetObjectMacro(vtkPhaseSpaceReferenceRenderer, VolumeProperty, vtkVolumeProperty);

namespace
{

constexpr int TransferFunctionTableSize = 4096;

darksheet::Camera ConvertCamera(vtkCamera* camera)
{
  darksheet::Camera c;
  c.Position = glm::dvec3(camera->GetPosition()[0], camera->GetPosition()[1], camera->GetPosition()[2]);
  c.FocalPoint =
    glm::dvec3(camera->GetFocalPoint()[0], camera->GetFocalPoint()[1], camera->GetFocalPoint()[2]);
  c.ViewUp = glm::dvec3(camera->GetViewUp()[0], camera->GetViewUp()[1], camera->GetViewUp()[2]);
  c.ViewAngleDegrees = camera->GetViewAngle();
  c.Parallel = camera->GetParallelProjection() != 0;
  c.ParallelScale = camera->GetParallelScale();
  return c;
}

// VTK's transfer functions map scalar values through their nodes; both are sampled over
// the union of their node ranges, the same tables a GPU mapper would upload.
darksheet::TransferFunction ConvertTransferFunction(vtkVolumeProperty* property, int scale)
{
  darksheet::TransferFunction tf;
  tf.Scale = scale == vtkPhaseSpaceReferenceRenderer::Log10 ? darksheet::ScalarScale::Log10
                                                           : darksheet::ScalarScale::Linear;
  vtkColorTransferFunction* color = property->GetRGBTransferFunction(0);
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(0);
  double range[2] = { VTK_DOUBLE_MAX, VTK_DOUBLE_MIN };
  for (const double* r : { color->GetRange(), opacity->GetRange() })
  {
    range[0] = std::min(range[0], r[0]);
    range[1] = std::max(range[1], r[1]);
  }
  if (!(range[1] > range[0]))
  {
    range[1] = range[0] + 1.0;
  }
  tf.RangeMin = range[0];
  tf.RangeMax = range[1];
  std::vector<double> rgb(3 * TransferFunctionTableSize);
  std::vector<double> alpha(TransferFunctionTableSize);
  color->GetTable(range[0], range[1], TransferFunctionTableSize, rgb.data());
  opacity->GetTable(range[0], range[1], TransferFunctionTableSize, alpha.data());
  tf.Colors.resize(TransferFunctionTableSize);
  tf.Opacities.resize(TransferFunctionTableSize);
  for (int i = 0; i < TransferFunctionTableSize; ++i)
  {
    tf.Colors[i] = glm::vec3(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]);
    tf.Opacities[i] = static_cast<float>(std::clamp(alpha[i], 0.0, 1.0));
  }
  tf.ScalarOpacityUnitDistance = property->GetScalarOpacityUnitDistance(0);
  return tf;
}

// Views (or, for double points, copies) the input as the core's tet mesh. Fails unless
// every cell is a tetrahedron.
struct MeshAdapter
{
  std::vector<float> PointCopy;
  darksheet::TetMeshView View;
};

void AdaptMesh(vtkUnstructuredGrid* input, const std::string& densityName, MeshAdapter& adapter)
{
  const vtkIdType nCells = input->GetNumberOfCells();
  vtkUnsignedCharArray* types = input->GetCellTypesArray();
  for (vtkIdType c = 0; c < nCells; ++c)
  {
    if (types->GetValue(c) != VTK_TETRA)
    {
      throw darksheet::Error("input cell " + std::to_string(c) + " is not a tetrahedron; "
                             "only tetrahedral meshes can be rendered");
    }
  }
  vtkDataArray* density = input->GetCellData()->GetArray(densityName.c_str());
  auto* floatDensity = vtkFloatArray::SafeDownCast(density);
  if (!floatDensity || floatDensity->GetNumberOfComponents() != 1)
  {
    throw darksheet::Error("input has no float cell array '" + densityName + "'");
  }
  vtkPoints* points = input->GetPoints();
  if (!points)
  {
    throw darksheet::Error("input has no points");
  }
  darksheet::TetMeshView& view = adapter.View;
  if (auto* fp = vtkFloatArray::SafeDownCast(points->GetData()))
  {
    view.Points = fp->GetPointer(0);
  }
  else
  {
    adapter.PointCopy.resize(3 * points->GetNumberOfPoints());
    for (vtkIdType p = 0; p < points->GetNumberOfPoints(); ++p)
    {
      const double* x = points->GetPoint(p);
      for (int a = 0; a < 3; ++a)
      {
        adapter.PointCopy[3 * p + a] = static_cast<float>(x[a]);
      }
    }
    view.Points = adapter.PointCopy.data();
  }
  view.NumberOfPoints = static_cast<std::size_t>(points->GetNumberOfPoints());
  vtkCellArray* cells = input->GetCells();
  // All cells are tets, so the connectivity is exactly 4 ids per cell in cell order.
  if (cells->IsStorage64Bit())
  {
    view.Connectivity64 =
      reinterpret_cast<const std::int64_t*>(cells->GetConnectivityArray64()->GetPointer(0));
  }
  else
  {
    view.Connectivity32 =
      reinterpret_cast<const std::uint32_t*>(cells->GetConnectivityArray32()->GetPointer(0));
  }
  view.Density = floatDensity->GetPointer(0);
  view.NumberOfTets = static_cast<std::size_t>(nCells);
}

template <typename T>
vtkNew<vtkFloatArray> MakeImageArray(const char* name, int components, const std::vector<T>& values, vtkIdType pixels)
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
    MeshAdapter adapter;
    AdaptMesh(input, this->DensityArrayName, adapter);
    darksheet::TransferFunction tf;
    if (this->VolumeProperty)
    {
      tf = ConvertTransferFunction(this->VolumeProperty, this->ScalarScale);
    }
    darksheet::ReferenceRenderSettings settings;
    settings.Width = this->ImageSize[0];
    settings.Height = this->ImageSize[1];
    settings.Mode = this->Mode == ColumnDensity ? darksheet::RenderMode::ColumnDensity
                                                : darksheet::RenderMode::EmissionAbsorption;
    settings.NumberOfThreads = this->NumberOfThreads;
    settings.Progress = [this](double f) { this->UpdateProgress(f); };
    const darksheet::Camera camera = ConvertCamera(this->Camera);
    const darksheet::Image image = darksheet::RenderReference(adapter.View, camera, tf, settings);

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
  const double mean = std::log10(meanDensity);
  vtkNew<vtkColorTransferFunction> color;
  // Voids dark, sheets purple, filaments orange, halo cores near white.
  color->AddRGBPoint(mean - 0.5, 0.05, 0.00, 0.15);
  color->AddRGBPoint(mean + 0.3, 0.45, 0.10, 0.65);
  color->AddRGBPoint(mean + 1.2, 0.95, 0.35, 0.40);
  color->AddRGBPoint(mean + 2.2, 1.00, 0.75, 0.20);
  color->AddRGBPoint(mean + 3.5, 1.00, 1.00, 0.95);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(mean - 0.5, 0.0);
  opacity->AddPoint(mean + 0.3, 0.03);
  opacity->AddPoint(mean + 1.2, 0.15);
  opacity->AddPoint(mean + 2.2, 0.5);
  opacity->AddPoint(mean + 3.5, 0.9);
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
