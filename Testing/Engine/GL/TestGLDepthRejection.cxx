// The k-buffer pass split by the depth test (GPURenderSettings::DepthTestRejection;
// kbuffer.frag, "Rejected by the depth test"): the tets that start beyond a pixel's bound go
// to the grid in a second draw, past the list. The list must stay the K nearest events and
// the grid the same sums, so against the one-draw frame: the same chords, overflowed events
// and depth complexity, the same column to float rounding, and colours at least as close
// to the CPU model of the overflow grid (OverflowGridModel.h: the same rules on the exact
// events). Not bit-identical: the grid's float sums see their adds in another order, and a
// chord the one draw inserted and later evicted gives two deposits where the second draw
// gives one (measured: the split is 0 to 0.9 dB closer to the model here, 0.6 to 2.4 dB in
// GLEngine.SnapshotMatchesTheCPUModelOfItsGrid). For Lagrangian and generic meshes,
// perspective and parallel cameras, heavy overflow, tiles and the geometry shader; and the
// second draw must really take most chords where K is small.
#include "Core/Render/ImageCompare.h"
#include "Core/Render/OverflowGridModel.h"
#include "GLTestUtilities.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cmath>

using namespace dstest;

namespace
{

double LargestRelativeColumnDifference(const Image& a, const Image& b)
{
  double worst = 0.0;
  for (std::size_t p = 0; p < a.ColumnDensity.size(); ++p)
  {
    const double x = a.ColumnDensity[p], y = b.ColumnDensity[p];
    worst = std::max(worst, std::abs(x - y) / std::max({ std::abs(x), std::abs(y), 1e-30 }));
  }
  return worst;
}

/// The CPU model of the GPU's frame (exact events, the overflow grid's rules).
Image ModelImage(PhaseSpaceGLEngine& engine, const Snapshot& snap, const Camera& camera,
  const TransferFunction& tf, const GPURenderSettings& s)
{
  std::vector<std::vector<DensityEvent>> events(static_cast<std::size_t>(s.Width) * s.Height);
  ReferenceRenderSettings rs;
  rs.Width = s.Width;
  rs.Height = s.Height;
  rs.PixelEvents = [&](int px, int py, const std::vector<DensityEvent>& pixel)
  { events[static_cast<std::size_t>(py) * s.Width + px] = pixel; };
  Image model = RenderReference(snap.Tets.View(), camera, tf, rs);
  OverflowGridSettings overflow;
  overflow.K = s.K;
  overflow.Slices = s.GridSlices;
  glm::dvec3 lo, hi;
  engine.GetMeshBounds(&lo.x, &hi.x);
  BoxDepthRange(CameraFrame::Make(camera, s.Width, s.Height), lo, hi, overflow.HistogramNear,
    overflow.HistogramFar);
  for (std::size_t p = 0; p < events.size(); ++p)
  {
    model.RGBA[p] = glm::vec4(CompositeWithOverflowGrid(events[p], tf, overflow).RGBA);
  }
  return model;
}

/// Renders with and without the split and compares both to the model; returns the share
/// of chords the list's draw took.
double ExpectSplitKeepsTheFrame(PhaseSpaceGLEngine& engine, GPURenderSettings s,
  const Image& model, const char* what)
{
  const FramesOffAndOn frames =
    RenderOffAndOn(engine, s, &GPURenderSettings::DepthTestRejection);
  const Image& single = frames.Off;
  const GPUFrameStats& singleStats = frames.OffStats;
  const Image& split = frames.On;
  const GPUFrameStats& stats = frames.OnStats;
  const ColorAgreement splitToModel = CompareColors(split, model);
  const ColorAgreement singleToModel = CompareColors(single, model);
  const double column = LargestRelativeColumnDifference(split, single);
  const double share = stats.FragmentsTotal > 0
    ? static_cast<double>(stats.ChordsThroughList) / static_cast<double>(stats.FragmentsTotal)
    : 0.0;
  std::printf("%-34s tiles %d, chords %zu, through the list %zu (%.3f), overflowed %zu; to the "
              "model: split %.1f dB (%.4f within 1/255), one draw %.1f dB; column %.1e\n",
    what, stats.Tiles, stats.FragmentsTotal, stats.ChordsThroughList, share,
    stats.EventsOverflowed, splitToModel.PSNR, splitToModel.FractionWithin1Of255,
    singleToModel.PSNR, column);
  EXPECT_GT(stats.FragmentsTotal, 0u) << what;
  EXPECT_EQ(stats.FragmentsTotal, singleStats.FragmentsTotal) << what;
  EXPECT_EQ(stats.EventsOverflowed, singleStats.EventsOverflowed) << what;
  EXPECT_EQ(stats.MaxEventsPerPixel, singleStats.MaxEventsPerPixel) << what;
  EXPECT_EQ(singleStats.ChordsThroughList, singleStats.FragmentsTotal)
    << what << ": one draw takes every chord through the list";
  EXPECT_LE(stats.ChordsThroughList, stats.FragmentsTotal) << what;
  EXPECT_LT(column, 1e-5) << what << ": the column is the same sum in another order";
  // A lost or misplaced list event would change an interval's density outright.
  EXPECT_GE(splitToModel.PSNR, singleToModel.PSNR - 0.2) << what;
  EXPECT_GE(splitToModel.FractionWithin1Of255, 0.95) << what;
  if (stats.EventsOverflowed == 0)
  {
    EXPECT_TRUE(Identical(split, single)) << what << ": without overflow the grid is empty";
  }
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR)) << what;
  return share;
}

} // namespace

