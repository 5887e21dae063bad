// darksheet-benchmark-read: how long reading and meshing a snapshot takes, how much memory
// the mesh needs, and how long the exact reference renderer takes on it. A benchmark, not
// a test: it prints markdown tables and asserts nothing (Utilities/benchmark-read-mesh.sh
// builds and runs it).
//
//   darksheet-benchmark-read [--sizes 64,128,256] [--render-grids 64,128]
//                            [--images 256,512] [--runs R] [--part all|read|render]
//                            [--no-shuffle] [--smp BACKEND] [--tmp DIR]
//
// For each n of --sizes a Zel'dovich snapshot of n^3 particles (box 100 Mpc/h, z = 0,
// particles shuffled out of Lagrangian order as in a real snapshot) is generated and
// written as GADGET-4 style HDF5 (not timed), then timed: (a) darksheet::ReadSnapshot,
// (b) vtkNBodySnapshotReader::Update() (header, read, Lagrangian sort, tessellation, VTK
// arrays of both outputs), median of R runs (default 3 for n <= 128, else 1), plus one
// run split into its phases. Memory: the mesh output's GetActualMemorySize per particle
// and the increase of the process's peak RSS (VmHWM, reset through /proc/self/clear_refs
// before each measurement). Every size runs in its own child process, so sizes do not
// share heaps; big arrays are mmap-allocated (M_MMAP_THRESHOLD 1 MiB) so that freed
// memory leaves the RSS between measurements.
#include "SpawnSelf.h"
#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPolyData.h"
#include "vtkSMPTools.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeProperty.h"

