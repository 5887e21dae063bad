// DarkSheet core: colour agreement of two images (see ImageCompare.h).
#include "Core/Render/ImageCompare.h"

#include "Core/Common/Error.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace darksheet
{

ColorAgreement CompareColors(const Image& a, const Image& b)
{
  if (a.RGBA.size() != b.RGBA.size())
  {
    throw Error("CompareColors: the images differ in size");
  }
  auto byte = [](float v)
  { return static_cast<int>(std::lround(255.0 * std::clamp(v, 0.0f, 1.0f))); };
  double squared = 0.0;
  std::size_t within = 0;
  for (std::size_t p = 0; p < a.RGBA.size(); ++p)
  {
    int worst = 0;
    for (int c = 0; c < 3; ++c)
    {
      const int d = std::abs(byte(a.RGBA[p][c]) - byte(b.RGBA[p][c]));
      worst = std::max(worst, d);
      squared += d * d;
    }
    within += worst <= 1;
  }
  ColorAgreement agreement;
  if (!a.RGBA.empty())
  {
    const double mse = squared / (3.0 * a.RGBA.size());
    agreement.PSNR = mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 99.0;
    agreement.FractionWithin1Of255 = static_cast<double>(within) / a.RGBA.size();
  }
  return agreement;
}

} // namespace darksheet
