// DarkSheet GL engine: see GLDebug.h.
#include "GLDebug.h"

#include <algorithm>
#include <sstream>

namespace darksheet
{

const char* GLErrorName(GLenum code)
{
  switch (code)
  {
    case GL_NO_ERROR:
      return "GL_NO_ERROR";
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default:
      return "unknown GL error";
  }
}

void DrainErrors()
{
  for (int i = 0; i < 64 && glGetError() != GL_NO_ERROR; ++i)
  {
  }
}

std::string FramebufferStatus(GLenum status)
{
  std::ostringstream s;
  s << "framebuffer incomplete (0x" << std::hex << status << ")";
  return s.str();
}

namespace
{
template <typename GetParameter, typename GetLog>
std::string InfoLog(GLuint object, GetParameter getParameter, GetLog getLog)
{
  GLint length = 0;
  getParameter(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  getLog(object, length, nullptr, &log[0]);
  return log;
}
} // namespace

std::string ShaderInfoLog(GLuint shader)
{
  return InfoLog(shader, glGetShaderiv, glGetShaderInfoLog);
}

std::string ProgramInfoLog(GLuint program)
{
  return InfoLog(program, glGetProgramiv, glGetProgramInfoLog);
}

} // namespace darksheet
