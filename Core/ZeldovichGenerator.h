// DarkSheet core: Zel'dovich-approximation particle sets on a Lagrangian grid.
//
// Two kinds: a Gaussian random field with a flat-LCDM linear power spectrum (the embedded
// default cosmic web), and a single plane-wave "pancake" whose multi-stream density is
// known analytically (our physics test bed).
#pragma once

#include "ParticleSet.h"

#include <cstdint>
#include <vector>

namespace darksheet
{

struct ZeldovichParameters
{
  int GridSize = 64;              ///< n: n^3 particles on the Lagrangian grid
  double BoxSize = 100000.0;      ///< comoving box edge, kpc/h (GADGET code units)
  std::uint64_t Seed = 42;
  double ScaleFactor = 1.0;       ///< a = 1/(1+z) of the output
  double Sigma8 = 0.8;            ///< at z = 0
  double SpectralIndex = 0.96;    ///< n_s
  double OmegaMatter = 0.3;
  double OmegaBaryon = 0.045;     ///< enters the Eisenstein & Hu transfer function only
  double HubbleParam = 0.7;       ///< little h
  double TCMB = 2.7255;           ///< K, for the Eisenstein & Hu fit
  double ParticleMassOverride = 0.0; ///< 0: from Omega_m * rho_crit * box^3 / n^3
};

/// Particles with IDs following N-GenIC's rule (ID = (i*n + j)*n + k + 1), positions
/// q + D(a) psi(q) wrapped into the box, peculiar velocities a H(a) f(a) D(a) psi(q) in km/s.
/// Same layout as a snapshot read from disk. Deterministic for a given Seed on any machine.
ParticleSet GenerateZeldovich(const ZeldovichParameters& parameters);

/// The plane-wave pancake: x = q_x - A (L / 2 pi) sin(2 pi q_x / L), y = q_y, z = q_z with
/// amplitude A = D(a)/D(a_cross): shell crossing at A = 1, three streams for A > 1.
struct PancakeParameters
{
  int GridSize = 32;
  double BoxSize = 100000.0; ///< kpc/h
  double Amplitude = 2.0;    ///< A above
  double ParticleMass = 1.0; ///< code mass units
  double ScaleFactor = 1.0;
};

ParticleSet GeneratePancake(const PancakeParameters& parameters);

/// Exact multi-stream density of the pancake at Eulerian x, in units of the mean density:
/// the sum over all Lagrangian q with x(q) = x of 1/|1 - A cos(2 pi q / L)|.
double PancakeDensity(double x, double amplitude, double boxSize);

/// Exact mean of the pancake's density (in units of the mean density) over [x0, x1]: the
/// Lagrangian measure of {q : x(q) in [x0, x1]} divided by (x1 - x0). Finite at caustics.
double PancakeMeanDensity(double x0, double x1, double amplitude, double boxSize);

/// The linear overdensity field delta(q) on the n^3 grid at z = 0 that GenerateZeldovich
/// displaces with (for power-spectrum tests). Same seed, same field.
std::vector<double> GenerateLinearDensityField(const ZeldovichParameters& parameters);

/// Linear matter power spectrum at z = 0 in (kpc/h)^3 at wavenumber k in h/kpc,
/// Eisenstein & Hu 1998 fit, normalised to Sigma8.
double LinearPowerSpectrum(double k, const ZeldovichParameters& parameters);

} // namespace darksheet