TEST(GLDepthRejection, SnapshotFramesMatchTheSingleDraw)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(3);
  const glm::dvec3 centre(0.5 * snap.Box);
  const TransferFunction tf = DefaultTransferFunction(snap.MeanDensity, snap.Box / 32);
  const Camera perspective =
    MakeCamera(centre, { 1.7, 1.2, 1.4 }, 2.6 * snap.Box, false, 0.0, 30.0);
  const Camera parallel =
    MakeCamera(centre, { -0.45, 0.8, 0.35 }, 2.5 * snap.Box, true, 0.72 * snap.Box);
  const GPURenderSettings small = Settings(96, 72, RenderMode::EmissionAbsorption, 4, 32);
  const GPURenderSettings deep = Settings(96, 72, RenderMode::EmissionAbsorption, 4096, 32);
  const GPURenderSettings eight = Settings(96, 72, RenderMode::EmissionAbsorption, 8, 16);
  engine->SetTransferFunction(tf);
  for (bool lagrangian : { true, false })
  {
    if (lagrangian)
    {
      SetLagrangian(*engine, snap);
    }
    else
    {
      SetGeneric(*engine, snap);
    }
    // The model's depth bins span the engine's mesh bounds (the generic mesh's points are
    // the unwrapped copies, so its bounds differ).
    const Image smallModel = ModelImage(*engine, snap, perspective, tf, small);
    const Image deepModel = ModelImage(*engine, snap, perspective, tf, deep);
    const Image eightModel = ModelImage(*engine, snap, parallel, tf, eight);
    const std::string kind = lagrangian ? "Lagrangian" : "generic";
    engine->SetCamera(perspective);
    const double share =
      ExpectSplitKeepsTheFrame(*engine, small, smallModel, (kind + " perspective, K=4").c_str());
    // K = 4 of ~100 events per pixel: most chords start beyond the bound.
    EXPECT_LT(share, 0.5) << kind;
    const double all =
      ExpectSplitKeepsTheFrame(*engine, deep, deepModel, (kind + " perspective, K=4096").c_str());
    EXPECT_EQ(all, 1.0) << kind << ": K covers every pixel, so no bound is finite";
    engine->SetCamera(parallel);
    ExpectSplitKeepsTheFrame(*engine, eight, eightModel, (kind + " parallel, K=8").c_str());
  }
  engine->ReleaseGraphicsResources();
}

