// Every program of every shader variant through the Khronos reference compiler
// (glslangValidator, compile and link), without GL. llvmpipe builds one variant only (spin
// lock, GL_NV_shader_atomic_float); the interlock variants, which GPUs with
// GL_ARB/NV_fragment_shader_interlock build first, and the compare-and-swap sums of GPUs
// without float atomics are never compiled by the GL tests here. A typo in one of them would
// fail the engine's Initialize on those GPUs, where it cannot be seen from this machine.
//
// glslang knows the ARB interlock and GL_EXT_shader_atomic_float but not their NV twins,
// which differ only in names: the NV variants are checked with the ARB extension and its
// functions spelt by macros, and with the EXT float atomics (the same atomicAdd(float)
// overloads on buffer variables).
#include "EngineLayout.h"
#include "GL/ShaderSources.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#ifndef DARKSHEET_GLSLANG_VALIDATOR
#error "DARKSHEET_GLSLANG_VALIDATOR: the path of glslangValidator (Testing/Engine/CMakeLists.txt)"
#endif

using namespace darksheet;
namespace fs = std::filesystem;

namespace
{

const char* Extension(ShaderStage stage)
{
  switch (stage)
  {
    case ShaderStage::Vertex:
      return ".vert";
    case ShaderStage::Geometry:
      return ".geom";
    case ShaderStage::Compute:
      return ".comp";
    default:
      return ".frag";
  }
}

/// Replaces the one occurrence of `from` in `text`; false when there is none.
bool ReplaceOnce(std::string& text, const std::string& from, const std::string& to)
{
  const std::size_t at = text.find(from);
  if (at == std::string::npos)
  {
    return false;
  }
  text.replace(at, from.size(), to);
  return true;
}

/// The text glslang can read: the NV extensions spelt as their ARB / EXT twins (file
/// comment). Only the k-buffer's fragment stage enables them (TheCapabilitiesPickTheText).
std::string ForReferenceCompiler(std::string text)
{
  ReplaceOnce(text, "#extension GL_NV_fragment_shader_interlock : require\n",
    "#extension GL_ARB_fragment_shader_interlock : require\n"
    "#define beginInvocationInterlockNV beginInvocationInterlockARB\n"
    "#define endInvocationInterlockNV endInvocationInterlockARB\n");
  ReplaceOnce(text, "#extension GL_NV_shader_atomic_float : require\n",
    "#extension GL_EXT_shader_atomic_float : require\n");
  // #line's source-string numbers are kept: glslang reads them as GL does.
  return text;
}

struct CompileResult
{
  bool Ok = false;
  std::string Log;
};

/// Compiles and links the stages with glslangValidator (OpenGL GLSL, the default).
CompileResult Validate(const ProgramSource& program, const fs::path& dir, const std::string& stem)
{
  std::string command = std::string("'") + DARKSHEET_GLSLANG_VALIDATOR + "' -l";
  for (const StageSource& stage : program.Stages)
  {
    const fs::path file = dir / (stem + Extension(stage.Stage));
    std::ofstream(file) << ForReferenceCompiler(stage.Text);
    command += " '" + file.string() + "'";
  }
  command += " 2>&1";
  CompileResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe)
  {
    result.Log = "could not run " + command;
    return result;
  }
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe))
  {
    result.Log += buffer;
  }
  result.Ok = pclose(pipe) == 0;
  return result;
}

struct NamedVariant
{
  const char* Name;
  ShaderVariant Variant;
};

ShaderVariant Make(bool glsl450, KBufferLock lock, bool floatAtomics, int positionBuffers)
{
  ShaderVariant v;
  v.Glsl450 = glsl450;
  v.Lock = lock;
  v.FloatAtomics = floatAtomics;
  v.PositionBuffers = positionBuffers;
  return v;
}

