set(classes
  vtkPhaseSpaceReferenceRenderer)

vtk_module_add_module(DarkSheet::Rendering
  CLASSES ${classes})
vtk_module_link(DarkSheet::Rendering PRIVATE DarkSheetCore)
