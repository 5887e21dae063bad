#include "vtkPhaseSpaceCoreBridge.h"

#include "vtkCamera.h"
#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkDiscretizableColorTransferFunction.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkMath.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkSmartPointer.h"
#include "vtkTypeInt32Array.h"
#include "vtkTypeInt64Array.h"
#include "vtkTypeUInt64Array.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeProperty.h"

#include "Core/Common/Error.h"
#include "Core/Render/TransferFunctionPresets.h"
#include "PhaseSpaceGLEngine.h"

#include <algorithm>
#include <cmath>

vtkStandardNewMacro(vtkPhaseSpaceCoreBridge);

darksheet::Camera vtkPhaseSpaceCoreBridge::ConvertCamera(vtkCamera* camera, double aspect)
{
  darksheet::Camera c;
  const double* p = camera->GetPosition();
  const double* f = camera->GetFocalPoint();
  const double* u = camera->GetViewUp();
  c.Position = glm::dvec3(p[0], p[1], p[2]);
  c.FocalPoint = glm::dvec3(f[0], f[1], f[2]);
  c.ViewUp = glm::dvec3(u[0], u[1], u[2]);
  c.ViewAngleDegrees = camera->GetViewAngle();
  if (camera->GetUseHorizontalViewAngle() && aspect > 0.0)
  {
    const double half = vtkMath::RadiansFromDegrees(0.5 * camera->GetViewAngle());
    c.ViewAngleDegrees = 2.0 * vtkMath::DegreesFromRadians(std::atan(std::tan(half) / aspect));
  }
  c.Parallel = camera->GetParallelProjection() != 0;
  c.ParallelScale = camera->GetParallelScale();
  // A tile of a magnified screenshot (vtkWindowToImageFilter) is an off-axis window.
  const double* windowCenter = camera->GetWindowCenter();
  c.WindowCenter = glm::dvec2(windowCenter[0], windowCenter[1]);
  return c;
}

// VTK's transfer functions map scalar values through their nodes; both are sampled over
// the union of their node ranges, the tables a GPU mapper uploads too.
//
// Two conventions for Log10. VTK scripts (nodesAreDensities false): when the colour
// function is in log mode (VTK_CTF_LOG10) its nodes are densities and the tables sample it
// at rho = 10^s, uniformly in s = log10(rho); otherwise the nodes are already log10(rho)
// values. ParaView's colour-map editor always places its nodes at data values, densities
// here, so its representation reads them as densities whatever the maps' Log Scale says
// (nodesAreDensities true): Log10 then puts both maps on a log10 axis, as their log modes
// do; a linear map's nodes read as log10 values would leave the image empty.
namespace
{

/// A copy of the colour function in its log mode (interpolated in log10 of the value),
/// discretized as the original is (ParaView's colour maps are discretizable).
vtkSmartPointer<vtkColorTransferFunction> ColorOnLogAxis(vtkColorTransferFunction* color)
{
  auto copy = vtk::TakeSmartPointer(color->NewInstance());
  copy->DeepCopy(color);
  auto* discretizable = vtkDiscretizableColorTransferFunction::SafeDownCast(color);
  if (auto* discretizableCopy = vtkDiscretizableColorTransferFunction::SafeDownCast(copy))
  {
    discretizableCopy->SetDiscretize(discretizable->GetDiscretize());
    discretizableCopy->SetNumberOfValues(discretizable->GetNumberOfValues());
    discretizableCopy->SetUseLogScale(1);
    discretizableCopy->Build();
  }
  else
  {
    copy->SetScale(VTK_CTF_LOG10);
  }
  return copy;
}

vtkSmartPointer<vtkPiecewiseFunction> OpacityOnLogAxis(vtkPiecewiseFunction* opacity)
{
  vtkNew<vtkPiecewiseFunction> copy;
  copy->DeepCopy(opacity);
  copy->SetUseLogScale(true);
  return copy.Get();
}

} // namespace

