vtk_module_add_module(DarkSheet::Representation
  CLASSES vtkPhaseSpaceVolumeRepresentation
  SOURCES PhaseSpaceExitGuard.cxx PhaseSpaceBoxDistribution.cxx
  PRIVATE_HEADERS PhaseSpaceBoxDistribution.h)
# (PhaseSpaceParticlePiece.h, the input's reading, is DarkSheet::Rendering's: the mass maps
# read particle pieces too.)
# The box path speaks the core's Lagrangian boxes and kd bricks.
vtk_module_link(DarkSheet::Representation PRIVATE DarkSheetCore)
