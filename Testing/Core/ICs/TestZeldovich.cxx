// Tests of the Zel'dovich generator and its cosmology: growth, the Eisenstein & Hu spectrum,
// the Gaussian random field's power spectrum, the displacements and velocities, and the
// analytic pancake.
#include "Core/Common/Error.h"
#include "Core/ICs/Cosmology.h"
#include "Core/ICs/ZeldovichGenerator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <vector>

namespace
{

using darksheet::EisensteinHuTransfer;
using darksheet::FlatLambdaCDM;
using darksheet::LinearPowerSpectrumModel;
using darksheet::ZeldovichParameters;

constexpr double Pi = 3.14159265358979323846;
constexpr double TwoPi = 2.0 * Pi;

// ---------------------------------------------------------------------------------------------
// Helpers

/// Growing mode of flat LCDM normalised to D -> a at early times, by its hypergeometric form
/// D = a 2F1(1/3, 1; 11/6; -a^3 Omega_L / Omega_m): independent of the generator's quadrature.
/// The series converges for a^3 Omega_L / Omega_m < 1.
double HypergeometricGrowth(double a, double omegaMatter)
{
  const double z = -a * a * a * (1.0 - omegaMatter) / omegaMatter;
  double term = 1.0;
  double sum = 1.0;
  for (int n = 0; n < 2000 && std::abs(term) > 1e-18; ++n)
  {
    term *= (1.0 / 3.0 + n) * (1.0 + n) / ((11.0 / 6.0 + n) * (1.0 + n)) * z;
    sum += term;
  }
  return a * sum;
}

/// Eisenstein & Hu 1998 eqs. 29-31, the "no wiggle" shape fit, k in h/Mpc.
double NoWiggleTransfer(
  double kHOverMpc, double omegaMatter, double omegaBaryon, double h, double tcmb)
{
  const double omhh = omegaMatter * h * h;
  const double fb = omegaBaryon / omegaMatter;
  const double obhh = omhh * fb;
  const double theta = tcmb / 2.7;
  const double s = 44.5 * std::log(9.83 / omhh) / std::sqrt(1.0 + 10.0 * std::pow(obhh, 0.75));
  const double alphaGamma =
    1.0 - 0.328 * std::log(431.0 * omhh) * fb + 0.38 * std::log(22.3 * omhh) * fb * fb;
  const double k = kHOverMpc * h;
  const double gammaEff =
    omegaMatter * h * (alphaGamma + (1.0 - alphaGamma) / (1.0 + std::pow(0.43 * k * s, 4)));
  const double q = kHOverMpc * theta * theta / gammaEff;
  const double l0 = std::log(2.0 * std::exp(1.0) + 1.8 * q);
  const double c0 = 14.2 + 731.0 / (1.0 + 62.5 * q);
  return l0 / (l0 + c0 * q * q);
}

/// Full 3-D DFT (FFTW's sign, unnormalised) of a real n^3 field, by three passes of plain
/// 1-D DFTs: O(n^4), independent of FFTW, fast enough for n <= 64.
std::vector<std::complex<double>> DiscreteFourierTransform(const std::vector<double>& field, int n)
{
  std::vector<std::complex<double>> twiddle(n);
  for (int m = 0; m < n; ++m)
  {
    twiddle[m] = std::polar(1.0, -TwoPi * m / n);
  }
  std::vector<std::complex<double>> data(field.begin(), field.end());
  std::vector<std::complex<double>> line(n);
  const std::size_t strides[3] = { std::size_t(n) * n, std::size_t(n), 1 };
  for (int axis = 0; axis < 3; ++axis)
  {
    const std::size_t stride = strides[axis];
    for (std::size_t start = 0; start < data.size(); ++start)
    {
      if ((start / stride) % n != 0)
      {
        continue; // not the first element of a line along this axis
      }
      for (int k = 0; k < n; ++k)
      {
        std::complex<double> sum = 0.0;
        for (int j = 0; j < n; ++j)
        {
          sum += data[start + j * stride] * twiddle[(std::size_t(j) * k) % n];
        }
        line[k] = sum;
      }
      for (int k = 0; k < n; ++k)
      {
        data[start + k * stride] = line[k];
      }
    }
  }
  return data;
}

int WaveNumber(int m, int n)
{
  return 2 * m <= n ? m : m - n;
}

bool IsNyquist(int m, int n)
{
  return n % 2 == 0 && 2 * m == n;
}

double MinimumImage(double d, double boxSize)
{
  return d - boxSize * std::round(d / boxSize);
}

/// psi = (x - q) / D per particle and axis, minimum image, as n^3 fields.
std::vector<std::vector<double>> Displacements(
  const darksheet::ParticleSet& particles, int n, double boxSize)
{
  std::vector<std::vector<double>> psi(3, std::vector<double>(particles.Size()));
  for (int i = 0; i < n; ++i)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int k = 0; k < n; ++k)
      {
        const std::size_t index = (std::size_t(i) * n + j) * n + k;
        const int lattice[3] = { i, j, k };
        for (int axis = 0; axis < 3; ++axis)
        {
          const double q = lattice[axis] * boxSize / n;
          psi[axis][index] = MinimumImage(particles.Positions[index][axis] - q, boxSize);
        }
      }
    }
  }
  return psi;
}

