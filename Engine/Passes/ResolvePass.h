// DarkSheet GL engine, the last pass (resolve.frag): one full-screen triangle over the
// tile's rectangle of the output, blended (ONE, ONE_MINUS_SRC_ALPHA). Emission-absorption:
// front-to-back compositing, exact through the k-buffer's intervals, then slab by slab
// through the overflow grid (each slab as background plus a dense part with the slab's
// mean and second moment of density), early termination, stopping at the opaque depth.
// Column-density mode (on screen): the column mapped through the transfer function. Owns
// the transfer function's tables on the GPU.
#pragma once

#include "GL/GLResources.h"
#include "PassFrame.h"

#include <glm/vec2.hpp>

namespace darksheet
{

class RayBuffers;

/// Where the resolve draws and how it reads the opaque depth texture.
struct ResolveTarget
{
  GLuint Framebuffer = 0;
  int ViewportX = 0, ViewportY = 0;
  bool Offscreen = false; ///< the engine's own image (also writes the column)
  /// The full-resolution pixel of a (reduced) pixel centre c is c * OpaqueScale -
  /// OpaqueOffset, in an OpaqueSize image (0: the frame's own size).
  float OpaqueScale = 1.0f;
  glm::vec2 OpaqueOffset{ 0.0f };
  glm::ivec2 OpaqueSize{ 0 };
};

class ResolvePass
{
public:
  explicit ResolvePass(EngineContext& context);

  /// Uploads the tables into a two-row RGBA32F texture: row 0 the colours (r, g, b, 0), row
  /// 1 the opacities (o, 0, 0, 0), the CPU reference's entries; Draw is then given the same
  /// transfer function for their sizes and range. A texture, not a storage buffer: the
  /// resolve looks the table up for every interval and slab, and llvmpipe gathers texels
  /// in one vector operation where it loads a storage buffer's words lane by lane (the
  /// 64^3 frame at 512^2: resolve 1.19 -> 0.50 s, the image bit for bit the same).
  bool SetTransferFunction(const TransferFunction& transferFunction, std::string& error);
  std::size_t Bytes() const { return this->Tables.Bytes(); }
  void Release() { this->Tables.Release(); }

  /// `rays` (emission-absorption) and `columnTexture` (the tile's column: the column pass's
  /// target, or the ray buffers' column target) hold the tile's data.
  void Draw(const PassFrame& frame, const TransferFunction& transfer, const ResolveTarget& target,
    const RayBuffers& rays, GLuint columnTexture) const;

private:
  void SetTransferUniforms(const ShaderProgram& program, const TransferFunction& tf) const;
  void SetOpaqueUniforms(
    const ShaderProgram& program, const PassFrame& frame, const ResolveTarget& target) const;

  EngineContext& Context;
  GLTexture Tables;
};

} // namespace darksheet
