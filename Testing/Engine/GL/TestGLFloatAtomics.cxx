// The k-buffer's float sums (the column and the overflow grid, added outside the spin
// lock's section) by GL_NV_shader_atomic_float's atomicAdd where the GL offers it.
#include "GLTestUtilities.h"

#include <cstdlib>

using namespace dstest;

// GL_NV_shader_atomic_float's atomicAdd for the k-buffer's float sums against the
// compare-and-swap loop that GLs without it run (DARKSHEET_GL_NO_FLOAT_ATOMICS): both add
// the same floats in the same per-pixel order on llvmpipe, so the frames are bit-identical.
TEST(GLFloatAtomics, AtomicAddsMatchCompareAndSwap)
{
  const Snapshot& snap = LoadSnapshot(3);
  const GPURenderSettings s = Settings(64, 48, RenderMode::EmissionAbsorption, 4, 16);
  Image images[2];
  bool atomics[2] = { false, false };
  for (int withAtomics = 0; withAtomics < 2; ++withAtomics)
  {
    if (!withAtomics)
    {
      setenv("DARKSHEET_GL_NO_FLOAT_ATOMICS", "1", 1);
    }
    auto engine = MakeEngine();
    unsetenv("DARKSHEET_GL_NO_FLOAT_ATOMICS");
    atomics[withAtomics] = engine->GetCapabilities().ShaderAtomicFloatNV;
    ShowSnapshot(*engine, snap, { 1.7, 1.2, 1.4 }, 2.6);
    images[withAtomics] = RenderImage(*engine, s);
    EXPECT_GT(engine->GetLastFrameStats().EventsOverflowed, 0u);
    engine->ReleaseGraphicsResources();
  }
  std::printf("GL_NV_shader_atomic_float %s\n", atomics[1] ? "used" : "not offered here");
  EXPECT_FALSE(atomics[0]) << "DARKSHEET_GL_NO_FLOAT_ATOMICS must turn the atomics off";
  EXPECT_TRUE(Identical(images[0], images[1]));
}
