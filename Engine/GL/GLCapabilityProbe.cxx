// DarkSheet GL engine: see GLCapabilityProbe.h.
#include "GLCapabilityProbe.h"

#include "EngineLayout.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <vector>

namespace darksheet
{

bool ProbeCapabilities(
  bool forceSpinLock, GLCapabilities& caps, KBufferLock& lock, std::string& error)
{
  caps = GLCapabilities();
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  if (!renderer || !version)
  {
    error = "PhaseSpaceGLEngine: no current OpenGL context";
    return false;
  }
  caps.Renderer = renderer;
  caps.Version = version;
  caps.SoftwareRasterizer = IsSoftwareRenderer(caps.Renderer);
  caps.Major = epoxy_gl_version() / 10;
  caps.Minor = epoxy_gl_version() % 10;
  std::vector<std::string> missing;
  if (epoxy_is_desktop_gl() == 0)
  {
    missing.push_back("desktop OpenGL (this is OpenGL ES)");
  }
  if (caps.Major < 4 || (caps.Major == 4 && caps.Minor < 3))
  {
    std::ostringstream s;
    s << "OpenGL 4.3 required, context is " << caps.Major << "." << caps.Minor << " (" << version
      << "); 4.3 brings GL_ARB_shader_storage_buffer_object, GL_ARB_compute_shader, "
         "GL_ARB_framebuffer_no_attachments";
    missing.push_back(s.str());
    // Name the individual features a 4.2-or-older context may still offer as extensions.
    const char* needed[] = { "GL_ARB_shader_storage_buffer_object",
      "GL_ARB_shader_image_load_store", "GL_ARB_framebuffer_no_attachments",
      "GL_ARB_clear_buffer_object", "GL_ARB_gpu_shader_fp64" };
    for (const char* extension : needed)
    {
      if (!epoxy_has_gl_extension(extension))
      {
        missing.push_back(std::string(extension) + " missing");
      }
    }
  }
  if (!missing.empty())
  {
    error = "PhaseSpaceGLEngine: the OpenGL context lacks what the engine needs: ";
    for (std::size_t i = 0; i < missing.size(); ++i)
    {
      error += (i ? "; " : "") + missing[i];
    }
    return false;
  }
  GLint blockSize = 0;
  glGetIntegerv(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &blockSize);
  caps.MaxShaderStorageBlockSize = static_cast<std::size_t>(static_cast<GLuint>(blockSize));
  GLint64 blockSize64 = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &blockSize64);
  if (blockSize64 > 0)
  {
    caps.MaxShaderStorageBlockSize = static_cast<std::size_t>(blockSize64);
  }
  GLint fragmentBlocks = 0, geometryBlocks = 0, imageUnits = 0;
  glGetIntegerv(GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS, &fragmentBlocks);
  glGetIntegerv(GL_MAX_GEOMETRY_SHADER_STORAGE_BLOCKS, &geometryBlocks);
  glGetIntegerv(GL_MAX_FRAGMENT_IMAGE_UNIFORMS, &imageUnits);
  if (fragmentBlocks < 5 || geometryBlocks < 3 || imageUnits < 1)
  {
    std::ostringstream s;
    s << "PhaseSpaceGLEngine: the GL lacks shader storage or image units: "
      << "GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS = " << fragmentBlocks << " (need 5), "
      << "GL_MAX_GEOMETRY_SHADER_STORAGE_BLOCKS = " << geometryBlocks << " (need 3), "
      << "GL_MAX_FRAGMENT_IMAGE_UNIFORMS = " << imageUnits << " (need 1)";
    error = s.str();
    return false;
  }
  // The set-up pre-pass needs bindings 8 and 9 and storage blocks in the vertex and compute
  // stages (GL 4.3 guarantees 8 bindings and none in the vertex stage); without them the
  // geometry shader builds the tets in every pass.
  GLint bindings = 0, vertexBlocks = 0, computeBlocks = 0;
  glGetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &bindings);
  glGetIntegerv(GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS, &vertexBlocks);
  glGetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &computeBlocks);
  caps.SetUpPrePass = bindings >= static_cast<GLint>(layout::BindingCommands) + 1 &&
    vertexBlocks >= 1 && computeBlocks >= 5;
  // Positions in up to 4 storage buffers where the bindings (10..12) and the geometry and
  // compute stages' block counts allow it.
  caps.PositionBuffers =
    bindings >= static_cast<GLint>(layout::BindingPositionParts) + layout::MaxPositionParts - 1 &&
      geometryBlocks >= layout::MaxPositionParts + 1 &&
      (!caps.SetUpPrePass || computeBlocks >= layout::MaxPositionParts + 3)
    ? layout::MaxPositionParts
    : 1;
  GLint subPixelBits = 0;
  glGetIntegerv(GL_SUBPIXEL_BITS, &subPixelBits);
  caps.SubPixelBits = subPixelBits;
  caps.FragmentShaderInterlockARB = epoxy_has_gl_extension("GL_ARB_fragment_shader_interlock");
  caps.FragmentShaderInterlockNV = epoxy_has_gl_extension("GL_NV_fragment_shader_interlock");
  const auto set = [](const char* name)
  {
    const char* value = std::getenv(name);
    return value && std::strcmp(value, "0") != 0 && value[0] != '\0';
  };
  // DARKSHEET_GL_NO_FLOAT_ATOMICS: the compare-and-swap float adds GLs without it use.
  caps.ShaderAtomicFloatNV = epoxy_has_gl_extension("GL_NV_shader_atomic_float") &&
    !set("DARKSHEET_GL_NO_FLOAT_ATOMICS");
  const bool spin = forceSpinLock || set("DARKSHEET_GL_SPINLOCK");
  lock = ChooseKBufferLock(caps, spin);
  caps.KBufferSynchronisation = KBufferLockName(lock);
  return true;
}

bool IsSoftwareRenderer(std::string renderer)
{
  std::transform(renderer.begin(), renderer.end(), renderer.begin(),
    [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* name : { "llvmpipe", "softpipe", "swrast", "osmesa", "software rasterizer" })
  {
    if (renderer.find(name) != std::string::npos)
    {
      return true;
    }
  }
  return false;
}

const char* KBufferLockName(KBufferLock lock)
{
  return lock == KBufferLock::InterlockARB ? "interlock (ARB)"
    : lock == KBufferLock::InterlockNV     ? "interlock (NV)"
                                           : "atomic spin lock";
}

KBufferLock ChooseKBufferLock(const GLCapabilities& caps, bool forceSpinLock)
{
  // The interlock extensions are written against GLSL 4.50: in a "#version 430" shader
  // (a GL 4.3 or 4.4 context) their layout qualifier is an error (the reference compiler,
  // TestShaderVariants), so such a context takes the spin lock. Every GL with interlock
  // known to us offers 4.5 or later.
  const bool glsl450 = caps.Major > 4 || (caps.Major == 4 && caps.Minor >= 5);
  if (forceSpinLock || !glsl450)
  {
    return KBufferLock::SpinLock;
  }
  return caps.FragmentShaderInterlockARB ? KBufferLock::InterlockARB
    : caps.FragmentShaderInterlockNV     ? KBufferLock::InterlockNV
                                         : KBufferLock::SpinLock;
}

} // namespace darksheet
