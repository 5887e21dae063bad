// darksheet-render: an exact, noise-free volume rendering of a phase-space mesh to PNG.
//
//   darksheet-render [--snapshot FILE] [--output FILE.png] [--size W H] [--grid N]
//                    [--box KPC_H] [--seed S] [--redshift Z] [--column-density]
//                    [--threads T]
//
// Without --snapshot it renders the embedded default: a Zel'dovich cosmic web.
// Progress goes to stderr; bad input gives a clear message and a non-zero exit.
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeProperty.h"
#include "vtkZeldovichSource.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>

namespace
{

struct Options
{
  std::string Snapshot;
  std::string Output = "darksheet-default.png";
  int Width = 768;
  int Height = 768;
  int Grid = 64;
  double Box = 100000.0;
  int Seed = 42;
  double Redshift =
    1.0; // z = 1: sheets and filaments before the Zel'dovich approximation smears them
  bool ColumnDensity = false;
  int Threads = 0;
};

[[noreturn]] void Usage(const char* message)
{
  std::cerr << "darksheet-render: " << message << "\n"
            << "usage: darksheet-render [--snapshot FILE] [--output FILE.png] [--size W H]\n"
            << "       [--grid N] [--box KPC_H] [--seed S] [--redshift Z] [--column-density]\n"
            << "       [--threads T]\n";
  std::exit(2);
}

Options Parse(int argc, char* argv[])
{
  Options o;
  auto next = [&](int& i) -> const char*
  {
    if (i + 1 >= argc)
    {
      Usage((std::string(argv[i]) + " needs a value").c_str());
    }
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--snapshot")
      o.Snapshot = next(i);
    else if (a == "--output")
      o.Output = next(i);
    else if (a == "--size")
    {
      o.Width = std::atoi(next(i));
      o.Height = std::atoi(next(i));
    }
    else if (a == "--grid")
      o.Grid = std::atoi(next(i));
    else if (a == "--box")
      o.Box = std::atof(next(i));
    else if (a == "--seed")
      o.Seed = std::atoi(next(i));
    else if (a == "--redshift")
      o.Redshift = std::atof(next(i));
    else if (a == "--column-density")
      o.ColumnDensity = true;
    else if (a == "--threads")
      o.Threads = std::atoi(next(i));
    else if (a == "--help" || a == "-h")
      Usage("exact reference rendering to PNG");
    else
      Usage(("unknown option " + a).c_str());
  }
  if (o.Width <= 0 || o.Height <= 0 || o.Grid < 2)
  {
    Usage("image size must be positive and the grid at least 2");
  }
  return o;
}

double FieldScalar(vtkDataObject* data, const char* name, int component = 0)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(component, 0) : std::nan("");
}

} // namespace

int main(int argc, char* argv[])
{
  const Options options = Parse(argc, argv);
  vtkSmartPointer<vtkAlgorithm> source;
  if (options.Snapshot.empty())
  {
    vtkNew<vtkZeldovichSource> zeldovich;
    zeldovich->SetGridSize(options.Grid);
    zeldovich->SetBoxSize(options.Box);
    zeldovich->SetSeed(options.Seed);
    zeldovich->SetRedshift(options.Redshift);
    source = zeldovich;
    std::cerr << "darksheet-render: Zel'dovich cosmic web, " << options.Grid << "^3 particles, "
              << options.Box / 1000.0 << " Mpc/h box, z = " << options.Redshift << "\n";
  }
  else
  {
    vtkNew<vtkNBodySnapshotReader> reader;
    reader->SetFileName(options.Snapshot.c_str());
    source = reader;
    std::cerr << "darksheet-render: reading " << options.Snapshot << "\n";
  }
  source->Update();
  auto* mesh = vtkUnstructuredGrid::SafeDownCast(source->GetOutputDataObject(0));
  if (!mesh || mesh->GetNumberOfCells() == 0)
  {
    std::cerr << "darksheet-render: no mesh to render (see the error above)\n";
    return 1;
  }
  const double box = FieldScalar(mesh, "BoxSize");
  const double meanDensity = FieldScalar(mesh, "MeanDensity");
  const double dims = FieldScalar(mesh, "LagrangianDimensions");
  std::cerr << "darksheet-render: " << mesh->GetNumberOfCells() << " tetrahedra\n";

  // An oblique perspective view of the whole box.
  vtkNew<vtkCamera> camera;
  const double c = 0.5 * box;
  camera->SetFocalPoint(c, c, c);
  camera->SetPosition(c + 1.55 * box, c + 1.0 * box, c + 1.25 * box);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetViewAngle(30.0);
  if (options.ColumnDensity)
  {
    camera->ParallelProjectionOn();
    camera->SetPosition(c, c, c + 2.0 * box);
    camera->SetViewUp(0.0, 1.0, 0.0);
    camera->SetParallelScale(0.5 * box);
  }
  vtkNew<vtkVolumeProperty> property;
  vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(property, meanDensity, box / dims);

  vtkNew<vtkPhaseSpaceReferenceRenderer> renderer;
  renderer->SetInputData(mesh);
  renderer->SetCamera(camera);
  renderer->SetVolumeProperty(property);
  renderer->SetImageSize(options.Width, options.Height);
  renderer->SetNumberOfThreads(options.Threads);
  renderer->SetMode(options.ColumnDensity ? vtkPhaseSpaceReferenceRenderer::ColumnDensity
                                          : vtkPhaseSpaceReferenceRenderer::EmissionAbsorption);
  renderer->Update();
  vtkImageData* image = renderer->GetOutput();
  if (!image || image->GetNumberOfPoints() == 0)
  {
    std::cerr << "darksheet-render: rendering failed (see the error above)\n";
    return 1;
  }
  if (options.ColumnDensity)
  {
    // Map log10 column density to grey for the PNG; the numbers stay in the image data.
    vtkDataArray* column = image->GetPointData()->GetArray("ColumnDensity");
    vtkDataArray* rgba = image->GetPointData()->GetArray("RGBA");
    const double mean = meanDensity * box;
    for (vtkIdType p = 0; p < image->GetNumberOfPoints(); ++p)
    {
      const double v = column->GetTuple1(p) / mean;
      const double g = v > 0 ? std::clamp((std::log10(v) + 0.5) / 2.5, 0.0, 1.0) : 0.0;
      rgba->SetTuple4(p, g, g, g, 1.0);
    }
  }
  if (!renderer->WritePNG(options.Output.c_str()))
  {
    return 1;
  }
  std::cout << "darksheet-render: wrote " << options.Output << " (" << options.Width << " x "
            << options.Height << ")\n";
  return 0;
}
