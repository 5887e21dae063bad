#include "vtkPhaseSpaceMeshBuilder.h"

#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkCellType.h"
#include "vtkDarkSheetSMP.h"
#include "vtkDataObject.h"
#include "vtkDataSetAttributes.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkInformation.h"
#include "vtkInformationIntegerKey.h"
#include "vtkIntArray.h"
#include "vtkLeadingTuplesView.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkParticlePieceRequestKey.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSMPTools.h"
#include "vtkSignedCharArray.h"
#include "vtkStringArray.h"
#include "vtkTypeInt32Array.h"
#include "vtkTypeInt64Array.h"
#include "vtkTypeUInt32Array.h"
#include "vtkTypeUInt64Array.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"
#include "Core/IO/ParticleSet.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <new>
#include <numeric>
#include <sstream>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

vtkStandardNewMacro(vtkPhaseSpaceMeshBuilder);
vtkInformationKeyMacro(vtkPhaseSpaceMeshBuilder, AUTOMATIC_MESH_KIND, Integer);

vtkInformationIntegerKey* vtkPhaseSpaceMeshBuilder::PARTICLE_PIECE_SUFFICES()
{
  // Never deleted: vtkCommonInformationKeyManager would delete it after ParaView has
  // unloaded the plugin that holds its class's code (a crash at exit).
  static auto* key = new vtkParticlePieceRequestKey(
    "PARTICLE_PIECE_SUFFICES", "vtkPhaseSpaceMeshBuilder", AUTOMATIC_MESH_KIND());
  return key;
}

void vtkPhaseSpaceMeshBuilder::AcceptParticlePiece(vtkInformation* inputPortInfo)
{
  if (inputPortInfo)
  {
    inputPortInfo->Set(PARTICLE_PIECE_SUFFICES(), 1);
  }
}

void vtkPhaseSpaceMeshBuilder::AnnounceRequest(vtkInformation* outInfo)
{
  // On the source's port, whence REQUEST_INFORMATION copies it onto every port downstream.
  if (outInfo && !outInfo->Has(PARTICLE_PIECE_SUFFICES()))
  {
    outInfo->Set(PARTICLE_PIECE_SUFFICES(), 1);
  }
}

vtkPhaseSpaceMeshBuilder::MeshKind vtkPhaseSpaceMeshBuilder::KindToBuild(
  int mode, vtkInformation* outInfo)
{
  switch (mode)
  {
    case BuildMeshOff:
      return ParticlePiece;
    case BuildMeshAutomatic:
      return static_cast<vtkParticlePieceRequestKey*>(PARTICLE_PIECE_SUFFICES())
          ->ConsumersWantCells(outInfo)
        ? TetrahedralMesh
        : ParticlePiece;
    default:
      return TetrahedralMesh;
  }
}

double vtkPhaseSpaceMeshBuilder::LagrangianSpacing(const double bounds[6], double lagrangianPoints)
{
  const double volume = (bounds[1] - bounds[0]) * (bounds[3] - bounds[2]) * (bounds[5] - bounds[4]);
  if (!(volume > 0.0) || !(lagrangianPoints >= 1.0))
  {
    return 0.0;
  }
  return std::cbrt(volume / lagrangianPoints);
}

void vtkPhaseSpaceMeshBuilder::RecordKind(int mode, MeshKind kind, vtkDataObject* output)
{
  if (!output)
  {
    return;
  }
  if (mode == BuildMeshAutomatic)
  {
    output->GetInformation()->Set(AUTOMATIC_MESH_KIND(), kind);
  }
  else
  {
    output->GetInformation()->Remove(AUTOMATIC_MESH_KIND());
  }
}

