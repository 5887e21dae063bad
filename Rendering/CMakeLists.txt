set(classes
  vtkPhaseSpaceColumnDensity
  vtkPhaseSpaceReferenceRenderer
  vtkPhaseSpaceStillFrames
  vtkPhaseSpaceVolumeMapper)
# Its API speaks the core's types, so it is not client-server wrapped.
set(private_classes
  vtkPhaseSpaceCPUEngine
  vtkPhaseSpaceCoreBridge)

vtk_module_add_module(DarkSheet::Rendering
  CLASSES ${classes}
  PRIVATE_CLASSES ${private_classes}
  SOURCES PhaseSpaceFilterContext.cxx PhaseSpaceLodMesh.cxx PhaseSpaceParticlePiece.cxx
    PhaseSpaceRankSum.cxx
  # PhaseSpaceParticlePiece.h is also read by DarkSheet::Representation (in the build tree).
  PRIVATE_HEADERS PhaseSpaceFilterContext.h PhaseSpaceLodMesh.h PhaseSpaceParticlePiece.h
    PhaseSpaceRankSum.h)
# DarkSheetHeadless: the mass map's EGL context on ranks without an X display
# (PhaseSpaceFilterContext.h).
vtk_module_link(DarkSheet::Rendering PRIVATE DarkSheetCore DarkSheetGLEngine DarkSheetEngineControl
  DarkSheetHeadless)