TEST(GLDepthRejection, TilesAndGeometryShaderMatchTheSingleDraw)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(2);
  const Camera camera = ShowSnapshot(*engine, snap, { 0.6, 1.1, -0.7 }, 2.4);
  const TransferFunction tf = DefaultTransferFunction(snap.MeanDensity, snap.Box / 32);
  engine->SetTransferFunction(tf);
  GPURenderSettings s = Settings(80, 64, RenderMode::EmissionAbsorption, 4, 16);
  const Image model = ModelImage(*engine, snap, camera, tf, s);
  GPURenderSettings tiled = s;
  tiled.MemoryBudgetBytes = BudgetForTiles(*engine, s, 5);
  ExpectSplitKeepsTheFrame(*engine, tiled, model, "tiled, K=4");
  EXPECT_GE(engine->GetLastFrameStats().Tiles, 4);
  GPURenderSettings geometry = s;
  geometry.SetUpPrePass = false;
  ExpectSplitKeepsTheFrame(*engine, geometry, model, "geometry shader, K=4");
  // One slice: its 5 words hold only 5 count bins, so the bounds are coarse but valid.
  const GPURenderSettings one = Settings(80, 64, RenderMode::EmissionAbsorption, 4, 1);
  ExpectSplitKeepsTheFrame(
    *engine, one, ModelImage(*engine, snap, camera, tf, one), "one slice (5 count bins), K=4");
  engine->ReleaseGraphicsResources();
}

// The records sorted between the two draws (GPURenderSettings::SplitRecordsBetweenDraws,
// drawsplit.comp): a record drawn by one draw alone must have no fragment the depth test
// would give the other, so the frame and its counts are bit-identical with and without the
// sort; and the sort must really leave most records to one draw.
TEST(GLDepthRejection, SortingTheRecordsKeepsTheFrameBitForBit)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(3);
  GPURenderSettings s = Settings(97, 71, RenderMode::EmissionAbsorption, 4, 32);
  s.ReuseRayPasses = false; // the sort is not part of the rays' key: run both frames' passes
  ForBothMeshesAndCameras(*engine, snap,
    [&](const std::string& view)
    {
      for (int k : { 4, 16 })
      {
        for (bool tiled : { false, true })
        {
          GPURenderSettings frame = s;
          frame.K = k;
          if (tiled)
          {
            frame.MemoryBudgetBytes = BudgetForTiles(*engine, frame, 5);
          }
          const std::string what = view + ", K=" + std::to_string(k) + (tiled ? ", tiled" : "");
          const FramesOffAndOn frames =
            RenderOffAndOn(*engine, frame, &GPURenderSettings::SplitRecordsBetweenDraws);
          const GPUFrameStats& on = frames.OnStats;
          const GPUFrameStats& off = frames.OffStats;
          const std::size_t* classes = on.RecordsPerDrawClass;
          const std::size_t records = classes[0] + classes[1] + classes[2];
          std::printf("%-36s tiles %d: records %zu, both draws %zu, first alone %zu, second "
                      "alone %zu\n",
            what.c_str(), on.Tiles, records, classes[0], classes[1], classes[2]);
          EXPECT_TRUE(Identical(frames.On, frames.Off)) << what;
          EXPECT_EQ(on.TilesResolvedAlone, 0) << what;
          EXPECT_EQ(on.FragmentsTotal, off.FragmentsTotal) << what;
          EXPECT_EQ(on.ChordsThroughList, off.ChordsThroughList) << what;
          EXPECT_EQ(on.EventsOverflowed, off.EventsOverflowed) << what;
          EXPECT_EQ(
            off.RecordsPerDrawClass[0] + off.RecordsPerDrawClass[1] + off.RecordsPerDrawClass[2],
            0u)
            << what << ": no sort, no classes";
          EXPECT_GT(classes[1] + classes[2], records / 2) << what;
          if (tiled)
          {
            EXPECT_GE(on.Tiles, 4) << what;
          }
        }
      }
    });
  // The geometry shader's tets have no records to sort.
  GPURenderSettings geometry = s;
  geometry.SetUpPrePass = false;
  RenderImage(*engine, geometry);
  const GPUFrameStats& stats = engine->GetLastFrameStats();
  EXPECT_EQ(
    stats.RecordsPerDrawClass[0] + stats.RecordsPerDrawClass[1] + stats.RecordsPerDrawClass[2], 0u);
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}