darksheet::TransferFunction vtkPhaseSpaceCoreBridge::ConvertTransferFunction(
  vtkVolumeProperty* property, darksheet::ScalarScale scale, bool nodesAreDensities)
{
  darksheet::TransferFunction tf;
  tf.Scale = scale;
  vtkSmartPointer<vtkColorTransferFunction> color = property->GetRGBTransferFunction(0);
  vtkSmartPointer<vtkPiecewiseFunction> opacity = property->GetScalarOpacity(0);
  const bool log10 = scale == darksheet::ScalarScale::Log10;
  if (log10 && nodesAreDensities)
  {
    color = color->GetScale() == VTK_CTF_LOG10 ? color : ColorOnLogAxis(color);
    opacity = opacity->GetUseLogScale() ? opacity : OpacityOnLogAxis(opacity);
  }
  const bool densityNodes = log10 && color->GetScale() == VTK_CTF_LOG10;
  double range[2] = { VTK_DOUBLE_MAX, VTK_DOUBLE_MIN };
  for (const double* r : { color->GetRange(), opacity->GetRange() })
  {
    range[0] = std::min(range[0], r[0]);
    range[1] = std::max(range[1], r[1]);
  }
  if (densityNodes)
  {
    // Densities are positive; a non-positive node cannot be placed on a log axis.
    range[0] = std::log10(std::max(range[0], 1e-30 * std::max(range[1], 1e-30)));
    range[1] = std::log10(std::max(range[1], 1e-30));
  }
  if (!(range[1] > range[0]))
  {
    range[1] = range[0] + 1.0;
  }
  tf.RangeMin = range[0];
  tf.RangeMax = range[1];
  // On a log scale, VTK's piecewise function gives NaN between a non-positive node and the
  // next one, where its colour function falls back to linear interpolation: those samples
  // take the same opacity function interpolated linearly, as the colours are. (A NaN in the
  // table would be opaque on the GPU engine and transparent on the CPU engine.)
  vtkNew<vtkPiecewiseFunction> linearOpacity;
  linearOpacity->DeepCopy(opacity);
  linearOpacity->SetUseLogScale(false);
  const auto finiteOr0 = [](double v) { return std::isfinite(v) ? v : 0.0; };
  const int n = TransferFunctionTableSize;
  tf.Colors.resize(n);
  tf.Opacities.resize(n);
  for (int i = 0; i < n; ++i)
  {
    const double s = range[0] + (range[1] - range[0]) * i / (n - 1);
    const double x = densityNodes ? std::pow(10.0, s) : s;
    double rgb[3];
    color->GetColor(x, rgb);
    tf.Colors[i] = glm::vec3(finiteOr0(rgb[0]), finiteOr0(rgb[1]), finiteOr0(rgb[2]));
    double alpha = opacity->GetValue(x);
    alpha = std::isfinite(alpha) ? alpha : finiteOr0(linearOpacity->GetValue(x));
    tf.Opacities[i] = static_cast<float>(std::clamp(alpha, 0.0, 1.0));
  }
  tf.ScalarOpacityUnitDistance = property->GetScalarOpacityUnitDistance(0);
  return tf;
}