#include "Core/Common/Error.h"
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/IO/ParticleSet.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace
{

constexpr double BoxKpcPerH = 100000.0;
constexpr double GoalSeconds = 3.0; // 128^3 read + meshed
constexpr double GoalBytesPerParticle = 200.0;

struct Options
{
  std::vector<int> Sizes{ 64, 128, 256 };
  std::vector<int> RenderGrids{ 64, 128 };
  std::vector<int> Images{ 256, 512 };
  int Runs = 0; // 0: 3 for n <= 128, else 1
  std::string Part = "all";
  bool Shuffle = true;
  std::string SMPBackend; // empty: VTK's default
  std::string TempDir;
  // Child modes (internal)
  int ChildRead = 0;
  bool ChildRender = false;
};

[[noreturn]] void Usage(const std::string& message)
{
  std::cerr << "darksheet-benchmark-read: " << message << "\n"
            << "usage: darksheet-benchmark-read [--sizes 64,128,256] [--render-grids 64,128]\n"
            << "       [--images 256,512] [--runs R] [--part all|read|render] [--no-shuffle]\n"
            << "       [--smp Sequential|STDThread] [--tmp DIR]\n";
  std::exit(2);
}

std::vector<int> ParseList(const std::string& text)
{
  std::vector<int> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
  {
    const int value = std::atoi(item.c_str());
    if (value < 2)
    {
      Usage("bad list entry '" + item + "'");
    }
    values.push_back(value);
  }
  return values;
}

Options Parse(int argc, char* argv[])
{
  Options o;
  auto next = [&](int& i) -> std::string
  {
    if (i + 1 >= argc)
    {
      Usage(std::string(argv[i]) + " needs a value");
    }
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--sizes")
      o.Sizes = ParseList(next(i));
    else if (a == "--render-grids")
      o.RenderGrids = ParseList(next(i));
    else if (a == "--images")
      o.Images = ParseList(next(i));
    else if (a == "--runs")
      o.Runs = std::atoi(next(i).c_str());
    else if (a == "--part")
      o.Part = next(i);
    else if (a == "--no-shuffle")
      o.Shuffle = false;
    else if (a == "--smp")
      o.SMPBackend = next(i);
    else if (a == "--tmp")
      o.TempDir = next(i);
    else if (a == "--child-read")
      o.ChildRead = std::atoi(next(i).c_str());
    else if (a == "--child-render")
      o.ChildRender = true;
    else if (a == "--help" || a == "-h")
      Usage("read/mesh/render benchmark");
    else
      Usage("unknown option " + a);
  }
  if (o.Part != "all" && o.Part != "read" && o.Part != "render")
  {
    Usage("--part must be all, read or render");
  }
  return o;
}

// ---------------------------------------------------------------------------------------
// Measuring

double Now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double Median(std::vector<double> values)
{
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

/// A field of /proc/self/status in kB ("VmHWM", "VmRSS").
long StatusKiB(const char* field)
{
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(in, line))
  {
    if (line.compare(0, key.size(), key) == 0)
    {
      return std::atol(line.c_str() + key.size());
    }
  }
  return -1;
}

/// Resets VmHWM to the current RSS (Linux >= 4.0). Returns false where not allowed.
bool ResetPeakRSS()
{
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return out.good();
}

/// Peak RSS increase of one call of `work`, in bytes.
struct PeakProbe
{
  long BaselineKiB = 0;
  bool Valid = false;
  void Start()
  {
    this->Valid = ResetPeakRSS();
    this->BaselineKiB = StatusKiB("VmRSS");
  }
  double IncreaseBytes() const
  {
    return this->Valid ? 1024.0 * double(StatusKiB("VmHWM") - this->BaselineKiB) : -1.0;
  }
};

std::string Fixed(double value, int digits)
{
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << value;
  return out.str();
}

std::string MiB(double bytes)
{
  return bytes < 0 ? "n/a" : Fixed(bytes / (1024.0 * 1024.0), 0);
}

// ---------------------------------------------------------------------------------------
// The synthetic snapshot

/// A Zel'dovich snapshot of n^3 particles at z = 0, optionally shuffled, written as HDF5.
void WriteSyntheticSnapshot(int n, bool shuffle, const std::string& path)
{
  darksheet::ZeldovichParameters parameters;
  parameters.GridSize = n;
  parameters.BoxSize = BoxKpcPerH;
  parameters.ScaleFactor = 1.0;
  darksheet::ParticleSet particles = darksheet::GenerateZeldovich(parameters);
  if (shuffle)
  {
    // Real snapshots come in the code's (domain) order, not in Lagrangian order.
    std::vector<std::uint32_t> order(particles.Size());
    std::iota(order.begin(), order.end(), 0u);
    std::shuffle(order.begin(), order.end(), std::mt19937_64(12345));
    darksheet::ParticleSet shuffled = particles;
    for (std::size_t i = 0; i < order.size(); ++i)
    {
      shuffled.Positions[i] = particles.Positions[order[i]];
      shuffled.Velocities[i] = particles.Velocities[order[i]];
      shuffled.IDs[i] = particles.IDs[order[i]];
    }
    particles = std::move(shuffled);
  }
  darksheet::WriteGadgetHDF5(path, particles);
}

vtkSmartPointer<vtkNBodySnapshotReader> ReadMesh(const std::string& path)
{
  auto reader = vtkSmartPointer<vtkNBodySnapshotReader>::New();
  reader->SetFileName(path.c_str());
  reader->Update();
  auto* mesh = vtkUnstructuredGrid::SafeDownCast(reader->GetOutputDataObject(0));
  if (!mesh || mesh->GetNumberOfCells() == 0)
  {
    throw darksheet::Error(path + ": vtkNBodySnapshotReader gave no mesh (see above)");
  }
  return reader;
}

std::string SnapshotPath(const Options& o, int n)
{
  return o.TempDir + "/zeldovich_" + std::to_string(n) + ".hdf5";
}

// ---------------------------------------------------------------------------------------
// Child: one size of the read part; prints one row of each read table to stdout, rows
// tagged "R|" and "P|" for the parent to sort into the tables.

int ChildRead(const Options& o)
{
  const int n = o.ChildRead;
  const std::string path = SnapshotPath(o, n);
  const double particles = double(n) * n * n;
  const int runs = o.Runs > 0 ? o.Runs : (n <= 128 ? 3 : 1);

  const double setupStart = Now();
  WriteSyntheticSnapshot(n, o.Shuffle, path);
  const double setupSeconds = Now() - setupStart;

  // (a) ReadSnapshot.
  std::vector<double> readTimes;
  double readPeak = 0.0;
  for (int r = 0; r < runs; ++r)
  {
    PeakProbe probe;
    probe.Start();
    const double start = Now();
    darksheet::ParticleSet set = darksheet::ReadSnapshot(path);
    readTimes.push_back(Now() - start);
    readPeak = std::max(readPeak, probe.IncreaseBytes());
  }

  // (b) The VTK path, a fresh reader per run, the previous output freed first.
  std::vector<double> meshTimes;
  double meshPeak = 0.0, meshBytes = 0.0, pointsBytes = 0.0, tets = 0.0, copies = 0.0;
  for (int r = 0; r < runs; ++r)
  {
    PeakProbe probe;
    probe.Start();
    const double start = Now();
    vtkSmartPointer<vtkNBodySnapshotReader> reader = ReadMesh(path);
    meshTimes.push_back(Now() - start);
    meshPeak = std::max(meshPeak, probe.IncreaseBytes());
    auto* mesh = vtkUnstructuredGrid::SafeDownCast(reader->GetOutputDataObject(0));
    meshBytes = 1024.0 * double(mesh->GetActualMemorySize());
    pointsBytes = 1024.0 * double(reader->GetParticlesOutput()->GetActualMemorySize());
    tets = double(mesh->GetNumberOfCells());
    copies = double(mesh->GetNumberOfPoints()) - particles;
  }

  // One run split into its phases (the reader's RequestData does exactly these).
  double tRead = 0, tSort = 0, tPlan = 0, tCells = 0, tBuild = 0;
  {
    double start = Now();
    darksheet::ParticleSet set = darksheet::ReadSnapshot(path);
    tRead = Now() - start;
    darksheet::ParticleSet copy = set;
    start = Now();
    const darksheet::LagrangianGrid grid =
      darksheet::SortIntoLagrangianOrder(copy, { 0, 0, 0 }, path);
    tSort = Now() - start;
    start = Now();
    const darksheet::PhaseSpaceTessellation tessellation(copy.Positions.data(), grid, copy.BoxSize);
    tPlan = Now() - start;
    {
      std::vector<float> points(3 * tessellation.NumberOfPoints());
      std::vector<std::uint32_t> connectivity(4 * tessellation.NumberOfTets());
      std::vector<float> density(tessellation.NumberOfTets());
      std::vector<std::int8_t> parity(tessellation.NumberOfTets());
      start = Now();
      tessellation.FillPoints(points.data());
      tessellation.FillCells(
        connectivity.data(), density.data(), parity.data(), copy.ParticleMass, nullptr);
      tCells = Now() - start;
    }
    copy = darksheet::ParticleSet();
    vtkNew<vtkUnstructuredGrid> mesh;
    vtkNew<vtkPolyData> points;
    start = Now();
    vtkPhaseSpaceMeshBuilder::Build(set, { 0, 0, 0 }, path, mesh, points, {});
    tBuild = Now() - start;
  }
  std::filesystem::remove(path);

  const double meshMedian = Median(meshTimes);
  const double meshPerParticle = meshBytes / particles;
  std::string timeGoal = "-";
  if (n == 128)
  {
    timeGoal = meshMedian <= GoalSeconds ? "met" : "MISSED";
  }
  const std::string memoryGoal = meshPerParticle <= GoalBytesPerParticle ? "met" : "MISSED";
  std::cout << "R|| " << n << "^3 | " << Fixed(particles / 1e6, 2) << " M | "
            << Fixed(tets / 1e6, 1) << " M | " << runs << " | " << Fixed(Median(readTimes), 3)
            << " | " << Fixed(meshMedian, 2) << " | " << timeGoal << " | "
            << Fixed(meshPerParticle, 1) << " | " << memoryGoal << " | "
            << Fixed(pointsBytes / particles, 1) << " | " << MiB(readPeak) << " | " << MiB(meshPeak)
            << " (" << Fixed(meshPeak / particles, 0) << " B/p) | "
            << Fixed(100.0 * copies / particles, 2) << " % | " << Fixed(setupSeconds, 1) << " |\n";
  std::cout << "P|| " << n << "^3 | " << Fixed(tRead, 3) << " | " << Fixed(tSort, 3) << " | "
            << Fixed(tPlan, 3) << " | " << Fixed(tCells, 3) << " | " << Fixed(tBuild, 3) << " | "
            << Fixed(tRead + tBuild, 3) << " |\n";
  return 0;
}

// ---------------------------------------------------------------------------------------
// Child: the render part; prints rows tagged "X|".

double FieldScalar(vtkDataObject* data, const char* name)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(0, 0) : std::nan("");
}

