vtk_module_add_module(DarkSheet::Representation
  CLASSES vtkPhaseSpaceVolumeRepresentation
  SOURCES PhaseSpaceExitGuard.cxx)
