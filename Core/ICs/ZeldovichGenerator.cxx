#include "Core/ICs/ZeldovichGenerator.h"

#include "Core/Common/Error.h"
#include "Core/ICs/Cosmology.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <locale>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

namespace darksheet
{
namespace
{

constexpr double Pi = 3.14159265358979323846;
constexpr double TwoPi = 2.0 * Pi;
constexpr int MaximumGridSize = 4096;

// ---------------------------------------------------------------------------------------------
// Validation

void RequirePositiveFinite(double value, const char* what, const char* context)
{
  if (!(value > 0.0) || !std::isfinite(value))
  {
    throw Error(std::string(context) + ": " + what + " must be positive and finite, got " +
      std::to_string(value));
  }
}

void RequireGridSize(int n, const char* context)
{
  if (n < 2 || n > MaximumGridSize)
  {
    throw Error(std::string(context) + ": the grid size n must be in [2, " +
      std::to_string(MaximumGridSize) + "], got " + std::to_string(n));
  }
}

/// Checks the grid and output parameters; the cosmological ones are checked by the
/// cosmology classes, which the callers construct before any large allocation.
void ValidateZeldovich(const ZeldovichParameters& parameters)
{
  const char* context = "Zel'dovich generator";
  RequireGridSize(parameters.GridSize, context);
  RequirePositiveFinite(parameters.BoxSize, "the box size", context);
  RequirePositiveFinite(parameters.ScaleFactor, "the scale factor", context);
  if (!(parameters.ParticleMassOverride >= 0.0) || !std::isfinite(parameters.ParticleMassOverride))
  {
    throw Error(
      std::string(context) + ": the particle mass override must be 0 (derive it) or positive");
  }
}

LinearPowerSpectrumModel MakeSpectrum(const ZeldovichParameters& parameters)
{
  return LinearPowerSpectrumModel(parameters.OmegaMatter, parameters.OmegaBaryon,
    parameters.HubbleParam, parameters.TCMB, parameters.SpectralIndex, parameters.Sigma8);
}

// ---------------------------------------------------------------------------------------------
// Threads

/// Runs body(begin, end) on disjoint slices of [0, count) in parallel. Each index is computed
/// by exactly one thread, independently of the others, so results do not depend on the
/// number of threads.
template <typename Body>
void ParallelFor(std::size_t count, const Body& body)
{
  const std::size_t hardware = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t threads = std::min<std::size_t>({ hardware, 16, count });
  if (threads <= 1)
  {
    body(std::size_t(0), count);
    return;
  }
  const std::size_t chunk = (count + threads - 1) / threads;
  std::vector<std::thread> workers;
  for (std::size_t begin = 0; begin < count; begin += chunk)
  {
    workers.emplace_back(
      [&body, begin, chunk, count]() { body(begin, std::min(count, begin + chunk)); });
  }
  for (std::thread& worker : workers)
  {
    worker.join();
  }
}

// ---------------------------------------------------------------------------------------------
// Random numbers: our own, because std::normal_distribution differs between standard
// libraries and the field must be the same on every machine.

std::uint64_t SplitMix64(std::uint64_t& state)
{
  state += 0x9E3779B97F4A7C15ull;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// xoshiro256** (Blackman & Vigna), seeded through splitmix64 as its authors recommend.
class Xoshiro256StarStar
{
public:
  explicit Xoshiro256StarStar(std::uint64_t seed)
  {
    for (std::uint64_t& word : this->State)
    {
      word = SplitMix64(seed);
    }
  }

  std::uint64_t Next()
  {
    std::uint64_t* s = this->State;
    const std::uint64_t result = RotateLeft(s[1] * 5, 7) * 9;
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = RotateLeft(s[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double UniformClosedOpen() { return (this->Next() >> 11) * 0x1.0p-53; }

  /// Uniform in (0, 1]: safe to take the logarithm of.
  double UniformOpenClosed() { return ((this->Next() >> 11) + 1) * 0x1.0p-53; }

private:
  static std::uint64_t RotateLeft(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  std::uint64_t State[4];
};

/// Fills values[0, count) with independent standard normal deviates (Box-Muller).
void FillStandardNormal(Xoshiro256StarStar& generator, double* values, std::size_t count)
{
  for (std::size_t i = 0; i < count; i += 2)
  {
    const double radius = std::sqrt(-2.0 * std::log(generator.UniformOpenClosed()));
    const double angle = TwoPi * generator.UniformClosedOpen();
    values[i] = radius * std::cos(angle);
    if (i + 1 < count)
    {
      values[i + 1] = radius * std::sin(angle);
    }
  }
}

/// Unit white noise on the n^3 grid. Each x-slab i draws from its own stream, seeded from
/// (Seed, i), so the slabs can be filled in parallel and the result is still one fixed field.
void FillWhiteNoise(double* noise, int n, std::uint64_t seed)
{
  const std::size_t slabSize = std::size_t(n) * n;
  ParallelFor(std::size_t(n),
    [noise, slabSize, seed](std::size_t begin, std::size_t end)
    {
      for (std::size_t i = begin; i < end; ++i)
      {
        std::uint64_t slabSeed = seed ^ (0xD1B54A32D192ED03ull * (i + 1));
        Xoshiro256StarStar generator(SplitMix64(slabSeed));
        FillStandardNormal(generator, noise + i * slabSize, slabSize);
      }
    });
}

// ---------------------------------------------------------------------------------------------
// FFTW buffers and grids

struct FftwDeleter
{
  void operator()(void* pointer) const { fftw_free(pointer); }
};
using RealBuffer = std::unique_ptr<double[], FftwDeleter>;
using ComplexBuffer = std::unique_ptr<fftw_complex[], FftwDeleter>;

RealBuffer AllocateReal(std::size_t count)
{
  auto* pointer = static_cast<double*>(fftw_malloc(sizeof(double) * count));
  if (pointer == nullptr)
  {
    throw Error(
      "Zel'dovich generator: out of memory for " + std::to_string(count) + " grid values");
  }
  return RealBuffer(pointer);
}

ComplexBuffer AllocateComplex(std::size_t count)
{
  auto* pointer = static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * count));
  if (pointer == nullptr)
  {
    throw Error(
      "Zel'dovich generator: out of memory for " + std::to_string(count) + " Fourier modes");
  }
  return ComplexBuffer(pointer);
}

/// The n^3 real grid and its n * n * (n/2 + 1) half-complex Fourier grid.
struct FourierGrid
{
  int N;
  double BoxSize;
  std::size_t Cells;
  std::size_t ModesZ; ///< n/2 + 1 stored kz
  std::size_t Modes;

  FourierGrid(int n, double boxSize)
    : N(n)
    , BoxSize(boxSize)
    , Cells(std::size_t(n) * n * n)
    , ModesZ(std::size_t(n) / 2 + 1)
    , Modes(std::size_t(n) * n * (std::size_t(n) / 2 + 1))
  {
  }

  double FundamentalMode() const { return TwoPi / this->BoxSize; }

  /// Signed integer wave number of FFT index m: 0, 1, ..., n/2, -(n - 1)/2, ..., -1.
  int WaveNumber(std::size_t m) const
  {
    return 2 * m <= std::size_t(this->N) ? int(m) : int(m) - this->N;
  }

  /// Nyquist plane: k_i = pi n / L is its own negative, so no real field has a sine there.
  bool IsNyquist(std::size_t m) const { return this->N % 2 == 0 && 2 * m == std::size_t(this->N); }
};

/// Forward r2c transform, unnormalised (FFTW's convention: exp(-i k x)).
void ForwardTransform(const FourierGrid& grid, double* real, fftw_complex* modes)
{
  fftw_plan plan = fftw_plan_dft_r2c_3d(grid.N, grid.N, grid.N, real, modes, FFTW_ESTIMATE);
  fftw_execute(plan);
  fftw_destroy_plan(plan);
}

/// Backward c2r transform, unnormalised; destroys modes (as multi-dimensional c2r does).
void BackwardTransform(const FourierGrid& grid, fftw_complex* modes, double* real)
{
  fftw_plan plan = fftw_plan_dft_c2r_3d(grid.N, grid.N, grid.N, modes, real, FFTW_ESTIMATE);
  fftw_execute(plan);
  fftw_destroy_plan(plan);
}

/// Calls visit(modeIndex, mx, my, mz) for every stored Fourier mode, in parallel over x.
template <typename Visit>
void ForEachMode(const FourierGrid& grid, const Visit& visit)
{
  ParallelFor(std::size_t(grid.N),
    [&grid, &visit](std::size_t begin, std::size_t end)
    {
      for (std::size_t i = begin; i < end; ++i)
      {
        for (std::size_t j = 0; j < std::size_t(grid.N); ++j)
        {
          const std::size_t row = (i * grid.N + j) * grid.ModesZ;
          for (std::size_t k = 0; k < grid.ModesZ; ++k)
          {
            visit(row + k, i, j, k);
          }
        }
      }
    });
}

// ---------------------------------------------------------------------------------------------
// The Gaussian random field

/// Per |m|^2 = mx^2 + my^2 + mz^2 (integer, wave vector k = kf m), the factor that turns the
/// DFT of unit white noise into the DFT of delta divided by N: sqrt(P(k) / (V N)).
/// White noise has <|w_k|^2> = N, so the product has <|.|^2> = P/V and the unnormalised c2r
/// returns delta itself with <|DFT(delta)_k|^2> = N^2 P(k) / V. P depends on |m|^2 only, so
/// one spectrum evaluation per integer |m|^2 replaces one per mode.
std::vector<double> AmplitudeTable(
  const FourierGrid& grid, const LinearPowerSpectrumModel& spectrum)
{
  const std::size_t half = std::size_t(grid.N) / 2;
  std::vector<double> table(3 * half * half + 1, 0.0);
  const double volumeTimesCells =
    grid.BoxSize * grid.BoxSize * grid.BoxSize * static_cast<double>(grid.Cells);
  const double kf = grid.FundamentalMode();
  ParallelFor(table.size(),
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t m2 = std::max<std::size_t>(begin, 1); m2 < end; ++m2)
      {
        const double k = kf * std::sqrt(static_cast<double>(m2));
        table[m2] = std::sqrt(spectrum(k) / volumeTimesCells);
      }
    });
  return table;
}

/// DFT(delta)/N of the linear density at z = 0: k = 0 and the Nyquist planes are zero.
ComplexBuffer DensityModes(const FourierGrid& grid, const LinearPowerSpectrumModel& spectrum,
  std::uint64_t seed, double* scratchReal)
{
  FillWhiteNoise(scratchReal, grid.N, seed);
  ComplexBuffer modes = AllocateComplex(grid.Modes);
  ForwardTransform(grid, scratchReal, modes.get());

  const std::vector<double> amplitude = AmplitudeTable(grid, spectrum);
  fftw_complex* data = modes.get();
  ForEachMode(grid,
    [&grid, &amplitude, data](std::size_t index, std::size_t i, std::size_t j, std::size_t k)
    {
      const long long mx = grid.WaveNumber(i);
      const long long my = grid.WaveNumber(j);
      const long long mz = static_cast<long long>(k);
      const bool nyquist = grid.IsNyquist(i) || grid.IsNyquist(j) || grid.IsNyquist(k);
      const double factor = nyquist ? 0.0 : amplitude[mx * mx + my * my + mz * mz];
      data[index][0] *= factor;
      data[index][1] *= factor;
    });
  return modes;
}

/// psi_axis(k) = i k_axis / k^2 delta(k), so that delta = -div psi.
void DisplacementModes(
  const FourierGrid& grid, const fftw_complex* density, int axis, fftw_complex* displacement)
{
  const double kf = grid.FundamentalMode();
  ForEachMode(grid,
    [&grid, density, axis, displacement, kf](
      std::size_t index, std::size_t i, std::size_t j, std::size_t k)
    {
      const long long m[3] = { grid.WaveNumber(i), grid.WaveNumber(j), static_cast<long long>(k) };
      const long long m2 = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
      // The density is already zero at k = 0 and on the Nyquist planes.
      const double scale = m2 == 0 ? 0.0 : m[axis] / (kf * static_cast<double>(m2));
      displacement[index][0] = -scale * density[index][1];
      displacement[index][1] = scale * density[index][0];
    });
}

/// Wraps x into [0, L) such that also the float it is stored as is below L.
float WrapIntoBox(double x, double boxSize)
{
  double wrapped = x - boxSize * std::floor(x / boxSize);
  if (wrapped < 0.0)
  {
    wrapped += boxSize;
  }
  if (wrapped >= boxSize)
  {
    wrapped -= boxSize;
  }
  float stored = static_cast<float>(std::max(wrapped, 0.0));
  while (static_cast<double>(stored) >= boxSize)
  {
    stored = std::nextafter(stored, 0.0f);
  }
  return stored;
}

/// Allocates the particle arrays, sets the IDs (N-GenIC rule) and the unperturbed positions.
void InitialiseLagrangianGrid(ParticleSet& particles, int n, double boxSize)
{
  const std::size_t count = std::size_t(n) * n * n;
  particles.Positions.assign(count, glm::vec3(0.0f));
  particles.Velocities.assign(count, glm::vec3(0.0f));
  particles.IDs.resize(count);
  const double spacing = boxSize / n;
  ParallelFor(std::size_t(n),
    [&particles, n, spacing, boxSize](std::size_t begin, std::size_t end)
    {
      for (std::size_t i = begin; i < end; ++i)
      {
        for (std::size_t j = 0; j < std::size_t(n); ++j)
        {
          for (std::size_t k = 0; k < std::size_t(n); ++k)
          {
            const std::size_t index = (i * n + j) * n + k;
            particles.IDs[index] = index + 1;
            particles.Positions[index] = glm::vec3(WrapIntoBox(i * spacing, boxSize),
              WrapIntoBox(j * spacing, boxSize), WrapIntoBox(k * spacing, boxSize));
          }
        }
      }
    });
}

/// Sets component axis of positions (q + growth * psi) and velocities (velocityFactor * psi).
void ApplyDisplacement(ParticleSet& particles, const FourierGrid& grid, const double* psi, int axis,
  double growth, double velocityFactor)
{
  const int n = grid.N;
  const double spacing = grid.BoxSize / n;
  ParallelFor(std::size_t(n),
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t i = begin; i < end; ++i)
      {
        for (std::size_t j = 0; j < std::size_t(n); ++j)
        {
          for (std::size_t k = 0; k < std::size_t(n); ++k)
          {
            const std::size_t index = (i * n + j) * n + k;
            const std::size_t lattice[3] = { i, j, k };
            const double q = lattice[axis] * spacing;
            particles.Positions[index][axis] = WrapIntoBox(q + growth * psi[index], grid.BoxSize);
            particles.Velocities[index][axis] = static_cast<float>(velocityFactor * psi[index]);
          }
        }
      }
    });
}

std::string Describe(const ZeldovichParameters& p)
{
  std::ostringstream text;
  text.imbue(std::locale::classic());
  text << "Zel'dovich approximation, n=" << p.GridSize << ", seed=" << p.Seed
       << ", box=" << p.BoxSize << " kpc/h, a=" << p.ScaleFactor << ", sigma8=" << p.Sigma8
       << ", ns=" << p.SpectralIndex << ", Omega_m=" << p.OmegaMatter
       << ", Omega_b=" << p.OmegaBaryon << ", h=" << p.HubbleParam << ", Eisenstein & Hu 1998 P(k)";
  return text.str();
}

void SetHeader(ParticleSet& particles, double boxSize, double a, double omegaMatter, double h)
{
  particles.BoxSize[0] = particles.BoxSize[1] = particles.BoxSize[2] = boxSize;
  particles.ScaleFactor = a;
  particles.Redshift = 1.0 / a - 1.0;
  particles.Cosmo.OmegaMatter = omegaMatter;
  particles.Cosmo.OmegaLambda = 1.0 - omegaMatter;
  particles.Cosmo.HubbleParam = h;
}

// ---------------------------------------------------------------------------------------------
// The pancake in the phase u = 2 pi q / L, where the map is X(u) = u - A sin u and
// X(u + 2 pi) = X(u) + 2 pi.

double PancakeMap(double u, double amplitude)
{
  return u - amplitude * std::sin(u);
}

void ValidatePancakeShape(double amplitude, double boxSize)
{
  if (!std::isfinite(amplitude))
  {
    throw Error("Pancake: the amplitude must be finite");
  }
  RequirePositiveFinite(boxSize, "the box size", "Pancake");
}

/// The root of X(u) = target on [lo, hi] where X is monotone (rising when increasing) and
/// brackets target, by bisection down to adjacent doubles: robust also next to a caustic,
/// where X' -> 0 and Newton's method would not be.
double BisectPancakeRoot(double lo, double hi, bool increasing, double target, double amplitude)
{
  for (int iteration = 0; iteration < 200; ++iteration)
  {
    const double middle = lo + 0.5 * (hi - lo);
    if (middle <= lo || middle >= hi)
    {
      break;
    }
    const bool below = PancakeMap(middle, amplitude) < target;
    if (below == increasing)
    {
      lo = middle;
    }
    else
    {
      hi = middle;
    }
  }
  return lo + 0.5 * (hi - lo);
}

/// Calls visit(u, direction) for every real root u of X(u) = target, direction = +1 where X
/// rises and -1 where it falls. For |A| > 1, X is monotone between its extrema
/// u = +-arccos(1/A) + 2 pi m, and both pieces around a shared extremum count it (a tangent
/// root, zero measure; its two directions cancel in the signed sums). For |A| <= 1, X rises
/// everywhere and the pieces [2 pi m, 2 pi (m+1)) are half-open so no root counts twice.
template <typename Visit>
void ForEachPancakeRoot(double target, double amplitude, const Visit& visit)
{
  // |X(u) - u| <= |A|: all roots lie in [target - |A|, target + |A|].
  const double reach = std::abs(amplitude) + 1.0;
  const long long firstPeriod = static_cast<long long>(std::floor((target - reach) / TwoPi)) - 1;
  const long long lastPeriod = static_cast<long long>(std::floor((target + reach) / TwoPi)) + 1;
  const bool multiStream = std::abs(amplitude) > 1.0;
  const double extremum = multiStream ? std::acos(1.0 / amplitude) : 0.0;
  for (long long period = firstPeriod; period <= lastPeriod; ++period)
  {
    const double offset = TwoPi * static_cast<double>(period);
    // Piece boundaries, each computed once so adjacent pieces share the same double.
    const double bounds[3] = { offset + extremum, offset + TwoPi - extremum,
      offset + TwoPi + extremum };
    const int pieces = multiStream ? 2 : 1;
    for (int piece = 0; piece < pieces; ++piece)
    {
      const double lo = multiStream ? bounds[piece] : offset;
      const double hi = multiStream ? bounds[piece + 1] : offset + TwoPi;
      const double xLo = PancakeMap(lo, amplitude);
      const double xHi = PancakeMap(hi, amplitude);
      const bool increasing = xHi > xLo;
      const bool bracketed = multiStream
        ? (increasing ? (xLo <= target && target <= xHi) : (xHi <= target && target <= xLo))
        : (xLo <= target && target < xHi);
      if (bracketed)
      {
        visit(BisectPancakeRoot(lo, hi, increasing, target, amplitude), increasing ? 1 : -1);
      }
    }
  }
}

/// Phase of x reduced into [0, 2 pi): the pancake is periodic, and small phases keep the
/// roots' absolute rounding small.
double ReducedPhase(double x, double boxSize)
{
  const double wrapped = x - boxSize * std::floor(x / boxSize);
  return TwoPi * wrapped / boxSize;
}

/// G(xi) = sum over roots of direction * u: the Lagrangian measure of {u : X(u) <= xi} up to
/// a constant, because the sorted roots r1 < r2 < ... alternate rising/falling and
/// {X <= xi} = (-inf, r1] U [r2, r3] U ... So the mass between xi0 and xi1 is G(xi1) - G(xi0).
double SignedRootSum(double phase, double amplitude)
{
  double sum = 0.0;
  ForEachPancakeRoot(phase, amplitude, [&sum](double u, int direction) { sum += direction * u; });
  return sum;
}

} // namespace