// ---------------------------------------------------------------------------------------------
// Background and growth

TEST(ZeldovichCosmology, EinsteinDeSitterLimits)
{
  const FlatLambdaCDM eds(1.0);
  for (double a : { 0.01, 0.1, 0.5, 1.0, 2.0 })
  {
    EXPECT_NEAR(eds.GrowthFactor(a) / a, 1.0, 1e-12) << "a = " << a;
    EXPECT_NEAR(eds.GrowthRate(a), 1.0, 1e-12) << "a = " << a;
    EXPECT_NEAR(eds.E(a), std::pow(a, -1.5), 1e-12 * std::pow(a, -1.5));
  }
  EXPECT_NEAR(eds.GrowthSuppressionToday(), 1.0, 1e-12);
}

TEST(ZeldovichCosmology, HubbleInCodeUnits)
{
  const FlatLambdaCDM cosmology(0.3);
  EXPECT_DOUBLE_EQ(cosmology.Hubble(1.0), 0.1);
  EXPECT_NEAR(cosmology.Hubble(0.5), 0.1 * std::sqrt(0.3 * 8.0 + 0.7), 1e-15);
  EXPECT_NEAR(cosmology.OmegaMatterAt(1.0), 0.3, 1e-15);
}

TEST(ZeldovichCosmology, GrowthFactorMatchesHypergeometricForm)
{
  for (double omegaMatter : { 0.25, 0.3, 0.5 })
  {
    const FlatLambdaCDM cosmology(omegaMatter);
    EXPECT_DOUBLE_EQ(cosmology.GrowthFactor(1.0), 1.0);
    const double reference = 0.6;
    for (double a : { 0.01, 0.1, 0.3, 0.5 })
    {
      const double expected =
        HypergeometricGrowth(a, omegaMatter) / HypergeometricGrowth(reference, omegaMatter);
      const double actual = cosmology.GrowthFactor(a) / cosmology.GrowthFactor(reference);
      EXPECT_NEAR(actual / expected, 1.0, 1e-10) << "Omega_m = " << omegaMatter << ", a = " << a;
    }
  }
}

TEST(ZeldovichCosmology, GrowthSuppressionMatchesCarrollPressTurner)
{
  const double omegaMatter = 0.3;
  const double omegaLambda = 0.7;
  const FlatLambdaCDM cosmology(omegaMatter);
  // Carroll, Press & Turner (1992) fit, good to about 1%.
  const double fit = 2.5 * omegaMatter /
    (std::pow(omegaMatter, 4.0 / 7.0) - omegaLambda +
      (1.0 + omegaMatter / 2.0) * (1.0 + omegaLambda / 70.0));
  EXPECT_NEAR(cosmology.GrowthSuppressionToday() / fit, 1.0, 0.01);
  // Early on the growing mode is D = a / g(1) with D(1) = 1.
  const double a = 1e-3;
  EXPECT_NEAR(cosmology.GrowthFactor(a) / a * cosmology.GrowthSuppressionToday(), 1.0, 1e-8);
}

TEST(ZeldovichCosmology, GrowthRateIsLogarithmicDerivative)
{
  const FlatLambdaCDM cosmology(0.3);
  const double step = 1e-4;
  for (double a : { 0.1, 0.5, 1.0, 1.5 })
  {
    const double numerical = (std::log(cosmology.GrowthFactor(a * std::exp(step))) -
                               std::log(cosmology.GrowthFactor(a * std::exp(-step)))) /
      (2.0 * step);
    EXPECT_NEAR(cosmology.GrowthRate(a), numerical, 1e-8) << "a = " << a;
  }
}

