// DarkSheet core: flat-LCDM background, linear growth and the Eisenstein & Hu (1998) linear
// power spectrum, for the Zel'dovich generator.
//
// Units follow GADGET's code units wherever a quantity meets the particles: lengths in kpc/h,
// wavenumbers in h/kpc, velocities in km/s, so H0 = 0.1 (km/s)/(kpc/h). The Eisenstein & Hu
// fit itself is written in the paper's own units (Mpc^-1, no h) and converted at its edges.
#pragma once

namespace darksheet
{

/// H0 in GADGET code units, (km/s)/(kpc/h): 100 h km/s/Mpc with lengths in kpc/h.
constexpr double HubbleConstantCodeUnits = 0.1;

/// rho_crit = 3 H0^2 / (8 pi G) = 2.77536627e11 h^2 Msun/Mpc^3, in (1e10 Msun/h)/(kpc/h)^3.
constexpr double CriticalDensityCodeUnits = 2.77536627e-8;

/// Flat LCDM (Omega_Lambda = 1 - Omega_m), radiation neglected.
class FlatLambdaCDM
{
public:
  /// Throws darksheet::Error unless 0 < omegaMatter <= 1.
  explicit FlatLambdaCDM(double omegaMatter);

  double OmegaMatter() const { return this->OmegaM; }
  double OmegaLambda() const { return 1.0 - this->OmegaM; }

  /// E(a) = H(a)/H0 = sqrt(Omega_m a^-3 + Omega_Lambda).
  double E(double a) const;

  /// H(a) in (km/s)/(kpc/h): the unit in which a H(a) f D psi is km/s for psi in kpc/h.
  double Hubble(double a) const;

  /// Omega_m(a) = Omega_m a^-3 / E(a)^2.
  double OmegaMatterAt(double a) const;

  /// Linear growing mode D(a), normalised to D(1) = 1 (D = a in Einstein-de Sitter).
  double GrowthFactor(double a) const;

  /// Growth rate f(a) = dln D / dln a, exact for the integral form of D.
  double GrowthRate(double a) const;

  /// The growth suppression today, g = (5/2) Omega_m I(1): the growing mode normalised to
  /// D -> a at early times instead of D(1) = 1, evaluated at a = 1 (1 in Einstein-de Sitter).
  double GrowthSuppressionToday() const;

private:
  /// I(a) = integral_0^a da' / (a' E(a'))^3 by Gauss-Legendre quadrature.
  double GrowthIntegral(double a) const;

  double OmegaM;
  double GrowthIntegralToday;
};

/// Eisenstein & Hu 1998 (ApJ 496, 605) fit of the matter transfer function with baryon
/// acoustic oscillations (their eqs. 2-24), cold dark matter plus baryons, no neutrinos.
class EisensteinHuTransfer
{
public:
  /// Throws darksheet::Error on non-physical parameters (0 <= Omega_b < Omega_m <= 1, h > 0,
  /// T_CMB > 0).
  EisensteinHuTransfer(double omegaMatter, double omegaBaryon, double hubbleParam, double tcmb);

  /// T(k) with k in h/Mpc (the paper's k in Mpc^-1 is h times that).
  double operator()(double kHOverMpc) const;

  /// The paper's zero-baryon fit, eq. 29 with alpha_Gamma = 1 (all matter cold dark matter):
  /// the reference the full fit must approach for Omega_b -> 0.
  static double ZeroBaryon(double kHOverMpc, double omegaMatter, double hubbleParam, double tcmb);

  /// Sound horizon at the drag epoch (eq. 6), Mpc (no h).
  double SoundHorizon() const { return this->SoundHorizonMpc; }

private:
  /// Eq. 19: the pressureless transfer function T0(k; alpha_c, beta_c) at q = k/(13.41 k_eq).
  static double Pressureless(double q, double alphaC, double betaC);

  double BaryonFraction;
  double KEquality; ///< Mpc^-1
  double SoundHorizonMpc;
  double KSilk; ///< Mpc^-1
  double AlphaC;
  double BetaC;
  double AlphaB;
  double BetaB;
  double BetaNode;
  double HubbleParam;
};

/// Linear matter power spectrum at z = 0, P(k) = A k^ns T(k)^2 with A fixed by sigma_8,
/// in code units: k in h/kpc, P in (kpc/h)^3.
class LinearPowerSpectrumModel
{
public:
  LinearPowerSpectrumModel(double omegaMatter, double omegaBaryon, double hubbleParam, double tcmb,
    double spectralIndex, double sigma8);

  /// P(k) in (kpc/h)^3 for k in h/kpc; P(0) = 0.
  double operator()(double kHOverKpc) const;

  /// rms linear overdensity at z = 0 in a spherical top-hat of radius R (kpc/h).
  double Sigma(double radiusKpcOverH) const;

  /// The top-hat window W(x) = 3 (sin x - x cos x) / x^3, accurate also for small x.
  static double TopHatWindow(double x);

private:
  /// P / A in (Mpc/h)^3 for k in h/Mpc.
  double ShapeMpc(double kHOverMpc) const;

  /// sigma^2(R) / A for R in Mpc/h.
  double SigmaSquaredShape(double radiusMpcOverH) const;

  EisensteinHuTransfer Transfer;
  double SpectralIndex;
  double Amplitude = 1.0; ///< A, (Mpc/h)^(3 + ns)
};

} // namespace darksheet
