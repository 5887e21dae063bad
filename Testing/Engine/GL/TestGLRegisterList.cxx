// The k-buffer pass's first draw with the list in registers (GPURenderSettings::RegisterList,
// kbuffer.frag with DS_LIST_SLOTS = K for K = 4, 8, 16, 32): it must insert, evict and pend
// exactly what the shifting insertion does, so the frame and its counts are bit-identical
// with the setting off and on, for both mesh kinds, both cameras, the set-up pre-pass and
// the geometry shader, one draw or two (DepthTestRejection), tiles, and heavy overflow; any
// other K takes the shifting insertion either way.
#include "GLTestUtilities.h"

#include <epoxy/gl.h>

#include <string>

using namespace dstest;

namespace
{

struct ListCase
{
  int K;
  bool PrePass;
  bool DepthTestRejection;
  bool Tiled;
};

std::string Describe(const ListCase& c)
{
  return ", K=" + std::to_string(c.K) + (c.PrePass ? ", set-up pre-pass" : ", geometry shader") +
    (c.DepthTestRejection ? ", two draws" : ", one draw") + (c.Tiled ? ", tiled" : "");
}

} // namespace

TEST(GLRegisterList, TheListInRegistersKeepsTheFrameBitForBit)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(3);
  GPURenderSettings s = Settings(83, 61, RenderMode::EmissionAbsorption, 4, 32);
  s.ReuseRayPasses = false; // the list's build is not part of the rays' key
  const ListCase cases[] = {
    { 4, true, true, false }, { 8, true, true, false }, { 16, true, true, true },
    { 32, true, true, false }, { 16, true, false, false }, { 16, false, true, false },
    { 4, false, false, true },
    { 12, true, true, false }, // not a register length: the shifting insertion both times
  };
  ForBothMeshesAndCameras(*engine, snap,
    [&](const std::string& view)
    {
      for (const ListCase& c : cases)
      {
        GPURenderSettings frame = s;
        frame.K = c.K;
        frame.SetUpPrePass = c.PrePass;
        frame.DepthTestRejection = c.DepthTestRejection;
        if (c.Tiled)
        {
          frame.MemoryBudgetBytes = BudgetForTiles(*engine, frame, 5);
        }
        const std::string what = view + Describe(c);
        const FramesOffAndOn frames =
          RenderOffAndOn(*engine, frame, &GPURenderSettings::RegisterList);
        const GPUFrameStats& on = frames.OnStats;
        const GPUFrameStats& off = frames.OffStats;
        EXPECT_TRUE(Identical(frames.On, frames.Off)) << what;
        EXPECT_EQ(on.FragmentsTotal, off.FragmentsTotal) << what;
        EXPECT_EQ(on.ChordsThroughList, off.ChordsThroughList) << what;
        EXPECT_EQ(on.EventsOverflowed, off.EventsOverflowed) << what;
        EXPECT_EQ(on.MaxEventsPerPixel, off.MaxEventsPerPixel) << what;
        EXPECT_EQ(off.KBufferListSlots, 0) << what;
        EXPECT_EQ(on.KBufferListSlots, c.K == 12 ? 0 : c.K) << what;
        // Overflow, so that eviction and pending are exercised, not only insertion.
        EXPECT_GT(on.EventsOverflowed, 0u) << what;
        if (c.Tiled)
        {
          EXPECT_GE(on.Tiles, 4) << what;
        }
      }
    });
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}