TEST(ZeldovichCosmology, GrowthRateMatchesOmegaToTheGamma)
{
  // f = Omega_m(a)^gamma with gamma = 0.55 (Linder 2005) within 1% for Omega_m >= 0.25 (at
  // Omega_m = 0.2 today gamma is 0.558, 1.3% off), and gamma -> 6/11 in the matter era.
  for (double omegaMatter : { 0.25, 0.3, 0.5 })
  {
    const FlatLambdaCDM cosmology(omegaMatter);
    for (double a : { 0.2, 0.5, 1.0 })
    {
      const double approximation = std::pow(cosmology.OmegaMatterAt(a), 0.55);
      EXPECT_NEAR(cosmology.GrowthRate(a) / approximation, 1.0, 0.01)
        << "Omega_m = " << omegaMatter << ", a = " << a;
    }
    const double early = 0.05;
    const double gamma =
      std::log(cosmology.GrowthRate(early)) / std::log(cosmology.OmegaMatterAt(early));
    EXPECT_NEAR(gamma, 6.0 / 11.0, 1e-3) << "Omega_m = " << omegaMatter;
  }
  EXPECT_NEAR(FlatLambdaCDM(0.3).GrowthRate(1.0), 0.5128, 1e-4); // gamma = 0.5547
}

// ---------------------------------------------------------------------------------------------
// Eisenstein & Hu transfer function and the normalised spectrum

TEST(ZeldovichTransfer, LargeScaleLimitAndDecrease)
{
  const EisensteinHuTransfer transfer(0.3, 0.045, 0.7, 2.7255);
  EXPECT_NEAR(transfer(1e-6), 1.0, 1e-5);
  EXPECT_NEAR(transfer(1e-4), 1.0, 1e-3);
  double previous = transfer(1e-4);
  for (double lnK = std::log(1e-4); lnK < std::log(100.0); lnK += 0.5)
  {
    const double current = transfer(std::exp(lnK + 0.5));
    EXPECT_LT(current, previous) << "k = " << std::exp(lnK + 0.5) << " h/Mpc";
    EXPECT_GT(current, 0.0);
    previous = current;
  }
}

TEST(ZeldovichTransfer, SoundHorizonMatchesApproximateFit)
{
  const double omegaMatter = 0.3;
  const double omegaBaryon = 0.045;
  const double h = 0.7;
  const EisensteinHuTransfer transfer(omegaMatter, omegaBaryon, h, 2.7255);
  const double omhh = omegaMatter * h * h;
  const double obhh = omegaBaryon * h * h;
  // EH98 eq. 26, which they quote as good to 2% of eq. 6.
  const double fit = 44.5 * std::log(9.83 / omhh) / std::sqrt(1.0 + 10.0 * std::pow(obhh, 0.75));
  EXPECT_NEAR(transfer.SoundHorizon() / fit, 1.0, 0.02);
}

TEST(ZeldovichTransfer, ApproachesZeroBaryonFit)
{
  const double omegaMatter = 0.3;
  const double h = 0.7;
  const double tcmb = 2.7255;
  const EisensteinHuTransfer tinyBaryons(omegaMatter, 1e-7, h, tcmb);
  const EisensteinHuTransfer noBaryons(omegaMatter, 0.0, h, tcmb);
  double worst = 0.0;
  for (double lnK = std::log(1e-4); lnK <= std::log(50.0); lnK += 0.1)
  {
    const double k = std::exp(lnK);
    EXPECT_NEAR(tinyBaryons(k) / noBaryons(k), 1.0, 1e-5) << "k = " << k << " h/Mpc";
    const double zeroBaryonFit = EisensteinHuTransfer::ZeroBaryon(k, omegaMatter, h, tcmb);
    worst = std::max(worst, std::abs(tinyBaryons(k) / zeroBaryonFit - 1.0));
  }
  // Eqs. 16-24 and eq. 29 are separate fits to the same CDM transfer function.
  EXPECT_LT(worst, 0.01);
}

TEST(ZeldovichTransfer, WigglesAroundNoWiggleShape)
{
  const double omegaMatter = 0.3;
  const double omegaBaryon = 0.045;
  const double h = 0.7;
  const double tcmb = 2.7255;
  const EisensteinHuTransfer transfer(omegaMatter, omegaBaryon, h, tcmb);
  double smallest = 1.0;
  double largest = 1.0;
  for (double lnK = std::log(1e-3); lnK <= std::log(10.0); lnK += 0.01)
  {
    const double k = std::exp(lnK);
    const double ratio = transfer(k) / NoWiggleTransfer(k, omegaMatter, omegaBaryon, h, tcmb);
    smallest = std::min(smallest, ratio);
    largest = std::max(largest, ratio);
  }
  // Baryon acoustic oscillations of a few per cent about the smooth shape, nothing more.
  EXPECT_GT(largest, 1.01);
  EXPECT_LT(smallest, 0.99);
  EXPECT_LT(largest, 1.08);
  EXPECT_GT(smallest, 0.92);
}

