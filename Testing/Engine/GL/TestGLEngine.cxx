// The GPU engine against the exact CPU reference (darksheet::RenderReference with the same
// camera and transfer function): synthetic overlapping tets and the real GADGET-4 snapshots
// through both geometry paths, both camera kinds, both modes; k-buffer overflow error vs K;
// mass conservation; determinism; opaque depth; Render() into a host framebuffer with GL
// state restored; resizes; error paths. Images are small: llvmpipe runs this on 2 cores.
#include "Core/Render/ImageCompare.h"
#include "Core/Render/OverflowGridModel.h"
#include "GLTestUtilities.h"
#include "HostFramebuffer.h"

#include <epoxy/gl.h>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>

#include <cmath>
#include <cstring>
#include <random>

using namespace dstest;

namespace
{

Image Reference(const TetMeshView& mesh, const Camera& camera, const TransferFunction& tf, int w,
  int h, RenderMode mode)
{
  ReferenceRenderSettings rs;
  rs.Width = w;
  rs.Height = h;
  rs.Mode = mode;
  return RenderReference(mesh, camera, tf, rs);
}

/// max |gpu - cpu| / max |cpu| over pixels, and the relative difference of the sums.
void ColumnError(const Image& gpu, const Image& cpu, double& maxRelative, double& sumRelative)
{
  const ColumnDifference d = CompareColumns(gpu, cpu);
  maxRelative = d.MaxAbs / d.Peak;
  sumRelative = Sum(gpu.ColumnDensity) / Sum(cpu.ColumnDensity) - 1.0;
}

struct Scene
{
  const char* Name;
  Camera Cam;
};

std::vector<Scene> SyntheticScenes()
{
  return { { "perspective oblique",
             MakeCamera(glm::dvec3(0.5), { 0.8, -0.55, 0.43 }, 2.5, false, 0.6, 35.0) },
    { "parallel oblique",
      MakeCamera(glm::dvec3(0.5), { -0.3, 0.7, 0.61 }, 2.0, true, 0.62, 30.0, { 0.1, 0.0, 1.0 }) },
    { "perspective, eye inside the cloud",
      MakeCamera(glm::dvec3(0.45, 0.52, 0.5), { 0.31, 0.2, -0.17 }, 0.33, false, 0.5, 70.0) } };
}

} // namespace

TEST(GLEngine, SyntheticMatchesReferenceWhenKCoversDepthComplexity)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(400, 7, 0.15);
  SetMesh(*engine, mesh);
  const TransferFunction tf = SyntheticTransferFunction();
  engine->SetTransferFunction(tf);
  for (const Scene& scene : SyntheticScenes())
  {
    engine->SetCamera(scene.Cam);
    for (RenderMode mode : { RenderMode::EmissionAbsorption, RenderMode::ColumnDensity })
    {
      if (mode == RenderMode::ColumnDensity && scene.Cam.Parallel)
      {
        continue; // parallel column density is a different quantity (column mass), below
      }
      const Image cpu = Reference(mesh.View(), scene.Cam, tf, 96, 80, mode);
      const auto start = std::chrono::steady_clock::now();
      const Image gpu = RenderImage(*engine, Settings(96, 80, mode, 256, 32));
      const double seconds = Seconds(start);
      const GPUFrameStats& stats = engine->GetLastFrameStats();
      double maxRel = 0, sumRel = 0;
      ColumnError(gpu, cpu, maxRel, sumRel);
      const ImageError e = CompareRGBA(gpu, cpu);
      std::printf("%-34s %s: %.2f s, max events/pixel %zu, RGBA max %.2e mean %.2e within 1/255 "
                  "%.5f; column max rel %.2e, sum rel %.2e\n",
        scene.Name, mode == RenderMode::ColumnDensity ? "column" : "EA    ", seconds,
        stats.MaxEventsPerPixel, e.MaxAbs, e.MeanAbs, e.FractionWithin1Of255, maxRel, sumRel);
      if (mode == RenderMode::EmissionAbsorption)
      {
        EXPECT_LE(stats.MaxEventsPerPixel, 256u);
        EXPECT_EQ(stats.EventsOverflowed, 0u);
        EXPECT_GE(e.FractionWithin1Of255, 0.999) << scene.Name;
        EXPECT_GT(Sum(cpu.ColumnDensity), 0.0);
      }
      EXPECT_LT(maxRel, 1e-4) << scene.Name;
      EXPECT_LT(std::abs(sumRel), 1e-5) << scene.Name;
    }
  }
  engine->ReleaseGraphicsResources();
}

