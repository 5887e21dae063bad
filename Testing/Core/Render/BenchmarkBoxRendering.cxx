// Benchmark (not a test): the exact renderer on a Zel'dovich n^3 set, explicit serial mesh
// against box mode (LagrangianBoxSet, implicit tets), in one run: time per frame, the
// bytes each mode allocates at most during a frame (counting allocator), the bytes of the
// inputs, and how the two images compare.
//   BenchmarkBoxRendering [n = 64] [pixels = 512] [box edge = 8] [threads = 0 (all)]
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"
#include "Testing/Core/Render/CountingAllocator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

using namespace darksheet;

namespace
{

struct Frame
{
  ReferenceImage Image;
  double Seconds = 0.0;    ///< wall clock
  double CpuSeconds = 0.0; ///< of all the process's threads (less sensitive to other load)
  std::size_t PeakBytes = 0; ///< allocated during the frame at most, beyond what was live
};

Frame RenderFrame(const TetMeshView& mesh, const Camera& camera, const TransferFunction& tf,
  const ReferenceRenderSettings& settings)
{
  Frame frame;
  const std::size_t before = countingallocator::LiveBytes();
  countingallocator::ResetPeak();
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpuStart = std::clock();
  frame.Image = RenderReferenceExact(mesh, camera, tf, settings);
  frame.CpuSeconds = static_cast<double>(std::clock() - cpuStart) / CLOCKS_PER_SEC;
  frame.Seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  frame.PeakBytes = countingallocator::PeakBytes() - before;
  return frame;
}

} // namespace

int main(int argc, char** argv)
{
  const int n = argc > 1 ? std::atoi(argv[1]) : 64;
  const int pixels = argc > 2 ? std::atoi(argv[2]) : 512;
  const int edge = argc > 3 ? std::atoi(argv[3]) : 8;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 0;

  ZeldovichParameters parameters;
  parameters.GridSize = n;
  parameters.BoxSize = 100000.0;
  ParticleSet particles = GenerateZeldovich(parameters);
  const LagrangianGrid grid = SortIntoLagrangianOrder(particles, { 0, 0, 0 }, "zeldovich");
  const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(particles, grid);
  const LagrangianBoxSet boxes =
    BoxesOfBlock(reinterpret_cast<const float*>(particles.Positions.data()), grid,
      WholeGridBlock(grid), particles.BoxSize, particles.ParticleMass, edge);
  const double box = parameters.BoxSize;
  const double particleCount = static_cast<double>(grid.NumberOfPoints());
  const TransferFunction tf = SampleTransferFunctionPreset("cosmic-web",
    particles.ParticleMass * particleCount / (box * box * box), box / n);
  const double meshBytes = 4.0 * mesh.Points.size() + 4.0 * mesh.Connectivity.size() +
    4.0 * mesh.Density.size();
  const double boxBytes = 4.0 * boxes.Points.size() +
    sizeof(LagrangianBox) * boxes.Boxes.size() + 16.0 * boxes.FirstTet.size();
  std::printf("Zel'dovich %d^3 (%zu tets, %zu mesh points), %d^2 pixels, box edge %d (%zu boxes), "
              "%s threads\n",
    n, mesh.Density.size(), mesh.Points.size() / 3, pixels, edge, boxes.Boxes.size(),
    threads ? argv[4] : "all");
  std::printf("input held: explicit mesh %.1f B/particle (points, connectivity, density), box "
              "set %.1f B/particle\n",
    meshBytes / particleCount, boxBytes / particleCount);

  Camera camera;
  camera.Position = { 1.9 * box, 0.7 * box, 1.35 * box };
  camera.FocalPoint = glm::dvec3(0.5 * box);
  camera.ViewUp = { 0.0, 0.0, 1.0 };
  camera.ViewAngleDegrees = 38.0;
  for (const RenderMode mode : { RenderMode::EmissionAbsorption, RenderMode::ColumnDensity })
  {
    ReferenceRenderSettings settings;
    settings.Width = settings.Height = pixels;
    settings.Mode = mode;
    settings.NumberOfThreads = threads;
    Frame best[2];
    for (int repeat = 0; repeat < 2; ++repeat)
    {
      for (int boxMode = 0; boxMode < 2; ++boxMode)
      {
        Frame frame = RenderFrame(boxMode ? ViewOfBoxes(boxes) : mesh.View(), camera, tf, settings);
        if (repeat == 0 || frame.Seconds < best[boxMode].Seconds)
        {
          best[boxMode] = std::move(frame);
        }
      }
    }
    double colour = 0.0, column = 0.0, columnScale = 0.0;
    const ReferenceImage& a = best[0].Image;
    const ReferenceImage& b = best[1].Image;
    for (std::size_t i = 0; i < a.RGBA.size(); ++i)
    {
      for (int c = 0; c < 4; ++c)
      {
        colour = std::max(colour, std::abs(a.RGBA[i][c] - b.RGBA[i][c]));
      }
      column = std::max(column, std::abs(a.ColumnDensity[i] - b.ColumnDensity[i]));
      columnScale = std::max(columnScale, std::abs(a.ColumnDensity[i]));
    }
    const char* name = mode == RenderMode::EmissionAbsorption ? "emission-absorption" : "column density";
    for (int boxMode = 0; boxMode < 2; ++boxMode)
    {
      std::printf("%-20s %-8s %7.3f s/frame, %7.3f s CPU (best of 2), frame peak %6.1f MB = %5.1f "
                  "B/particle, %llu events\n",
        name, boxMode ? "boxes" : "explicit", best[boxMode].Seconds, best[boxMode].CpuSeconds,
        best[boxMode].PeakBytes / 1e6,
        best[boxMode].PeakBytes / particleCount,
        static_cast<unsigned long long>(best[boxMode].Image.Events));
    }
    std::printf("%-20s box / explicit time %.2f (CPU %.2f); images: max |RGBA| difference %.3g, column "
                "density %.3g relative\n",
      name, best[1].Seconds / best[0].Seconds, best[1].CpuSeconds / best[0].CpuSeconds, colour, columnScale > 0 ? column / columnScale : column);
  }
  return 0;
}
