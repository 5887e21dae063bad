// darksheet-benchmark-massmap: the GPU engine's mass map (parallel column density) against
// the exact CPU reference's column density of the same view, in one process, through a
// headless EGL context (no X).
//
//   darksheet-benchmark-massmap [--snapshot FILE]... [--grids 64,128] [--size N]
//                               [--redshift Z] [--seed S] [--box KPC_H] [--frames N]
//                               [--threads T] [--budget-mib MIB]
//
// Each case (every --snapshot, then a seeded Zel'dovich mesh per --grids entry) is viewed
// down -z with a parallel camera fitted to the mesh's bounds (as the Phase Space Column
// Density filter fits it) at N x N pixels. The GPU mass map runs --frames times (the
// engine is initialised before, so no frame compiles shaders; its first and best times are
// printed), then the CPU reference --frames times with T threads (0: all cores; its best
// time). The machine's load moves both: compare the ratio of one run. Printed per
// case: both times and their ratio, the mass in the image against the mesh's mass (GPU and
// CPU), and the largest per-pixel difference GPU - CPU relative to the CPU image's peak and
// to the pixel's own value (pixels above 1e-3 of the peak). Exit status 1 when a run fails.
#include "Core/Common/Error.h"
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/Camera.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunction.h"
#include "HeadlessEGLContext.h"
#include "PhaseSpaceGLEngine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace
{

struct Options
{
  std::vector<std::string> Snapshots;
  std::vector<int> Grids;
  int Size = 512;
  double Redshift = 0.0;
  int Seed = 42;
  double Box = 100000.0;
  int Frames = 2;
  int Threads = 0;
  int BudgetMiB = 2048;
};

[[noreturn]] void Usage(const char* problem)
{
  std::cerr << "darksheet-benchmark-massmap: " << problem
            << "\nusage: darksheet-benchmark-massmap [--snapshot FILE]... [--grids 64,128] "
               "[--size N] [--redshift Z] [--seed S] [--box KPC_H] [--frames N] [--threads T] "
               "[--budget-mib MIB]\n";
  std::exit(2);
}

Options Parse(int argc, char* argv[])
{
  Options o;
  bool gridsGiven = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    const auto next = [&]() -> std::string
    {
      if (i + 1 >= argc)
      {
        Usage(("missing value after " + arg).c_str());
      }
      return argv[++i];
    };
    try
    {
      if (arg == "--snapshot")
        o.Snapshots.push_back(next());
      else if (arg == "--grids")
      {
        gridsGiven = true;
        std::stringstream list(next());
        for (std::string item; std::getline(list, item, ',');)
        {
          o.Grids.push_back(std::stoi(item));
        }
      }
      else if (arg == "--size")
        o.Size = std::stoi(next());
      else if (arg == "--redshift")
        o.Redshift = std::stod(next());
      else if (arg == "--seed")
        o.Seed = std::stoi(next());
      else if (arg == "--box")
        o.Box = std::stod(next());
      else if (arg == "--frames")
        o.Frames = std::stoi(next());
      else if (arg == "--threads")
        o.Threads = std::stoi(next());
      else if (arg == "--budget-mib")
        o.BudgetMiB = std::stoi(next());
      else
        Usage(("unknown option " + arg).c_str());
    }
    catch (const std::logic_error&)
    {
      Usage(("bad value for " + arg).c_str());
    }
  }
  if (!gridsGiven && o.Snapshots.empty())
  {
    o.Grids = { 64, 128 };
  }
  if (o.Size < 1 || o.Frames < 1 || o.BudgetMiB < 1 ||
    std::any_of(o.Grids.begin(), o.Grids.end(), [](int n) { return n < 2; }))
  {
    Usage("need --size, --frames, --budget-mib >= 1 and grids >= 2");
  }
  return o;
}

