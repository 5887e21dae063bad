// The depth-range pass walking the set-up records in compute (GPURenderSettings::DepthRange
// Walk, depthrange.comp) instead of rasterising them (Raster, depthrange.frag): both must
// find the same chords and add the same integer sums, so the frame and its counts are
// bit-identical, for both mesh kinds, both cameras, K below and above the depth
// complexity, one k-buffer draw or two and tiles; Automatic walks exactly where the GL is
// a software rasterizer; the geometry shader's path (no records) always rasterises.
#include "GL/GLCapabilityProbe.h"
#include "GLTestUtilities.h"

#include <epoxy/gl.h>

#include <string>

using namespace dstest;

namespace
{

struct WalkCase
{
  int K;
  bool DepthTestRejection;
  bool Tiled;
};

GPURenderSettings WithPath(GPURenderSettings s, DepthRangePath path)
{
  s.DepthRange = path;
  return s;
}

} // namespace

TEST(GLDepthRangeWalk, WalkingTheRecordsKeepsTheFrameBitForBit)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(3);
  GPURenderSettings s = Settings(83, 61, RenderMode::EmissionAbsorption, 4, 32);
  s.ReuseRayPasses = false; // the path is not part of the rays' key
  const WalkCase cases[] = { { 4, true, false }, { 16, true, true }, { 16, false, false },
    { 512, true, false } };
  ForBothMeshesAndCameras(*engine, snap,
    [&](const std::string& view)
    {
      for (const WalkCase& c : cases)
      {
        GPURenderSettings frame = s;
        frame.K = c.K;
        frame.DepthTestRejection = c.DepthTestRejection;
        if (c.Tiled)
        {
          frame.MemoryBudgetBytes = BudgetForTiles(*engine, frame, 5);
        }
        const std::string what = view + ", K=" + std::to_string(c.K) +
          (c.DepthTestRejection ? ", two draws" : ", one draw") + (c.Tiled ? ", tiled" : "");
        const Image raster = RenderImage(*engine, WithPath(frame, DepthRangePath::Raster));
        const GPUFrameStats rasterStats = engine->GetLastFrameStats();
        const Image walked = RenderImage(*engine, WithPath(frame, DepthRangePath::Walk));
        const GPUFrameStats& walkStats = engine->GetLastFrameStats();
        EXPECT_FALSE(rasterStats.DepthRangeWalked) << what;
        EXPECT_TRUE(walkStats.DepthRangeWalked) << what;
        EXPECT_TRUE(Identical(walked, raster)) << what;
        EXPECT_GT(walkStats.FragmentsTotal, 0u) << what;
        EXPECT_EQ(walkStats.FragmentsTotal, rasterStats.FragmentsTotal) << what;
        // The rejection bound comes from the depth range pass's counts: the same chords
        // through the list means the same bounds.
        EXPECT_EQ(walkStats.ChordsThroughList, rasterStats.ChordsThroughList) << what;
        EXPECT_EQ(walkStats.EventsOverflowed, rasterStats.EventsOverflowed) << what;
        if (c.Tiled)
        {
          EXPECT_GE(walkStats.Tiles, 4) << what;
        }
      }
    });
  // Automatic: the walk on a software rasterizer only; the geometry shader never walks.
  GPURenderSettings automatic = WithPath(s, DepthRangePath::Automatic);
  RenderImage(*engine, automatic);
  EXPECT_EQ(
    engine->GetLastFrameStats().DepthRangeWalked, engine->GetCapabilities().SoftwareRasterizer);
  GPURenderSettings geometryShader = WithPath(s, DepthRangePath::Walk);
  geometryShader.SetUpPrePass = false;
  RenderImage(*engine, geometryShader);
  EXPECT_FALSE(engine->GetLastFrameStats().DepthRangeWalked);
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}

TEST(GLDepthRangeWalk, SoftwareRenderersAreNamed)
{
  EXPECT_TRUE(IsSoftwareRenderer("llvmpipe (LLVM 15.0.6, 256 bits)"));
  EXPECT_TRUE(IsSoftwareRenderer("softpipe"));
  EXPECT_TRUE(IsSoftwareRenderer("Mesa X11 OSMesa"));
  EXPECT_TRUE(IsSoftwareRenderer("Software Rasterizer"));
  EXPECT_FALSE(IsSoftwareRenderer("NVIDIA H100 80GB HBM3/PCIe/SSE2"));
  EXPECT_FALSE(IsSoftwareRenderer("AMD Radeon RX 7900 XTX (radeonsi, navi31, LLVM 15.0.7)"));
}
