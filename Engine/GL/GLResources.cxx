// DarkSheet GL engine: see GLResources.h.
#include "GLResources.h"

#include "GLDebug.h"

#include <algorithm>

namespace darksheet
{

std::size_t GLResourceRegistry::HeldBytes() const
{
  std::size_t bytes = 0;
  for (const GLResource* member : this->Members)
  {
    bytes += member->Held;
  }
  return bytes;
}

void GLResourceRegistry::ReleaseAll()
{
  for (GLResource* member : this->Members)
  {
    member->Release();
  }
}

void GLResourceRegistry::AbandonAll()
{
  for (GLResource* member : this->Members)
  {
    member->Object = 0;
    member->Held = 0;
  }
}

GLResource::GLResource(GLResourceRegistry& registry)
  : Registry(&registry)
{
  registry.Members.push_back(this);
}

GLResource::~GLResource()
{
  auto& members = this->Registry->Members;
  members.erase(std::remove(members.begin(), members.end(), this), members.end());
}

void GLResource::Release()
{
  if (this->Object)
  {
    this->Delete(this->Object);
  }
  this->Object = 0;
  this->Held = 0;
}

bool GLBuffer::Allocate(
  std::size_t bytes, const void* data, GLenum usage, const std::string& what, std::string& error)
{
  DrainErrors();
  if (!this->Object)
  {
    glGenBuffers(1, &this->Object);
  }
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Object);
  const std::size_t size = std::max<std::size_t>(bytes, 16);
  glBufferData(
    GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(size), bytes ? data : nullptr, usage);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
  const GLenum code = glGetError();
  if (code != GL_NO_ERROR)
  {
    this->Release();
    error = "PhaseSpaceGLEngine: allocating the " + what + " (" + MiB(bytes) +
      ") failed: " + GLErrorName(code);
    return false;
  }
  this->Held = size;
  return true;
}

bool GLBuffer::AllocateStorage(std::size_t bytes, const void* data, std::size_t limit,
  const std::string& what, std::string& error)
{
  if (bytes > limit)
  {
    error = "PhaseSpaceGLEngine: the " + what + " need " + MiB(bytes) +
      ", more than GL_MAX_SHADER_STORAGE_BLOCK_SIZE (" + MiB(limit) + ")";
    return false;
  }
  return this->Allocate(bytes, data, GL_STATIC_DRAW, what, error);
}

void GLBuffer::Write(const void* data, std::size_t bytes, GLenum usage)
{
  if (!this->Object)
  {
    glGenBuffers(1, &this->Object);
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Object);
  if (bytes > this->Held)
  {
    glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(bytes), data, usage);
    this->Held = bytes;
  }
  else
  {
    glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(bytes), data);
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
}

void GLBuffer::Read(void* data, std::size_t bytes) const
{
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Object);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(bytes), data);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
}

void GLBuffer::Delete(GLuint name)
{
  glDeleteBuffers(1, &name);
}

GLenum GLTexture::Allocate(GLenum internalFormat, GLenum format, GLenum type, int width, int height,
  const void* data, std::size_t bytesPerPixel)
{
  this->Release();
  glGenTextures(1, &this->Object);
  glBindTexture(GL_TEXTURE_2D, this->Object);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  glTexImage2D(
    GL_TEXTURE_2D, 0, static_cast<GLint>(internalFormat), width, height, 0, format, type, data);
  this->Held = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * bytesPerPixel;
  return glGetError();
}

void GLTexture::SetLinear()
{
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

void GLTexture::Delete(GLuint name)
{
  glDeleteTextures(1, &name);
}

void GLFramebuffer::CreateAndBind()
{
  this->Release();
  glGenFramebuffers(1, &this->Object);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->Object);
}

void GLFramebuffer::Delete(GLuint name)
{
  glDeleteFramebuffers(1, &name);
}

void ColorTarget::Release()
{
  this->Textures[0].Release();
  this->Textures[1].Release();
  this->FBO.Release();
  this->Width = this->Height = 0;
}

bool ColorTarget::Ensure(int width, int height, std::initializer_list<GLenum> formats, bool linear,
  const char* what, std::string& error)
{
  if (this->Width == width && this->Height == height && this->FBO)
  {
    return true;
  }
  this->Release();
  DrainErrors();
  const GLenum attachments[2] = { GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1 };
  int count = 0;
  GLenum code = GL_NO_ERROR;
  for (GLenum format : formats)
  {
    const bool single = format == GL_R32F;
    code = this->Textures[count].Allocate(format, single ? GL_RED : GL_RGBA, GL_FLOAT, width,
      height, nullptr,
      single                   ? 4
        : format == GL_RGBA16F ? 8
                               : 16);
    if (linear)
    {
      this->Textures[count].SetLinear();
    }
    ++count;
    if (code != GL_NO_ERROR)
    {
      break;
    }
  }
  if (code != GL_NO_ERROR)
  {
    this->Release();
    error = std::string("PhaseSpaceGLEngine: allocating the ") + what +
      " target failed: " + GLErrorName(code);
    return false;
  }
  this->FBO.CreateAndBind();
  for (int i = 0; i < count; ++i)
  {
    glFramebufferTexture2D(
      GL_DRAW_FRAMEBUFFER, attachments[i], GL_TEXTURE_2D, this->Textures[i].Name(), 0);
  }
  glDrawBuffers(count, attachments);
  const GLenum status = glCheckFramebufferStatus(GL_DRAW_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
  {
    this->Release();
    error = std::string("PhaseSpaceGLEngine: ") + what + " " + FramebufferStatus(status);
    return false;
  }
  this->Width = width;
  this->Height = height;
  return true;
}

} // namespace darksheet