int ChildRender(const Options& o)
{
  for (int n : o.RenderGrids)
  {
    const std::string path = SnapshotPath(o, n);
    WriteSyntheticSnapshot(n, o.Shuffle, path);
    vtkSmartPointer<vtkNBodySnapshotReader> reader = ReadMesh(path);
    std::filesystem::remove(path);
    auto* mesh = vtkUnstructuredGrid::SafeDownCast(reader->GetOutputDataObject(0));
    const double box = FieldScalar(mesh, "BoxSize");
    const double meanDensity = FieldScalar(mesh, "MeanDensity");
    const double dims = FieldScalar(mesh, "LagrangianDimensions");
    for (int size : o.Images)
    {
      for (int mode : { int(vtkPhaseSpaceReferenceRenderer::EmissionAbsorption),
             int(vtkPhaseSpaceReferenceRenderer::ColumnDensity) })
      {
        const bool column = mode == vtkPhaseSpaceReferenceRenderer::ColumnDensity;
        // The cameras of darksheet-render: oblique perspective, or parallel down z.
        vtkNew<vtkCamera> camera;
        const double c = 0.5 * box;
        camera->SetFocalPoint(c, c, c);
        camera->SetPosition(c + 1.55 * box, c + 1.0 * box, c + 1.25 * box);
        camera->SetViewUp(0.0, 0.0, 1.0);
        camera->SetViewAngle(30.0);
        if (column)
        {
          camera->ParallelProjectionOn();
          camera->SetPosition(c, c, c + 2.0 * box);
          camera->SetViewUp(0.0, 1.0, 0.0);
          camera->SetParallelScale(0.5 * box);
        }
        vtkNew<vtkVolumeProperty> property;
        vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(
          property, meanDensity, box / dims);
        vtkNew<vtkPhaseSpaceReferenceRenderer> renderer;
        renderer->SetInputData(mesh);
        renderer->SetCamera(camera);
        renderer->SetVolumeProperty(property);
        renderer->SetImageSize(size, size);
        renderer->SetMode(mode);
        const double start = Now();
        renderer->Update();
        const double seconds = Now() - start;
        vtkImageData* image = renderer->GetOutput();
        const bool ok = image && image->GetNumberOfPoints() == vtkIdType(size) * size;
        std::cout << "X|| " << n << "^3 | " << Fixed(mesh->GetNumberOfCells() / 1e6, 1) << " M | "
                  << size << "^2 | "
                  << (column ? "ColumnDensity, parallel" : "EmissionAbsorption, perspective")
                  << " | " << (ok ? Fixed(seconds, 2) : std::string("failed")) << " |\n";
        std::cout.flush();
      }
    }
  }
  return 0;
}