// Small K: events beyond the K nearest go to the grid, composited slab by slab with each
// slab's mean density. Bound stated and justified: the column density (integral of rho)
// stays exact for any K (the slab integrals rho_in (b - a) + M are exact), so only the
// colour/opacity distribution along the ray beyond t_K is approximated; alpha and colour
// stay in [0, 1], so the error per channel is < 1, and measured it is far smaller:
// asserted mean |error| <= 0.01 and max <= 0.3 for K >= 4, decreasing to exact at K >=
// the depth complexity.
TEST(GLEngine, SyntheticSmallKErrorIsBoundedAndColumnExact)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(400, 7, 0.15);
  SetMesh(*engine, mesh);
  const TransferFunction tf = SyntheticTransferFunction();
  engine->SetTransferFunction(tf);
  const Camera camera = SyntheticScenes()[0].Cam;
  engine->SetCamera(camera);
  const Image cpu = Reference(mesh.View(), camera, tf, 96, 80, RenderMode::EmissionAbsorption);
  std::printf(
    "   K  overflowed   max|err|  mean|err|   PSNR  within1/255  column sum rel (events)\n");
  double previousMean = 1.0;
  for (int k : { 1, 2, 4, 8, 16, 32, 64 })
  {
    GPURenderSettings s = Settings(96, 80, RenderMode::EmissionAbsorption, k, 32);
    s.ColumnFromEvents = true;
    const Image gpu = RenderImage(*engine, s);
    const ImageError e = CompareRGBA(gpu, cpu);
    double maxRel = 0, sumRel = 0;
    ColumnError(gpu, cpu, maxRel, sumRel);
    std::printf("%4d  %10zu  %9.2e  %9.2e  %5.1f  %11.5f  %.2e\n", k,
      engine->GetLastFrameStats().EventsOverflowed, e.MaxAbs, e.MeanAbs, e.PSNR,
      e.FractionWithin1Of255, sumRel);
    EXPECT_LT(std::abs(sumRel), 1e-5) << "K = " << k;
    EXPECT_LT(maxRel, 1e-4) << "K = " << k;
    if (k >= 4)
    {
      EXPECT_LE(e.MeanAbs, 0.01) << "K = " << k;
      EXPECT_LE(e.MaxAbs, 0.3) << "K = " << k;
    }
    EXPECT_LE(e.MeanAbs, previousMean * 1.05 + 1e-6) << "error grew with K = " << k;
    previousMean = e.MeanAbs;
  }
  engine->ReleaseGraphicsResources();
}

// The real snapshots through both geometry paths, K above the measured depth complexity.
// snapshot_003 is z = 0 (deep halos: up to ~2500 events on a pixel), so images are 64^2 to
// keep the k-buffer (64*64*3072*8 B = 96 MiB) inside llvmpipe's 128 MiB SSBO limit.
TEST(GLEngine, SnapshotsMatchReferenceBothPaths)
{
  auto engine = MakeEngine();
  for (int number : { 1, 3 })
  {
    const Snapshot& snap = LoadSnapshot(number);
    const TransferFunction tf = DefaultTransferFunction(snap.MeanDensity, snap.Box / 32);
    engine->SetTransferFunction(tf);
    const int k = number == 1 ? 512 : 3072;
    const glm::dvec3 centre(0.5 * snap.Box);
    const Camera cameras[2] = {
      MakeCamera(centre, { 1.7, 1.2, 1.4 }, 2.6 * snap.Box, false, 0.0, 30.0),
      MakeCamera(centre, { -0.45, 0.8, 0.35 }, 2.5 * snap.Box, true, 0.72 * snap.Box, 30.0),
    };
    for (const Camera& camera : cameras)
    {
      const Image cpu =
        Reference(snap.Tets.View(), camera, tf, 64, 64, RenderMode::EmissionAbsorption);
      for (int generic : { 0, 1 })
      {
        if (generic)
        {
          SetGeneric(*engine, snap);
        }
        else
        {
          SetLagrangian(*engine, snap);
        }
        engine->SetCamera(camera);
        const auto start = std::chrono::steady_clock::now();
        const Image gpu = RenderImage(*engine, Settings(64, 64, RenderMode::EmissionAbsorption, k));
        const double seconds = Seconds(start);
        const GPUFrameStats& stats = engine->GetLastFrameStats();
        const ImageError e = CompareRGBA(gpu, cpu);
        double maxRel = 0, sumRel = 0;
        ColumnError(gpu, cpu, maxRel, sumRel);
        std::printf("snapshot_00%d %-11s %-8s: %.2f s (GPU %.0f ms), max events/pixel %zu, "
                    "overflow %zu, RGBA max %.2e mean %.2e within 1/255 %.5f PSNR %.1f; column "
                    "max rel %.2e sum rel %.2e\n",
          number, camera.Parallel ? "parallel" : "perspective", generic ? "generic" : "Lagrange",
          seconds, stats.MilliSeconds, stats.MaxEventsPerPixel, stats.EventsOverflowed, e.MaxAbs,
          e.MeanAbs, e.FractionWithin1Of255, e.PSNR, maxRel, sumRel);
        EXPECT_LE(stats.MaxEventsPerPixel, static_cast<std::size_t>(k));
        EXPECT_GE(e.FractionWithin1Of255, 0.999);
        // Float chords of thin caustic tets: see ClipRay; measured <= 1.6e-4 on z = 0.
        EXPECT_LT(std::abs(sumRel), number == 1 ? 1e-4 : 5e-4);
      }
    }
  }
  engine->ReleaseGraphicsResources();
}

