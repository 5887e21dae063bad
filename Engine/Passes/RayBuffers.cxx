// DarkSheet GL engine: see RayBuffers.h.
#include "RayBuffers.h"

#include "GL/GLDebug.h"

#include <limits>
#include <vector>

namespace darksheet
{

RayBuffers::RayBuffers(EngineContext& context)
  : Context(context)
  , Counts(context.Registry)
  , Events(context.Registry)
  , Grid(context.Registry)
  , BoundBlocks(context.Registry)
  , Column(context.Registry)
  , Lock(context.Registry)
  , BoundDepth(context.Registry)
  , Raster(context.Registry)
{
}

std::size_t RayBuffers::Bytes() const
{
  return this->Counts.Bytes() + this->Events.Bytes() + this->Grid.Bytes() +
    this->BoundBlocks.Bytes() + this->Column.Bytes() + this->Lock.Bytes() +
    this->BoundDepth.Bytes();
}

void RayBuffers::Release()
{
  for (GLResource* resource :
    std::initializer_list<GLResource*>{ &this->Counts, &this->Events, &this->Grid,
      &this->BoundBlocks, &this->Column, &this->Lock, &this->BoundDepth, &this->Raster })
  {
    resource->Release();
  }
  this->Width = this->Height = this->K = this->Slices = 0;
}

bool RayBuffers::Ensure(int width, int height, int k, int slices, std::string& error)
{
  if (this->Width == width && this->Height == height && this->K == k && this->Slices == slices &&
    this->Counts)
  {
    return true;
  }
  this->Release();
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  GLBuffer* buffers[4] = { &this->Counts, &this->Events, &this->Grid, &this->BoundBlocks };
  const std::size_t sizes[4] = { pixels * layout::CountBytesPerPixel,
    pixels * k * layout::EventBytes, pixels * layout::GridFloatsPerPixel(slices) * 4,
    BoundBlockBytes(RenderMode::EmissionAbsorption, width, height) };
  const char* names[4] = { "event-count buffer", "k-buffer", "overflow grid", "bound blocks" };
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
  // Every pixel's bound is written by the slab-ends pass before the k-buffer reads it; the
  // targets are cleared per tile (Clear).
  const struct
  {
    GLTexture* Texture;
    GLenum InternalFormat, Format, Type;
    std::size_t Bytes;
    const char* Name;
  } targets[2] = {
    { &this->BoundDepth, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT,
      layout::BoundDepthBytesPerPixel, "the k-buffer's depth buffer" },
    { &this->Column, GL_RG32F, GL_RG, GL_FLOAT, layout::RayColumnBytesPerPixel,
      "the column target" },
  };
  for (const auto& target : targets)
  {
    const GLenum code = target.Texture->Allocate(
      target.InternalFormat, target.Format, target.Type, width, height, nullptr, target.Bytes);
    if (code != GL_NO_ERROR)
    {
      this->Release();
      error = std::string("PhaseSpaceGLEngine: allocating ") + target.Name +
        " failed: " + GLErrorName(code);
      return false;
    }
  }
  this->Raster.CreateAndBind();
  glFramebufferTexture2D(
    GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, this->BoundDepth.Name(), 0);
  glFramebufferTexture2D(
    GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, this->Column.Name(), 0);
  const GLenum status = glCheckFramebufferStatus(GL_DRAW_FRAMEBUFFER);
  this->DrawColumn(false);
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
  GLint previous = 0, drawFramebuffer = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &drawFramebuffer);
  const float noColumn[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->Raster.Name());
  this->DrawColumn(true);
  glClearBufferfv(GL_COLOR, 0, noColumn);
  this->DrawColumn(false);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(drawFramebuffer));
  const GLuint emptySlot[2] = { 0x7F800000u, 0u }; // +inf, 0
  const GLuint zero = 0;
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Counts.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  // Empty k-buffer slots: (+inf, 0), so the last slot's depth rejects nothing until the
  // list is full (kbuffer.frag).
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Events.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_RG32UI, GL_RG_INTEGER, GL_UNSIGNED_INT, emptySlot);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->Grid.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  // Each block's (least, greatest) bound as float bits, which order as the non-negative
  // depths do: (+inf, 0) until the slab-ends pass takes the minimum and maximum.
  // The counters before them to 0.
  const GLuint noBound[2] = { 0x7F800000u, 0u };
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->BoundBlocks.Name());
  glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_RG32UI, GL_RG_INTEGER, GL_UNSIGNED_INT, noBound);
  glClearBufferSubData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, 0, 4 * layout::BoundBlockCounterWords,
    GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
}