TEST(ZeldovichTransfer, SigmaEightNormalisation)
{
  ZeldovichParameters parameters;
  const LinearPowerSpectrumModel spectrum(parameters.OmegaMatter, parameters.OmegaBaryon,
    parameters.HubbleParam, parameters.TCMB, parameters.SpectralIndex, parameters.Sigma8);
  EXPECT_NEAR(spectrum.Sigma(8000.0), parameters.Sigma8, 1e-12);

  // Independent check: the trapezoid rule in ln k with a fine step, in code units.
  for (double radius : { 8000.0, 20000.0 })
  {
    const double step = 1e-3;
    double sum = 0.0;
    for (double lnK = std::log(1e-5 / radius); lnK <= std::log(1e4 / radius); lnK += step)
    {
      const double k = std::exp(lnK);
      const double window = LinearPowerSpectrumModel::TopHatWindow(k * radius);
      sum += k * k * k * spectrum(k) * window * window * step;
    }
    const double sigma = std::sqrt(sum / (2.0 * Pi * Pi));
    EXPECT_NEAR(sigma / spectrum.Sigma(radius), 1.0, 1e-6) << "R = " << radius << " kpc/h";
  }
  EXPECT_LT(spectrum.Sigma(20000.0), spectrum.Sigma(8000.0));

  // Order of magnitude in code units: P(0.1 h/Mpc) is several thousand (Mpc/h)^3.
  const double p = darksheet::LinearPowerSpectrum(1e-4, parameters);
  EXPECT_GT(p, 3e12);
  EXPECT_LT(p, 1e13);
  EXPECT_DOUBLE_EQ(p, spectrum(1e-4));
}

TEST(ZeldovichTransfer, TopHatWindowSeries)
{
  for (double x : { 1e-3, 5e-3, 0.0099, 0.0101, 0.02 })
  {
    const double direct = 3.0 * (std::sin(x) - x * std::cos(x)) / (x * x * x);
    EXPECT_NEAR(LinearPowerSpectrumModel::TopHatWindow(x), direct, 1e-8) << "x = " << x;
  }
  EXPECT_DOUBLE_EQ(LinearPowerSpectrumModel::TopHatWindow(0.0), 1.0);
}

// ---------------------------------------------------------------------------------------------
// The Gaussian random field

TEST(ZeldovichField, PowerSpectrumMatchesInput)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 64;
  parameters.BoxSize = 200000.0;
  const int n = parameters.GridSize;
  const double boxSize = parameters.BoxSize;
  const std::vector<double> delta = darksheet::GenerateLinearDensityField(parameters);
  ASSERT_EQ(delta.size(), std::size_t(n) * n * n);
  const std::vector<std::complex<double>> modes = DiscreteFourierTransform(delta, n);

  const LinearPowerSpectrumModel spectrum(parameters.OmegaMatter, parameters.OmegaBaryon,
    parameters.HubbleParam, parameters.TCMB, parameters.SpectralIndex, parameters.Sigma8);
  const double volume = boxSize * boxSize * boxSize;
  const double cells = static_cast<double>(delta.size());
  const double kf = TwoPi / boxSize;

  // Per spherical shell of width kf: mean over modes of P_measured / P_input, each term an
  // exponential deviate of mean 1, with k and -k equal (real field).
  const int bins = n / 2;
  std::vector<double> ratioSum(bins + 1, 0.0);
  std::vector<double> modeCount(bins + 1, 0.0);
  double excludedPower = 0.0;
  for (int i = 0; i < n; ++i)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int k = 0; k < n; ++k)
      {
        const std::complex<double> mode = modes[(std::size_t(i) * n + j) * n + k];
        const double measured = volume * std::norm(mode) / (cells * cells);
        const int m[3] = { WaveNumber(i, n), WaveNumber(j, n), WaveNumber(k, n) };
        const double length = std::sqrt(double(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]));
        if (IsNyquist(i, n) || IsNyquist(j, n) || IsNyquist(k, n) || length == 0.0)
        {
          excludedPower += measured;
          continue;
        }
        const int bin = static_cast<int>(std::floor(length + 0.5));
        if (bin > bins)
        {
          continue;
        }
        ratioSum[bin] += measured / spectrum(kf * length);
        modeCount[bin] += 1.0;
      }
    }
  }
  EXPECT_LT(excludedPower, 1e-20 * spectrum(kf)) << "k = 0 or Nyquist modes not zero";

  double chiSquared = 0.0;
  int degreesOfFreedom = 0;
  for (int bin = 1; bin <= bins; ++bin)
  {
    ASSERT_GT(modeCount[bin], 0.0);
    const double ratio = ratioSum[bin] / modeCount[bin];
    const double sigma = std::sqrt(2.0 / modeCount[bin]);
    EXPECT_LT(std::abs(ratio - 1.0), 4.5 * sigma)
      << "bin " << bin << ": P_measured / P_input = " << ratio << " over " << modeCount[bin]
      << " modes";
    chiSquared += (ratio - 1.0) * (ratio - 1.0) / (sigma * sigma);
    ++degreesOfFreedom;
  }
  EXPECT_LT(chiSquared / degreesOfFreedom, 2.0);
  RecordProperty("ChiSquared", std::to_string(chiSquared));
  std::printf("power spectrum: chi^2 = %.3f for %d bins\n", chiSquared, degreesOfFreedom);
}

