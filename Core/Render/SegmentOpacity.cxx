// DarkSheet core: segment opacities (see SegmentOpacity.h).
#include "Core/Render/SegmentOpacity.h"

#include <cmath>

#if DARKSHEET_HAVE_LIBMVEC
#include <emmintrin.h>

// glibc's vector-ABI expm1 for two doubles (x86-64 "b" ISA class: SSE2 registers; the
// library picks its SSE4.1 code at load time where the CPU has it).
extern "C" __m128d _ZGVbN2v_expm1(__m128d);
#endif

namespace darksheet
{

#if DARKSHEET_HAVE_LIBMVEC

double SegmentOpacity(double x)
{
  double out[2];
  _mm_storeu_pd(out, _ZGVbN2v_expm1(_mm_set1_pd(x)));
  return -out[0];
}

void SegmentOpacities(const double* x, double* out, std::size_t count)
{
  std::size_t i = 0;
  for (; i + 2 <= count; i += 2)
  {
    const __m128d e = _ZGVbN2v_expm1(_mm_loadu_pd(x + i));
    _mm_storeu_pd(out + i, _mm_xor_pd(e, _mm_set1_pd(-0.0))); // -e, zeros included
  }
  for (; i < count; ++i)
  {
    out[i] = SegmentOpacity(x[i]);
  }
}

bool SegmentOpacityIsVectorized()
{
  return true;
}

#else

double SegmentOpacity(double x)
{
  return -std::expm1(x);
}

void SegmentOpacities(const double* x, double* out, std::size_t count)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    out[i] = SegmentOpacity(x[i]);
  }
}

bool SegmentOpacityIsVectorized()
{
  return false;
}

#endif

} // namespace darksheet