void RayBuffers::BindForTetPasses() const
{
  this->BindForResolve();
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingBoundBlocks, this->BoundBlocks.Name());
  if (this->Context.SpinLock())
  {
    glBindImageTexture(
      layout::ImageUnitLock, this->Lock.Name(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->Raster.Name());
}

void RayBuffers::DrawColumn(bool on) const
{
  // Draw-buffer state belongs to the bound framebuffer: the raster's own.
  GLint bound = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &bound);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->Raster.Name());
  glDrawBuffer(on ? GL_COLOR_ATTACHMENT0 : GL_NONE);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(bound));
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
  this->Grid.Read(counters.data(), counters.size() * sizeof(GLuint));
  raster = hits = 0;
  for (std::size_t p = 0; p < pixels; ++p)
  {
    raster += counters[2 * p];
    hits += counters[2 * p + 1];
  }
}

void RayBuffers::CountRecordClasses(std::size_t counts[3]) const
{
  GLuint words[layout::BoundBlockCounterWords] = {};
  this->BoundBlocks.Read(words, sizeof(words));
  for (int c = 0; c < 3; ++c)
  {
    counts[c] = words[c];
  }
}

EventCounts RayBuffers::CountEvents(const Tile& tile, int k) const
{
  EventCounts sums;
  if (!this->Counts)
  {
    return sums;
  }
  // The first draw's events are counted in the storage buffer (the section needs them);
  // the second draw's in the column target's second channel, by additive blending, which
  // on llvmpipe costs less than an atomic (kbuffer.frag).
  std::vector<GLuint> counts(tile.Pixels());
  this->Counts.Read(counts.data(), counts.size() * layout::CountBytesPerPixel);
  std::vector<float> column(2 * static_cast<std::size_t>(this->Width) * this->Height);
  GLint texture = 0, packAlignment = 4;
  glGetIntegerv(GL_TEXTURE_BINDING_2D, &texture);
  glGetIntegerv(GL_PACK_ALIGNMENT, &packAlignment);
  glBindTexture(GL_TEXTURE_2D, this->Column.Name());
  // Into client memory whatever the host bound (the frame's GLStateGuard restores it).
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glGetTexImage(GL_TEXTURE_2D, 0, GL_RG, GL_FLOAT, column.data());
  glPixelStorei(GL_PACK_ALIGNMENT, packAlignment);
  glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(texture));
  std::size_t total = 0;
  for (int y = 0; y < tile.Height; ++y)
  {
    for (int x = 0; x < tile.Width; ++x)
    {
      // The tile's pixel p = y * tile.Width + x (TilePixel); the target's texel (x, y).
      const std::size_t p = static_cast<std::size_t>(y) * tile.Width + x;
      const std::size_t texel = static_cast<std::size_t>(y) * this->Width + x;
      const std::size_t c = counts[p] + static_cast<std::size_t>(column[2 * texel + 1]);
      total += c;
      sums.Overflowed += c > static_cast<std::size_t>(k) ? c - k : 0;
      sums.Worst = std::max(sums.Worst, c);
    }
  }
  sums.Fragments = total / 2;
  return sums;
}

} // namespace darksheet