double Seconds(std::chrono::steady_clock::time_point since)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/// The filter's view (vtkPhaseSpaceColumnDensity): down -z, y up, the bounds' projection
/// inside square pixels with a hair of margin.
darksheet::Camera MassMapCamera(const glm::dvec3& lo, const glm::dvec3& hi, int size)
{
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const glm::dvec3 half = 0.5 * (hi - lo);
  const double pixel = 1.0001 * 2.0 * std::max(half.x, half.y) / size;
  darksheet::Camera camera;
  camera.Parallel = true;
  camera.ParallelScale = 0.5 * pixel * size;
  camera.FocalPoint = centre;
  camera.Position = centre + glm::dvec3(0.0, 0.0, 2.0 * half.z + 1.0);
  camera.ViewUp = glm::dvec3(0.0, 1.0, 0.0);
  return camera;
}

double Sum(const std::vector<float>& values)
{
  double sum = 0.0;
  for (float v : values)
  {
    sum += v;
  }
  return sum;
}

bool RunCase(const Options& options, const std::string& name, darksheet::ParticleSet particles,
  darksheet::PhaseSpaceGLEngine& engine)
{
  darksheet::LagrangianGrid grid;
  try
  {
    grid = darksheet::SortIntoLagrangianOrder(particles, { 0, 0, 0 }, name);
  }
  catch (const darksheet::Error& e)
  {
    std::cerr << "darksheet-benchmark-massmap: " << e.what() << "\n";
    return false;
  }
  const double tetMass = particles.ParticleMass / darksheet::TetsPerCell;
  engine.SetLagrangianParticles(reinterpret_cast<const float*>(particles.Positions.data()),
    grid.Dims.data(), particles.BoxSize, tetMass);
  glm::dvec3 lo, hi;
  engine.GetMeshBounds(&lo.x, &hi.x);
  const darksheet::Camera camera = MassMapCamera(lo, hi, options.Size);
  engine.SetCamera(camera);
  darksheet::GPURenderSettings settings;
  settings.Width = settings.Height = options.Size;
  settings.Mode = darksheet::RenderMode::ColumnDensity;
  settings.MemoryBudgetBytes = static_cast<std::size_t>(options.BudgetMiB) << 20;
  darksheet::Image gpu;
  std::string error;
  double first = 0.0, best = 1e300;
  for (int frame = 0; frame < options.Frames; ++frame)
  {
    const auto start = std::chrono::steady_clock::now();
    if (!engine.RenderToImage(settings, gpu, error))
    {
      std::cerr << "darksheet-benchmark-massmap: GPU mass map failed: " << error << "\n";
      return false;
    }
    const double seconds = Seconds(start);
    first = frame == 0 ? seconds : first;
    best = std::min(best, seconds);
  }
  const int tiles = engine.GetLastFrameStats().Tiles;

  const darksheet::PhaseSpaceMesh mesh = darksheet::BuildPhaseSpaceMesh(particles, grid);
  darksheet::ReferenceRenderSettings reference;
  reference.Width = reference.Height = options.Size;
  reference.Mode = darksheet::RenderMode::ColumnDensity;
  reference.NumberOfThreads = options.Threads;
  darksheet::ReferenceImage cpu;
  double cpuSeconds = 1e300;
  for (int frame = 0; frame < options.Frames; ++frame)
  {
    const auto start = std::chrono::steady_clock::now();
    try
    {
      cpu = darksheet::RenderReferenceExact(
        mesh.View(), camera, darksheet::TransferFunction(), reference);
    }
    catch (const darksheet::Error& e)
    {
      std::cerr << "darksheet-benchmark-massmap: reference failed: " << e.what() << "\n";
      return false;
    }
    cpuSeconds = std::min(cpuSeconds, Seconds(start));
  }

  const double pixel = 2.0 * camera.ParallelScale / options.Size;
  const double meshMass = tetMass * static_cast<double>(mesh.Density.size());
  double cpuSum = 0.0, peak = 0.0;
  for (double v : cpu.ColumnDensity)
  {
    cpuSum += v;
    peak = std::max(peak, std::abs(v));
  }
  double worstOfPeak = 0.0, worstOwn = 0.0;
  for (std::size_t p = 0; p < cpu.ColumnDensity.size(); ++p)
  {
    const double difference =
      std::abs(static_cast<double>(gpu.ColumnDensity[p]) - cpu.ColumnDensity[p]);
    worstOfPeak = std::max(worstOfPeak, difference / peak);
    if (std::abs(cpu.ColumnDensity[p]) > 1e-3 * peak)
    {
      worstOwn = std::max(worstOwn, difference / std::abs(cpu.ColumnDensity[p]));
    }
  }
  std::printf("%-28s %9zu %4d^2 %5d %9.3f %9.3f %9.3f %7.3f  %+9.2e %+9.2e  %8.2e %8.2e\n",
    name.c_str(), mesh.Density.size(), options.Size, tiles, first, best, cpuSeconds,
    best / cpuSeconds, Sum(gpu.ColumnDensity) * pixel * pixel / meshMass - 1.0,
    cpuSum * pixel * pixel / meshMass - 1.0, worstOfPeak, worstOwn);
  std::fflush(stdout);
  return true;
}

} // namespace