TEST(ZeldovichField, DeterministicPerSeed)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 16;
  const darksheet::ParticleSet first = darksheet::GenerateZeldovich(parameters);
  const darksheet::ParticleSet second = darksheet::GenerateZeldovich(parameters);
  ASSERT_EQ(first.Size(), second.Size());
  const std::size_t bytes = first.Size() * sizeof(glm::vec3);
  EXPECT_EQ(std::memcmp(first.Positions.data(), second.Positions.data(), bytes), 0);
  EXPECT_EQ(std::memcmp(first.Velocities.data(), second.Velocities.data(), bytes), 0);
  EXPECT_EQ(darksheet::GenerateLinearDensityField(parameters),
    darksheet::GenerateLinearDensityField(parameters));

  parameters.Seed = 43;
  const darksheet::ParticleSet other = darksheet::GenerateZeldovich(parameters);
  EXPECT_NE(std::memcmp(first.Positions.data(), other.Positions.data(), bytes), 0);
  EXPECT_NE(std::memcmp(first.Velocities.data(), other.Velocities.data(), bytes), 0);
}

TEST(ZeldovichField, OddGridSize)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 5;
  const std::vector<double> delta = darksheet::GenerateLinearDensityField(parameters);
  ASSERT_EQ(delta.size(), 125u);
  double mean = 0.0;
  double variance = 0.0;
  for (double value : delta)
  {
    ASSERT_TRUE(std::isfinite(value));
    mean += value / 125.0;
    variance += value * value / 125.0;
  }
  EXPECT_NEAR(mean, 0.0, 1e-12 * std::sqrt(variance)); // no k = 0 mode
  EXPECT_GT(variance, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Particles

TEST(ZeldovichParticles, LayoutAndHeader)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 8;
  parameters.ScaleFactor = 0.25;
  const darksheet::ParticleSet particles = darksheet::GenerateZeldovich(parameters);
  const int n = parameters.GridSize;
  ASSERT_EQ(particles.Size(), std::size_t(n) * n * n);
  ASSERT_EQ(particles.Velocities.size(), particles.Size());
  ASSERT_EQ(particles.IDs.size(), particles.Size());
  EXPECT_TRUE(particles.Masses.empty());
  for (std::size_t index = 0; index < particles.Size(); ++index)
  {
    EXPECT_EQ(particles.IDs[index], index + 1);
    for (int axis = 0; axis < 3; ++axis)
    {
      const float x = particles.Positions[index][axis];
      EXPECT_GE(x, 0.0f);
      EXPECT_LT(static_cast<double>(x), parameters.BoxSize);
    }
  }
  for (double edge : particles.BoxSize)
  {
    EXPECT_EQ(edge, parameters.BoxSize);
  }
  EXPECT_DOUBLE_EQ(particles.ScaleFactor, 0.25);
  EXPECT_DOUBLE_EQ(particles.Redshift, 3.0);
  EXPECT_DOUBLE_EQ(particles.Cosmo.OmegaMatter, 0.3);
  EXPECT_DOUBLE_EQ(particles.Cosmo.OmegaLambda, 0.7);
  EXPECT_DOUBLE_EQ(particles.Cosmo.HubbleParam, 0.7);
  EXPECT_EQ(particles.CodeUnits.LengthName, "kpc/h");
  const double expectedMass = 0.3 * 2.77536627e-8 * std::pow(parameters.BoxSize, 3) / (n * n * n);
  EXPECT_NEAR(particles.ParticleMass / expectedMass, 1.0, 1e-14);
  EXPECT_NE(particles.SourceDescription.find("n=8, seed=42"), std::string::npos)
    << particles.SourceDescription;

  parameters.ParticleMassOverride = 2.5;
  EXPECT_DOUBLE_EQ(darksheet::GenerateZeldovich(parameters).ParticleMass, 2.5);
}