// ---------------------------------------------------------------------------------------------
// Public API

double LinearPowerSpectrum(double k, const ZeldovichParameters& parameters)
{
  return MakeSpectrum(parameters)(k);
}

std::vector<double> GenerateLinearDensityField(const ZeldovichParameters& parameters)
{
  ValidateZeldovich(parameters);
  const LinearPowerSpectrumModel spectrum = MakeSpectrum(parameters);
  const FourierGrid grid(parameters.GridSize, parameters.BoxSize);
  RealBuffer real = AllocateReal(grid.Cells);
  ComplexBuffer modes = DensityModes(grid, spectrum, parameters.Seed, real.get());
  BackwardTransform(grid, modes.get(), real.get());
  return std::vector<double>(real.get(), real.get() + grid.Cells);
}

ParticleSet GenerateZeldovich(const ZeldovichParameters& parameters)
{
  ValidateZeldovich(parameters);
  const LinearPowerSpectrumModel spectrum = MakeSpectrum(parameters);
  const FlatLambdaCDM cosmology(parameters.OmegaMatter);
  const double a = parameters.ScaleFactor;
  const double growth = cosmology.GrowthFactor(a);
  // v = a dx/dt = a Ddot psi = a H f D psi: km/s for psi in kpc/h and H in (km/s)/(kpc/h).
  const double velocityFactor = a * cosmology.Hubble(a) * cosmology.GrowthRate(a) * growth;

  const FourierGrid grid(parameters.GridSize, parameters.BoxSize);
  ParticleSet particles;
  InitialiseLagrangianGrid(particles, grid.N, grid.BoxSize);

  RealBuffer real = AllocateReal(grid.Cells);
  const ComplexBuffer density = DensityModes(grid, spectrum, parameters.Seed, real.get());
  ComplexBuffer displacement = AllocateComplex(grid.Modes);
  for (int axis = 0; axis < 3; ++axis)
  {
    DisplacementModes(grid, density.get(), axis, displacement.get());
    BackwardTransform(grid, displacement.get(), real.get());
    ApplyDisplacement(particles, grid, real.get(), axis, growth, velocityFactor);
  }

  const double cells = static_cast<double>(grid.Cells);
  particles.ParticleMass = parameters.ParticleMassOverride > 0.0
    ? parameters.ParticleMassOverride
    : parameters.OmegaMatter * CriticalDensityCodeUnits * std::pow(grid.BoxSize, 3) / cells;
  SetHeader(particles, grid.BoxSize, a, parameters.OmegaMatter, parameters.HubbleParam);
  particles.SourceDescription = Describe(parameters);
  return particles;
}

