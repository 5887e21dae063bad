vtk_module_add_module(DarkSheet::Representation
  CLASSES vtkPhaseSpaceVolumeRepresentation
  SOURCES PhaseSpaceExitGuard.cxx PhaseSpaceParticlePiece.cxx PhaseSpaceBoxDistribution.cxx
  PRIVATE_HEADERS PhaseSpaceParticlePiece.h PhaseSpaceBoxDistribution.h)
# The box path speaks the core's Lagrangian boxes and kd bricks.
vtk_module_link(DarkSheet::Representation PRIVATE DarkSheetCore)
