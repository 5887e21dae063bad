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

using Lanes = __m128d (*)(__m128d);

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

double Expm1(double x)
{
  return OneValue(_ZGVbN2v_expm1, x);
}
double Log10(double x)
{
  return OneValue(_ZGVbN2v_log10, x);
}
double Log1p(double x)
{
  return OneValue(_ZGVbN2v_log1p, x);
}
void Expm1(const double* x, double* out, std::size_t count)
{
  Batch(_ZGVbN2v_expm1, x, out, count);
}
void Log10(const double* x, double* out, std::size_t count)
{
  Batch(_ZGVbN2v_log10, x, out, count);
}
void Log1p(const double* x, double* out, std::size_t count)
{
  Batch(_ZGVbN2v_log1p, x, out, count);
}
constexpr bool Vectorized = true;

#else

double Expm1(double x)
{
  return std::expm1(x);
}
double Log10(double x)
{
  return std::log10(x);
}
double Log1p(double x)
{
  return std::log1p(x);
}
void Expm1(const double* x, double* out, std::size_t count)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    out[i] = std::expm1(x[i]);
  }
}
void Log10(const double* x, double* out, std::size_t count)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    out[i] = std::log10(x[i]);
  }
}
void Log1p(const double* x, double* out, std::size_t count)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    out[i] = std::log1p(x[i]);
  }
}
constexpr bool Vectorized = false;

#endif

} // namespace

double SegmentOpacity(double x)
{
  return -Expm1(x);
}

void SegmentOpacities(const double* x, double* out, std::size_t count)
{
  Expm1(x, out, count);
  for (std::size_t i = 0; i < count; ++i)
  {
    out[i] = -out[i];
  }
}

double LaneLog10(double x)
{
  return Log10(x);
}

void LaneLog10(const double* x, double* out, std::size_t count)
{
  Log10(x, out, count);
}

double LaneLog1p(double x)
{
  return Log1p(x);
}

void LaneLog1p(const double* x, double* out, std::size_t count)
{
  Log1p(x, out, count);
}

bool LaneMathIsVectorized()
{
  return Vectorized;
}

} // namespace darksheet
