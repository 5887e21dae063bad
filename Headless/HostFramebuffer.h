// DarkSheet GL engine: a host framebuffer for Render() outside a window (the headless
// renderer's on-screen path, tests): one W x H RGBA32F colour texture, read back as
// premultiplied RGBA rows bottom to top. Needs the owning context current for its whole
// life.
#pragma once

#include <glm/vec4.hpp>

#include <vector>

namespace darksheet
{

class HostFramebuffer
{
public:
  HostFramebuffer(int width, int height);
  ~HostFramebuffer();
  HostFramebuffer(const HostFramebuffer&) = delete;
  HostFramebuffer& operator=(const HostFramebuffer&) = delete;

  /// Binds it as the draw and read framebuffer and clears it to `clear` (RGBA).
  void BindAndClear(const float clear[4]);
  /// Binds it and reads every pixel back (waits for the GPU).
  std::vector<glm::vec4> Read() const;
  unsigned int Framebuffer() const { return this->FBO; }
  int Width() const { return this->W; }
  int Height() const { return this->H; }

private:
  int W = 0, H = 0;
  unsigned int Texture = 0, FBO = 0;
};

} // namespace darksheet
