// DarkSheet core: Zel'dovich-approximation particle sets on a Lagrangian grid.
//
// Two kinds: a Gaussian random field with a flat-LCDM linear power spectrum (the embedded
// default cosmic web), and a single plane-wave "pancake" whose multi-stream density is
// known analytically (our physics test bed).
//
// Grid convention (as N-GenIC): particle (i, j, k), 0 <= i, j, k < n, sits at the Lagrangian
// position q = (i, j, k) L / n (no half-cell offset), has index (i*n + j)*n + k in the output
// arrays and ID index + 1. Every function throws darksheet::Error on bad parameters.
#pragma once

#include "Core/IO/ParticleSet.h"

#include <cstdint>
#include <vector>

namespace darksheet
{

struct ZeldovichParameters
{
  int GridSize = 64;         ///< n: n^3 particles on the Lagrangian grid, 2 <= n <= 4096
  double BoxSize = 100000.0; ///< comoving box edge, kpc/h (GADGET code units)
  std::uint64_t Seed = 42;
  double ScaleFactor = 1.0;          ///< a = 1/(1+z) of the output
  double Sigma8 = 0.8;               ///< at z = 0, top-hat of radius 8 Mpc/h
  double SpectralIndex = 0.96;       ///< n_s
  double OmegaMatter = 0.3;          ///< flat: Omega_Lambda = 1 - Omega_m; 0 < Omega_m <= 1
  double OmegaBaryon = 0.045;        ///< enters the Eisenstein & Hu transfer function only
  double HubbleParam = 0.7;          ///< little h
  double TCMB = 2.7255;              ///< K, for the Eisenstein & Hu fit
  double ParticleMassOverride = 0.0; ///< 0: from Omega_m * rho_crit * box^3 / n^3
};

/// Particles with IDs following N-GenIC's rule (ID = (i*n + j)*n + k + 1), positions
/// q + D(a) psi(q) wrapped into [0, L) (also after rounding to float), peculiar velocities
/// a H(a) f(a) D(a) psi(q) in km/s, where psi(k) = i k / k^2 delta(k) is the z = 0 linear
/// displacement (delta = -div psi) of GenerateLinearDensityField's delta. Same layout as a
/// snapshot read from disk; Masses is empty. The white noise behind it is bit-reproducible
/// for a given Seed on any machine; the FFTs (FFTW, single-threaded, FFTW_ESTIMATE) are
/// bit-reproducible on one machine and agree to rounding across machines. Creates FFTW
/// plans, so it must not run concurrently with other FFTW planning in the process.
ParticleSet GenerateZeldovich(const ZeldovichParameters& parameters);

/// The plane-wave pancake: x = q_x - A (L / 2 pi) sin(2 pi q_x / L), y = q_y, z = q_z with
/// amplitude A = D(a)/D(a_cross): shell crossing at A = 1, three streams for A > 1.
/// Velocities are the Zel'dovich ones for a displacement growing as D(a) in the flat LCDM
/// given here: v_x = a H(a) f(a) (x - q_x) in km/s (for L in kpc/h), v_y = v_z = 0.
struct PancakeParameters
{
  int GridSize = 32;
  double BoxSize = 100000.0; ///< kpc/h
  double Amplitude = 2.0;    ///< A above, any finite value (-A: the same pancake shifted L/2)
  double ParticleMass = 1.0; ///< code mass units
  double ScaleFactor = 1.0;
  double OmegaMatter = 0.3; ///< for the velocities only (and ParticleSet::Cosmo)
  double HubbleParam = 0.7; ///< for ParticleSet::Cosmo only: velocities in km/s need no h
};

ParticleSet GeneratePancake(const PancakeParameters& parameters);

/// All Lagrangian q in [0, L) with x(q) = x modulo L, ascending: one stream per element.
std::vector<double> PancakeStreams(double x, double amplitude, double boxSize);

/// Exact multi-stream density of the pancake at Eulerian x, in units of the mean density:
/// the sum over all Lagrangian q with x(q) = x of 1/|1 - A cos(2 pi q / L)| (infinite on a
/// caustic).
double PancakeDensity(double x, double amplitude, double boxSize);

/// Exact mean of the pancake's density (in units of the mean density) over [x0, x1], x0 < x1:
/// the Lagrangian measure of {q : x(q) in [x0, x1] modulo L} divided by (x1 - x0), with
/// periodic images counted, so intervals may wrap or be longer than L. Finite at caustics.
double PancakeMeanDensity(double x0, double x1, double amplitude, double boxSize);

/// The linear overdensity field delta(q) on the n^3 grid at z = 0 that GenerateZeldovich
/// displaces with (for power-spectrum tests), index (i*n + j)*n + k. Same seed, same field.
/// Its discrete Fourier modes delta_k = sum_j delta_j exp(-i k q_j) satisfy
/// <|delta_k|^2> = N^2 P(k) / L^3 (N = n^3 cells), i.e. the continuum convention
/// <|delta(k)|^2> = P(k)/V; the k = 0 mode and the Nyquist planes (any |k_i| = pi n / L,
/// n even) are zero.
std::vector<double> GenerateLinearDensityField(const ZeldovichParameters& parameters);

/// Linear matter power spectrum at z = 0 in (kpc/h)^3 at wavenumber k in h/kpc,
/// Eisenstein & Hu 1998 fit, normalised to Sigma8. Normalises afresh on every call (about a
/// millisecond): for many k use LinearPowerSpectrumModel from Cosmology.h.
double LinearPowerSpectrum(double k, const ZeldovichParameters& parameters);

} // namespace darksheet