// The real z = 0 snapshot seen from outside (up to ~2400 events per pixel, so the grid
// does most of the work at small K), on a new engine with the default transfer function.
struct DeepSnapshotView
{
  std::unique_ptr<PhaseSpaceGLEngine> Engine = MakeEngine();
  const Snapshot* Snap = &LoadSnapshot(3);
  Camera View = ShowSnapshot(*Engine, *Snap, { 1.7, 1.2, 1.4 }, 2.6);
  TransferFunction Transfer = DefaultTransferFunction(Snap->MeanDensity, Snap->Box / 32);
};

// The GPU against the CPU model of its overflow grid (OverflowGridModel.h) on the real z = 0
// snapshot: the same rules on the reference's exact events, so the two differ only by the
// GPU's float rounding (an event within rounding of a slab end can land in the other slab).
// Far closer than either is to the exact image: the GPU does what the model says.
TEST(GLEngine, SnapshotMatchesTheCPUModelOfItsGrid)
{
  DeepSnapshotView view;
  PhaseSpaceGLEngine* engine = view.Engine.get();
  const Snapshot& snap = *view.Snap;
  const TransferFunction& tf = view.Transfer;
  const Camera& camera = view.View;
  const int size = 96;
  std::vector<std::vector<DensityEvent>> events(size * size);
  ReferenceRenderSettings rs;
  rs.Width = rs.Height = size;
  rs.PixelEvents = [&](int px, int py, const std::vector<DensityEvent>& pixel)
  { events[py * size + px] = pixel; };
  const Image exact = RenderReference(snap.Tets.View(), camera, tf, rs);
  OverflowGridSettings overflow;
  glm::dvec3 lo, hi;
  engine->GetMeshBounds(&lo.x, &hi.x);
  BoxDepthRange(
    CameraFrame::Make(camera, size, size), lo, hi, overflow.HistogramNear, overflow.HistogramFar);
  for (int k : { 4, 16 })
  {
    for (int slices : { 16, 64 })
    {
      overflow.K = k;
      overflow.Slices = slices;
      Image model = exact;
      for (std::size_t p = 0; p < events.size(); ++p)
      {
        model.RGBA[p] = glm::vec4(CompositeWithOverflowGrid(events[p], tf, overflow).RGBA);
      }
      const Image gpu =
        RenderImage(*engine, Settings(size, size, RenderMode::EmissionAbsorption, k, slices));
      const ColorAgreement toModel = CompareColors(gpu, model);
      const ColorAgreement toExact = CompareColors(gpu, exact);
      std::printf("K = %2d, %2d slices: GPU vs model %.1f dB (%.4f within 1/255), GPU vs exact "
                  "%.1f dB, model vs exact %.1f dB\n",
        k, slices, toModel.PSNR, toModel.FractionWithin1Of255, toExact.PSNR,
        CompareColors(model, exact).PSNR);
      EXPECT_GE(toModel.FractionWithin1Of255, 0.95) << "K = " << k << ", " << slices << " slices";
      EXPECT_GT(toModel.PSNR, toExact.PSNR + 5.0) << "K = " << k << ", " << slices << " slices";
    }
  }
  engine->ReleaseGraphicsResources();
}

// Error vs K on the real z = 0 snapshot (how the default K was chosen).
TEST(GLEngine, SnapshotErrorVersusK)
{
  DeepSnapshotView view;
  PhaseSpaceGLEngine* engine = view.Engine.get();
  const Snapshot& snap = *view.Snap;
  const TransferFunction& tf = view.Transfer;
  const Camera& camera = view.View;
  const Image cpu = Reference(snap.Tets.View(), camera, tf, 96, 96, RenderMode::EmissionAbsorption);
  std::printf("snapshot_003, 96x96 perspective, 64 slices\n   K  overflowed   max|err|  "
              "mean|err|   PSNR  within1/255  column sum rel (events)   GPU ms\n");
  for (int k : { 4, 8, 16, 32, 64, 128 })
  {
    GPURenderSettings s = Settings(96, 96, RenderMode::EmissionAbsorption, k, 64);
    s.ColumnFromEvents = true;
    const Image gpu = RenderImage(*engine, s);
    const ImageError e = CompareRGBA(gpu, cpu);
    double maxRel = 0, sumRel = 0;
    ColumnError(gpu, cpu, maxRel, sumRel);
    std::printf("%4d  %10zu  %9.2e  %9.2e  %5.1f  %11.5f  %.2e  %8.0f\n", k,
      engine->GetLastFrameStats().EventsOverflowed, e.MaxAbs, e.MeanAbs, e.PSNR,
      e.FractionWithin1Of255, sumRel, engine->GetLastFrameStats().MilliSeconds);
    EXPECT_LT(std::abs(sumRel), 5e-4) << "K = " << k;
    EXPECT_LE(e.MeanAbs, 0.02) << "K = " << k;
    EXPECT_LE(e.MaxAbs, 0.3) << "K = " << k;
  }
  std::printf(
    "K = 16, grid slices varied\n   S   max|err|  mean|err|   PSNR  within1/255   GPU ms\n");
  for (int slices : { 16, 64, 256 })
  {
    const Image gpu =
      RenderImage(*engine, Settings(96, 96, RenderMode::EmissionAbsorption, 16, slices));
    const ImageError e = CompareRGBA(gpu, cpu);
    std::printf("%4d  %9.2e  %9.2e  %5.1f  %11.5f  %8.0f\n", slices, e.MaxAbs, e.MeanAbs, e.PSNR,
      e.FractionWithin1Of255, engine->GetLastFrameStats().MilliSeconds);
    EXPECT_LE(e.MeanAbs, 0.02) << "S = " << slices;
    // Measured 42.6 / 50.3 / 58.2 dB: slices placed by mass, the slabs' two-density model
    // (resolve.frag, SlabSegments) with q scaled by the stream factor. Placed by the events'
    // count 41.4 / 48.9 / 57.3 dB; without the stream factor too 41.4 / 48.1 / 55.4 dB; with
    // one mean density per slab 40.2 dB at 64 slices.
    EXPECT_GE(e.PSNR, slices == 16 ? 40.0 : slices == 64 ? 49.5 : 56.5) << "S = " << slices;
  }
  engine->ReleaseGraphicsResources();
}