TEST(ZeldovichParticles, DisplacementIsInverseDivergenceOfDensity)
{
  // delta = -div psi, checked mode by mode: delta_k = -i k . psi_k.
  ZeldovichParameters parameters;
  parameters.GridSize = 32;
  parameters.BoxSize = 200000.0;
  parameters.ScaleFactor = 1.0; // D = 1: the positions hold psi itself
  const int n = parameters.GridSize;
  const darksheet::ParticleSet particles = darksheet::GenerateZeldovich(parameters);
  const std::vector<std::vector<double>> psi = Displacements(particles, n, parameters.BoxSize);
  const std::vector<std::complex<double>> deltaModes =
    DiscreteFourierTransform(darksheet::GenerateLinearDensityField(parameters), n);
  std::vector<std::vector<std::complex<double>>> psiModes;
  for (const std::vector<double>& component : psi)
  {
    psiModes.push_back(DiscreteFourierTransform(component, n));
  }

  const double kf = TwoPi / parameters.BoxSize;
  double errorNorm = 0.0;
  double norm = 0.0;
  double predictedMeanSquare = 0.0;
  double predictedVariance = 0.0;
  const LinearPowerSpectrumModel spectrum(parameters.OmegaMatter, parameters.OmegaBaryon,
    parameters.HubbleParam, parameters.TCMB, parameters.SpectralIndex, parameters.Sigma8);
  const double volume = std::pow(parameters.BoxSize, 3);
  for (int i = 0; i < n; ++i)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int k = 0; k < n; ++k)
      {
        if (IsNyquist(i, n) || IsNyquist(j, n) || IsNyquist(k, n))
        {
          continue;
        }
        const std::size_t index = (std::size_t(i) * n + j) * n + k;
        const double m[3] = { double(WaveNumber(i, n)), double(WaveNumber(j, n)),
          double(WaveNumber(k, n)) };
        std::complex<double> divergence = 0.0;
        for (int axis = 0; axis < 3; ++axis)
        {
          divergence += std::complex<double>(0.0, kf * m[axis]) * psiModes[axis][index];
        }
        errorNorm += std::norm(-divergence - deltaModes[index]);
        norm += std::norm(deltaModes[index]);
        const double k2 = kf * kf * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        if (k2 > 0.0)
        {
          const double weight = spectrum(std::sqrt(k2)) / (volume * k2);
          predictedMeanSquare += weight;
          predictedVariance += 2.0 * weight * weight;
        }
      }
    }
  }
  EXPECT_LT(std::sqrt(errorNorm / norm), 1e-4);

  // rms displacement against the input spectrum, within cosmic variance.
  double meanSquare = 0.0;
  for (const std::vector<double>& component : psi)
  {
    for (double value : component)
    {
      meanSquare += value * value / static_cast<double>(component.size());
    }
  }
  EXPECT_LT(std::abs(meanSquare - predictedMeanSquare), 4.5 * std::sqrt(predictedVariance))
    << "rms displacement " << std::sqrt(meanSquare) << " kpc/h, expected "
    << std::sqrt(predictedMeanSquare);
}

TEST(ZeldovichParticles, VelocitiesProportionalToDisplacements)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 16;
  parameters.BoxSize = 200000.0;
  parameters.ScaleFactor = 0.5;
  const int n = parameters.GridSize;
  const darksheet::ParticleSet particles = darksheet::GenerateZeldovich(parameters);
  const std::vector<std::vector<double>> displacement =
    Displacements(particles, n, parameters.BoxSize);

  const FlatLambdaCDM cosmology(parameters.OmegaMatter);
  const double a = parameters.ScaleFactor;
  const double factor = a * cosmology.Hubble(a) * cosmology.GrowthRate(a);
  // Positions are floats near 2e5 kpc/h: half an ulp is 0.008 kpc/h.
  const double positionRounding = 0.008;
  double largest = 0.0;
  for (int axis = 0; axis < 3; ++axis)
  {
    for (std::size_t index = 0; index < particles.Size(); ++index)
    {
      const double velocity = particles.Velocities[index][axis];
      const double expected = factor * displacement[axis][index];
      ASSERT_NEAR(velocity, expected, factor * positionRounding + 1e-6 * std::abs(velocity))
        << "particle " << index << ", axis " << axis;
      largest = std::max(largest, std::abs(velocity));
    }
  }
  EXPECT_GT(largest, 10.0); // km/s: the check above is not trivially about zeros
}

// ---------------------------------------------------------------------------------------------
// The pancake

double PancakeMap(double q, double amplitude, double boxSize)
{
  return q - amplitude * boxSize / TwoPi * std::sin(TwoPi * q / boxSize);
}

