// DarkSheet core: elementary functions in lanes (see LaneMath.h).
#include "Core/Render/LaneMath.h"

#include <cmath>

#if DARKSHEET_HAVE_LIBMVEC
#include <emmintrin.h>

// glibc's vector-ABI functions of two doubles (x86-64 "b" ISA class: SSE2 registers; the
// library picks its SSE4.1 code at load time where the CPU has it).
extern "C" __m128d _ZGVbN2v_expm1(__m128d);
extern "C" __m128d _ZGVbN2v_log10(__m128d);
extern "C" __m128d _ZGVbN2v_log1p(__m128d);
#endif

namespace darksheet
{
namespace
{

#if DARKSHEET_HAVE_LIBMVEC

/// A function of two lanes: libmvec's.
using Lanes = __m128d (*)(__m128d);
constexpr Lanes Expm1 = _ZGVbN2v_expm1;
constexpr Lanes Log10 = _ZGVbN2v_log10;
constexpr Lanes Log1p = _ZGVbN2v_log1p;
constexpr bool Vectorized = true;

/// f on one value: both lanes hold it.
double OneValue(Lanes f, double x)
{
  double out[2];
  _mm_storeu_pd(out, f(_mm_set1_pd(x)));
  return out[0];
}

/// f on a batch, two at a time; an odd last value alone.
void Batch(Lanes f, const double* x, double* out, std::size_t count)
{
  std::size_t i = 0;
  for (; i + 2 <= count; i += 2)
  {
    _mm_storeu_pd(out + i, f(_mm_loadu_pd(x + i)));
  }
  if (i < count)
  {
    out[i] = OneValue(f, x[i]);
  }
}

#else

/// Without libmvec: the scalar function, one value after the other.
using Lanes = double (*)(double);
const Lanes Expm1 = [](double x) { return std::expm1(x); };
const Lanes Log10 = [](double x) { return std::log10(x); };
const Lanes Log1p = [](double x) { return std::log1p(x); };
constexpr bool Vectorized = false;

double OneValue(Lanes f, double x)
{
  return f(x);
}

void Batch(Lanes f, const double* x, double* out, std::size_t count)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    out[i] = f(x[i]);
  }
}

#endif

} // namespace

double SegmentOpacity(double x)
{
  return -OneValue(Expm1, x);
}

void SegmentOpacities(const double* x, double* out, std::size_t count)
{
  Batch(Expm1, x, out, count);
  for (std::size_t i = 0; i < count; ++i)
  {
    out[i] = -out[i];
  }
}

double LaneLog10(double x)
{
  return OneValue(Log10, x);
}

void LaneLog10(const double* x, double* out, std::size_t count)
{
  Batch(Log10, x, out, count);
}

double LaneLog1p(double x)
{
  return OneValue(Log1p, x);
}

void LaneLog1p(const double* x, double* out, std::size_t count)
{
  Batch(Log1p, x, out, count);
}

bool LaneMathIsVectorized()
{
  return Vectorized;
}

} // namespace darksheet