ParticleSet GeneratePancake(const PancakeParameters& parameters)
{
  const char* context = "Pancake";
  RequireGridSize(parameters.GridSize, context);
  ValidatePancakeShape(parameters.Amplitude, parameters.BoxSize);
  RequirePositiveFinite(parameters.ScaleFactor, "the scale factor", context);
  RequirePositiveFinite(parameters.ParticleMass, "the particle mass", context);
  RequirePositiveFinite(parameters.HubbleParam, "the Hubble parameter h", context);
  const FlatLambdaCDM cosmology(parameters.OmegaMatter);
  const double a = parameters.ScaleFactor;
  // The displacement grows as D(a), so its velocity is a H f times the displacement.
  const double velocityFactor = a * cosmology.Hubble(a) * cosmology.GrowthRate(a);

  const int n = parameters.GridSize;
  const double boxSize = parameters.BoxSize;
  const double amplitude = parameters.Amplitude;
  ParticleSet particles;
  InitialiseLagrangianGrid(particles, n, boxSize);
  const std::size_t slab = std::size_t(n) * n;
  for (std::size_t i = 0; i < std::size_t(n); ++i)
  {
    const double q = i * boxSize / n;
    const double displacement = -amplitude * boxSize / TwoPi * std::sin(TwoPi * q / boxSize);
    const float x = WrapIntoBox(q + displacement, boxSize);
    const float vx = static_cast<float>(velocityFactor * displacement);
    for (std::size_t index = i * slab; index < (i + 1) * slab; ++index)
    {
      particles.Positions[index].x = x;
      particles.Velocities[index].x = vx;
    }
  }

  particles.ParticleMass = parameters.ParticleMass;
  SetHeader(particles, boxSize, a, parameters.OmegaMatter, parameters.HubbleParam);
  std::ostringstream text;
  text.imbue(std::locale::classic());
  text << "Zel'dovich pancake, n=" << n << ", A=" << amplitude << ", box=" << boxSize
       << " kpc/h, a=" << a;
  particles.SourceDescription = text.str();
  return particles;
}