namespace
{

/// Storage for an output array that VTK will release with free(). Arrays of megabytes are
/// 2 MiB aligned and advised to use transparent huge pages (Linux, where THP is in
/// "madvise" mode): a mesh is hundreds of MB written once, and with 4 KiB pages the
/// first-touch page faults cost about as much as computing it.
void* AllocateOutput(std::size_t bytes)
{
#ifdef __linux__
  constexpr std::size_t hugePage = std::size_t(2) << 20;
  if (bytes >= hugePage)
  {
    void* memory = nullptr;
    if (posix_memalign(&memory, hugePage, bytes) != 0)
    {
      return nullptr;
    }
    madvise(memory, bytes, MADV_HUGEPAGE); // advice only; failure changes nothing
    return memory;
  }
#endif
  return malloc(std::max<std::size_t>(bytes, 1));
}

/// A named array of `tuples` uninitialised tuples in AllocateOutput's storage.
template <typename ArrayT>
vtkNew<ArrayT> MakeArray(const char* name, int components, vtkIdType tuples)
{
  using Value = typename ArrayT::ValueType;
  const vtkIdType values = components * tuples;
  auto* memory = static_cast<Value*>(AllocateOutput(sizeof(Value) * std::size_t(values)));
  if (!memory)
  {
    throw std::bad_alloc();
  }
  vtkNew<ArrayT> array;
  array->SetName(name);
  array->SetNumberOfComponents(components);
  array->SetArray(memory, values, /*save=*/0, vtkAbstractArray::VTK_DATA_ARRAY_FREE);
  return array;
}

void AddScalar(vtkFieldData* fd, const char* name, double value)
{
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
}

void AddString(vtkFieldData* fd, const char* name, const std::string& value)
{
  vtkNew<vtkStringArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
}

std::string PointOrderText(
  const darksheet::LagrangianGrid& grid, const darksheet::LagrangianBlock& block)
{
  if (!block.HasGhostPlane && block.OwnedPlanes() == grid.Dims[0])
  {
    return "points 0..N-1 are the particles in Lagrangian order, index = (i*ny + j)*nz + k; "
           "point N+c is a periodic copy of point PeriodicCopySource[c] shifted by a multiple "
           "of BoxSize";
  }
  return "a piece of the mesh: the cells of Lagrangian planes i0 <= i < i1 (LagrangianBlock "
         "i0 i1 j0 j1 k0 k1), 6 tets each; points 0..M-1 are their particles, M = (i1-i0)*ny*nz, "
         "index = ((i-i0)*ny + j)*nz + k; points M..M+ny*nz-1 are the ghost plane i1 mod nx "
         "(another piece's particles, vtkGhostType DUPLICATEPOINT), when i0 < i1; then point "
         "P+c is a periodic copy of point PeriodicCopySource[c] shifted by a multiple of "
         "BoxSize (a ghost when its source is)";
}

// The field data of both kinds of output; `copies` is null for the particle piece, which has
// no periodic copies.
void AddFieldData(vtkFieldData* fd, const darksheet::ParticleSet& particles,
  const darksheet::LagrangianGrid& grid, const darksheet::LagrangianBlock& block,
  const std::vector<std::uint32_t>* copies, const std::string& pointOrder)
{
  vtkNew<vtkIntArray> dims;
  dims->SetName("LagrangianDimensions");
  dims->SetNumberOfValues(3);
  for (int a = 0; a < 3; ++a)
  {
    dims->SetValue(a, grid.Dims[a]);
  }
  fd->AddArray(dims);
  vtkNew<vtkDoubleArray> box;
  box->SetName("BoxSize");
  box->SetNumberOfValues(3);
  for (int a = 0; a < 3; ++a)
  {
    box->SetValue(a, particles.BoxSize[a]);
  }
  fd->AddArray(box);
  AddScalar(fd, vtkPhaseSpaceMeshBuilder::LagrangianPointsArray,
    static_cast<double>(grid.NumberOfPoints()));
  if (copies)
  {
    vtkNew<vtkTypeUInt32Array> copySource;
    copySource->SetName("PeriodicCopySource");
    copySource->SetNumberOfValues(static_cast<vtkIdType>(copies->size()));
    std::copy(copies->begin(), copies->end(), copySource->GetPointer(0));
    fd->AddArray(copySource);
  }

  const double boxVolume = particles.BoxSize[0] * particles.BoxSize[1] * particles.BoxSize[2];
  AddScalar(fd, "ParticleMass", particles.ParticleMass);
  AddScalar(fd, "TetrahedronMass", particles.ParticleMass / darksheet::TetsPerCell);
  AddScalar(fd, "MeanDensity", particles.ParticleMass * grid.NumberOfPoints() / boxVolume);
  AddScalar(fd, "ScaleFactor", particles.ScaleFactor);
  AddScalar(fd, "Redshift", particles.Redshift);
  AddScalar(fd, "OmegaMatter", particles.Cosmo.OmegaMatter);
  AddScalar(fd, "OmegaLambda", particles.Cosmo.OmegaLambda);
  AddScalar(fd, "HubbleParam", particles.Cosmo.HubbleParam);
  const darksheet::Units& u = particles.CodeUnits;
  AddString(fd, "LengthUnit", u.LengthName + " (comoving)");
  AddString(fd, "MassUnit", u.MassName);
  AddString(fd, "VelocityUnit", u.VelocityName + " (peculiar)");
  AddString(fd, "DensityUnit", u.MassName + " / (" + u.LengthName + ")^3 (comoving)");
  vtkNew<vtkIntArray> cells;
  cells->SetName("LagrangianBlock");
  cells->SetNumberOfValues(6);
  for (int a = 0; a < 3; ++a)
  {
    cells->SetValue(2 * a, block.CellBegin[a]);
    cells->SetValue(2 * a + 1, block.CellEnd[a]);
  }
  fd->AddArray(cells);
  AddString(fd, "PointOrder", pointOrder);
  AddString(fd, "TetrahedronSplit",
    "6 tets per cube (i,j,k)-(i+1,j+1,k+1), tet 6*cell+s, corners c = dx + 2dy + 4dz: "
    "(0,1,3,7) (0,5,1,7) (0,3,2,7) (0,2,6,7) (0,4,5,7) (0,6,4,7); corners unwrapped "
    "periodically relative to corner 0");
  AddString(fd, "Source", particles.SourceDescription);
}

vtkSmartPointer<vtkCellArray> MakeTetCells(
  const darksheet::PhaseSpaceTessellation& tessellation, const std::uint32_t* connectivity)
{
  const auto tets = static_cast<vtkIdType>(tessellation.NumberOfTets());
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  if (tessellation.NumberOfPoints() < 0x7FFFFFFFull &&
    4 * tessellation.NumberOfTets() < 0x7FFFFFFFull)
  {
    auto offsets = MakeArray<vtkTypeInt32Array>(nullptr, 1, tets + 1);
    auto* o = offsets->GetPointer(0);
    vtkSMPTools::For(0, tets + 1,
      [&](vtkIdType b, vtkIdType e)
      {
        for (vtkIdType t = b; t < e; ++t)
        {
          o[t] = static_cast<vtkTypeInt32>(4 * t);
        }
      });
    vtkNew<vtkTypeInt32Array> conn;
    // The connectivity was written in place as uint32 values below 2^31.
    conn->SetArray(reinterpret_cast<vtkTypeInt32*>(const_cast<std::uint32_t*>(connectivity)),
      4 * tets, /*save=*/0, vtkAbstractArray::VTK_DATA_ARRAY_FREE);
    cells->SetData(offsets, conn);
    return cells;
  }
  vtkNew<vtkTypeInt64Array> offsets;
  offsets->SetNumberOfValues(tets + 1);
  for (vtkIdType t = 0; t <= tets; ++t)
  {
    offsets->SetValue(t, 4 * t);
  }
  vtkNew<vtkTypeInt64Array> conn;
  conn->SetNumberOfValues(4 * tets);
  std::copy(connectivity, connectivity + 4 * tets, conn->GetPointer(0));
  free(const_cast<std::uint32_t*>(connectivity));
  cells->SetData(offsets, conn);
  return cells;
}

// vtkGhostType of `points` points whose first `owned` are this piece's and the next up to
// `particles` are the ghost plane's (DUPLICATEPOINT); the flags of the rest are left to
// the caller.
vtkSmartPointer<vtkUnsignedCharArray> GhostFlags(
  std::size_t owned, std::size_t particles, std::size_t points)
{
  auto ghosts = vtkSmartPointer<vtkUnsignedCharArray>::New();
  ghosts->SetName(vtkDataSetAttributes::GhostArrayName());
  ghosts->SetNumberOfValues(static_cast<vtkIdType>(points));
  unsigned char* flag = ghosts->GetPointer(0);
  std::fill_n(flag, owned, static_cast<unsigned char>(0));
  std::fill(flag + owned, flag + particles, vtkDataSetAttributes::DUPLICATEPOINT);
  return ghosts;
}

// DUPLICATEPOINT on the points another piece owns: the ghost plane, the periodic copies of
// ghost-plane particles.
vtkSmartPointer<vtkUnsignedCharArray> GhostPoints(
  const darksheet::PhaseSpaceTessellation& tessellation)
{
  const std::size_t owned = tessellation.NumberOfCells(); // one base particle per cell
  const std::size_t particles = tessellation.NumberOfParticles();
  const auto& copySource = tessellation.GetCopySource();
  auto ghosts = GhostFlags(owned, particles, tessellation.NumberOfPoints());
  unsigned char* flag = ghosts->GetPointer(0);
  for (std::size_t c = 0; c < copySource.size(); ++c)
  {
    flag[particles + c] = copySource[c] < owned ? 0 : vtkDataSetAttributes::DUPLICATEPOINT;
  }
  return ghosts;
}

void FillMesh(const darksheet::ParticleSet& particles, const darksheet::LagrangianGrid& grid,
  const darksheet::PhaseSpaceTessellation& tessellation, vtkUnstructuredGrid* mesh,
  const std::function<void(double)>& progress)
{
  const auto nPoints = static_cast<vtkIdType>(tessellation.NumberOfPoints());
  const auto nTets = static_cast<vtkIdType>(tessellation.NumberOfTets());
  const std::size_t nParticles = particles.Size();
  const auto& copySource = tessellation.GetCopySource();

  auto xyz = MakeArray<vtkFloatArray>("Points", 3, nPoints);
  tessellation.FillPoints(xyz->GetPointer(0));
  vtkNew<vtkPoints> points;
  points->SetData(xyz);

  // Allocated for free() so the 32-bit connectivity array can adopt it without a copy.
  auto* connectivity = static_cast<std::uint32_t*>(
    AllocateOutput(sizeof(std::uint32_t) * 4 * tessellation.NumberOfTets()));
  if (!connectivity)
  {
    throw darksheet::Error("phase-space mesh: out of memory for the connectivity");
  }
  auto density = MakeArray<vtkFloatArray>(vtkPhaseSpaceMeshBuilder::DensityArray, 1, nTets);
  auto parity = MakeArray<vtkSignedCharArray>("StreamParity", 1, nTets);
  tessellation.FillCells(connectivity, density->GetPointer(0), parity->GetPointer(0),
    particles.ParticleMass, particles.Masses.empty() ? nullptr : particles.Masses.data());
  if (progress)
  {
    progress(0.8);
  }
  vtkSmartPointer<vtkCellArray> cells = MakeTetCells(tessellation, connectivity);
  auto types = MakeArray<vtkUnsignedCharArray>(nullptr, 1, nTets);
  std::fill_n(types->GetPointer(0), nTets, static_cast<unsigned char>(VTK_TETRA));

  // Points 0..N-1 are the block's particles themselves: straight copies; then the periodic
  // copies.
  auto velocity = MakeArray<vtkFloatArray>("Velocity", 3, nPoints);
  auto ids = MakeArray<vtkTypeUInt64Array>("ParticleID", 1, nPoints);
  float* v = velocity->GetPointer(0);
  vtkTypeUInt64* id = ids->GetPointer(0);
  if (particles.Velocities.empty())
  {
    std::fill_n(v, 3 * nPoints, 0.0f);
  }
  else
  {
    std::copy_n(&particles.Velocities[0].x, 3 * nParticles, v);
  }
  std::copy_n(particles.IDs.data(), nParticles, id);
  for (std::size_t c = 0; c < copySource.size(); ++c)
  {
    const std::size_t s = copySource[c], p = nParticles + c;
    if (!particles.Velocities.empty())
    {
      std::copy_n(&particles.Velocities[s].x, 3, v + 3 * p);
    }
    id[p] = particles.IDs[s];
  }

  mesh->Initialize();
  if (tessellation.GetBlock().HasGhostPlane || tessellation.GetBlock().Empty())
  {
    mesh->GetPointData()->AddArray(GhostPoints(tessellation));
  }
  mesh->SetPoints(points);
  mesh->SetCells(types, cells);
  mesh->GetCellData()->AddArray(density);
  mesh->GetCellData()->SetActiveScalars(vtkPhaseSpaceMeshBuilder::DensityArray);
  mesh->GetCellData()->AddArray(parity);
  mesh->GetPointData()->AddArray(velocity);
  mesh->GetPointData()->SetActiveVectors("Velocity");
  mesh->GetPointData()->AddArray(ids);
  AddFieldData(mesh->GetFieldData(), particles, grid, tessellation.GetBlock(),
    &tessellation.GetCopySource(), PointOrderText(grid, tessellation.GetBlock()));
}

// The Lagrangian particle piece: the block's particles (owned, then the ghost plane) as the
// points of an unstructured grid without cells; the tets stay implicit.
void FillParticlePiece(const darksheet::ParticleSet& particles,
  const darksheet::LagrangianGrid& grid, const darksheet::LagrangianBlock& block,
  vtkUnstructuredGrid* piece)
{
  const std::size_t count = darksheet::BlockParticleCount(grid, block);
  const auto n = static_cast<vtkIdType>(count);
  auto xyz = MakeArray<vtkFloatArray>("Points", 3, n);
  auto velocity = MakeArray<vtkFloatArray>("Velocity", 3, n);
  auto ids = MakeArray<vtkTypeUInt64Array>("ParticleID", 1, n);
  if (n > 0)
  {
    std::copy_n(&particles.Positions[0].x, 3 * n, xyz->GetPointer(0));
    if (particles.Velocities.empty())
    {
      std::fill_n(velocity->GetPointer(0), 3 * n, 0.0f);
    }
    else
    {
      std::copy_n(&particles.Velocities[0].x, 3 * n, velocity->GetPointer(0));
    }
    std::copy_n(particles.IDs.data(), n, ids->GetPointer(0));
  }
  vtkNew<vtkPoints> points;
  points->SetData(xyz);
  // Empty cell arrays rather than none: code that walks the cells finds zero of them.
  vtkNew<vtkUnsignedCharArray> types;
  vtkNew<vtkCellArray> cells;
  piece->Initialize();
  if (block.HasGhostPlane || block.Empty())
  {
    piece->GetPointData()->AddArray(
      GhostFlags(darksheet::BlockCellCount(grid, block), count, count));
  }
  piece->SetPoints(points);
  piece->SetCells(types, cells);
  piece->GetPointData()->AddArray(velocity);
  piece->GetPointData()->SetActiveVectors("Velocity");
  piece->GetPointData()->AddArray(ids);
  AddFieldData(piece->GetFieldData(), particles, grid, block, nullptr,
    vtkPhaseSpaceMeshBuilder::ParticlePiecePointOrder);
}

// The first `count` particles (a block's owned ones) as vertices. When `piece`, the
// Lagrangian particle piece of the same block, is given, its points start with these
// particles: its arrays are shared (the whole grid) or viewed (a slab, whose ghost plane
// follows), not copied, so the particles are held once whichever output is used.
void FillParticles(const darksheet::ParticleSet& particles, std::size_t count, vtkPolyData* output,
  vtkUnstructuredGrid* piece)
{
  const auto n = static_cast<vtkIdType>(count);
  vtkSmartPointer<vtkDataArray> xyz, velocity, ids;
  if (piece && piece->GetNumberOfPoints() == n && n > 0)
  {
    xyz = piece->GetPoints()->GetData();
    velocity = piece->GetPointData()->GetArray("Velocity");
    ids = piece->GetPointData()->GetArray("ParticleID");
  }
  else if (piece && piece->GetNumberOfPoints() > n && n > 0)
  {
    xyz = vtkLeadingTuplesView::Of(piece->GetPoints()->GetData(), n);
    velocity = vtkLeadingTuplesView::Of(piece->GetPointData()->GetArray("Velocity"), n);
    ids = vtkLeadingTuplesView::Of(piece->GetPointData()->GetArray("ParticleID"), n);
  }
  else
  {
    auto newXyz = MakeArray<vtkFloatArray>("Points", 3, n);
    auto newVelocity = MakeArray<vtkFloatArray>("Velocity", 3, n);
    auto newIds = MakeArray<vtkTypeUInt64Array>("ParticleID", 1, n);
    if (n > 0)
    {
      std::copy_n(&particles.Positions[0].x, 3 * n, newXyz->GetPointer(0));
      if (particles.Velocities.empty())
      {
        std::fill_n(newVelocity->GetPointer(0), 3 * n, 0.0f);
      }
      else
      {
        std::copy_n(&particles.Velocities[0].x, 3 * n, newVelocity->GetPointer(0));
      }
      std::copy_n(particles.IDs.data(), n, newIds->GetPointer(0));
    }
    xyz = newXyz.Get();
    velocity = newVelocity.Get();
    ids = newIds.Get();
  }
  vtkNew<vtkPoints> points;
  points->SetData(xyz);
  auto offsets = MakeArray<vtkTypeInt32Array>(nullptr, 1, n + 1);
  auto conn = MakeArray<vtkTypeInt32Array>(nullptr, 1, n);
  std::iota(offsets->GetPointer(0), offsets->GetPointer(0) + n + 1, vtkTypeInt32(0));
  std::iota(conn->GetPointer(0), conn->GetPointer(0) + n, vtkTypeInt32(0));
  vtkNew<vtkCellArray> verts;
  verts->SetData(offsets, conn);
  output->Initialize();
  output->SetPoints(points);
  output->SetVerts(verts);
  output->GetPointData()->AddArray(velocity);
  output->GetPointData()->SetActiveVectors("Velocity");
  output->GetPointData()->AddArray(ids);
  if (!particles.Masses.empty())
  {
    auto masses = MakeArray<vtkFloatArray>("Mass", 1, n);
    std::copy_n(particles.Masses.begin(), n, masses->GetPointer(0));
    output->GetPointData()->AddArray(masses);
  }
}

} // namespace