int main(int argc, char* argv[])
{
  const Options options = Parse(argc, argv);
  darksheet::HeadlessEGLContext context;
  std::string error;
  if (!context.Create(error))
  {
    std::cerr << "darksheet-benchmark-massmap: no EGL OpenGL context: " << error << "\n";
    return 1;
  }
  darksheet::PhaseSpaceGLEngine engine;
  if (!engine.Initialize(error))
  {
    std::cerr << "darksheet-benchmark-massmap: " << error << "\n";
    return 1;
  }
  std::printf("darksheet-benchmark-massmap: %s, %s; CPU reference with %s threads\n",
    context.GetPlatformDescription().c_str(), engine.GetCapabilities().Renderer.c_str(),
    options.Threads > 0 ? std::to_string(options.Threads).c_str() : "all");
  std::printf("%-28s %9s %6s %5s %9s %9s %9s %7s  %9s %9s  %8s %8s\n", "case", "tets", "image",
    "tiles", "GPU 1st s", "GPU s", "CPU s", "GPU/CPU", "GPU mass", "CPU mass", "max/peak",
    "max/own");
  bool ok = true;
  for (const std::string& path : options.Snapshots)
  {
    try
    {
      darksheet::ParticleSet particles = darksheet::ReadSnapshot(path);
      const std::size_t slash = path.find_last_of('/');
      ok = RunCase(
             options, path.substr(slash == std::string::npos ? 0 : slash + 1), particles, engine) &&
        ok;
    }
    catch (const darksheet::Error& e)
    {
      std::cerr << "darksheet-benchmark-massmap: " << e.what() << "\n";
      ok = false;
    }
  }
  for (int n : options.Grids)
  {
    darksheet::ZeldovichParameters p;
    p.GridSize = n;
    p.BoxSize = options.Box;
    p.Seed = static_cast<std::uint64_t>(options.Seed);
    p.ScaleFactor = 1.0 / (1.0 + options.Redshift);
    char name[64];
    std::snprintf(name, sizeof(name), "Zel'dovich %d^3 z=%g", n, options.Redshift);
    try
    {
      ok = RunCase(options, name, darksheet::GenerateZeldovich(p), engine) && ok;
    }
    catch (const darksheet::Error& e)
    {
      std::cerr << "darksheet-benchmark-massmap: " << e.what() << "\n";
      ok = false;
    }
  }
  std::printf("GPU mass: image sum x pixel area / mesh mass - 1; max/peak: largest |GPU - CPU| "
              "over the CPU image's peak; max/own: over the pixel's own value (pixels above 1e-3 "
              "of the peak)\n");
  engine.ReleaseGraphicsResources();
  return ok ? 0 : 1;
}
