// The headless EGL context, capability checks and error paths, GL state restoration.
#include "GLTestUtilities.h"

#include <epoxy/gl.h>

using namespace dstest;

TEST(GLBasics, HeadlessContextGivesGL43OrNewer)
{
  HeadlessEGLContext& context = Context();
  ASSERT_TRUE(context.IsValid());
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  ASSERT_NE(version, nullptr);
  std::printf("GL_VERSION %s, GL_RENDERER %s\n", version, renderer);
  EXPECT_GE(epoxy_gl_version(), 43);
}

TEST(GLBasics, TriangleThroughEGL)
{
  Context();
  // A framebuffer with an RGBA8 texture, cleared, one full-screen triangle in red.
  GLuint texture = 0, fbo = 0, vao = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 8, 8, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture, 0);
  ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), GLenum(GL_FRAMEBUFFER_COMPLETE));
  const char* vs =
    "#version 430 core\nvoid main(){ vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), "
    "float((gl_VertexID >> 1) * 4 - 1)); gl_Position = vec4(p, 0, 1); }";
  const char* fs = "#version 430 core\nout vec4 c; void main(){ c = vec4(1, 0, 0, 1); }";
  GLuint program = glCreateProgram();
  for (auto [stage, text] :
    { std::pair<GLenum, const char*>{ GL_VERTEX_SHADER, vs }, { GL_FRAGMENT_SHADER, fs } })
  {
    GLuint shader = glCreateShader(stage);
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    glAttachShader(program, shader);
    glDeleteShader(shader);
  }
  glLinkProgram(program);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  ASSERT_TRUE(linked);
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glViewport(0, 0, 8, 8);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT);
  glUseProgram(program);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  std::vector<unsigned char> pixels(8 * 8 * 4);
  glReadPixels(0, 0, 8, 8, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  EXPECT_EQ(pixels[0], 255);
  EXPECT_EQ(pixels[1], 0);
  EXPECT_EQ(pixels[4 * 63 + 3], 255);
  glUseProgram(0);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glDeleteProgram(program);
  glDeleteVertexArrays(1, &vao);
  glDeleteFramebuffers(1, &fbo);
  glDeleteTextures(1, &texture);
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
}

TEST(GLBasics, InitializeReportsCapabilities)
{
  auto engine = MakeEngine();
  const GLCapabilities& caps = engine->GetCapabilities();
  std::printf("renderer %s, GL %d.%d, interlock ARB %d NV %d, atomic float NV %d, k-buffer "
              "synchronisation: %s, max SSBO %zu MiB, sub-pixel bits %d\n",
    caps.Renderer.c_str(), caps.Major, caps.Minor, caps.FragmentShaderInterlockARB,
    caps.FragmentShaderInterlockNV, caps.ShaderAtomicFloatNV, caps.KBufferSynchronisation.c_str(),
    caps.MaxShaderStorageBlockSize >> 20, caps.SubPixelBits);
  EXPECT_FALSE(caps.KBufferSynchronisation.empty());
  EXPECT_GE(caps.SubPixelBits, 4); // GL's minimum; the coverage margin assumes no fewer
  engine->ReleaseGraphicsResources();
}

// A context too old for the engine. Mesa hands out its newest core version whatever
// older core version is asked for, so where the 3.3 core request comes back >= 4.3 the
// test uses an OpenGL ES 3.x context instead (NVIDIA gives a real 3.3).
TEST(GLBasics, InitializeOnTooOldContextNamesGL43)
{
  HeadlessEGLContext& main = Context();
  std::string error;
  for (bool es : { false, true })
  {
    HeadlessEGLContext old;
    HeadlessEGLContext::Options options;
    options.Major = 3;
    options.Minor = es ? 0 : 3;
    options.OpenGLES = es;
    if (!old.Create(options, error))
    {
      std::printf("no %s context: %s\n", es ? "ES 3" : "3.3 core", error.c_str());
      continue;
    }
    const int version = epoxy_gl_version();
    std::printf("asked for %s, got %s\n", es ? "ES 3.0" : "3.3 core",
      reinterpret_cast<const char*>(glGetString(GL_VERSION)));
    if (!es && version >= 43)
    {
      old.Destroy();
      continue; // Mesa: try ES
    }
    PhaseSpaceGLEngine engine;
    EXPECT_FALSE(engine.Initialize(error));
    std::printf("message: %s\n", error.c_str());
    EXPECT_NE(error.find("OpenGL 4.3 required, context is 3."), std::string::npos) << error;
    engine.ReleaseGraphicsResources();
    old.Destroy();
    break;
  }
  ASSERT_TRUE(main.MakeCurrent());
  EXPECT_GE(epoxy_gl_version(), 43);
  EXPECT_TRUE(epoxy_is_desktop_gl());
}

TEST(GLBasics, RenderBeforeInitializeFails)
{
  Context();
  PhaseSpaceGLEngine engine;
  Image image;
  std::string error;
  EXPECT_FALSE(engine.RenderToImage(GPURenderSettings(), image, error));
  EXPECT_NE(error.find("not initialised"), std::string::npos) << error;
}

TEST(GLBasics, TransferFunctionUploadFailureIsReported)
{
  auto engine = MakeEngine();
  engine->SetCamera(MakeCamera(glm::dvec3(0.5), glm::dvec3(1.0, 0.3, 0.2), 3.0, false, 1.0));
  // One opacity entry more than GL_MAX_TEXTURE_SIZE: wider than the table texture can be.
  GLint maxSize = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
  TransferFunction wide = SyntheticTransferFunction();
  wide.Opacities.assign(static_cast<std::size_t>(maxSize) + 1, 0.5f);
  engine->SetTransferFunction(wide);
  Image image;
  std::string error;
  EXPECT_FALSE(
    engine->RenderToImage(Settings(8, 8, RenderMode::EmissionAbsorption, 4), image, error));
  EXPECT_NE(error.find("transfer function has"), std::string::npos) << error;
  EXPECT_NE(error.find("GL_MAX_TEXTURE_SIZE"), std::string::npos) << error;
  // A table that fits uploads, and the error is gone.
  engine->SetTransferFunction(SyntheticTransferFunction());
  error.clear();
  EXPECT_TRUE(
    engine->RenderToImage(Settings(8, 8, RenderMode::EmissionAbsorption, 4), image, error))
    << error;
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}