// Parallel ColumnDensity: the image times the pixel area is the mass in view.
TEST(GLEngine, ParallelColumnDensitySumsToMass)
{
  auto engine = MakeEngine();
  // Synthetic: every tet in view.
  {
    const Mesh mesh = RandomMesh(400, 11, 0.15);
    SetMesh(*engine, mesh);
    const Camera camera =
      MakeCamera(glm::dvec3(0.5), { 0.3, -0.5, 0.81 }, 3.0, true, 0.9, 30.0, { 1, 0, 0 });
    engine->SetCamera(camera);
    const Image gpu = RenderImage(*engine, Settings(90, 70, RenderMode::ColumnDensity, 1));
    const Image cpu =
      Reference(mesh.View(), camera, TransferFunction(), 90, 70, RenderMode::ColumnDensity);
    const double pixel = 2.0 * 0.9 / 70;
    const double mass = Sum(gpu.ColumnDensity) * pixel * pixel;
    double maxRel = 0, sumRel = 0;
    ColumnError(gpu, cpu, maxRel, sumRel);
    std::printf("synthetic: image mass / mesh mass - 1 = %.2e, per pixel max rel vs CPU %.2e\n",
      mass / mesh.Mass() - 1.0, maxRel);
    EXPECT_NEAR(mass / mesh.Mass(), 1.0, 1e-5);
    EXPECT_LT(maxRel, 1e-3);
  }
  const Snapshot& snap = LoadSnapshot(3);
  const double box = snap.Box;
  // Small images: the test is about the sums (per-pixel agreement: TestGLColumnMass.cxx).
  const glm::dvec3 directions[2] = { { 0.3, -0.5, 0.81 }, { -0.7, 0.2, -0.4 } };
  for (int generic : { 0, 1 })
  {
    if (generic)
    {
      SetGeneric(*engine, snap);
    }
    else
    {
      SetLagrangian(*engine, snap);
    }
    for (const glm::dvec3& d : directions)
    {
      if (generic == (&d == &directions[0]))
      {
        continue; // each path once, each direction once
      }
      const Camera camera =
        MakeCamera(glm::dvec3(0.5 * box), d, 3.0 * box, true, 1.1 * box, 30.0, { 1, 0, 0 });
      engine->SetCamera(camera);
      const auto start = std::chrono::steady_clock::now();
      const Image gpu = RenderImage(*engine, Settings(41, 35, RenderMode::ColumnDensity, 1));
      const double seconds = Seconds(start);
      const double pixel = 2.0 * 1.1 * box / 35;
      const double mass = Sum(gpu.ColumnDensity) * pixel * pixel;
      std::printf("snapshot_003 %s, direction (%.1f %.1f %.1f): image mass / total - 1 = %.2e "
                  "(%.2f s)\n",
        generic ? "generic " : "Lagrange", d.x, d.y, d.z, mass / snap.TotalMass - 1.0, seconds);
      EXPECT_NEAR(mass / snap.TotalMass, 1.0, 1e-4);
    }
  }
  engine->ReleaseGraphicsResources();
}

