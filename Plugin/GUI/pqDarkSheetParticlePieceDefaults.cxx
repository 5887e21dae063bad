#include "pqDarkSheetParticlePieceDefaults.h"

#include "pqApplicationCore.h"
#include "pqDataRepresentation.h"
#include "pqServerManagerModel.h"
#include "vtkPVArrayInformation.h"
#include "vtkPVDataInformation.h"
#include "vtkPVDataSetAttributesInformation.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkSMPropertyHelper.h"
#include "vtkSMProxy.h"
#include "vtkSMSourceProxy.h"

#include <cmath>

namespace
{
constexpr const char* UnitDistanceProperty = "ScalarOpacityUnitDistance";

// What ParaView's approximate cell length gives an input without cells: the diagonal.
double CellFreeDefault(vtkPVDataInformation* info)
{
  double b[6];
  info->GetBounds(b);
  return std::sqrt(
    (b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) + (b[5] - b[4]) * (b[5] - b[4]));
}

// The piece's mean Lagrangian spacing when the input is a Lagrangian particle piece (no
// cells, DarkSheet's field data); else 0. Every rank's piece carries the whole grid's
// particle count, so its gathered range is one value, and the gathered bounds are all
// ranks' pieces together, the box.
double ParticlePieceSpacing(vtkPVDataInformation* info)
{
  if (!info || info->GetNumberOfCells() != 0 || info->GetNumberOfPoints() == 0)
  {
    return 0.0;
  }
  vtkPVDataSetAttributesInformation* fields = info->GetFieldDataInformation();
  vtkPVArrayInformation* particles =
    fields ? fields->GetArrayInformation(vtkPhaseSpaceMeshBuilder::LagrangianPointsArray) : nullptr;
  if (!particles)
  {
    return 0.0;
  }
  double bounds[6];
  info->GetBounds(bounds);
  return vtkPhaseSpaceMeshBuilder::LagrangianSpacing(bounds, particles->GetComponentRange(0)[1]);
}
}

pqDarkSheetParticlePieceDefaults::pqDarkSheetParticlePieceDefaults(QObject* parent)
  : Superclass(parent)
{
}

pqDarkSheetParticlePieceDefaults::~pqDarkSheetParticlePieceDefaults() = default;

void pqDarkSheetParticlePieceDefaults::startup()
{
  // Direct: the slot runs inside Show(), after ParaView set the domain defaults and before
  // the display's first update.
  QObject::connect(pqApplicationCore::instance()->getServerManagerModel(),
    &pqServerManagerModel::representationAdded, this,
    &pqDarkSheetParticlePieceDefaults::representationAdded, Qt::DirectConnection);
}

void pqDarkSheetParticlePieceDefaults::shutdown()
{
  if (pqApplicationCore* core = pqApplicationCore::instance())
  {
    QObject::disconnect(core->getServerManagerModel(), nullptr, this, nullptr);
  }
}

void pqDarkSheetParticlePieceDefaults::representationAdded(pqRepresentation* representation)
{
  auto* display = qobject_cast<pqDataRepresentation*>(representation);
  vtkSMProxy* proxy = display ? display->getProxy() : nullptr;
  if (!proxy || !proxy->GetProperty(UnitDistanceProperty) || !proxy->GetProperty("Input"))
  {
    return;
  }
  // From the proxy: the pq object does not know its input yet while it is being added.
  vtkSMPropertyHelper input(proxy, "Input", /*quiet=*/true);
  auto* source = vtkSMSourceProxy::SafeDownCast(input.GetAsProxy());
  vtkPVDataInformation* info = source ? source->GetDataInformation(input.GetOutputPort()) : nullptr;
  const double spacing = ParticlePieceSpacing(info);
  if (spacing <= 0.0)
  {
    return;
  }
  vtkSMPropertyHelper unitDistance(proxy, UnitDistanceProperty);
  const double diagonal = CellFreeDefault(info);
  // Only ParaView's cell-free default is replaced (equal up to rounding).
  if (std::abs(unitDistance.GetAsDouble() - diagonal) <= 1e-9 * diagonal)
  {
    unitDistance.Set(spacing);
    proxy->UpdateVTKObjects();
  }
}
