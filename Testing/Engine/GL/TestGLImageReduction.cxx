// Reduced-resolution interactive frames (GPURenderSettings::ImageReduction): Render() at
// reduction r must equal the offscreen frame of ceil(W/r) x ceil(H/r) pixels whose camera
// is widened by the overhang (so each reduced pixel's ray is the full image's ray through
// that pixel's centre), magnified bilinearly over the viewport. The test rebuilds that
// expectation on the CPU from RenderToImage, for perspective and parallel cameras and a
// viewport offset, and prints the PSNR of the reduced frames against full resolution.
#include "GLTestUtilities.h"
#include "HostFramebuffer.h"

#include <epoxy/gl.h>

#include <glm/trigonometric.hpp>

using namespace dstest;

namespace
{

/// Bilinear sample of `image` at pixel coordinates q (texel centres at +0.5), clamped to
/// the edge, as GL_LINEAR with GL_CLAMP_TO_EDGE.
glm::vec4 Bilinear(const Image& image, glm::dvec2 q)
{
  const glm::dvec2 t = q - 0.5;
  const int x0 = static_cast<int>(std::floor(t.x)), y0 = static_cast<int>(std::floor(t.y));
  const double fx = t.x - x0, fy = t.y - y0;
  auto at = [&](int x, int y)
  {
    x = std::clamp(x, 0, image.Width - 1);
    y = std::clamp(y, 0, image.Height - 1);
    return glm::dvec4(image.RGBA[static_cast<std::size_t>(y) * image.Width + x]);
  };
  return glm::vec4((1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
    fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1)));
}

GPURenderSettings Settings(int w, int h)
{
  return dstest::Settings(w, h, RenderMode::EmissionAbsorption, 64, 32);
}

} // namespace

TEST(GLImageReduction, EqualsMagnifiedReducedFrame)
{
  auto engine = MakeEngine();
  const Snapshot& snapshot = LoadSnapshot(2);
  SetLagrangian(*engine, snapshot);
  const double box = snapshot.Particles.BoxSize[0];
  const double mean =
    snapshot.Particles.ParticleMass * snapshot.Particles.Size() / (box * box * box);
  engine->SetTransferFunction(DefaultTransferFunction(mean, box / snapshot.Grid.Dims[0]));
  const int w = 90, h = 70, ox = 5, oy = 3;
  HostFramebuffer host(w + 2 * ox, h + 2 * oy);
  for (bool parallel : { false, true })
  {
    const Camera camera =
      MakeCamera(glm::dvec3(0.5 * box), { 1.0, 0.7, 0.5 }, 2.2 * box, parallel, 0.7 * box, 30.0);
    engine->SetCamera(camera);
    Image full;
    std::string error;
    ASSERT_TRUE(engine->RenderToImage(Settings(w, h), full, error)) << error;
    for (int r : { 2, 3, 4 })
    {
      // The expectation: the widened reduced frame, magnified on the CPU.
      const int rw = (w + r - 1) / r, rh = (h + r - 1) / r;
      const double grow = static_cast<double>(rh) * r / h;
      Camera widened = camera;
      if (parallel)
      {
        widened.ParallelScale *= grow;
      }
      else
      {
        widened.ViewAngleDegrees = 2.0 *
          glm::degrees(std::atan(std::tan(glm::radians(0.5 * camera.ViewAngleDegrees)) * grow));
      }
      engine->SetCamera(widened);
      Image reduced;
      ASSERT_TRUE(engine->RenderToImage(Settings(rw, rh), reduced, error)) << error;
      engine->SetCamera(camera);
      const glm::dvec2 overhang(0.5 * (rw * r - w), 0.5 * (rh * r - h));

      const float clear[4] = { 0, 0, 0, 0 };
      host.BindAndClear(clear);
      GPURenderSettings s = Settings(w, h);
      s.ImageReduction = r;
      s.ViewportX = ox;
      s.ViewportY = oy;
      ASSERT_TRUE(engine->Render(s, error)) << error;
      const std::vector<glm::vec4> got = host.Read();

      double worst = 0.0, outside = 0.0;
      Image magnified = full;
      for (int y = 0; y < host.Height(); ++y)
      {
        for (int x = 0; x < host.Width(); ++x)
        {
          const glm::vec4 g = got[static_cast<std::size_t>(y) * host.Width() + x];
          const int px = x - ox, py = y - oy;
          if (px < 0 || py < 0 || px >= w || py >= h)
          {
            outside = std::max(outside, static_cast<double>(glm::length(g)));
            continue;
          }
          const glm::dvec2 q = (glm::dvec2(px + 0.5, py + 0.5) + overhang) / double(r);
          const glm::vec4 expected = Bilinear(reduced, q);
          for (int c = 0; c < 4; ++c)
          {
            // RGBA16F storage: 11-bit mantissa.
            worst = std::max(worst, std::abs(double(g[c]) - expected[c]) / (1.0 + expected[c]));
          }
          magnified.RGBA[static_cast<std::size_t>(py) * w + px] = g;
        }
      }
      const ImageError e = CompareRGBA(magnified, full);
      std::printf("%s, reduction %d (%dx%d for %dx%d): max rel diff to the magnified frame %.2e, "
                  "outside the viewport %.1e; against full resolution PSNR %.1f dB\n",
        parallel ? "parallel" : "perspective", r, rw, rh, w, h, worst, outside, e.PSNR);
      EXPECT_LT(worst, 2e-3);
      EXPECT_EQ(outside, 0.0);
      EXPECT_GT(e.PSNR, 20.0); // recognisably the same image (values printed above)
    }
  }
  engine->ReleaseGraphicsResources();
}

TEST(GLImageReduction, RejectsReductionBelowOne)
{
  auto engine = MakeEngine();
  SetLagrangian(*engine, LoadSnapshot(2));
  engine->SetTransferFunction(SyntheticTransferFunction());
  engine->SetCamera(MakeCamera(glm::dvec3(25000.0), { 1, 1, 1 }, 100000.0, false, 1.0));
  GPURenderSettings s = Settings(16, 16);
  s.ImageReduction = 0;
  std::string error;
  EXPECT_FALSE(engine->Render(s, error));
  EXPECT_NE(error.find("ImageReduction"), std::string::npos) << error;
}