// The same frame 10 times, with the grid in heavy use (K = 4). On llvmpipe every path is
// deterministic (it shades a pixel's fragments in order). By construction: the kept list
// is the same set whatever the order (the K nearest; ties aside); with interlock
// (pixel_interlock_ordered) everything runs in primitive order and is bit-identical; with
// the spin lock on a GPU the grid's float sums S0, M and the column sum may be added in
// another order, so only those may differ, by float rounding (~1e-6 relative).
TEST(GLEngine, RepeatedFramesAreIdentical)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(2000, 3, 0.1);
  SetMesh(*engine, mesh);
  engine->SetTransferFunction(SyntheticTransferFunction());
  engine->SetCamera(SyntheticScenes()[0].Cam);
  const GPURenderSettings s = Settings(80, 64, RenderMode::EmissionAbsorption, 4, 16);
  const Image first = RenderImage(*engine, s);
  EXPECT_GT(engine->GetLastFrameStats().EventsOverflowed, 0u);
  const bool ordered = engine->GetCapabilities().KBufferSynchronisation != "atomic spin lock" ||
    engine->GetCapabilities().Renderer.find("llvmpipe") != std::string::npos;
  for (int i = 1; i < 10; ++i)
  {
    const Image again = RenderImage(*engine, s);
    if (ordered)
    {
      EXPECT_EQ(0, std::memcmp(first.RGBA.data(), again.RGBA.data(), first.RGBA.size() * 16)) << i;
      EXPECT_EQ(0,
        std::memcmp(
          first.ColumnDensity.data(), again.ColumnDensity.data(), first.ColumnDensity.size() * 4))
        << i;
    }
    else
    {
      EXPECT_LT(CompareRGBA(again, first).MaxAbs, 1e-5) << i;
    }
  }
  engine->ReleaseGraphicsResources();
}

// An opaque plane in front of part of the volume (left half of the image): those pixels
// must hold exactly the composite of the events truncated at the plane's t.
TEST(GLEngine, OpaqueDepthStopsRays)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(300, 5, 0.15);
  SetMesh(*engine, mesh);
  const TransferFunction tf = SyntheticTransferFunction();
  engine->SetTransferFunction(tf);
  const int w = 96, h = 80;
  for (bool parallel : { false, true })
  {
    Camera camera = SyntheticScenes()[0].Cam;
    camera.Parallel = parallel;
    engine->SetCamera(camera);
    const CameraFrame frame = CameraFrame::Make(camera, w, h);
    const double distance = glm::length(camera.FocalPoint - camera.Position);
    const glm::dmat4 view = glm::lookAt(camera.Position, camera.FocalPoint, camera.ViewUp);
    const double aspect = static_cast<double>(w) / h, near = 0.1, far = 10.0;
    const glm::dmat4 projection = parallel
      ? glm::ortho(-camera.ParallelScale * aspect, camera.ParallelScale * aspect,
          -camera.ParallelScale, camera.ParallelScale, near, far)
      : glm::perspective(glm::radians(camera.ViewAngleDegrees), aspect, near, far);
    const glm::dmat4 viewProjection = projection * view;
    // Plane depth: t = distance for every pixel of the left half (a sphere of rays for
    // perspective, a plane for parallel), cleared depth 1 on the right.
    std::vector<float> depth(static_cast<std::size_t>(w) * h, 1.0f);
    std::vector<double> tPlane(depth.size(), -1.0);
    for (int py = 0; py < h; ++py)
    {
      for (int px = 0; px < w / 2; ++px)
      {
        const Ray ray = frame.RayThrough(px + 0.5, py + 0.5);
        const glm::dvec4 clip =
          viewProjection * glm::dvec4(ray.Origin + distance * ray.Direction, 1.0);
        depth[py * w + px] = static_cast<float>(0.5 * clip.z / clip.w + 0.5);
        tPlane[py * w + px] = distance;
      }
    }
    GLuint texture = 0;
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(
      GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, w, h, 0, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
    glBindTexture(GL_TEXTURE_2D, 0);
    GPURenderSettings s = Settings(w, h, RenderMode::EmissionAbsorption, 256, 32);
    s.OpaqueDepthTexture = texture;
    s.OpaqueViewProjection = viewProjection;
    const Image gpu = RenderImage(*engine, s);
    glDeleteTextures(1, &texture);

    // CPU: the events of every tet along each pixel ray, cut at the plane.
    Image expected;
    expected.RGBA.assign(depth.size(), glm::vec4(0.0f));
    const TetMeshView v = mesh.View();
    std::size_t blocked = 0;
    for (int py = 0; py < h; ++py)
    {
      for (int px = 0; px < w; ++px)
      {
        const std::size_t p = static_cast<std::size_t>(py) * w + px;
        const Ray ray = frame.RayThrough(px + 0.5, py + 0.5);
        const double cut = tPlane[p] >= 0.0 ? tPlane[p] : 1e300;
        std::vector<DensityEvent> events;
        for (std::size_t t = 0; t < v.NumberOfTets; ++t)
        {
          glm::dvec3 c[4];
          for (int k = 0; k < 4; ++k)
          {
            const auto q = v.Vertex(t, k);
            c[k] = { v.Points[3 * q], v.Points[3 * q + 1], v.Points[3 * q + 2] };
          }
          double a = 0, b = 0;
          if (IntersectRayTetrahedron(ray, c, a, b) && a < cut)
          {
            blocked += b > cut;
            events.push_back({ a, v.Density[t] });
            events.push_back({ std::min(b, cut), -v.Density[t] });
          }
        }
        expected.RGBA[p] = glm::vec4(CompositeEvents(events, tf));
      }
    }
    const ImageError e = CompareRGBA(gpu, expected);
    std::printf("%s: %zu chords cut by the plane; RGBA vs truncated CPU composite: max %.2e, "
                "within 1/255 %.5f\n",
      parallel ? "parallel" : "perspective", blocked, e.MaxAbs, e.FractionWithin1Of255);
    EXPECT_GT(blocked, 100u);
    EXPECT_GE(e.FractionWithin1Of255, 0.999);
  }
  engine->ReleaseGraphicsResources();
}