/// The variants a GL can pick (ShaderVariant::Of, ChooseKBufferLock): the k-buffer's
/// serialisation, float atomics or not, GLSL 4.30 (a GL 4.3 or 4.4 context: spin lock only)
/// or 4.50, positions split or not.
std::vector<NamedVariant> Variants()
{
  return {
    { "spin lock, float atomics (llvmpipe)", Make(true, KBufferLock::SpinLock, true, 4) },
    { "spin lock, compare-and-swap sums", Make(true, KBufferLock::SpinLock, false, 4) },
    { "spin lock, GLSL 4.30, one position buffer", Make(false, KBufferLock::SpinLock, false, 1) },
    { "ARB interlock", Make(true, KBufferLock::InterlockARB, false, 4) },
    { "ARB interlock, float atomics", Make(true, KBufferLock::InterlockARB, true, 4) },
    { "NV interlock, float atomics", Make(true, KBufferLock::InterlockNV, true, 4) },
    { "NV interlock, one position buffer", Make(true, KBufferLock::InterlockNV, false, 1) },
  };
}

class ShaderVariants : public ::testing::Test
{
protected:
  void SetUp() override
  {
    this->Dir =
      fs::temp_directory_path() / ("darksheet-shader-variants-" + std::to_string(getpid()));
    fs::create_directories(this->Dir);
  }
  void TearDown() override
  {
    std::error_code ignored;
    fs::remove_all(this->Dir, ignored);
  }
  fs::path Dir;
};

} // namespace

TEST_F(ShaderVariants, EveryProgramOfEveryVariantCompilesAndLinks)
{
  int checked = 0;
  for (const NamedVariant& named : Variants())
  {
    for (int k = 0; k < ProgramKindCount; ++k)
    {
      const ProgramKind kind = static_cast<ProgramKind>(k);
      for (MeshKind mesh : { MeshKind::Generic, MeshKind::Lagrangian })
      {
        if (mesh == MeshKind::Lagrangian && !IsPerMeshProgram(kind))
        {
          continue;
        }
        // The program's own build, and the k-buffer list's builds in registers.
        for (int slots : { 0, 4, 8, 16, 32 })
        {
          if (slots != 0 && !HasRegisterListBuilds(kind))
          {
            continue;
          }
          const ProgramSource program = ComposeProgram(kind, mesh, named.Variant, slots);
          const CompileResult result = Validate(program, this->Dir, "p" + std::to_string(checked));
          EXPECT_TRUE(result.Ok) << named.Name << ": " << program.Label << "\n" << result.Log;
          ++checked;
        }
      }
    }
  }
  std::printf("%d programs checked\n", checked);
}

// The check itself: a program with an error in one variant's code is rejected. The
// interlock branch of the k-buffer's second draw is spoiled; the spin-lock variant, which
// compiles around it, still passes, the interlock variant does not.
TEST_F(ShaderVariants, TheReferenceCompilerRejectsAnErrorInOneVariantsBranch)
{
  for (const NamedVariant& named : { Variants()[0], Variants()[3] })
  {
    ProgramSource program =
      ComposeProgram(ProgramKind::QuadKBufferReject, MeshKind::Generic, named.Variant);
    ASSERT_EQ(program.Stages.back().Stage, ShaderStage::Fragment);
    ASSERT_TRUE(ReplaceOnce(program.Stages.back().Text, "beginInvocationInterlockARB();",
      "beginInvocationInterlockARB(); undeclaredInInterlock = 1;"));
    const CompileResult result = Validate(program, this->Dir, "spoiled");
    const bool interlock = named.Variant.Lock != KBufferLock::SpinLock;
    EXPECT_EQ(result.Ok, !interlock) << named.Name << "\n" << result.Log;
    if (interlock)
    {
      EXPECT_NE(result.Log.find("undeclaredInInterlock"), std::string::npos) << result.Log;
    }
  }
}

// Interlock only where its qualifier compiles (GLSL 4.50), ARB before NV.
TEST(ShaderVariantsOf, InterlockNeedsGlsl450)
{
  GLCapabilities caps;
  caps.Major = 4;
  caps.Minor = 4;
  caps.FragmentShaderInterlockARB = caps.FragmentShaderInterlockNV = true;
  EXPECT_EQ(ChooseKBufferLock(caps, false), KBufferLock::SpinLock);
  caps.Minor = 5;
  EXPECT_EQ(ChooseKBufferLock(caps, false), KBufferLock::InterlockARB);
  EXPECT_EQ(ChooseKBufferLock(caps, true), KBufferLock::SpinLock);
  caps.FragmentShaderInterlockARB = false;
  caps.Major = 6;
  caps.Minor = 0;
  EXPECT_EQ(ChooseKBufferLock(caps, false), KBufferLock::InterlockNV);
  caps.FragmentShaderInterlockNV = false;
  EXPECT_EQ(ChooseKBufferLock(caps, false), KBufferLock::SpinLock);
}

