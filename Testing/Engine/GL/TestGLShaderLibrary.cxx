// The engine's GL parts on their own: the capability probe compiles nothing, the shader
// library builds every program, checks uniform names, and the resource registry sums and
// frees what it holds.
#include "GLTestUtilities.h"

#include "GL/GLCapabilityProbe.h"
#include "GL/GLResources.h"
#include "GL/ShaderLibrary.h"

#include <epoxy/gl.h>

#include <stdexcept>

using namespace dstest;
using namespace darksheet;

TEST(GLShaderLibrary, ProbeIsCheapAndAgreesWithInitialize)
{
  Context();
  GLCapabilities caps;
  KBufferLock lock = KBufferLock::InterlockARB;
  std::string error;
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(PhaseSpaceGLEngine::IsSupported(error)) << error;
  ASSERT_TRUE(ProbeCapabilities(true, caps, lock, error)) << error;
  const double probeSeconds = Seconds(start);
  EXPECT_EQ(lock, KBufferLock::SpinLock);
  auto engine = MakeEngine(true);
  EXPECT_EQ(engine->GetCapabilities().SetUpPrePass, caps.SetUpPrePass);
  EXPECT_EQ(engine->GetCapabilities().PositionBuffers, caps.PositionBuffers);
  EXPECT_EQ(engine->GetCapabilities().KBufferSynchronisation, caps.KBufferSynchronisation);
  std::printf("probe %.4f s\n", probeSeconds);
  engine->ReleaseGraphicsResources();
}

TEST(GLShaderLibrary, EveryProgramBuildsAndMisspeltUniformsAreErrors)
{
  Context();
  GLCapabilities caps;
  KBufferLock lock = KBufferLock::SpinLock;
  std::string error;
  ASSERT_TRUE(ProbeCapabilities(true, caps, lock, error)) << error;
  ShaderLibrary shaders;
  ASSERT_TRUE(shaders.Build(caps, lock, error)) << error;
  for (int k = 0; k < ProgramKindCount; ++k)
  {
    const ProgramKind kind = static_cast<ProgramKind>(k);
    // The floor calibration's programs and the walked depth range are built on demand
    // (Ensure), not by Build.
    const bool onDemand = kind == ProgramKind::QuadFloorRaster ||
      kind == ProgramKind::QuadFloorAdd || kind == ProgramKind::QuadFloorInsert ||
      kind == ProgramKind::FloorWalk || kind == ProgramKind::DepthRangeWalk;
    EXPECT_EQ(shaders.Has(kind), !onDemand) << k;
    EXPECT_TRUE(shaders.Ensure(kind, MeshKind::Generic, error)) << k << ": " << error;
    EXPECT_TRUE(shaders.Has(kind)) << k;
  }
  EXPECT_TRUE(shaders.Has(ProgramKind::TetKBuffer, MeshKind::Lagrangian));
  EXPECT_TRUE(shaders.Has(ProgramKind::SetUp, MeshKind::Lagrangian));
  EXPECT_FALSE(shaders.Has(ProgramKind::Resolve, MeshKind::Lagrangian)); // one mesh kind only
  // The records' stride check (EngineLayout's SetUpRecordBytes against the compiled
  // TetRecord) finds its variable here, so it runs.
  EXPECT_NE(glGetProgramResourceIndex(
              shaders.Get(ProgramKind::SetUp).Name(), GL_BUFFER_VARIABLE, "records[0].plane[0]"),
    GL_INVALID_INDEX);
  const ShaderProgram& resolve = shaders.Get(ProgramKind::Resolve);
  EXPECT_GE(resolve.Uniform("uRangeMin"), 0);
  // Declared by a shader the resolve does not use (tet.geom): ignored, not an error.
  EXPECT_EQ(resolve.Uniform("uNdcScale"), -1);
  EXPECT_THROW(resolve.Uniform("uRangeMni"), std::logic_error);
  EXPECT_THROW(resolve.Uniform("uRange"), std::logic_error); // a prefix is not a name
  shaders.Release();
  EXPECT_FALSE(shaders.Has(ProgramKind::Resolve));
}

// An interlock variant that does not build (here: llvmpipe lacks the extension; on a GPU, a
// driver bug) leaves a working engine on the spin lock, which says why, and draws the same
// frame as an engine that chose the spin lock itself.
TEST(GLShaderLibrary, AnInterlockThatDoesNotBuildFallsBackToTheSpinLock)
{
  Context();
  const Snapshot& snapshot = LoadSnapshot(2);
  Image images[2];
  for (int tryInterlock = 0; tryInterlock < 2; ++tryInterlock)
  {
    auto engine = std::make_unique<PhaseSpaceGLEngine>();
    if (tryInterlock)
    {
      engine->SetKBufferLockForTesting(KBufferLock::InterlockARB);
    }
    std::string error;
    ASSERT_TRUE(engine->Initialize(error)) << error;
    const std::string& lock = engine->GetCapabilities().KBufferSynchronisation;
    if (tryInterlock)
    {
      EXPECT_EQ(lock.rfind("atomic spin lock (interlock (ARB) did not build: ", 0), 0u) << lock;
      EXPECT_NE(lock.find("k-buffer"), std::string::npos) << lock; // names the program
      std::printf("%s\n", lock.c_str());
    }
    else
    {
      EXPECT_EQ(lock, "atomic spin lock");
    }
    ShowSnapshot(*engine, snapshot, glm::dvec3(0.3, -0.4, -1.0), 1.6);
    images[tryInterlock] =
      RenderImage(*engine, Settings(64, 48, RenderMode::EmissionAbsorption, 4));
    engine->ReleaseGraphicsResources();
  }
  EXPECT_TRUE(Identical(images[0], images[1]));
  EXPECT_GT(Sum(images[0].ColumnDensity), 0.0);
}

TEST(GLShaderLibrary, RegistrySumsAndReleasesItsObjects)
{
  Context();
  GLResourceRegistry registry;
  std::string error;
  {
    GLBuffer buffer(registry);
    GLTexture texture(registry);
    ASSERT_TRUE(buffer.Allocate(1000, nullptr, GL_STATIC_DRAW, "test buffer", error)) << error;
    ASSERT_EQ(texture.Allocate(GL_R32F, GL_RED, GL_FLOAT, 16, 8, nullptr, 4), GLenum(GL_NO_ERROR));
    EXPECT_EQ(registry.HeldBytes(), 1000u + 16 * 8 * 4);
    EXPECT_FALSE(buffer.AllocateStorage(2000, nullptr, 1024, "big buffer", error));
    EXPECT_NE(error.find("the big buffer need"), std::string::npos) << error;
    const GLuint name = texture.Name();
    registry.ReleaseAll();
    EXPECT_EQ(registry.HeldBytes(), 0u);
    EXPECT_FALSE(glIsTexture(name));
    ASSERT_TRUE(buffer.Allocate(10, nullptr, GL_STATIC_DRAW, "test buffer", error)) << error;
    EXPECT_EQ(registry.HeldBytes(), 16u); // never below 16 bytes
  }
  EXPECT_EQ(registry.HeldBytes(), 0u); // the objects left the registry with their scope
}
