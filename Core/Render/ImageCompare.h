// DarkSheet core: how closely two images agree, the measure every GPU image is judged by
// against the reference and the CPU model (tests, the headless renderer's checks).
#pragma once

#include "Core/Render/RenderTypes.h"

namespace darksheet
{

/// How closely two images' colours agree as 8-bit RGB (each channel clamped to [0, 1] and
/// rounded to 1/255, as a PNG holds them, premultiplied over black).
struct ColorAgreement
{
  double PSNR = 99.0;                ///< dB over all pixels and channels; 99 when identical
  double FractionWithin1Of255 = 1.0; ///< pixels whose worst channel differs by <= 1/255
};

/// `a` against `b`; throws darksheet::Error when their sizes differ.
ColorAgreement CompareColors(const Image& a, const Image& b);

} // namespace darksheet
