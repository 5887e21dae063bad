// DarkSheet GL engine: offscreen tiles read back into the caller's image.
#pragma once

#include "Core/Render/RenderTypes.h"
#include "FramePlan.h"

#include <epoxy/gl.h>

namespace darksheet
{

/// Reads the tile from `framebuffer` (emission-absorption: RGBA in attachment 0, column in
/// 1; column mode: the column in 0) into the tile's rectangle of `image` (sized already).
void ReadTile(GLuint framebuffer, bool emissionAbsorption, const Tile& tile, Image& image);

} // namespace darksheet