darksheet::TetMeshView vtkPhaseSpaceCoreBridge::ViewTetMesh(
  vtkUnstructuredGrid* input, const std::string& densityName, std::vector<float>& pointCopy)
{
  if (!input || !input->GetPoints())
  {
    throw darksheet::Error("input has no points");
  }
  const vtkIdType nCells = input->GetNumberOfCells();
  vtkUnsignedCharArray* types = input->GetCellTypesArray();
  for (vtkIdType c = 0; c < nCells; ++c)
  {
    if (types->GetValue(c) != VTK_TETRA)
    {
      throw darksheet::Error("input cell " + std::to_string(c) +
        " is not a tetrahedron; only tetrahedral meshes can be rendered");
    }
  }
  auto* density = vtkFloatArray::SafeDownCast(input->GetCellData()->GetArray(densityName.c_str()));
  if (!density || density->GetNumberOfComponents() != 1)
  {
    throw darksheet::Error("input has no float cell array '" + densityName + "'");
  }
  darksheet::TetMeshView view;
  vtkPoints* points = input->GetPoints();
  if (auto* fp = vtkFloatArray::SafeDownCast(points->GetData()))
  {
    view.Points = fp->GetPointer(0);
  }
  else
  {
    pointCopy.resize(3 * points->GetNumberOfPoints());
    for (vtkIdType p = 0; p < points->GetNumberOfPoints(); ++p)
    {
      const double* x = points->GetPoint(p);
      for (int a = 0; a < 3; ++a)
      {
        pointCopy[3 * p + a] = static_cast<float>(x[a]);
      }
    }
    view.Points = pointCopy.data();
  }
  view.NumberOfPoints = static_cast<std::size_t>(points->GetNumberOfPoints());
  // All cells are tets, so the connectivity is exactly 4 ids per cell in cell order.
  vtkCellArray* cells = input->GetCells();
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
  view.Density = density->GetPointer(0);
  view.NumberOfTets = static_cast<std::size_t>(nCells);
  return view;
}

namespace
{

/// Whether the input still is the whole mesh in the reader's point order (field data
/// PointOrder): 6 n tets, points = the n particles in Lagrangian order then the periodic
/// copies. Field data travel through filters that reorder points or keep a part of the
/// cells (a piece of the parallel reader, ParaView's redistribution for ordered
/// compositing, a clip), so the field data alone do not say it: a piece (LagrangianBlock
/// not the whole grid) is not, and the particle IDs must follow the order (O(points), once
/// per new geometry).
bool IsWholeLagrangianMesh(vtkUnstructuredGrid* input, std::size_t n)
{
  vtkFieldData* fd = input->GetFieldData();
  auto* copies = vtkDataArray::SafeDownCast(fd->GetAbstractArray("PeriodicCopySource"));
  const vtkIdType copyCount = copies ? copies->GetNumberOfTuples() : 0;
  if (input->GetNumberOfCells() != static_cast<vtkIdType>(6 * n) ||
    input->GetNumberOfPoints() != static_cast<vtkIdType>(n) + copyCount)
  {
    return false;
  }
  if (auto* block = vtkDataArray::SafeDownCast(fd->GetAbstractArray("LagrangianBlock")))
  {
    auto* dims = vtkDataArray::SafeDownCast(fd->GetAbstractArray("LagrangianDimensions"));
    if (block->GetNumberOfValues() != 6)
    {
      return false;
    }
    for (int a = 0; a < 3; ++a)
    {
      if (block->GetComponent(2 * a, 0) != 0 ||
        block->GetComponent(2 * a + 1, 0) != dims->GetComponent(a, 0))
      {
        return false;
      }
    }
  }
  auto* ids = vtkTypeUInt64Array::SafeDownCast(input->GetPointData()->GetArray("ParticleID"));
  if (!ids)
  {
    return false;
  }
  const vtkTypeUInt64* id = ids->GetPointer(0);
  for (std::size_t i = 1; i < n; ++i)
  {
    if (id[i] != id[0] + i)
    {
      return false;
    }
  }
  for (vtkIdType c = 0; c < copyCount; ++c)
  {
    const auto source = static_cast<std::size_t>(copies->GetComponent(c, 0));
    if (source >= n || id[n + c] != id[source])
    {
      return false;
    }
  }
  return true;
}

} // namespace