// ---------------------------------------------------------------------------------------
// Parent: machine description, children, tables.

/// The 1, 5 and 15 minute load averages: other work on the machine skews the timings.
std::string LoadAverage()
{
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

std::string CPUModel()
{
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
  {
    if (line.rfind("model name", 0) == 0)
    {
      const std::size_t colon = line.find(':');
      return colon == std::string::npos ? line : line.substr(colon + 2);
    }
  }
  return "unknown";
}

/// Runs this program again with `arguments`; returns its stdout lines and sets `status`.
std::vector<std::string> RunChild(const std::vector<std::string>& arguments, std::string& status)
{
  std::vector<std::string> lines;
  const SpawnedChild child = SpawnSelf(arguments);
  if (child.Pid < 0)
  {
    status = child.Error;
    return lines;
  }
  const pid_t pid = child.Pid;
  const int readFd = child.StdoutFd;
  std::string pending;
  char buffer[4096];
  ssize_t got = 0;
  while ((got = read(readFd, buffer, sizeof buffer)) > 0)
  {
    pending.append(buffer, std::size_t(got));
  }
  close(readFd);
  std::stringstream in(pending);
  std::string line;
  while (std::getline(in, line))
  {
    lines.push_back(line);
  }
  int wstatus = 0;
  waitpid(pid, &wstatus, 0);
  if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0)
  {
    status.clear();
  }
  else if (WIFSIGNALED(wstatus))
  {
    status = "killed by signal " + std::to_string(WTERMSIG(wstatus)) +
      (WTERMSIG(wstatus) == SIGKILL ? " (out of memory?)" : "");
  }
  else
  {
    status = "exit status " + std::to_string(WEXITSTATUS(wstatus));
  }
  return lines;
}

