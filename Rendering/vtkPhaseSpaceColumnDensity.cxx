#include "vtkPhaseSpaceColumnDensity.h"

#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkLogger.h"
#include "vtkMath.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPhaseSpaceCoreBridge.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "PhaseSpaceFilterContext.h"
#include "PhaseSpaceGLEngine.h"
#include "PhaseSpaceRankSum.h"

#include <algorithm>
#include <cmath>
#include <vector>

vtkStandardNewMacro(vtkPhaseSpaceColumnDensity);

// The private context (an offscreen window, or headless EGL where no X display answers)
// exists only to own a GL context for the engine.
struct vtkPhaseSpaceColumnDensity::vtkInternals
{
  PhaseSpaceFilterContext Context;
  std::unique_ptr<darksheet::PhaseSpaceGLEngine> Engine; // after Context: destroyed first

  ~vtkInternals()
  {
    std::string ignored;
    if (this->Engine && this->Context.MakeCurrent(ignored))
    {
      this->Engine->ReleaseGraphicsResources();
    }
  }

  bool MakeContextCurrent(std::string& error)
  {
    if (!this->Context.MakeCurrent(error))
    {
      return false;
    }
    static bool saidHeadless = false; // once per process: every new map makes a context
    if (this->Context.IsHeadless() && !saidHeadless)
    {
      vtkLog(INFO, "DarkSheet mass map: GL context of " << this->Context.Description());
      saidHeadless = true;
    }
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

vtkCxxSetObjectMacro(vtkPhaseSpaceColumnDensity, Controller, vtkMultiProcessController);

vtkPhaseSpaceColumnDensity::vtkPhaseSpaceColumnDensity()
  : Internals(new vtkInternals)
{
  this->SetController(vtkMultiProcessController::GetGlobalController());
}

vtkPhaseSpaceColumnDensity::~vtkPhaseSpaceColumnDensity()
{
  this->SetController(nullptr);
}

int vtkPhaseSpaceColumnDensity::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkUnstructuredGrid");
  // Tets or a particle piece: a reader on BuildMesh Automatic builds no tets for this.
  vtkPhaseSpaceMeshBuilder::AcceptParticlePiece(info);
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

// The view: rays along Direction, image axes Right and Up, a parallel camera whose square
// pixels fit the projected bounds of the whole mesh (on every rank the same).
struct vtkPhaseSpaceColumnDensity::ViewFrame
{
  double Direction[3];
  double Up[3];
  double Right[3];
  double Centre[3];
  double Pixel = 0.0;
  darksheet::Camera Camera;
};

std::string vtkPhaseSpaceColumnDensity::MakeFrame(const double bounds[6], ViewFrame& f) const
{
  const int width = this->Resolution[0], height = this->Resolution[1];
  if (width <= 0 || height <= 0)
  {
    return "Resolution must be positive";
  }
  double* d = f.Direction;
  double* up = f.Up;
  std::copy(this->ViewDirection, this->ViewDirection + 3, d);
  std::copy(this->ViewUp, this->ViewUp + 3, up);
  if (vtkMath::Normalize(d) == 0.0)
  {
    return "ViewDirection is zero";
  }
  const double along = vtkMath::Dot(up, d);
  for (int a = 0; a < 3; ++a)
  {
    up[a] -= along * d[a];
  }
  if (vtkMath::Normalize(up) < 1e-12)
  {
    return "ViewUp is parallel to ViewDirection";
  }
  vtkMath::Cross(d, up, f.Right);
  if (!(bounds[0] <= bounds[1] && bounds[2] <= bounds[3] && bounds[4] <= bounds[5]))
  {
    return ""; // no tets anywhere: the caller reports that, once all ranks know it
  }
  for (int a = 0; a < 3; ++a)
  {
    f.Centre[a] = 0.5 * (bounds[2 * a] + bounds[2 * a + 1]);
  }
  double halfRight = 0.0, halfUp = 0.0, halfDepth = 0.0;
  for (int corner = 0; corner < 8; ++corner)
  {
    double offset[3];
    for (int a = 0; a < 3; ++a)
    {
      offset[a] = bounds[2 * a + ((corner >> a) & 1)] - f.Centre[a];
    }
    halfRight = std::max(halfRight, std::abs(vtkMath::Dot(offset, f.Right)));
    halfUp = std::max(halfUp, std::abs(vtkMath::Dot(offset, up)));
    halfDepth = std::max(halfDepth, std::abs(vtkMath::Dot(offset, d)));
  }
  // Square pixels, the whole projected box inside (a hair of margin for rounding).
  f.Pixel = 1.0001 * std::max(2.0 * halfRight / width, 2.0 * halfUp / height);
  f.Camera.Parallel = true;
  f.Camera.ParallelScale = 0.5 * f.Pixel * height;
  f.Camera.FocalPoint = glm::dvec3(f.Centre[0], f.Centre[1], f.Centre[2]);
  f.Camera.Position = f.Camera.FocalPoint - (2.0 * halfDepth + 1.0) * glm::dvec3(d[0], d[1], d[2]);
  f.Camera.ViewUp = glm::dvec3(up[0], up[1], up[2]);
  return "";
}

namespace
{

// The engine rebuilds the tets from the particles alone when the field data describes a
// Lagrangian grid and the points hold it (vtkPhaseSpaceCoreBridge::UploadGeometry). A
// piece of a distributed mesh keeps the whole mesh's field data but only some of its tets,
// so it goes to the engine as explicit tets: a shallow copy without the field data.
vtkSmartPointer<vtkUnstructuredGrid> ExplicitUnlessWhole(vtkUnstructuredGrid* piece)
{
  auto* count =
    vtkDataArray::SafeDownCast(piece->GetFieldData()->GetAbstractArray("NumberOfLagrangianPoints"));
  const bool whole = count && count->GetNumberOfValues() == 1 &&
    6.0 * count->GetComponent(0, 0) == piece->GetNumberOfCells();
  if (!count || whole)
  {
    return piece;
  }
  auto copy = vtkSmartPointer<vtkUnstructuredGrid>::New();
  copy->ShallowCopy(piece);
  vtkNew<vtkFieldData> none;
  copy->SetFieldData(none);
  return copy;
}

} // namespace

// This rank's tets into `column` (per pixel, mass / pixel area); a non-empty message on error.
// A particle piece's boxes go to the engine as boxes (their tets built on the GPU from the
// points), a mesh as UploadGeometry gives it.
std::string vtkPhaseSpaceColumnDensity::DepositPiece(
  const darksheet::ranks::OwnedTets& tets, const ViewFrame& frame, std::vector<double>& column)
{
  std::string error;
  vtkInternals& in = *this->Internals;
  if (!in.MakeContextCurrent(error))
  {
    return "GPU column density unavailable: " + error;
  }
  darksheet::Image image;
  try
  {
    std::vector<float> pointCopy;
    if (tets.Boxes)
    {
      in.Engine->SetLagrangianBoxes(*tets.Boxes);
    }
    else
    {
      vtkPhaseSpaceCoreBridge::UploadGeometry(
        *in.Engine, ExplicitUnlessWhole(tets.Cells), this->DensityArrayName, pointCopy);
    }
    in.Engine->SetCamera(frame.Camera);
    darksheet::GPURenderSettings settings;
    settings.Width = this->Resolution[0];
    settings.Height = this->Resolution[1];
    settings.Mode = darksheet::RenderMode::ColumnDensity;
    if (!in.Engine->RenderToImage(settings, image, error))
    {
      throw darksheet::Error(error);
    }
  }
  catch (const darksheet::Error& e)
  {
    return std::string("GPU column density failed: ") + e.what();
  }
  column.assign(image.ColumnDensity.begin(), image.ColumnDensity.end());
  return "";
}

// Collective under a parallel controller (see the class comment): the calls to
// darksheet::ranks are reached by every rank in the same order, whatever happened before.
int vtkPhaseSpaceColumnDensity::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  namespace ranks = darksheet::ranks;
  vtkUnstructuredGrid* input = vtkUnstructuredGrid::GetData(inputVector[0], 0);
  vtkImageData* output = vtkImageData::GetData(outputVector, 0);
  output->Initialize();
  vtkMultiProcessController* controller = this->Controller;
  const bool root = ranks::Index(controller) == 0;

  // A mesh's own cells, or a particle piece's slab as Lagrangian boxes (ranks::OwnTets).
  const ranks::OwnedTets owned = ranks::OwnTets(input, "Phase Space Column Density");
  const long long tets = owned.Count;
  double bounds[6];
  ranks::TetBounds(owned, bounds);
  ViewFrame frame;
  std::string error = owned.Error;
  if (error.empty())
  {
    error = this->MakeFrame(bounds, frame); // settings only: bounds are local
  }
  ranks::Agreement agreed = ranks::Agree(controller, error, tets, input);
  if (!agreed.Error.empty())
  {
    vtkErrorMacro("Phase space column density: " << agreed.Error);
    return 0;
  }
  const std::string duplication = ranks::DuplicationWarning(agreed);
  if (!duplication.empty() && ranks::Index(controller) == 0)
  {
    vtkWarningMacro(<< duplication);
  }
  ranks::UniteBounds(controller, bounds);
  if (agreed.Tets == 0)
  {
    vtkErrorMacro("Need a non-empty tetrahedral mesh or Lagrangian particle piece (no piece on"
                  " any of the "
      << ranks::Count(controller) << " ranks holds a cell or a Lagrangian cell).");
    return 0;
  }
  this->MakeFrame(bounds, frame);

  const int width = this->Resolution[0], height = this->Resolution[1];
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  std::vector<double> column(pixels, 0.0);
  error = tets > 0 ? this->DepositPiece(owned, frame, column) : std::string();
  agreed = ranks::Agree(controller, error, tets);
  if (!agreed.Error.empty())
  {
    vtkErrorMacro(<< agreed.Error);
    return 0;
  }
  // Each rank's image is its fixed-point sums rounded once to float (the engine's). Those
  // partial images are added in double and rounded once more: every pixel is a sum of
  // non-negative masses, so each rounding is relative to at most the pixel's value, and the
  // result is within (ranks + 1) float roundings of the single-rank image. The ranks' fixed-
  // point units differ (each from its own mass bound: its tet count times its largest tet
  // mass), which is why the sums are not added in fixed point; with fewer tets of the same
  // masses a rank's unit is no coarser than the single-rank one.
  ranks::SumOntoRoot(controller, column);

  const double area = frame.Pixel * frame.Pixel;
  double mass = 0.0;
  vtkNew<vtkFloatArray> image;
  image->SetName("ColumnDensity");
  if (root)
  {
    image->SetNumberOfTuples(static_cast<vtkIdType>(pixels));
    for (std::size_t p = 0; p < pixels; ++p)
    {
      const float value = static_cast<float>(column[p]);
      image->SetValue(static_cast<vtkIdType>(p), value);
      mass += value;
    }
    mass *= area;
  }
  mass = ranks::FromRoot(controller, mass);

  // Rank 0 holds the image; the others an empty image on the same grid (class comment).
  if (root)
  {
    output->SetDimensions(width, height, 1);
  }
  else
  {
    output->SetExtent(0, -1, 0, -1, 0, -1);
  }
  output->SetSpacing(frame.Pixel, frame.Pixel, 1.0);
  output->SetOrigin(-0.5 * frame.Pixel * (width - 1), -0.5 * frame.Pixel * (height - 1), 0.0);
  output->GetPointData()->SetScalars(image);
  vtkFieldData* fd = output->GetFieldData();
  AddVector(fd, "PixelArea", &area, 1);
  AddVector(fd, "MassInView", &mass, 1);
  AddVector(fd, "ImageCentre", frame.Centre, 3);
  AddVector(fd, "ImageRight", frame.Right, 3);
  AddVector(fd, "ImageUp", frame.Up, 3);
  AddVector(fd, "ViewDirection", frame.Direction, 3);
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
  os << indent << "Controller: " << this->Controller << "\n";
}