// Render() composites over the host's framebuffer at the settings' viewport and restores
// the GL state it documents.
TEST(GLEngine, RenderBlendsIntoHostFramebufferAndRestoresState)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(300, 5, 0.15);
  SetMesh(*engine, mesh);
  engine->SetTransferFunction(SyntheticTransferFunction());
  engine->SetCamera(SyntheticScenes()[0].Cam);
  const int w = 64, h = 48, ox = 10, oy = 7, fw = 90, fh = 70;
  const Image offscreen =
    RenderImage(*engine, Settings(w, h, RenderMode::EmissionAbsorption, 128, 32));

  GLuint hostProgram = 0, vao = 0, ssbo = 0;
  HostFramebuffer host(fw, fh);
  const GLuint fbo = host.Framebuffer();
  const float background[4] = { 0.2f, 0.4f, 0.6f, 1.0f };
  host.BindAndClear(background);
  // Host state the engine must leave alone.
  hostProgram = glCreateProgram();
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(1, &ssbo);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, ssbo);
  glBufferData(GL_SHADER_STORAGE_BUFFER, 64, nullptr, GL_STATIC_DRAW);
  glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 5, ssbo, 0, 32);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_CULL_FACE);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE);
  glDisable(GL_BLEND);
  glViewport(1, 2, 3, 4);
  glDepthMask(GL_TRUE);
  glActiveTexture(GL_TEXTURE3);

  GPURenderSettings s = Settings(w, h, RenderMode::EmissionAbsorption, 128, 32);
  s.ViewportX = ox;
  s.ViewportY = oy;
  std::string error;
  ASSERT_TRUE(engine->Render(s, error)) << error;

  GLint value = 0, viewport[4] = { 0 };
  glGetIntegerv(GL_CURRENT_PROGRAM, &value);
  EXPECT_EQ(value, 0); // glCreateProgram does not bind; 0 was current
  glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &value);
  EXPECT_EQ(value, static_cast<GLint>(vao));
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &value);
  EXPECT_EQ(value, static_cast<GLint>(fbo));
  glGetIntegeri_v(GL_SHADER_STORAGE_BUFFER_BINDING, 5, &value);
  EXPECT_EQ(value, static_cast<GLint>(ssbo));
  GLint64 size = 0;
  glGetInteger64i_v(GL_SHADER_STORAGE_BUFFER_SIZE, 5, &size);
  EXPECT_EQ(size, 32);
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &value);
  EXPECT_EQ(value, static_cast<GLint>(ssbo));
  EXPECT_TRUE(glIsEnabled(GL_DEPTH_TEST));
  EXPECT_TRUE(glIsEnabled(GL_CULL_FACE));
  EXPECT_FALSE(glIsEnabled(GL_BLEND));
  glGetIntegerv(GL_BLEND_SRC_RGB, &value);
  EXPECT_EQ(value, GL_SRC_ALPHA);
  glGetIntegerv(GL_BLEND_DST_ALPHA, &value);
  EXPECT_EQ(value, GL_ONE);
  glGetIntegerv(GL_VIEWPORT, viewport);
  EXPECT_EQ(viewport[0], 1);
  EXPECT_EQ(viewport[3], 4);
  glGetIntegerv(GL_ACTIVE_TEXTURE, &value);
  EXPECT_EQ(value, GL_TEXTURE3);
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));

  const std::vector<glm::vec4> pixels = host.Read();
  double worst = 0.0;
  for (int y = 0; y < fh; ++y)
  {
    for (int x = 0; x < fw; ++x)
    {
      const glm::vec4 bg(background[0], background[1], background[2], background[3]);
      glm::vec4 expected = bg;
      if (x >= ox && x < ox + w && y >= oy && y < oy + h)
      {
        const glm::vec4 src = offscreen.RGBA[(y - oy) * w + (x - ox)];
        expected = src + (1.0f - src.w) * bg;
      }
      const glm::vec4 got = pixels[y * fw + x];
      for (int c = 0; c < 4; ++c)
      {
        worst = std::max(worst, static_cast<double>(std::abs(got[c] - expected[c])));
      }
    }
  }
  EXPECT_LT(worst, 1e-5);
  // ColumnDensity on screen: the column mapped through the transfer function.
  s.Mode = RenderMode::ColumnDensity;
  ASSERT_TRUE(engine->Render(s, error)) << error;
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));

  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  glBindVertexArray(0);
  glActiveTexture(GL_TEXTURE0);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDeleteBuffers(1, &ssbo);
  glDeleteVertexArrays(1, &vao);
  glDeleteProgram(hostProgram);
  engine->ReleaseGraphicsResources();
}