vtkPhaseSpaceCoreBridge::LagrangianInfo vtkPhaseSpaceCoreBridge::GetLagrangianInfo(
  vtkUnstructuredGrid* input)
{
  LagrangianInfo info;
  vtkFieldData* fd = input ? input->GetFieldData() : nullptr;
  auto array = [&](const char* name)
  { return fd ? vtkDataArray::SafeDownCast(fd->GetAbstractArray(name)) : nullptr; };
  vtkDataArray* dims = array("LagrangianDimensions");
  vtkDataArray* box = array("BoxSize");
  vtkDataArray* mass = array("TetrahedronMass");
  vtkDataArray* count = array("NumberOfLagrangianPoints");
  if (!dims || !box || !mass || !count || dims->GetNumberOfValues() != 3 ||
    box->GetNumberOfValues() != 3 || !vtkFloatArray::SafeDownCast(input->GetPoints()->GetData()))
  {
    return info;
  }
  std::size_t n = 1;
  for (int a = 0; a < 3; ++a)
  {
    info.Dims[a] = static_cast<int>(dims->GetComponent(a, 0));
    info.BoxSize[a] = box->GetComponent(a, 0);
    n *= static_cast<std::size_t>(std::max(info.Dims[a], 0));
  }
  info.TetrahedronMass = mass->GetComponent(0, 0);
  info.Valid = n > 0 && static_cast<double>(n) == count->GetComponent(0, 0) &&
    info.TetrahedronMass > 0.0 && IsWholeLagrangianMesh(input, n);
  return info;
}

void vtkPhaseSpaceCoreBridge::UploadGeometry(darksheet::PhaseSpaceGLEngine& engine,
  vtkUnstructuredGrid* input, const std::string& densityName, std::vector<float>& pointCopy)
{
  const LagrangianInfo lagrangian = GetLagrangianInfo(input);
  if (lagrangian.Valid)
  {
    auto* xyz = vtkFloatArray::SafeDownCast(input->GetPoints()->GetData());
    engine.SetLagrangianParticles(
      xyz->GetPointer(0), lagrangian.Dims.data(), lagrangian.BoxSize, lagrangian.TetrahedronMass);
    return;
  }
  const darksheet::TetMeshView mesh = ViewTetMesh(input, densityName, pointCopy);
  std::vector<std::uint32_t> wide; // the engine takes 32-bit indices
  const std::uint32_t* connectivity = mesh.Connectivity32;
  if (!connectivity)
  {
    wide.assign(mesh.Connectivity64, mesh.Connectivity64 + 4 * mesh.NumberOfTets);
    connectivity = wide.data();
  }
  engine.SetTetrahedra(
    mesh.Points, mesh.NumberOfPoints, connectivity, mesh.Density, mesh.NumberOfTets);
}

darksheet::TransferFunction vtkPhaseSpaceCoreBridge::PresetTransferFunction(
  vtkUnstructuredGrid* input, const std::string& densityName)
{
  vtkFieldData* fd = input->GetFieldData();
  auto field = [&](const char* name, int index)
  {
    auto* a = vtkDataArray::SafeDownCast(fd->GetAbstractArray(name));
    return a && a->GetNumberOfValues() > index ? a->GetComponent(index, 0) : -1.0;
  };
  double mean = field("MeanDensity", 0);
  double spacing = field("BoxSize", 0) / field("LagrangianDimensions", 0);
  if (!(mean > 0.0))
  {
    auto* density =
      vtkFloatArray::SafeDownCast(input->GetCellData()->GetArray(densityName.c_str()));
    if (!density || density->GetNumberOfTuples() == 0)
    {
      throw darksheet::Error("input has no float cell array '" + densityName + "'");
    }
    std::vector<float> values(
      density->GetPointer(0), density->GetPointer(0) + density->GetNumberOfTuples());
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    mean = values[values.size() / 2];
  }
  if (!(spacing > 0.0) || !std::isfinite(spacing))
  {
    double b[6];
    input->GetBounds(b);
    const double volume = (b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]);
    spacing = std::cbrt(6.0 * volume / std::max<vtkIdType>(1, input->GetNumberOfCells()));
  }
  return PresetTransferFunction(mean, spacing);
}

darksheet::TransferFunction vtkPhaseSpaceCoreBridge::PresetTransferFunction(
  double meanDensity, double spacing)
{
  return darksheet::SampleTransferFunctionPreset("cosmic-web", meanDensity, spacing);
}
