set(classes
  vtkNBodySnapshotReader
  vtkNBodySnapshotWriter
  vtkZeldovichSource)
set(nowrap_classes
  vtkDarkSheetSMP
  vtkLagrangianBlockExchange
  vtkLeadingTuplesView
  vtkParticlePieceRequestKey
  vtkPhaseSpaceMeshBuilder)

vtk_module_add_module(DarkSheet::Filters
  CLASSES ${classes}
  NOWRAP_CLASSES ${nowrap_classes})
vtk_module_link(DarkSheet::Filters PRIVATE DarkSheetCore)
