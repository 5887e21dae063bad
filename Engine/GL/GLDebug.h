// DarkSheet GL engine: GL error names, draining and the messages the engine builds from
// them.
#pragma once

#include "Messages.h"

#include <epoxy/gl.h>

#include <cstddef>
#include <string>

namespace darksheet
{

const char* GLErrorName(GLenum code);
/// Consumes pending glGetError flags (the host's, or a probe's), so that the engine's next
/// check sees only its own.
void DrainErrors();
/// "framebuffer incomplete (0x8cd6)".
std::string FramebufferStatus(GLenum status);
std::string ShaderInfoLog(GLuint shader);
std::string ProgramInfoLog(GLuint program);

} // namespace darksheet