void vtkPhaseSpaceMeshBuilder::Build(darksheet::ParticleSet& particles,
  const std::array<int, 3>& dims, const std::string& sourceName, vtkUnstructuredGrid* mesh,
  vtkPolyData* points, const std::function<void(double)>& progress, int piece, int pieces,
  MeshKind kind)
{
  darksheet::CheckFinitePositions(particles, sourceName);
  const darksheet::LagrangianGrid grid =
    darksheet::ChooseLagrangianGrid(particles.IDs, dims, sourceName);
  const darksheet::LagrangianBlock block = darksheet::SlabOfPiece(grid, piece, pieces);
  if (pieces == 1)
  {
    BuildBlock(particles, grid, block, sourceName, mesh, points, progress, kind);
    return;
  }
  darksheet::ParticleSet mine =
    darksheet::ParticlesOfPiece(particles, grid, piece, pieces, sourceName);
  BuildBlock(mine, grid, block, sourceName, mesh, points, progress, kind);
}

void vtkPhaseSpaceMeshBuilder::BuildBlock(darksheet::ParticleSet& particles,
  const darksheet::LagrangianGrid& grid, const darksheet::LagrangianBlock& block,
  const std::string& sourceName, vtkUnstructuredGrid* mesh, vtkPolyData* points,
  const std::function<void(double)>& progress, MeshKind kind)
{
  darksheet::SortIntoBlockOrder(particles, grid, block, sourceName);
  if (progress)
  {
    progress(0.3);
  }
  if (mesh && kind == ParticlePiece)
  {
    FillParticlePiece(particles, grid, block, mesh);
  }
  else if (mesh)
  {
    const darksheet::PhaseSpaceTessellation tessellation(
      particles.Positions.data(), grid, block, particles.BoxSize, vtkDarkSheetSMP::For);
    if (progress)
    {
      progress(0.5);
    }
    FillMesh(particles, grid, tessellation, mesh, progress);
  }
  if (points)
  {
    FillParticles(particles, darksheet::BlockCellCount(grid, block), points,
      kind == ParticlePiece ? mesh : nullptr);
  }
  if (progress)
  {
    progress(1.0);
  }
}

void vtkPhaseSpaceMeshBuilder::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
