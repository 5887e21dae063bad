#include "vtkPhaseSpaceColumnDensity.h"

#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkPhaseSpaceCoreBridge.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkRenderWindow.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"
#include "PhaseSpaceGLEngine.h"

#include <algorithm>
#include <cmath>
#include <vector>

vtkStandardNewMacro(vtkPhaseSpaceColumnDensity);

// The private offscreen window exists only to own a GL context for the engine.
struct vtkPhaseSpaceColumnDensity::vtkInternals
{
  vtkSmartPointer<vtkOpenGLRenderWindow> Window;
  std::unique_ptr<darksheet::PhaseSpaceGLEngine> Engine;

  ~vtkInternals()
  {
    if (this->Window && this->Engine)
    {
      this->Window->MakeCurrent();
      this->Engine->ReleaseGraphicsResources();
    }
  }

  bool MakeContextCurrent(std::string& error)
  {
    if (!this->Window)
    {
      this->Window = vtkOpenGLRenderWindow::SafeDownCast(vtkSmartPointer<vtkRenderWindow>::New());
      if (!this->Window)
      {
        error = "no OpenGL render window is available in this process";
        return false;
      }
      this->Window->SetOffScreenRendering(1);
      this->Window->SetSize(1, 1);
      this->Window->Initialize();
    }
    this->Window->MakeCurrent();
    if (!this->Engine)
    {
      this->Engine.reset(new darksheet::PhaseSpaceGLEngine);
      if (!this->Engine->Initialize(error))
      {
        this->Engine.reset();
        return false;
      }
    }
    return true;
  }
};

vtkPhaseSpaceColumnDensity::vtkPhaseSpaceColumnDensity()
  : Internals(new vtkInternals)
{
}

vtkPhaseSpaceColumnDensity::~vtkPhaseSpaceColumnDensity() = default;

int vtkPhaseSpaceColumnDensity::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkUnstructuredGrid");
  return 1;
}

int vtkPhaseSpaceColumnDensity::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  int extent[6] = { 0, this->Resolution[0] - 1, 0, this->Resolution[1] - 1, 0, 0 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_FLOAT, 1);
  return 1;
}

namespace
{

void AddVector(vtkFieldData* fd, const char* name, const double* v, int n)
{
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  for (int i = 0; i < n; ++i)
  {
    a->InsertNextValue(v[i]);
  }
  fd->AddArray(a);
}

} // namespace

int vtkPhaseSpaceColumnDensity::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* input = vtkUnstructuredGrid::GetData(inputVector[0], 0);
  vtkImageData* output = vtkImageData::GetData(outputVector, 0);
  output->Initialize();
  const int width = this->Resolution[0], height = this->Resolution[1];
  if (!input || input->GetNumberOfCells() == 0 || width <= 0 || height <= 0)
  {
    vtkErrorMacro("Need a non-empty tetrahedral mesh and a positive resolution.");
    return 0;
  }
  // The image frame: rays along d, image axes right and up.
  double d[3] = { this->ViewDirection[0], this->ViewDirection[1], this->ViewDirection[2] };
  double up[3] = { this->ViewUp[0], this->ViewUp[1], this->ViewUp[2] };
  if (vtkMath::Normalize(d) == 0.0)
  {
    vtkErrorMacro("ViewDirection is zero.");
    return 0;
  }
  const double along = vtkMath::Dot(up, d);
  for (int a = 0; a < 3; ++a)
  {
    up[a] -= along * d[a];
  }
  if (vtkMath::Normalize(up) < 1e-12)
  {
    vtkErrorMacro("ViewUp is parallel to ViewDirection.");
    return 0;
  }
  double right[3];
  vtkMath::Cross(d, up, right);
  double bounds[6];
  input->GetBounds(bounds);
  const double centre[3] = { 0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]),
    0.5 * (bounds[4] + bounds[5]) };
  double halfRight = 0.0, halfUp = 0.0, halfDepth = 0.0;
  for (int corner = 0; corner < 8; ++corner)
  {
    double offset[3];
    for (int a = 0; a < 3; ++a)
    {
      offset[a] = bounds[2 * a + ((corner >> a) & 1)] - centre[a];
    }
    halfRight = std::max(halfRight, std::abs(vtkMath::Dot(offset, right)));
    halfUp = std::max(halfUp, std::abs(vtkMath::Dot(offset, up)));
    halfDepth = std::max(halfDepth, std::abs(vtkMath::Dot(offset, d)));
  }
  // Square pixels, the whole projected box inside (a hair of margin for rounding).
  const double pixel = 1.0001 * std::max(2.0 * halfRight / width, 2.0 * halfUp / height);
  darksheet::Camera camera;
  camera.Parallel = true;
  camera.ParallelScale = 0.5 * pixel * height;
  camera.FocalPoint = glm::dvec3(centre[0], centre[1], centre[2]);
  camera.Position = camera.FocalPoint - (2.0 * halfDepth + 1.0) * glm::dvec3(d[0], d[1], d[2]);
  camera.ViewUp = glm::dvec3(up[0], up[1], up[2]);

  std::string error;
  vtkInternals& in = *this->Internals;
  if (!in.MakeContextCurrent(error))
  {
    vtkErrorMacro("GPU column density unavailable: " << error);
    return 0;
  }
  darksheet::Image image;
  try
  {
    std::vector<float> pointCopy;
    vtkPhaseSpaceCoreBridge::UploadGeometry(*in.Engine, input, this->DensityArrayName, pointCopy);
    in.Engine->SetCamera(camera);
    darksheet::GPURenderSettings settings;
    settings.Width = width;
    settings.Height = height;
    settings.Mode = darksheet::RenderMode::ColumnDensity;
    if (!in.Engine->RenderToImage(settings, image, error))
    {
      throw darksheet::Error(error);
    }
  }
  catch (const darksheet::Error& e)
  {
    vtkErrorMacro("GPU column density failed: " << e.what());
    return 0;
  }

  output->SetDimensions(width, height, 1);
  output->SetSpacing(pixel, pixel, 1.0);
  output->SetOrigin(-0.5 * pixel * (width - 1), -0.5 * pixel * (height - 1), 0.0);
  vtkNew<vtkFloatArray> column;
  column->SetName("ColumnDensity");
  column->SetNumberOfTuples(static_cast<vtkIdType>(width) * height);
  std::copy(image.ColumnDensity.begin(), image.ColumnDensity.end(), column->GetPointer(0));
  output->GetPointData()->SetScalars(column);
  double mass = 0.0;
  for (float v : image.ColumnDensity)
  {
    mass += v;
  }
  vtkFieldData* fd = output->GetFieldData();
  const double area = pixel * pixel;
  AddVector(fd, "PixelArea", &area, 1);
  mass *= area;
  AddVector(fd, "MassInView", &mass, 1);
  AddVector(fd, "ImageCentre", centre, 3);
  AddVector(fd, "ImageRight", right, 3);
  AddVector(fd, "ImageUp", up, 3);
  AddVector(fd, "ViewDirection", d, 3);
  return 1;
}

void vtkPhaseSpaceColumnDensity::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ViewDirection: " << this->ViewDirection[0] << " " << this->ViewDirection[1]
     << " " << this->ViewDirection[2] << "\n";
  os << indent << "ViewUp: " << this->ViewUp[0] << " " << this->ViewUp[1] << " " << this->ViewUp[2]
     << "\n";
  os << indent << "Resolution: " << this->Resolution[0] << " x " << this->Resolution[1] << "\n";
  os << indent << "DensityArrayName: " << this->DensityArrayName << "\n";
}
