// DarkSheet GL engine: GL objects that know their bytes. Every buffer, texture and
// framebuffer of the engine registers with one GLResourceRegistry, so the memory budget
// sums them in one place (HeldBytes) and the engine releases them in one place
// (ReleaseAll). Each object frees itself when destroyed; AbandonAll forgets them without
// GL calls, for an engine destroyed after its context (the context frees its objects).
#pragma once

#include <epoxy/gl.h>

#include <cstddef>
#include <initializer_list>
#include <string>
#include <vector>

namespace darksheet
{

class GLResource;

class GLResourceRegistry
{
public:
  GLResourceRegistry() = default;
  GLResourceRegistry(const GLResourceRegistry&) = delete;
  GLResourceRegistry& operator=(const GLResourceRegistry&) = delete;

  /// Bytes of every registered object (buffers and textures; framebuffers hold none).
  std::size_t HeldBytes() const;
  /// Frees every registered object (the owning context must be current).
  void ReleaseAll();
  /// Forgets every object without GL calls.
  void AbandonAll();

private:
  friend class GLResource;
  std::vector<GLResource*> Members;
};

class GLResource
{
public:
  GLResource(const GLResource&) = delete;
  GLResource& operator=(const GLResource&) = delete;

  GLuint Name() const { return this->Object; }
  std::size_t Bytes() const { return this->Held; }
  explicit operator bool() const { return this->Object != 0; }
  /// Frees the object (no-op when there is none).
  void Release();

protected:
  explicit GLResource(GLResourceRegistry& registry);
  virtual ~GLResource();
  virtual void Delete(GLuint name) = 0;

  GLuint Object = 0;
  std::size_t Held = 0;

private:
  friend class GLResourceRegistry;
  GLResourceRegistry* Registry;
};

/// A buffer object (shader storage, draw commands, ...).
class GLBuffer final : public GLResource
{
public:
  explicit GLBuffer(GLResourceRegistry& registry)
    : GLResource(registry)
  {
  }
  ~GLBuffer() override { this->Release(); }

  /// (Re)specifies the store: `bytes` (at least 16: a zero-sized buffer cannot be bound on
  /// some drivers) from `data` (may be null). The generic GL_SHADER_STORAGE_BUFFER binding
  /// is kept. On a GL error the buffer is freed and `error` says "allocating the <what>
  /// (<size>) failed: <GL error>".
  bool Allocate(
    std::size_t bytes, const void* data, GLenum usage, const std::string& what, std::string& error);
  /// Allocate(GL_STATIC_DRAW) of a storage buffer, refused with "the <what> need <size>,
  /// more than GL_MAX_SHADER_STORAGE_BLOCK_SIZE (<limit>)" past `limit`.
  bool AllocateStorage(std::size_t bytes, const void* data, std::size_t limit,
    const std::string& what, std::string& error);
  /// Writes `bytes` at offset 0, growing the store (never shrinking) when it is smaller.
  void Write(const void* data, std::size_t bytes, GLenum usage);
  /// Reads `bytes` from offset 0 into `data` after the shaders' writes (a stall), leaving the
  /// generic GL_SHADER_STORAGE_BUFFER binding as it found it.
  void Read(void* data, std::size_t bytes) const;

protected:
  void Delete(GLuint name) override;
};

/// A 2D texture of one level, nearest sampling unless SetLinear.
class GLTexture final : public GLResource
{
public:
  explicit GLTexture(GLResourceRegistry& registry)
    : GLResource(registry)
  {
  }
  ~GLTexture() override { this->Release(); }

  /// Creates a W x H texture of `bytesPerPixel`; returns the GL error (GL_NO_ERROR on
  /// success). Leaves it bound to GL_TEXTURE_2D of the active unit.
  GLenum Allocate(GLenum internalFormat, GLenum format, GLenum type, int width, int height,
    const void* data, std::size_t bytesPerPixel);
  /// Bilinear sampling, clamped to the edge (the magnified reduced frame).
  void SetLinear();

protected:
  void Delete(GLuint name) override;
};

class GLFramebuffer final : public GLResource
{
public:
  explicit GLFramebuffer(GLResourceRegistry& registry)
    : GLResource(registry)
  {
  }
  ~GLFramebuffer() override { this->Release(); }

  /// Creates it and binds it as the draw framebuffer.
  void CreateAndBind();

protected:
  void Delete(GLuint name) override;
};

/// A framebuffer with 1 or 2 float colour textures of one size (the column, offscreen and
/// reduced-resolution targets).
class ColorTarget
{
public:
  explicit ColorTarget(GLResourceRegistry& registry)
    : FBO(registry)
    , Textures{ GLTexture(registry), GLTexture(registry) }
  {
  }

  /// (Re)allocates when the size differs; formats: GL_RGBA32F, GL_RGBA16F or GL_R32F per
  /// attachment; linear: bilinear sampling (else nearest). `what` names it in errors.
  bool Ensure(int width, int height, std::initializer_list<GLenum> formats, bool linear,
    const char* what, std::string& error);
  void Release();
  std::size_t Bytes() const { return this->Textures[0].Bytes() + this->Textures[1].Bytes(); }
  GLuint Framebuffer() const { return this->FBO.Name(); }
  GLuint Texture(int attachment) const { return this->Textures[attachment].Name(); }

private:
  int Width = 0, Height = 0;
  GLFramebuffer FBO;
  GLTexture Textures[2];
};

} // namespace darksheet
