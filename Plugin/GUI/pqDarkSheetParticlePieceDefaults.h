/**
 * @class   pqDarkSheetParticlePieceDefaults
 * @brief   In the ParaView GUI, a Lagrangian particle piece's display starts with an
 *          opacity unit distance of the Lagrangian spacing, as a tet mesh does.
 *
 * ParaView sets a new display's ScalarOpacityUnitDistance to the input's approximate cell
 * length, the bounds' diagonal over the cube root of the cell count, which for a tet mesh
 * of the particles is about the Lagrangian spacing. A Lagrangian particle piece (DarkSheet's
 * reader or Zel'dovich source on BuildMesh Automatic, the default, or off: points without
 * cells, the tets implicit) has no cells, so it gets the whole diagonal, about 55 times the
 * spacing, which makes the Phase Space Volume in Color Map Editor mode a faint fog. When a
 * display of such a piece is created with that value, this gives it the mean Lagrangian
 * spacing instead (vtkPhaseSpaceMeshBuilder::LagrangianSpacing), the unit the README's
 * examples use. A value the user or the settings chose is left alone, and so is any later
 * change. (pvpython and pvbatch have no such hook: scripts set the property, as the README
 * shows.)
 */
#ifndef pqDarkSheetParticlePieceDefaults_h
#define pqDarkSheetParticlePieceDefaults_h

#include <QObject>

class pqRepresentation;

class pqDarkSheetParticlePieceDefaults : public QObject
{
  Q_OBJECT
  typedef QObject Superclass;

public:
  pqDarkSheetParticlePieceDefaults(QObject* parent = nullptr);
  ~pqDarkSheetParticlePieceDefaults() override;

  void startup();
  void shutdown();

private Q_SLOTS:
  void representationAdded(pqRepresentation* representation);

private:
  Q_DISABLE_COPY(pqDarkSheetParticlePieceDefaults)
};

#endif