TEST(ZeldovichPancake, MeanDensityIntegratesToOne)
{
  const double boxSize = 100000.0;
  for (double amplitude : { 0.5, 2.0, 5.0 })
  {
    const int bins = 1000;
    double mass = 0.0;
    for (int bin = 0; bin < bins; ++bin)
    {
      const double x0 = boxSize * bin / bins;
      const double x1 = boxSize * (bin + 1) / bins;
      mass += darksheet::PancakeMeanDensity(x0, x1, amplitude, boxSize) * (x1 - x0) / boxSize;
    }
    EXPECT_NEAR(mass, 1.0, 1e-10) << "A = " << amplitude;
    // The whole box in one interval, and one that wraps, and one longer than the box.
    EXPECT_NEAR(darksheet::PancakeMeanDensity(0.0, boxSize, amplitude, boxSize), 1.0, 1e-12);
    EXPECT_NEAR(
      darksheet::PancakeMeanDensity(-0.3 * boxSize, 0.7 * boxSize, amplitude, boxSize), 1.0, 1e-12);
    EXPECT_NEAR(
      darksheet::PancakeMeanDensity(0.2 * boxSize, 3.2 * boxSize, amplitude, boxSize), 1.0, 1e-12);
  }
}

TEST(ZeldovichPancake, SingleStreamDensity)
{
  const double boxSize = 100000.0;
  const double amplitude = 0.5;
  for (double q : { 0.0, 1234.5, 25000.0, 50000.0, 77777.0, 99999.0 })
  {
    const double x = PancakeMap(q, amplitude, boxSize);
    const std::vector<double> streams = darksheet::PancakeStreams(x, amplitude, boxSize);
    ASSERT_EQ(streams.size(), 1u) << "x = " << x;
    EXPECT_NEAR(streams[0], q, 1e-13 * boxSize);
    const double expected = 1.0 / (1.0 - amplitude * std::cos(TwoPi * q / boxSize));
    EXPECT_NEAR(darksheet::PancakeDensity(x, amplitude, boxSize) / expected, 1.0, 1e-12);
  }
}

TEST(ZeldovichPancake, ThreeStreamsBetweenCaustics)
{
  const double boxSize = 100000.0;
  const double amplitude = 2.0;
  // Caustics where cos(2 pi q / L) = 1/A, at x = +-(sqrt(A^2 - 1) - arccos(1/A)) L / 2 pi.
  const double caustic =
    (std::sqrt(amplitude * amplitude - 1.0) - std::acos(1.0 / amplitude)) * boxSize / TwoPi;
  for (double x : { 0.0, 0.3 * caustic, -0.9 * caustic + boxSize })
  {
    const std::vector<double> streams = darksheet::PancakeStreams(x, amplitude, boxSize);
    ASSERT_EQ(streams.size(), 3u) << "x = " << x;
    double density = 0.0;
    for (double q : streams)
    {
      EXPECT_GE(q, 0.0);
      EXPECT_LT(q, boxSize);
      EXPECT_NEAR(
        MinimumImage(PancakeMap(q, amplitude, boxSize) - x, boxSize), 0.0, 1e-10 * boxSize);
      density += 1.0 / std::abs(1.0 - amplitude * std::cos(TwoPi * q / boxSize));
    }
    EXPECT_NEAR(darksheet::PancakeDensity(x, amplitude, boxSize) / density, 1.0, 1e-12);
  }
  for (double x : { 1.1 * caustic, 0.5 * boxSize, boxSize - 1.1 * caustic })
  {
    EXPECT_EQ(darksheet::PancakeStreams(x, amplitude, boxSize).size(), 1u) << "x = " << x;
  }
}

TEST(ZeldovichPancake, MeanDensityOfTinyIntervalIsDensity)
{
  const double boxSize = 100000.0;
  for (double amplitude : { 0.5, 2.0, 5.0 })
  {
    for (double x : { 1000.0, 5000.0, 31000.0, 50000.0, 93000.0 })
    {
      const double density = darksheet::PancakeDensity(x, amplitude, boxSize);
      const double halfWidth = 1e-6 * boxSize;
      const double mean =
        darksheet::PancakeMeanDensity(x - halfWidth, x + halfWidth, amplitude, boxSize);
      EXPECT_NEAR(mean / density, 1.0, 1e-6) << "A = " << amplitude << ", x = " << x;
    }
  }
}

