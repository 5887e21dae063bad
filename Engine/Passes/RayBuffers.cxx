// DarkSheet GL engine: see RayBuffers.h.
#include "RayBuffers.h"

#include "GL/GLDebug.h"

#include <vector>

namespace darksheet
{

RayBuffers::RayBuffers(EngineContext& context)
  : Context(context)
  , Range(context.Registry)
  , Counts(context.Registry)
  , Events(context.Registry)
  , Grid(context.Registry)
  , Lock(context.Registry)
  , BoundDepth(context.Registry)
  , Raster(context.Registry)
{
}

std::size_t RayBuffers::Bytes() const
{
  return this->Range.Bytes() + this->Counts.Bytes() + this->Events.Bytes() + this->Grid.Bytes() +
    this->Lock.Bytes() + this->BoundDepth.Bytes();
}

void RayBuffers::Release()
{
  for (GLResource* resource : std::initializer_list<GLResource*>{
         &this->Range, &this->Counts, &this->Events, &this->Grid, &this->Lock, &this->BoundDepth,
         &this->Raster })
  {
    resource->Release();
  }
  this->Width = this->Height = this->K = this->Slices = 0;
}

bool RayBuffers::Ensure(int width, int height, int k, int slices, std::string& error)
{
  if (this->Width == width && this->Height == height && this->K == k && this->Slices == slices &&
    this->Range)
  {
    return true;
  }
  this->Release();
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  GLBuffer* buffers[4] = { &this->Range, &this->Counts, &this->Events, &this->Grid };
  const std::size_t sizes[4] = { pixels * layout::RangeBytesPerPixel,
    pixels * layout::CountBytesPerPixel, pixels * k * layout::EventBytes,
    pixels * layout::GridFloatsPerPixel(slices) * 4 };
  const char* names[4] = { "depth-range buffer", "event-count buffer", "k-buffer",
    "overflow grid" };
  for (int i = 0; i < 4; ++i)
  {
    if (sizes[i] > this->Context.BlockLimit())
    {
      error = std::string("PhaseSpaceGLEngine: the ") + names[i] + " needs " + MiB(sizes[i]) +
        " for " + std::to_string(width) + " x " + std::to_string(height) +
        " pixels (K = " + std::to_string(k) + ", slices = " + std::to_string(slices) +
        "), more than GL_MAX_SHADER_STORAGE_BLOCK_SIZE (" + MiB(this->Context.BlockLimit()) +
        "); lower K, GridSlices or the image size";
      return false;
    }
  }
  for (int i = 0; i < 4; ++i)
  {
    if (!buffers[i]->Allocate(sizes[i], nullptr, GL_DYNAMIC_COPY, names[i], error))
    {
      this->Release();
      return false;
    }
  }
  if (this->Context.SpinLock())
  {
    // The lock image starts free (0); every frame releases each lock it takes.
    const std::vector<GLuint> zeros(pixels, 0u);
    const GLenum code = this->Lock.Allocate(GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, width,
      height, zeros.data(), layout::LockBytesPerPixel);
    if (code != GL_NO_ERROR)
    {
      this->Release();
      error =
        std::string("PhaseSpaceGLEngine: allocating the lock image failed: ") + GLErrorName(code);
      return false;
    }
  }
  // Every pixel's bound is written by the slab-ends pass before the k-buffer reads it.
  const GLenum depthCode = this->BoundDepth.Allocate(GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT,
    GL_FLOAT, width, height, nullptr, layout::BoundDepthBytesPerPixel);
  if (depthCode != GL_NO_ERROR)
  {
    this->Release();
    error = std::string("PhaseSpaceGLEngine: allocating the k-buffer's depth buffer failed: ") +
      GLErrorName(depthCode);
    return false;
  }
  this->Raster.CreateAndBind();
  glFramebufferParameteri(GL_DRAW_FRAMEBUFFER, GL_FRAMEBUFFER_DEFAULT_WIDTH, width);
  glFramebufferParameteri(GL_DRAW_FRAMEBUFFER, GL_FRAMEBUFFER_DEFAULT_HEIGHT, height);
  glFramebufferTexture2D(
    GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, this->BoundDepth.Name(), 0);
  const GLenum status = glCheckFramebufferStatus(GL_DRAW_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
  {
    this->Release();
    error = "PhaseSpaceGLEngine: raster " + FramebufferStatus(status);
    return false;
  }
  this->Width = width;
  this->Height = height;
  this->K = k;
  this->Slices = slices;
  return true;
}

void RayBuffers::Clear() const
{
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  const GLuint rangeInit[2] = { 0x7F800000u, 0u }; // +inf, 0
  const GLuint zero = 0;
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Range.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_RG32UI, GL_RG_INTEGER, GL_UNSIGNED_INT, rangeInit);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Counts.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  // Empty k-buffer slots: (+inf, 0), so the last slot's depth rejects nothing until the
  // list is full (kbuffer.frag).
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Events.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_RG32UI, GL_RG_INTEGER, GL_UNSIGNED_INT, rangeInit);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Grid.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
}

void RayBuffers::BindForTetPasses() const
{
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingRange, this->Range.Name());
  this->BindForResolve();
  if (this->Context.SpinLock())
  {
    glBindImageTexture(
      layout::ImageUnitLock, this->Lock.Name(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->Raster.Name());
}

void RayBuffers::BindForResolve() const
{
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingCounts, this->Counts.Name());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingEvents, this->Events.Name());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingGrid, this->Grid.Name());
}

void RayBuffers::ClearFloorScratch() const
{
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  const GLuint empty = 0xFFFFFFFFu, zero = 0;
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Events.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &empty);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Grid.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
}

void RayBuffers::ReadFloorCounters(const Tile& tile, std::size_t& raster, std::size_t& hits) const
{
  const std::size_t pixels = tile.Pixels();
  std::vector<GLuint> counters(2 * pixels);
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Grid.Name());
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glGetBufferSubData(
    GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(pixels * 8), counters.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
  raster = hits = 0;
  for (std::size_t p = 0; p < pixels; ++p)
  {
    raster += counters[2 * p];
    hits += counters[2 * p + 1];
  }
}

EventCounts RayBuffers::CountEvents(const Tile& tile, int k) const
{
  EventCounts sums;
  if (!this->Counts)
  {
    return sums;
  }
  const std::size_t pixels = tile.Pixels();
  std::vector<GLuint> counts(2 * pixels);
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Counts.Name());
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glGetBufferSubData(
    GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(pixels * 8), counts.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
  std::size_t total = 0;
  for (std::size_t p = 0; p < pixels; ++p)
  {
    const GLuint c = counts[2 * p];
    total += c;
    sums.Overflowed += c > static_cast<GLuint>(k) ? c - k : 0;
    sums.Worst = std::max<std::size_t>(sums.Worst, c);
  }
  sums.Fragments = total / 2;
  return sums;
}

} // namespace darksheet
