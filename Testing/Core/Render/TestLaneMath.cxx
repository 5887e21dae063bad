// Segment opacities (Core/Render/LaneMath.h): a batch gives each value the bits it
// gets alone, wherever it sits, and every value is -expm1 to double rounding.
#include "Core/Render/LaneMath.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace
{

using darksheet::LaneLog10;
using darksheet::LaneLog1p;
using darksheet::SegmentOpacities;
using darksheet::SegmentOpacity;

std::vector<double> OpticalDepths()
{
  // Faint to opaque segments (x = length ln(1 - o) / unit <= 0), and the edge cases
  // compositing meets: 0 (o = 0), -inf (o = 1), denormal-small ones.
  std::vector<double> x = { 0.0, -0.0, -std::numeric_limits<double>::infinity(), -1e-300,
    -5e-324, -1e-17, -1e-9, -0.5, -1.0, -30.0, -800.0 };
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> decade(-20.0, 3.0);
  for (int i = 0; i < 20000; ++i)
  {
    x.push_back(-std::pow(10.0, decade(random)));
  }
  return x;
}

TEST(LaneMath, SegmentOpacityIsMinusExpm1ToRounding)
{
  for (const double x : OpticalDepths())
  {
    const double expected = -std::expm1(x);
    const double value = SegmentOpacity(x);
    if (std::isinf(x) || expected == 0.0)
    {
      EXPECT_EQ(value, expected) << x;
      continue;
    }
    EXPECT_LE(std::abs(value - expected), 4e-16 * std::abs(expected)) << x;
    EXPECT_GE(value, 0.0) << x;
    EXPECT_LE(value, 1.0) << x;
  }
}

TEST(LaneMath, SegmentOpacityBatchHasTheBitsOfEachValueAlone)
{
  const std::vector<double> x = OpticalDepths();
  // Every offset and odd length, so each value sits in either lane and in the tail.
  for (std::size_t offset : { 0u, 1u, 2u, 3u })
  {
    const std::size_t count = x.size() - offset - (offset % 2);
    std::vector<double> batch(count);
    SegmentOpacities(x.data() + offset, batch.data(), count);
    for (std::size_t i = 0; i < count; ++i)
    {
      const double alone = SegmentOpacity(x[offset + i]);
      ASSERT_EQ(0, std::memcmp(&alone, &batch[i], sizeof alone))
        << "x = " << x[offset + i] << " at " << i << " of " << count;
    }
  }
}

/// Densities over many decades (log10) and -opacities in (-1, 0] (log1p).
std::vector<double> Densities()
{
  std::vector<double> x = { 1e-300, 1.0, 10.0, 0.1, 1e300 };
  std::mt19937_64 random(9);
  std::uniform_real_distribution<double> decade(-30.0, 30.0);
  for (int i = 0; i < 20000; ++i)
  {
    x.push_back(std::pow(10.0, decade(random)));
  }
  return x;
}

std::vector<double> MinusOpacities()
{
  std::vector<double> x = { 0.0, -0.0, -1e-300, -1e-17, -0.5, -0.999999, -1.0 + 1e-16 };
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> opacity(0.0, 1.0);
  for (int i = 0; i < 20000; ++i)
  {
    x.push_back(-opacity(random) * (i % 3 == 0 ? 1e-6 : 1.0));
  }
  return x;
}

template <typename One, typename Many>
void ExpectBatchBitsAndAccuracy(const std::vector<double>& x, One one, Many many,
  double (*reference)(double), double relative, double absolute)
{
  for (const double v : x)
  {
    const double expected = reference(v);
    EXPECT_LE(std::abs(one(v) - expected), relative * std::abs(expected) + absolute) << v;
  }
  for (std::size_t offset : { 0u, 1u })
  {
    const std::size_t count = x.size() - offset - 1;
    std::vector<double> batch(count);
    many(x.data() + offset, batch.data(), count);
    for (std::size_t i = 0; i < count; ++i)
    {
      const double alone = one(x[offset + i]);
      ASSERT_EQ(0, std::memcmp(&alone, &batch[i], sizeof alone)) << x[offset + i];
    }
  }
}

TEST(LaneMath, Log10AndLog1pBatchesHaveTheBitsOfEachValueAlone)
{
  ExpectBatchBitsAndAccuracy(
    Densities(), [](double v) { return LaneLog10(v); },
    [](const double* x, double* out, std::size_t n) { LaneLog10(x, out, n); },
    [](double v) { return std::log10(v); }, 4e-16, 1e-300);
  ExpectBatchBitsAndAccuracy(
    MinusOpacities(), [](double v) { return LaneLog1p(v); },
    [](const double* x, double* out, std::size_t n) { LaneLog1p(x, out, n); },
    [](double v) { return std::log1p(v); }, 4e-16, 0.0);
}

} // namespace