TEST(GLEngine, ResizesAndRepeatedRenders)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(200, 9, 0.15);
  SetMesh(*engine, mesh);
  const TransferFunction tf = SyntheticTransferFunction();
  engine->SetTransferFunction(tf);
  const Camera camera = SyntheticScenes()[1].Cam;
  engine->SetCamera(camera);
  const Image small =
    RenderImage(*engine, Settings(40, 30, RenderMode::EmissionAbsorption, 64, 16));
  const std::size_t smallBytes = engine->GetLastFrameStats().BytesAllocated;
  const Image big = RenderImage(*engine, Settings(100, 75, RenderMode::EmissionAbsorption, 64, 16));
  const std::size_t bigBytes = engine->GetLastFrameStats().BytesAllocated;
  const Image smallAgain =
    RenderImage(*engine, Settings(40, 30, RenderMode::EmissionAbsorption, 64, 16));
  EXPECT_EQ(0, std::memcmp(small.RGBA.data(), smallAgain.RGBA.data(), small.RGBA.size() * 16));
  EXPECT_GT(bigBytes, smallBytes);
  EXPECT_EQ(engine->GetLastFrameStats().BytesAllocated, smallBytes);
  EXPECT_EQ(engine->EstimateBytes(Settings(40, 30, RenderMode::EmissionAbsorption, 64, 16), true),
    smallBytes);
  EXPECT_GE(
    CompareRGBA(big, Reference(mesh.View(), camera, tf, 100, 75, RenderMode::EmissionAbsorption))
      .FractionWithin1Of255,
    0.999);
  // Geometry replaced between frames.
  const Mesh other = RandomMesh(150, 10, 0.2);
  SetMesh(*engine, other);
  EXPECT_GE(
    CompareRGBA(RenderImage(*engine, Settings(40, 30, RenderMode::EmissionAbsorption, 64, 16)),
      Reference(other.View(), camera, tf, 40, 30, RenderMode::EmissionAbsorption))
      .FractionWithin1Of255,
    0.999);
  engine->ReleaseGraphicsResources();
}

// Meshes past the shaders' 32-bit index arithmetic (SetIndexRangeForTesting scales the
// limits down to these small meshes): a clear error naming the limit, nothing drawn, and
// a level of detail, which draws fewer tets, as the way out.
TEST(GLEngine, MeshesPastTheIndexRangeFailWithAClearMessage)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(2); // 32^3 particles, 196608 tets
  ShowSnapshot(*engine, snap, { 1.7, 1.2, 1.4 }, 2.6);
  GPURenderSettings s = Settings(48, 48, RenderMode::EmissionAbsorption, 8, 16);
  Image image;
  std::string error;
  auto expectFailure = [&](const GPURenderSettings& settings, const char* words)
  {
    EXPECT_FALSE(engine->RenderToImage(settings, image, error));
    std::printf("error: %s\n", error.c_str());
    EXPECT_NE(error.find(words), std::string::npos) << error;
    error.clear();
  };
  // Room for 200000 tets through the pre-pass, 100000 through the geometry shader.
  engine->SetIndexRangeForTesting(200000);
  EXPECT_TRUE(engine->RenderToImage(s, image, error)) << error;
  GPURenderSettings geometryShader = s;
  geometryShader.SetUpPrePass = false;
  expectFailure(geometryShader, "196608 tets, more than the 100000 that the geometry shader");
  // Room for 150000: the pre-pass fails too, the coarsest level of detail fits.
  engine->SetIndexRangeForTesting(150000);
  expectFailure(s, "196608 tets, more than the 150000 that the set-up pre-pass");
  GPURenderSettings coarse = s;
  coarse.LodPixelError = 1e6;
  EXPECT_TRUE(engine->RenderToImage(coarse, image, error)) << error;
  // Fewer particle indices than particles.
  engine->SetIndexRangeForTesting(30000);
  expectFailure(coarse, "32768 particles are more than the 30000");
  // A generic mesh: 4 connectivity indices per tet.
  const Mesh mesh = RandomMesh(10, 9, 0.15);
  const std::size_t tets = mesh.Density.size();
  SetMesh(*engine, mesh);
  engine->SetIndexRangeForTesting(4 * tets - 4);
  expectFailure(s, "generic mesh's 32-bit connectivity indices");
  engine->SetIndexRangeForTesting(4 * tets);
  EXPECT_TRUE(engine->RenderToImage(s, image, error)) << error;
  // The usual range again.
  engine->SetIndexRangeForTesting(0);
  SetLagrangian(*engine, snap);
  EXPECT_TRUE(engine->RenderToImage(geometryShader, image, error)) << error;
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}

