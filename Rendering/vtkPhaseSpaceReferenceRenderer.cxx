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
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPhaseSpaceMeshBuilder.h"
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
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"
#include "PhaseSpaceRankSum.h"

#include <algorithm>
#include <cmath>
#include <vector>

vtkStandardNewMacro(vtkPhaseSpaceReferenceRenderer);
vtkCxxSetObjectMacro(vtkPhaseSpaceReferenceRenderer, Camera, vtkCamera);
vtkCxxSetObjectMacro(vtkPhaseSpaceReferenceRenderer, VolumeProperty, vtkVolumeProperty);
vtkCxxSetObjectMacro(vtkPhaseSpaceReferenceRenderer, Controller, vtkMultiProcessController);

vtkPhaseSpaceReferenceRenderer::vtkPhaseSpaceReferenceRenderer()
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
  this->SetController(vtkMultiProcessController::GetGlobalController());
}

vtkPhaseSpaceReferenceRenderer::~vtkPhaseSpaceReferenceRenderer()
{
  this->SetCamera(nullptr);
  this->SetVolumeProperty(nullptr);
  this->SetController(nullptr);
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
  // Tets or a particle piece: a reader on BuildMesh Automatic builds no tets for this.
  vtkPhaseSpaceMeshBuilder::AcceptParticlePiece(info);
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

// This rank's tets rendered into `image` (double precision); a non-empty message on error.
// An empty piece is rendered as an empty mesh, so the settings and camera are checked on
// every rank alike and the image is transparent, with no column mass. A particle piece's
// boxes are rendered in box mode (their tets made on the fly, the explicit mesh's).
std::string vtkPhaseSpaceReferenceRenderer::RenderPiece(
  const darksheet::ranks::OwnedTets& tets, darksheet::ReferenceImage& image, double& pixel)
{
  try
  {
    std::vector<float> pointCopy;
    const darksheet::TetMeshView mesh = tets.Boxes ? darksheet::ViewOfBoxes(*tets.Boxes)
      : tets.Count > 0
      ? vtkPhaseSpaceCoreBridge::ViewTetMesh(tets.Cells, this->DensityArrayName, pointCopy)
      : darksheet::TetMeshView();
    darksheet::TransferFunction tf;
    if (this->VolumeProperty)
    {
      tf = vtkPhaseSpaceCoreBridge::ConvertTransferFunction(this->VolumeProperty,
        this->ScalarScale == Log10 ? darksheet::ScalarScale::Log10 : darksheet::ScalarScale::Linear,
        this->TransferFunctionNodesAreDensities);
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
    image = darksheet::RenderReferenceExact(mesh, camera, tf, settings);
    // Square pixels: the image height is 2 * ParallelScale world units.
    pixel = camera.Parallel ? 2.0 * camera.ParallelScale / image.Height : 0.0;
  }
  catch (const darksheet::Error& e)
  {
    return e.what();
  }
  return "";
}

// Collective under a parallel controller (see the class comment): the calls to
// darksheet::ranks are reached by every rank in the same order, whatever happened before.
int vtkPhaseSpaceReferenceRenderer::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  namespace ranks = darksheet::ranks;
  vtkUnstructuredGrid* input = vtkUnstructuredGrid::GetData(inputVector[0], 0);
  vtkImageData* output = vtkImageData::GetData(outputVector, 0);
  output->Initialize();
  vtkMultiProcessController* controller = this->Controller;

  // A mesh's own cells, or a particle piece's slab as Lagrangian boxes (ranks::OwnTets).
  const ranks::OwnedTets owned = ranks::OwnTets(input, "Phase Space Reference Render");
  const long long tets = owned.Count;
  std::string error = owned.Error;
  if (error.empty() && !this->Camera)
  {
    error = "no camera set";
  }
  else if (error.empty() && this->Mode == EmissionAbsorption && !this->VolumeProperty)
  {
    error = "no volume property (transfer functions) set";
  }
  ranks::Agreement agreed = ranks::Agree(controller, error, tets, input);
  const std::string duplication = ranks::DuplicationWarning(agreed);
  if (!duplication.empty() && ranks::Index(controller) == 0)
  {
    vtkWarningMacro(<< duplication);
  }
  if (agreed.Error.empty() && this->Mode == EmissionAbsorption && agreed.RanksWithTets > 1)
  {
    agreed.Error = "Emission-Absorption is not a sum over tets, so it cannot be rendered from "
                   "a mesh spread over " +
      std::to_string(agreed.RanksWithTets) +
      " ranks: use Column Density mode, the Phase Space Volume representation (which "
      "composites across ranks) or one rank";
  }
  if (!agreed.Error.empty())
  {
    vtkErrorMacro(<< agreed.Error);
    return 0;
  }
  darksheet::ReferenceImage image;
  double pixel = 0.0;
  error = this->RenderPiece(owned, image, pixel);
  agreed = ranks::Agree(controller, error, tets);
  if (!agreed.Error.empty())
  {
    vtkErrorMacro(<< agreed.Error);
    return 0;
  }
  // Column masses add up over the ranks' tets; in EmissionAbsorption only one rank holds
  // tets, so the sum is that rank's image. Added in double, rounded to float once.
  const std::size_t pixels = image.ColumnDensity.size();
  std::vector<double> sums(5 * pixels);
  for (std::size_t p = 0; p < pixels; ++p)
  {
    for (int c = 0; c < 4; ++c)
    {
      sums[4 * p + c] = image.RGBA[p][c];
    }
    sums[4 * pixels + p] = image.ColumnDensity[p];
  }
  ranks::SumOntoRoot(controller, sums);

  // Rank 0 holds the image; the others an empty image on the same grid (class comment).
  const bool root = ranks::Index(controller) == 0;
  const vtkIdType kept = root ? static_cast<vtkIdType>(pixels) : 0;
  vtkNew<vtkFloatArray> rgba;
  rgba->SetName("RGBA");
  rgba->SetNumberOfComponents(4);
  rgba->SetNumberOfTuples(kept);
  vtkNew<vtkFloatArray> column;
  column->SetName("ColumnDensity");
  column->SetNumberOfTuples(kept);
  for (vtkIdType p = 0; p < kept; ++p)
  {
    for (int c = 0; c < 4; ++c)
    {
      rgba->SetTypedComponent(p, c, static_cast<float>(sums[4 * p + c]));
    }
    column->SetValue(p, static_cast<float>(sums[4 * pixels + p]));
  }
  if (root)
  {
    output->SetDimensions(image.Width, image.Height, 1);
  }
  else
  {
    output->SetExtent(0, -1, 0, -1, 0, -1);
  }
  output->GetPointData()->SetScalars(rgba);
  output->GetPointData()->AddArray(column);
  if (pixel > 0.0)
  {
    output->SetSpacing(pixel, pixel, 1.0);
    vtkNew<vtkDoubleArray> area;
    area->SetName("PixelArea");
    area->InsertNextValue(pixel * pixel);
    output->GetFieldData()->AddArray(area);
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
  os << indent << "TransferFunctionNodesAreDensities: " << this->TransferFunctionNodesAreDensities
     << "\n";
  os << indent << "DensityArrayName: " << this->DensityArrayName << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "Camera: " << this->Camera << "\n";
  os << indent << "VolumeProperty: " << this->VolumeProperty << "\n";
  os << indent << "Controller: " << this->Controller << "\n";
}
