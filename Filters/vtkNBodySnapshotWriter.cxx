#include "vtkNBodySnapshotWriter.h"

#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkInformation.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkPointSet.h"
#include "vtkStringArray.h"

#include "Core/Common/Error.h"
#include "Core/IO/SnapshotIO.h"

#include <algorithm>
#include <cmath>
#include <string>

vtkStandardNewMacro(vtkNBodySnapshotWriter);

int vtkNBodySnapshotWriter::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkPointSet");
  return 1;
}

namespace
{

double FieldValue(vtkFieldData* fd, const char* name, int component, bool required)
{
  vtkDataArray* a = fd ? vtkDataArray::SafeDownCast(fd->GetAbstractArray(name)) : nullptr;
  if (!a || a->GetNumberOfValues() <= component)
  {
    if (required)
    {
      throw darksheet::Error(std::string("input has no field data '") + name + "'");
    }
    return std::nan("");
  }
  // Value number `component` in tuple-major order, whatever the array's tuple layout.
  const int nc = a->GetNumberOfComponents();
  return a->GetComponent(component / nc, component % nc);
}

// The particles of a mesh or particle piece are its first points: those of the cells it
// owns (LagrangianBlock), before its ghost plane and periodic copies. Other inputs (the
// particles output, a mesh without a block) are all theirs, or their first
// NumberOfLagrangianPoints.
vtkIdType OwnedParticleCount(vtkPointSet* input)
{
  vtkFieldData* fd = input->GetFieldData();
  vtkIdType n = input->GetNumberOfPoints();
  const double lagrangianPoints = FieldValue(fd, "NumberOfLagrangianPoints", 0, false);
  if (std::isfinite(lagrangianPoints))
  {
    n = static_cast<vtkIdType>(lagrangianPoints);
  }
  if (std::isfinite(FieldValue(fd, "LagrangianBlock", 5, false)))
  {
    n = 1;
    for (int a = 0; a < 3; ++a)
    {
      n *= static_cast<vtkIdType>(std::max(0.0,
        FieldValue(fd, "LagrangianBlock", 2 * a + 1, true) -
          FieldValue(fd, "LagrangianBlock", 2 * a, true)));
    }
  }
  if (n > input->GetNumberOfPoints())
  {
    throw darksheet::Error("input has " + std::to_string(input->GetNumberOfPoints()) +
      " points, fewer than its " + std::to_string(n) + " particles (field data " +
      "NumberOfLagrangianPoints / LagrangianBlock)");
  }
  return n;
}

darksheet::ParticleSet ParticlesFromInput(vtkPointSet* input)
{
  darksheet::ParticleSet set;
  vtkFieldData* fd = input->GetFieldData();
  vtkDataArray* ids = input->GetPointData()->GetArray("ParticleID");
  if (!ids)
  {
    throw darksheet::Error("input has no point data 'ParticleID'");
  }
  vtkDataArray* velocity = input->GetPointData()->GetArray("Velocity");
  const vtkIdType n = OwnedParticleCount(input);
  for (int a = 0; a < 3; ++a)
  {
    set.BoxSize[a] = FieldValue(fd, "BoxSize", a, true);
  }
  set.ParticleMass = FieldValue(fd, "ParticleMass", 0, true);
  set.ScaleFactor = FieldValue(fd, "ScaleFactor", 0, true);
  const double z = FieldValue(fd, "Redshift", 0, false);
  set.Redshift = std::isfinite(z) ? z : 1.0 / set.ScaleFactor - 1.0;
  set.Cosmo.OmegaMatter = FieldValue(fd, "OmegaMatter", 0, false);
  set.Cosmo.OmegaLambda = FieldValue(fd, "OmegaLambda", 0, false);
  set.Cosmo.HubbleParam = FieldValue(fd, "HubbleParam", 0, false);
  set.Positions.resize(n);
  set.Velocities.resize(n);
  set.IDs.resize(n);
  for (vtkIdType p = 0; p < n; ++p)
  {
    double x[3];
    input->GetPoint(p, x);
    set.Positions[p] = glm::vec3(x[0], x[1], x[2]);
    if (velocity)
    {
      const double* v = velocity->GetTuple3(p);
      set.Velocities[p] = glm::vec3(v[0], v[1], v[2]);
    }
    else
    {
      set.Velocities[p] = glm::vec3(0.0f);
    }
    set.IDs[p] = static_cast<std::uint64_t>(ids->GetComponent(p, 0));
  }
  return set;
}

} // namespace

void vtkNBodySnapshotWriter::WriteData()
{
  vtkPointSet* input = vtkPointSet::SafeDownCast(this->GetInput());
  if (!input || this->FileName.empty())
  {
    vtkErrorMacro("Need an input and a file name.");
    return;
  }
  try
  {
    const darksheet::ParticleSet particles = ParticlesFromInput(input);
    switch (this->Format)
    {
      case GadgetFormat2:
        darksheet::WriteGadgetFormat2(
          this->FileName, particles, darksheet::GadgetHeaderVariant::Gadget2, this->ParticleType);
        break;
      case GadgetFormat2Native:
        darksheet::WriteGadgetFormat2(
          this->FileName, particles, darksheet::GadgetHeaderVariant::Gadget4, this->ParticleType);
        break;
      default:
        darksheet::WriteGadgetHDF5(this->FileName, particles, this->ParticleType);
        break;
    }
  }
  catch (const darksheet::Error& e)
  {
    vtkErrorMacro(<< this->FileName << ": " << e.what());
  }
}

void vtkNBodySnapshotWriter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << this->FileName << "\n";
  os << indent << "Format: " << this->Format << "\n";
  os << indent << "ParticleType: " << this->ParticleType << "\n";
}