std::vector<std::string> Tagged(const std::vector<std::string>& lines, const std::string& tag)
{
  std::vector<std::string> rows;
  for (const std::string& line : lines)
  {
    if (line.rfind(tag, 0) == 0)
    {
      rows.push_back(line.substr(tag.size() - 1));
    }
  }
  return rows;
}

std::vector<std::string> CommonChildArguments(const Options& o)
{
  std::vector<std::string> a{ "--tmp", o.TempDir };
  if (o.Runs > 0)
  {
    a.insert(a.end(), { "--runs", std::to_string(o.Runs) });
  }
  if (!o.Shuffle)
  {
    a.push_back("--no-shuffle");
  }
  if (!o.SMPBackend.empty())
  {
    a.insert(a.end(), { "--smp", o.SMPBackend });
  }
  return a;
}

int Parent(Options o)
{
  const bool ownTemp = o.TempDir.empty();
  if (ownTemp)
  {
    o.TempDir =
      (std::filesystem::temp_directory_path() / ("darksheet-bench-" + std::to_string(getpid())))
        .string();
  }
  std::filesystem::create_directories(o.TempDir);

  long memKiB = 0;
  {
    std::ifstream in("/proc/meminfo");
    std::string key;
    in >> key >> memKiB;
  }
  std::cout << "## DarkSheet read / mesh / render benchmark\n\n"
            << "Machine: " << std::thread::hardware_concurrency() << " hardware threads (nproc "
            << sysconf(_SC_NPROCESSORS_ONLN) << "), CPU \"" << CPUModel() << "\", "
            << Fixed(memKiB / 1048576.0, 1)
            << " GiB RAM. VTK SMP backend: " << vtkSMPTools::GetBackend() << " ("
            << vtkSMPTools::GetEstimatedNumberOfThreads()
            << " threads); reference renderer: all hardware threads. Load average at start: "
            << LoadAverage() << ".\n\n"
            << "Input: Zel'dovich snapshot (darksheet::GenerateZeldovich, box 100 Mpc/h, z = 0, "
            << (o.Shuffle ? "particles shuffled out of Lagrangian order" : "Lagrangian order")
            << ") written by darksheet::WriteGadgetHDF5 to " << o.TempDir
            << " (page cache warm). Each size runs in its own process.\n\n"
            << "Goals: **128^3 (12.6M tets) read + meshed in <= " << GoalSeconds
            << " s; mesh memory <= " << GoalBytesPerParticle << " bytes per particle.**\n\n";
  std::cout.flush();

  int failures = 0;
  if (o.Part == "all" || o.Part == "read")
  {
    std::vector<std::string> readRows, phaseRows;
    for (int n : o.Sizes)
    {
      std::vector<std::string> arguments = CommonChildArguments(o);
      arguments.insert(arguments.end(), { "--child-read", std::to_string(n) });
      std::cerr << "darksheet-benchmark-read: read + mesh " << n << "^3 ...\n";
      std::string status;
      const double start = Now();
      const std::vector<std::string> lines = RunChild(arguments, status);
      std::cerr << "darksheet-benchmark-read:   " << n << "^3 done in " << Fixed(Now() - start, 1)
                << " s" << (status.empty() ? "" : ", " + status) << "\n";
      const std::vector<std::string> r = Tagged(lines, "R||"), p = Tagged(lines, "P||");
      if (!status.empty() || r.empty())
      {
        ++failures;
        readRows.push_back("| " + std::to_string(n) +
          "^3 | failed: " + (status.empty() ? "no result" : status) + " |");
        continue;
      }
      readRows.insert(readRows.end(), r.begin(), r.end());
      phaseRows.insert(phaseRows.end(), p.begin(), p.end());
    }
    std::cout
      << "### Read and mesh\n\n"
      << "(a) darksheet::ReadSnapshot alone; (b) vtkNBodySnapshotReader::Update(): header, "
         "read, Lagrangian sort, tessellation, mesh and particles outputs. Times: median of "
         "the runs, wall clock. Mesh B/p: vtkUnstructuredGrid::GetActualMemorySize() * 1024 "
         "per particle (goal <= "
      << GoalBytesPerParticle
      << "). Peak RSS: increase of VmHWM over the RSS before the call (b holds both outputs "
         "at the end).\n\n"
      << "| n^3 | particles | tets | runs | (a) ReadSnapshot s | (b) read + mesh s | goal <= 3 s "
         "(128^3) | mesh B/particle | goal <= 200 B/p | particles output B/p | peak RSS (a) "
         "MiB | peak RSS (b) MiB | periodic copies | setup s (generate + write, untimed) |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& row : readRows)
    {
      std::cout << row << "\n";
    }
    std::cout
      << "\n### Where the time of (b) goes (one run each)\n\n"
      << "Core phases with the core's own std::thread executor; Build = "
         "vtkPhaseSpaceMeshBuilder::Build (sort + tessellation + VTK arrays of both "
         "outputs, VTK SMP backend), which with ReadSnapshot is what the reader runs.\n\n"
      << "| n^3 | ReadSnapshot s | SortIntoLagrangianOrder s | PhaseSpaceTessellation "
         "(periodic copies) s | FillPoints + FillCells s | vtkPhaseSpaceMeshBuilder::Build s "
         "| ReadSnapshot + Build s |\n"
      << "|---|---|---|---|---|---|---|\n";
    for (const std::string& row : phaseRows)
    {
      std::cout << row << "\n";
    }
    std::cout << "\n";
    std::cout.flush();
  }
  if (o.Part == "all" || o.Part == "render")
  {
    std::vector<std::string> arguments = CommonChildArguments(o);
    arguments.push_back("--child-render");
    std::string grids, images;
    for (int n : o.RenderGrids)
    {
      grids += (grids.empty() ? "" : ",") + std::to_string(n);
    }
    for (int s : o.Images)
    {
      images += (images.empty() ? "" : ",") + std::to_string(s);
    }
    arguments.insert(arguments.end(), { "--render-grids", grids, "--images", images });
    std::cerr << "darksheet-benchmark-read: reference renders ...\n";
    std::string status;
    const std::vector<std::string> lines = RunChild(arguments, status);
    const std::vector<std::string> rows = Tagged(lines, "X||");
    std::cout << "### Reference renderer (vtkPhaseSpaceReferenceRenderer, one run each)\n\n"
              << "EmissionAbsorption: SetupDefaultTransferFunctions, darksheet-render's oblique "
                 "perspective camera (30 deg). ColumnDensity: parallel camera down z over the "
                 "box (exact per-pixel mass).\n\n"
              << "| mesh | tets | image | mode, camera | render s |\n"
              << "|---|---|---|---|---|\n";
    for (const std::string& row : rows)
    {
      std::cout << row << "\n";
    }
    if (!status.empty())
    {
      ++failures;
      std::cout << "| failed: " << status << " |\n";
    }
    std::cout << "\n";
  }
  std::cout << "Load average at end: " << LoadAverage() << ".\n";
  if (ownTemp)
  {
    std::error_code ignored;
    std::filesystem::remove_all(o.TempDir, ignored);
  }
  return failures == 0 ? 0 : 1;
}

} // namespace

int main(int argc, char* argv[])
{
  const Options options = Parse(argc, argv);
  if (!options.SMPBackend.empty() && !vtkSMPTools::SetBackend(options.SMPBackend.c_str()))
  {
    Usage("VTK has no SMP backend " + options.SMPBackend);
  }
  try
  {
    if (options.ChildRead > 0 || options.ChildRender)
    {
      // Big arrays from mmap, returned on free: each measurement starts from a clean RSS.
      mallopt(M_MMAP_THRESHOLD, 1 << 20);
      return options.ChildRead > 0 ? ChildRead(options) : ChildRender(options);
    }
    return Parent(options);
  }
  catch (const darksheet::Error& e)
  {
    std::cerr << "darksheet-benchmark-read: " << e.what() << "\n";
    return 1;
  }
  catch (const std::bad_alloc&)
  {
    std::cerr << "darksheet-benchmark-read: out of memory\n";
    return 1;
  }
}