TEST(GLEngine, OversizedBuffersFailWithAClearMessage)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(10, 9, 0.15);
  SetMesh(*engine, mesh);
  engine->SetTransferFunction(SyntheticTransferFunction());
  engine->SetCamera(SyntheticScenes()[0].Cam);
  const std::size_t limit = engine->GetCapabilities().MaxShaderStorageBlockSize;
  // A whole-image k-buffer just over the SSBO limit: rendered in tiles whose buffers fit.
  const int k = static_cast<int>(std::min<std::size_t>(limit / (64 * 64 * 8) + 1, 1 << 30));
  Image image;
  std::string error;
  GPURenderSettings big = Settings(64, 64, RenderMode::EmissionAbsorption, k);
  big.MemoryBudgetBytes = std::size_t(1) << 40; // only the SSBO limit splits
  EXPECT_TRUE(engine->RenderToImage(big, image, error)) << error;
  std::printf("K = %d at 64 x 64: %d tiles\n", k, engine->GetLastFrameStats().Tiles);
  EXPECT_GE(engine->GetLastFrameStats().Tiles, 2);
  // One pixel row's k-buffer over the limit: no tiling helps, a clear error.
  big.K = static_cast<int>(std::min<std::size_t>(limit / (64 * 8) + 1, 1 << 30));
  EXPECT_FALSE(engine->RenderToImage(big, image, error));
  std::printf("error: %s\n", error.c_str());
  EXPECT_NE(error.find("pixel row"), std::string::npos);
  EXPECT_NE(error.find("GL_MAX_SHADER_STORAGE_BLOCK_SIZE"), std::string::npos);
  // The engine still works afterwards.
  EXPECT_TRUE(
    engine->RenderToImage(Settings(32, 32, RenderMode::EmissionAbsorption, 8), image, error))
    << error;
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}

// Slivers: tets whose fourth corner lies a fraction 1e-3 to 1e-7 of their size off the
// plane of the other three (kappa up to 1e7), at densities mass / volume as in a caustic.
// The fragment stages clip in float, so a chord through such a tet is only accurate to
// about float epsilon x kappa; but the planes come from double (tetsetup.glsl,
// TetPlanes), so no rounding can flip a face's tilt and leave a wedge open along the ray:
// before, float cross products did, and chords came out ~1e38 long (inf columns in every
// view here). Every pixel stays finite; with slivers up to kappa 1e5 the column sum stays
// within 1 % of the reference's (0.3 % measured) and every pixel within 5 % of the peak
// column (2 % measured).
TEST(GLEngine, SliversKeepColumnsFinite)
{
  const auto slivers = [](double thinnest, double thickest)
  {
    std::mt19937_64 random(20261224);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const auto point = [&]() // in [0, 1)^3, drawn in a fixed order
    {
      const double x = unit(random), y = unit(random);
      return glm::dvec3(x, y, unit(random));
    };
    Mesh mesh;
    for (int t = 0; t < 4000; ++t)
    {
      const glm::dvec3 c = 0.2 + 0.6 * point();
      glm::dvec3 corners[4];
      for (int k = 0; k < 3; ++k)
      {
        corners[k] = c + 0.08 * (point() - 0.5);
      }
      const glm::dvec3 normal =
        glm::normalize(glm::cross(corners[1] - corners[0], corners[2] - corners[0]));
      const double a = unit(random), b = unit(random) * (1.0 - a);
      const double thin = thickest * std::pow(thinnest / thickest, unit(random));
      corners[3] = corners[0] + a * (corners[1] - corners[0]) + b * (corners[2] - corners[0]) +
        0.08 * thin * normal;
      const double volume = std::abs(glm::dot(corners[1] - corners[0],
                              glm::cross(corners[2] - corners[0], corners[3] - corners[0]))) /
        6.0;
      mesh.AddTet(corners, 1e-6 / volume);
    }
    return mesh;
  };
  auto engine = MakeEngine();
  const TransferFunction tf = SyntheticTransferFunction();
  engine->SetTransferFunction(tf);
  for (const bool thinnest : { true, false })
  {
    const Mesh mesh = thinnest ? slivers(1e-7, 1e-3) : slivers(1e-5, 1e-3);
    SetMesh(*engine, mesh);
    for (const Scene& scene : SyntheticScenes())
    {
      engine->SetCamera(scene.Cam);
      const Image cpu =
        Reference(mesh.View(), scene.Cam, tf, 96, 80, RenderMode::EmissionAbsorption);
      const Image gpu =
        RenderImage(*engine, Settings(96, 80, RenderMode::EmissionAbsorption, 16, 16));
      std::size_t notFinite = 0;
      for (std::size_t p = 0; p < gpu.ColumnDensity.size(); ++p)
      {
        notFinite += !std::isfinite(gpu.ColumnDensity[p]) ||
          !std::isfinite(glm::dot(gpu.RGBA[p], glm::vec4(1.0f)));
      }
      double maxRel = 0, sumRel = 0;
      ColumnError(gpu, cpu, maxRel, sumRel);
      std::printf("kappa up to %s, %-34s: %zu pixels not finite; column max rel %.3g, sum rel "
                  "%.3g\n",
        thinnest ? "1e7" : "1e5", scene.Name, notFinite, maxRel, sumRel);
      EXPECT_EQ(notFinite, 0u) << scene.Name;
      EXPECT_GT(Sum(gpu.ColumnDensity), 0.0) << scene.Name;
      if (!thinnest)
      {
        EXPECT_LT(maxRel, 0.05) << scene.Name;
        EXPECT_LT(std::abs(sumRel), 0.01) << scene.Name;
      }
    }
  }
  engine->ReleaseGraphicsResources();
}
