#include "HostFramebuffer.h"

#include <epoxy/gl.h>

namespace darksheet
{

HostFramebuffer::HostFramebuffer(int width, int height)
  : W(width)
  , H(height)
{
  glGenTextures(1, &this->Texture);
  glBindTexture(GL_TEXTURE_2D, this->Texture);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, width, height, 0, GL_RGBA, GL_FLOAT, nullptr);
  glGenFramebuffers(1, &this->FBO);
  glBindFramebuffer(GL_FRAMEBUFFER, this->FBO);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, this->Texture, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

HostFramebuffer::~HostFramebuffer()
{
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glDeleteFramebuffers(1, &this->FBO);
  glDeleteTextures(1, &this->Texture);
}

void HostFramebuffer::BindAndClear(const float clear[4])
{
  glBindFramebuffer(GL_FRAMEBUFFER, this->FBO);
  glClearBufferfv(GL_COLOR, 0, clear);
}

std::vector<glm::vec4> HostFramebuffer::Read() const
{
  std::vector<glm::vec4> pixels(static_cast<std::size_t>(this->W) * this->H);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, this->FBO);
  glReadPixels(0, 0, this->W, this->H, GL_RGBA, GL_FLOAT, pixels.data());
  return pixels;
}

} // namespace darksheet
