// Shared helpers of the GL engine tests: one headless EGL context per process, meshes
// (synthetic and the real GADGET-4 snapshots), transfer functions and image comparison.
#pragma once

#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/ReferenceRenderer.h"
#include "HeadlessEGLContext.h"
#include "PhaseSpaceGLEngine.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace dstest
{
using namespace darksheet;

/// The process's context (created on first use, kept current for the whole run).
inline HeadlessEGLContext& Context()
{
  static std::unique_ptr<HeadlessEGLContext> context;
  if (!context)
  {
    context.reset(new HeadlessEGLContext);
    std::string error;
    if (!context->Create(error))
    {
      ADD_FAILURE() << error;
    }
    else
    {
      std::printf("[ context  ] %s, GL %d.%d\n", context->GetPlatformDescription().c_str(),
        context->GetMajor(), context->GetMinor());
    }
  }
  return *context;
}

/// A generic tet mesh that owns its arrays.
struct Mesh
{
  std::vector<float> Points;
  std::vector<std::uint32_t> Connectivity;
  std::vector<float> Density;

  TetMeshView View() const
  {
    TetMeshView view;
    view.Points = this->Points.data();
    view.NumberOfPoints = this->Points.size() / 3;
    view.Connectivity32 = this->Connectivity.data();
    view.Density = this->Density.data();
    view.NumberOfTets = this->Density.size();
    return view;
  }
  void AddTet(const glm::dvec3 corners[4], double density)
  {
    for (int k = 0; k < 4; ++k)
    {
      this->Connectivity.push_back(static_cast<std::uint32_t>(this->Points.size() / 3));
      for (int a = 0; a < 3; ++a)
      {
        this->Points.push_back(static_cast<float>(corners[k][a]));
      }
    }
    this->Density.push_back(static_cast<float>(density));
  }
  double Mass() const
  {
    double mass = 0.0;
    for (std::size_t t = 0; t < this->Density.size(); ++t)
    {
      glm::dvec3 c[4];
      for (int k = 0; k < 4; ++k)
      {
        const std::size_t p = this->Connectivity[4 * t + k];
        c[k] = { this->Points[3 * p], this->Points[3 * p + 1], this->Points[3 * p + 2] };
      }
      mass += this->Density[t] *
        std::abs(glm::dot(c[1] - c[0], glm::cross(c[2] - c[0], c[3] - c[0]))) / 6.0;
    }
    return mass;
  }
};

/// Random overlapping tets in [0.1, 0.9]^3 (+ offset), densities over two decades.
inline Mesh RandomMesh(
  int count, unsigned seed, double size = 0.12, glm::dvec3 offset = glm::dvec3(0.0))
{
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> centre(0.1, 0.9), jitter(-size, size), logRho(-1.0, 1.0);
  Mesh mesh;
  for (int t = 0; t < count; ++t)
  {
    const glm::dvec3 c(centre(random), centre(random), centre(random));
    glm::dvec3 corners[4];
    for (auto& corner : corners)
    {
      corner = offset + c + glm::dvec3(jitter(random), jitter(random), jitter(random));
    }
    mesh.AddTet(corners, std::pow(10.0, logRho(random)));
  }
  return mesh;
}

/// A snapshot in Lagrangian order with its mesh.
struct Snapshot
{
  ParticleSet Particles;
  LagrangianGrid Grid;
  PhaseSpaceMesh Tets;
  double TetMass = 0.0;
  double Box = 0.0;
  double MeanDensity = 0.0;
  double TotalMass = 0.0;
};

inline const Snapshot& LoadSnapshot(int number)
{
  static std::unique_ptr<Snapshot> cache[10];
  if (!cache[number])
  {
    auto s = std::make_unique<Snapshot>();
    const std::string path = std::string(DARKSHEET_TEST_DATA_DIR) +
      "/gadget4-n32/hdf5/snapshot_00" + std::to_string(number) + ".hdf5";
    s->Particles = ReadSnapshot(path);
    s->Grid = SortIntoLagrangianOrder(s->Particles, { 0, 0, 0 }, path);
    s->Tets = BuildPhaseSpaceMesh(s->Particles, s->Grid);
    s->TetMass = s->Particles.ParticleMass / TetsPerCell;
    s->Box = s->Particles.BoxSize[0];
    s->TotalMass = s->Particles.ParticleMass * static_cast<double>(s->Particles.Size());
    s->MeanDensity = s->TotalMass / (s->Box * s->Box * s->Box);
    cache[number] = std::move(s);
  }
  return *cache[number];
}

/// DarkSheet's default look (vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions)
/// sampled into 256-entry tables over log10 rho.
inline TransferFunction DefaultTransferFunction(double meanDensity, double spacing)
{
  const double mean = std::log10(meanDensity);
  const double x[5] = { mean - 0.5, mean + 0.3, mean + 1.2, mean + 2.2, mean + 3.5 };
  const glm::vec3 colors[5] = { { 0.05f, 0.0f, 0.15f }, { 0.45f, 0.10f, 0.65f },
    { 0.95f, 0.35f, 0.40f }, { 1.0f, 0.75f, 0.20f }, { 1.0f, 1.0f, 0.95f } };
  const float opacities[5] = { 0.0f, 0.03f, 0.15f, 0.5f, 0.9f };
  TransferFunction tf;
  tf.RangeMin = x[0];
  tf.RangeMax = x[4];
  tf.Scale = ScalarScale::Log10;
  tf.ScalarOpacityUnitDistance = spacing;
  const int n = 256;
  for (int i = 0; i < n; ++i)
  {
    const double s = x[0] + (x[4] - x[0]) * i / (n - 1);
    int k = 0;
    while (k < 3 && s > x[k + 1])
    {
      ++k;
    }
    const float f = static_cast<float>(std::clamp((s - x[k]) / (x[k + 1] - x[k]), 0.0, 1.0));
    tf.Colors.push_back(colors[k] * (1.0f - f) + colors[k + 1] * f);
    tf.Opacities.push_back(opacities[k] * (1.0f - f) + opacities[k + 1] * f);
  }
  return tf;
}

/// A colourful linear-scale function for the synthetic meshes (densities 0.1 .. 10).
inline TransferFunction SyntheticTransferFunction()
{
  TransferFunction tf;
  tf.RangeMin = -1.0;
  tf.RangeMax = 1.5;
  tf.Scale = ScalarScale::Log10;
  tf.Colors = { { 0.1f, 0.2f, 1.0f }, { 0.2f, 1.0f, 0.3f }, { 1.0f, 0.9f, 0.1f },
    { 1.0f, 0.1f, 0.1f } };
  tf.Opacities = { 0.05f, 0.2f, 0.5f, 0.9f };
  tf.ScalarOpacityUnitDistance = 0.1;
  return tf;
}

/// Looks at `centre` from direction `dir` at `distance`.
inline Camera MakeCamera(const glm::dvec3& centre, const glm::dvec3& dir, double distance,
  bool parallel, double scale, double angle = 30.0, const glm::dvec3& up = { 0.0, 0.0, 1.0 })
{
  Camera camera;
  camera.FocalPoint = centre;
  camera.Position = centre + distance * glm::normalize(dir);
  camera.ViewUp = up;
  camera.Parallel = parallel;
  camera.ParallelScale = scale;
  camera.ViewAngleDegrees = angle;
  return camera;
}

struct ImageError
{
  double MaxAbs = 0.0;
  double MeanAbs = 0.0;
  double PSNR = 0.0;
  double FractionWithin1Of255 = 0.0;
};

inline ImageError CompareRGBA(const Image& gpu, const Image& cpu)
{
  ImageError e;
  double sum = 0.0, squares = 0.0;
  std::size_t good = 0;
  const std::size_t n = cpu.RGBA.size();
  for (std::size_t p = 0; p < n; ++p)
  {
    double worst = 0.0;
    for (int c = 0; c < 4; ++c)
    {
      const double d = std::abs(static_cast<double>(gpu.RGBA[p][c]) - cpu.RGBA[p][c]);
      worst = std::max(worst, d);
      sum += d;
      squares += d * d;
    }
    e.MaxAbs = std::max(e.MaxAbs, worst);
    good += worst <= 1.0 / 255.0;
  }
  e.MeanAbs = sum / (4.0 * n);
  const double mse = squares / (4.0 * n);
  e.PSNR = mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : 999.0;
  e.FractionWithin1Of255 = static_cast<double>(good) / n;
  return e;
}

/// The largest |got - reference| of the column densities, and the reference's largest |value|.
struct ColumnDifference
{
  double MaxAbs = 0.0;
  double Peak = 0.0;
};

inline ColumnDifference CompareColumns(const Image& got, const Image& reference)
{
  ColumnDifference e;
  for (std::size_t p = 0; p < reference.ColumnDensity.size(); ++p)
  {
    const double value = reference.ColumnDensity[p];
    e.MaxAbs = std::max(e.MaxAbs, std::abs(double(got.ColumnDensity[p]) - value));
    e.Peak = std::max(e.Peak, std::abs(value));
  }
  return e;
}

/// Tets the last frame submitted, all levels and tiles (GPUFrameStats::TetsDrawnPerLevel).
inline std::size_t TetsSubmitted(const GPUFrameStats& stats)
{
  std::size_t tets = 0;
  for (std::size_t perLevel : stats.TetsDrawnPerLevel)
  {
    tets += perLevel;
  }
  return tets;
}

inline double Sum(const std::vector<float>& values)
{
  double sum = 0.0;
  for (float v : values)
  {
    sum += v;
  }
  return sum;
}

/// Settings of one frame: size, mode, k-buffer depth and grid slices (the rest default).
/// Every frame runs every pass (ReuseRayPasses off), so that tests which draw a frame
/// again (race checks, A/B of settings) compare real frames; TestGLResolveOnly turns it on.
inline GPURenderSettings Settings(int w, int h, RenderMode mode, int k, int slices = 64)
{
  GPURenderSettings s;
  s.Width = w;
  s.Height = h;
  s.Mode = mode;
  s.K = k;
  s.GridSlices = slices;
  s.ReuseRayPasses = false;
  return s;
}

/// RenderToImage, failing the test (with the engine's message) when it fails.
inline Image RenderImage(PhaseSpaceGLEngine& engine, const GPURenderSettings& s)
{
  Image image;
  std::string error;
  EXPECT_TRUE(engine.RenderToImage(s, image, error)) << error;
  return image;
}

/// A frame rendered with a setting off, then on, and the statistics of each.
struct FramesOffAndOn
{
  Image Off, On;
  GPUFrameStats OffStats, OnStats;
};

inline FramesOffAndOn RenderOffAndOn(
  PhaseSpaceGLEngine& engine, GPURenderSettings s, bool GPURenderSettings::*setting)
{
  FramesOffAndOn frames;
  s.*setting = false;
  frames.Off = RenderImage(engine, s);
  frames.OffStats = engine.GetLastFrameStats();
  s.*setting = true;
  frames.On = RenderImage(engine, s);
  frames.OnStats = engine.GetLastFrameStats();
  return frames;
}

/// A memory budget that leaves the engine's fixed bytes (geometry, transfer function) and
/// 1/parts of `frame`'s per-pixel buffers, so that the frame runs in `parts` tiles or more.
inline std::size_t BudgetForTiles(
  PhaseSpaceGLEngine& engine, const GPURenderSettings& frame, int parts)
{
  GPURenderSettings none = frame;
  none.Width = none.Height = 0;
  const std::size_t fixed = engine.EstimateBytes(none, true);
  return fixed + (engine.EstimateBytes(frame, true) - fixed) / static_cast<std::size_t>(parts);
}

/// Bit-identical colour and column density.
inline bool Identical(const Image& a, const Image& b)
{
  return a.RGBA.size() == b.RGBA.size() && a.ColumnDensity.size() == b.ColumnDensity.size() &&
    std::memcmp(a.RGBA.data(), b.RGBA.data(), a.RGBA.size() * sizeof(glm::vec4)) == 0 &&
    std::memcmp(
      a.ColumnDensity.data(), b.ColumnDensity.data(), a.ColumnDensity.size() * sizeof(float)) == 0;
}

inline double Seconds(std::chrono::steady_clock::time_point since)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/// An initialised engine on the process's context.
inline std::unique_ptr<PhaseSpaceGLEngine> MakeEngine(bool forceSpinLock = false)
{
  Context();
  auto engine = std::make_unique<PhaseSpaceGLEngine>();
  engine->SetForceSpinLock(forceSpinLock);
  std::string error;
  EXPECT_TRUE(engine->Initialize(error)) << error;
  return engine;
}

inline void SetMesh(PhaseSpaceGLEngine& engine, const Mesh& mesh)
{
  engine.SetTetrahedra(mesh.Points.data(), mesh.Points.size() / 3, mesh.Connectivity.data(),
    mesh.Density.data(), mesh.Density.size());
}

inline void SetLagrangian(PhaseSpaceGLEngine& engine, const Snapshot& s)
{
  const int dims[3] = { s.Grid.Dims[0], s.Grid.Dims[1], s.Grid.Dims[2] };
  engine.SetLagrangianParticles(reinterpret_cast<const float*>(s.Particles.Positions.data()), dims,
    s.Particles.BoxSize, s.TetMass);
}

/// The snapshot on the engine as a Lagrangian mesh with the default transfer function,
/// seen from `direction` at `boxes` box sizes from its centre (perspective, 30 degrees);
/// returns that camera.
inline Camera ShowSnapshot(
  PhaseSpaceGLEngine& engine, const Snapshot& s, const glm::dvec3& direction, double boxes)
{
  SetLagrangian(engine, s);
  engine.SetTransferFunction(DefaultTransferFunction(s.MeanDensity, s.Box / 32));
  const Camera camera =
    MakeCamera(glm::dvec3(0.5 * s.Box), direction, boxes * s.Box, false, 0.0, 30.0);
  engine.SetCamera(camera);
  return camera;
}

inline void SetGeneric(PhaseSpaceGLEngine& engine, const Snapshot& s)
{
  engine.SetTetrahedra(s.Tets.Points.data(), s.Tets.Points.size() / 3, s.Tets.Connectivity.data(),
    s.Tets.Density.data(), s.Tets.Density.size());
}

/// `body(what)` with the snapshot on the engine as a Lagrangian mesh, then as a generic
/// one, each seen by an oblique perspective camera and an oblique parallel one (the
/// default transfer function); `what` names the mesh and the camera, for messages.
inline void ForBothMeshesAndCameras(PhaseSpaceGLEngine& engine, const Snapshot& snap,
  const std::function<void(const std::string& what)>& body)
{
  const glm::dvec3 centre(0.5 * snap.Box);
  engine.SetTransferFunction(DefaultTransferFunction(snap.MeanDensity, snap.Box / 32));
  const Camera perspective =
    MakeCamera(centre, { 1.7, 1.2, 1.4 }, 2.6 * snap.Box, false, 0.0, 30.0);
  const Camera parallel =
    MakeCamera(centre, { -0.45, 0.8, 0.35 }, 2.5 * snap.Box, true, 0.72 * snap.Box);
  for (bool lagrangian : { true, false })
  {
    if (lagrangian)
    {
      SetLagrangian(engine, snap);
    }
    else
    {
      SetGeneric(engine, snap);
    }
    for (const Camera* camera : { &perspective, &parallel })
    {
      engine.SetCamera(*camera);
      body(std::string(lagrangian ? "Lagrangian" : "generic") +
        (camera == &perspective ? " perspective" : " parallel"));
    }
  }
}

} // namespace dstest