// The variant a GL reports is the one composed: the extensions and defines follow it.
TEST(ShaderVariantsOf, TheCapabilitiesPickTheText)
{
  GLCapabilities caps;
  caps.Major = 4;
  caps.Minor = 3;
  caps.ShaderAtomicFloatNV = true;
  caps.PositionBuffers = 4;
  const ShaderVariant variant = ShaderVariant::Of(caps, KBufferLock::InterlockNV);
  const std::string text =
    ComposeProgram(ProgramKind::TetKBuffer, MeshKind::Generic, variant).Stages.back().Text;
  EXPECT_EQ(text.rfind("#version 430 core\n", 0), 0u);
  EXPECT_NE(text.find("#extension GL_NV_fragment_shader_interlock : require"), std::string::npos);
  EXPECT_NE(text.find("#extension GL_NV_shader_atomic_float : require"), std::string::npos);
  EXPECT_NE(text.find("#define DS_INTERLOCK 2\n"), std::string::npos);
  EXPECT_NE(text.find("#define DS_POSITION_PARTS 4\n"), std::string::npos);
  EXPECT_EQ(text.find("\n#pragma darksheet include"), std::string::npos); // spliced
  // Only the k-buffer's fragment stage enables the extensions (ShaderSources.cxx, KBuffer).
  for (ProgramKind other : { ProgramKind::TetDepthRange, ProgramKind::SetUp, ProgramKind::Resolve })
  {
    for (const StageSource& stage : ComposeProgram(other, MeshKind::Generic, variant).Stages)
    {
      EXPECT_EQ(stage.Text.find("#extension"), std::string::npos) << static_cast<int>(other);
    }
  }
  EXPECT_EQ(ComposeProgram(ProgramKind::TetKBuffer, MeshKind::Generic, variant)
              .Stages.front()
              .Text.find("#extension"),
    std::string::npos); // its vertex stage
  caps.Minor = 5;
  caps.ShaderAtomicFloatNV = false;
  const std::string spin = ComposeProgram(
    ProgramKind::TetKBuffer, MeshKind::Generic, ShaderVariant::Of(caps, KBufferLock::SpinLock))
                             .Stages.back()
                             .Text;
  EXPECT_EQ(spin.rfind("#version 450 core\n", 0), 0u);
  EXPECT_EQ(spin.find("#extension"), std::string::npos);
  EXPECT_NE(spin.find("#define DS_FLOAT_ATOMICS 0\n"), std::string::npos);
}

// The k-buffer list's register builds (ComposeProgram's listSlots, layout::RegisterListSlots):
// only the first draw's programs have them, only for the register lengths, and the length
// reaches the shader; every other build says 0 (the shifting insertion).
TEST(ShaderVariantsOf, TheListInRegistersIsBuiltForItsLengthsOnly)
{
  const ShaderVariant variant;
  for (ProgramKind kind : { ProgramKind::TetKBuffer, ProgramKind::QuadKBuffer })
  {
    ASSERT_TRUE(HasRegisterListBuilds(kind));
    const std::string text =
      ComposeProgram(kind, MeshKind::Generic, variant, 16).Stages.back().Text;
    EXPECT_NE(text.find("#define DS_LIST_SLOTS 16\n"), std::string::npos);
    EXPECT_THROW(ComposeProgram(kind, MeshKind::Generic, variant, 12), std::logic_error);
  }
  EXPECT_FALSE(HasRegisterListBuilds(ProgramKind::QuadKBufferReject));
  EXPECT_THROW(ComposeProgram(ProgramKind::QuadKBufferReject, MeshKind::Generic, variant, 16),
    std::logic_error);
  EXPECT_NE(ComposeProgram(ProgramKind::QuadKBuffer, MeshKind::Generic, variant)
              .Stages.back()
              .Text.find("#define DS_LIST_SLOTS 0\n"),
    std::string::npos);
  for (int k : { 1, 2, 3, 5, 6, 12, 24, 33, 64 })
  {
    EXPECT_EQ(layout::RegisterListSlots(k), 0) << k;
  }
  for (int k : { 4, 8, 16, 32 })
  {
    EXPECT_EQ(layout::RegisterListSlots(k), k) << k;
  }
}