std::vector<double> PancakeStreams(double x, double amplitude, double boxSize)
{
  ValidatePancakeShape(amplitude, boxSize);
  if (!std::isfinite(x))
  {
    throw Error("Pancake: the position must be finite");
  }
  std::vector<double> streams;
  ForEachPancakeRoot(ReducedPhase(x, boxSize), amplitude,
    [&streams, boxSize](double u, int)
    {
      const double phase = u - TwoPi * std::floor(u / TwoPi);
      // Rounding may land a phase just below 2 pi on L itself: keep q inside [0, L).
      streams.push_back(std::min(phase * boxSize / TwoPi, std::nextafter(boxSize, 0.0)));
    });
  std::sort(streams.begin(), streams.end());
  return streams;
}

double PancakeDensity(double x, double amplitude, double boxSize)
{
  ValidatePancakeShape(amplitude, boxSize);
  if (!std::isfinite(x))
  {
    throw Error("Pancake: the position must be finite");
  }
  double density = 0.0;
  ForEachPancakeRoot(ReducedPhase(x, boxSize), amplitude,
    [&density, amplitude](double u, int)
    { density += 1.0 / std::abs(1.0 - amplitude * std::cos(u)); });
  return density;
}

double PancakeMeanDensity(double x0, double x1, double amplitude, double boxSize)
{
  ValidatePancakeShape(amplitude, boxSize);
  if (!std::isfinite(x0) || !std::isfinite(x1) || !(x1 > x0))
  {
    throw Error("Pancake: the mean density needs finite x0 < x1, got [" + std::to_string(x0) +
      ", " + std::to_string(x1) + "]");
  }
  // Shift both ends by the same whole number of boxes so the phases stay small.
  const double shift = boxSize * std::floor(x0 / boxSize);
  const double phase0 = TwoPi * (x0 - shift) / boxSize;
  const double phase1 = TwoPi * (x1 - shift) / boxSize;
  const double lagrangianMeasure =
    SignedRootSum(phase1, amplitude) - SignedRootSum(phase0, amplitude);
  return lagrangianMeasure / (phase1 - phase0);
}

} // namespace darksheet
