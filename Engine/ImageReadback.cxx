// DarkSheet GL engine: see ImageReadback.h.
#include "ImageReadback.h"

#include <algorithm>
#include <vector>

namespace darksheet
{

/// Reads the tile's targets back into its rectangle of `image` (sized already). Through a
/// scratch copy rather than GL_PACK_ROW_LENGTH, which the host's state would then need
/// saving for.
void ReadTile(GLuint framebuffer, bool emissionAbsorption, const Tile& tile, Image& image)
{
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  std::vector<glm::vec4> rgba(emissionAbsorption ? tile.Pixels() : 0);
  std::vector<float> column(tile.Pixels());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
  if (emissionAbsorption)
  {
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, tile.Width, tile.Height, GL_RGBA, GL_FLOAT, rgba.data());
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, tile.Width, tile.Height, GL_RED, GL_FLOAT, column.data());
  }
  else
  {
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, tile.Width, tile.Height, GL_RED, GL_FLOAT, column.data());
  }
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  for (int y = 0; y < tile.Height; ++y)
  {
    const std::size_t from = static_cast<std::size_t>(y) * tile.Width;
    const std::size_t to = static_cast<std::size_t>(tile.Y + y) * image.Width + tile.X;
    if (emissionAbsorption)
    {
      std::copy(rgba.begin() + from, rgba.begin() + from + tile.Width, image.RGBA.begin() + to);
    }
    std::copy(
      column.begin() + from, column.begin() + from + tile.Width, image.ColumnDensity.begin() + to);
  }
}

} // namespace darksheet