TEST(ZeldovichPancake, MeanDensityIsIntegralOfDensity)
{
  // Away from caustics the density is smooth: Simpson's rule must agree with the exact mean.
  const double boxSize = 100000.0;
  const double amplitude = 2.0;
  const double x0 = 0.3 * boxSize;
  const double x1 = 0.6 * boxSize;
  const int intervals = 2000;
  double sum = 0.0;
  for (int i = 0; i <= intervals; ++i)
  {
    const double weight = (i == 0 || i == intervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    sum += weight * darksheet::PancakeDensity(x0 + (x1 - x0) * i / intervals, amplitude, boxSize);
  }
  const double simpson = sum / (3.0 * intervals);
  EXPECT_NEAR(darksheet::PancakeMeanDensity(x0, x1, amplitude, boxSize) / simpson, 1.0, 1e-10);
  // Across a caustic the mean stays finite although the density diverges there.
  const double across =
    darksheet::PancakeMeanDensity(-0.2 * boxSize, 0.2 * boxSize, amplitude, boxSize);
  EXPECT_TRUE(std::isfinite(across));
  EXPECT_GT(across, 1.0);
}

TEST(ZeldovichPancake, ParticlesFollowTheMap)
{
  darksheet::PancakeParameters parameters;
  parameters.GridSize = 16;
  parameters.Amplitude = 2.0;
  parameters.ScaleFactor = 0.5;
  const darksheet::ParticleSet particles = darksheet::GeneratePancake(parameters);
  const int n = parameters.GridSize;
  const double boxSize = parameters.BoxSize;
  ASSERT_EQ(particles.Size(), std::size_t(n) * n * n);
  const FlatLambdaCDM cosmology(parameters.OmegaMatter);
  const double a = parameters.ScaleFactor;
  const double factor = a * cosmology.Hubble(a) * cosmology.GrowthRate(a);
  for (int i = 0; i < n; ++i)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int k = 0; k < n; ++k)
      {
        const std::size_t index = (std::size_t(i) * n + j) * n + k;
        const double q[3] = { i * boxSize / n, j * boxSize / n, k * boxSize / n };
        const double x = PancakeMap(q[0], parameters.Amplitude, boxSize);
        const glm::vec3& position = particles.Positions[index];
        EXPECT_NEAR(MinimumImage(position.x - x, boxSize), 0.0, 0.01);
        EXPECT_GE(position.x, 0.0f);
        EXPECT_LT(static_cast<double>(position.x), boxSize);
        EXPECT_FLOAT_EQ(position.y, static_cast<float>(q[1]));
        EXPECT_FLOAT_EQ(position.z, static_cast<float>(q[2]));
        EXPECT_NEAR(particles.Velocities[index].x, factor * (x - q[0]), 1e-5 * factor * boxSize);
        EXPECT_EQ(particles.Velocities[index].y, 0.0f);
        EXPECT_EQ(particles.Velocities[index].z, 0.0f);
        EXPECT_EQ(particles.IDs[index], index + 1);
      }
    }
  }
  EXPECT_DOUBLE_EQ(particles.ParticleMass, parameters.ParticleMass);
  EXPECT_DOUBLE_EQ(particles.Redshift, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Bad parameters

TEST(ZeldovichErrors, BadParametersThrow)
{
  auto generate = [](void (*change)(ZeldovichParameters&))
  {
    ZeldovichParameters parameters;
    parameters.GridSize = 4;
    change(parameters);
    return darksheet::GenerateZeldovich(parameters);
  };
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.GridSize = 1; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.BoxSize = 0.0; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.BoxSize = -1.0; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.BoxSize = NAN; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.ScaleFactor = 0.0; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.Sigma8 = 0.0; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.OmegaMatter = 0.0; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.OmegaMatter = 1.2; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.OmegaBaryon = 0.3; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.OmegaBaryon = -0.01; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.HubbleParam = 0.0; }), darksheet::Error);
  EXPECT_THROW(generate([](ZeldovichParameters& p) { p.TCMB = 0.0; }), darksheet::Error);
  EXPECT_THROW(
    generate([](ZeldovichParameters& p) { p.ParticleMassOverride = -1.0; }), darksheet::Error);
  EXPECT_NO_THROW(generate([](ZeldovichParameters& p) { p.OmegaBaryon = 0.0; }));

  ZeldovichParameters parameters;
  parameters.GridSize = 1;
  EXPECT_THROW(darksheet::GenerateLinearDensityField(parameters), darksheet::Error);
  EXPECT_THROW(FlatLambdaCDM(0.3).GrowthFactor(0.0), darksheet::Error);

  darksheet::PancakeParameters pancake;
  pancake.GridSize = 1;
  EXPECT_THROW(darksheet::GeneratePancake(pancake), darksheet::Error);
  pancake.GridSize = 4;
  pancake.BoxSize = 0.0;
  EXPECT_THROW(darksheet::GeneratePancake(pancake), darksheet::Error);
  EXPECT_THROW(darksheet::PancakeDensity(0.0, 2.0, -1.0), darksheet::Error);
  EXPECT_THROW(darksheet::PancakeDensity(0.0, NAN, 1.0), darksheet::Error);
  EXPECT_THROW(darksheet::PancakeMeanDensity(1.0, 1.0, 2.0, 10.0), darksheet::Error);
  EXPECT_THROW(darksheet::PancakeMeanDensity(2.0, 1.0, 2.0, 10.0), darksheet::Error);
}

} // namespace
