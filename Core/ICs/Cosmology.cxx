#include "Core/ICs/Cosmology.h"

#include "Core/Common/Error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace darksheet
{
namespace
{

constexpr double Pi = 3.14159265358979323846;

/// Nodes and weights of the 16-point Gauss-Legendre rule on [-1, 1], by Newton iteration on
/// the Legendre polynomial: computed once rather than typed in, so no digit can be mistyped.
struct GaussLegendreRule
{
  static constexpr int Order = 16;
  std::array<double, Order> Nodes{};
  std::array<double, Order> Weights{};

  GaussLegendreRule()
  {
    for (int i = 0; i < Order; ++i)
    {
      // Tricomi's initial guess is close enough for Newton to converge to the i-th root.
      double x = std::cos(Pi * (i + 0.75) / (Order + 0.5));
      double derivative = 1.0;
      for (int iteration = 0; iteration < 100; ++iteration)
      {
        double previous = 1.0;
        double current = x;
        for (int degree = 2; degree <= Order; ++degree)
        {
          const double next =
            ((2.0 * degree - 1.0) * x * current - (degree - 1.0) * previous) / degree;
          previous = current;
          current = next;
        }
        derivative = Order * (x * current - previous) / (x * x - 1.0);
        const double step = current / derivative;
        x -= step;
        if (std::abs(step) < 1e-16)
        {
          break;
        }
      }
      this->Nodes[i] = x;
      this->Weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
    }
  }
};

const GaussLegendreRule& GaussLegendre()
{
  static const GaussLegendreRule rule;
  return rule;
}

/// Composite 16-point Gauss-Legendre quadrature of a smooth integrand over [a, b].
template <typename Integrand>
double IntegrateGaussLegendre(const Integrand& integrand, double a, double b, int panels)
{
  const GaussLegendreRule& rule = GaussLegendre();
  const double panelWidth = (b - a) / panels;
  double sum = 0.0;
  for (int panel = 0; panel < panels; ++panel)
  {
    const double center = a + (panel + 0.5) * panelWidth;
    double panelSum = 0.0;
    for (int i = 0; i < GaussLegendreRule::Order; ++i)
    {
      panelSum += rule.Weights[i] * integrand(center + 0.5 * panelWidth * rule.Nodes[i]);
    }
    sum += 0.5 * panelWidth * panelSum;
  }
  return sum;
}

void RequireScaleFactor(double a)
{
  if (!(a > 0.0) || !std::isfinite(a))
  {
    throw Error(
      "Cosmology: the scale factor must be positive and finite, got " + std::to_string(a));
  }
}

/// sin(x)/x without the 0/0 at x = 0.
double Sinc(double x)
{
  if (std::abs(x) < 1e-4)
  {
    return 1.0 - x * x / 6.0;
  }
  return std::sin(x) / x;
}

} // namespace

// ---------------------------------------------------------------------------------------------
// FlatLambdaCDM

FlatLambdaCDM::FlatLambdaCDM(double omegaMatter)
  : OmegaM(omegaMatter)
{
  if (!(omegaMatter > 0.0 && omegaMatter <= 1.0))
  {
    throw Error("Cosmology: flat LCDM needs 0 < Omega_m <= 1 (Omega_Lambda = 1 - Omega_m >= 0), "
                "got Omega_m = " +
      std::to_string(omegaMatter));
  }
  this->GrowthIntegralToday = this->GrowthIntegral(1.0);
}

double FlatLambdaCDM::E(double a) const
{
  RequireScaleFactor(a);
  return std::sqrt(this->OmegaM / (a * a * a) + this->OmegaLambda());
}

double FlatLambdaCDM::Hubble(double a) const
{
  return HubbleConstantCodeUnits * this->E(a);
}

double FlatLambdaCDM::OmegaMatterAt(double a) const
{
  const double e = this->E(a);
  return this->OmegaM / (a * a * a * e * e);
}

double FlatLambdaCDM::GrowthIntegral(double a) const
{
  // With a = u^2 the integrand a^1.5 / (Omega_m + Omega_L a^3)^1.5 becomes analytic in u
  // (no a^1.5 branch point at 0), so Gauss-Legendre converges exponentially: 16 nodes on
  // panels of width 0.05 in u are far below 1e-12 relative.
  const double omegaL = this->OmegaLambda();
  const double omegaM = this->OmegaM;
  auto integrand = [omegaM, omegaL](double u)
  {
    const double u2 = u * u;
    const double u6 = u2 * u2 * u2;
    const double denominator = omegaM + omegaL * u6;
    return 2.0 * u2 * u2 / (denominator * std::sqrt(denominator));
  };
  const double uMax = std::sqrt(a);
  const int panels = std::max(8, static_cast<int>(std::ceil(uMax / 0.05)));
  return IntegrateGaussLegendre(integrand, 0.0, uMax, panels);
}

double FlatLambdaCDM::GrowthFactor(double a) const
{
  RequireScaleFactor(a);
  // D(a) = (5 Omega_m / 2) E(a) I(a); the prefactor cancels in D(a) / D(1) and E(1) = 1.
  return this->E(a) * this->GrowthIntegral(a) / this->GrowthIntegralToday;
}

double FlatLambdaCDM::GrowthRate(double a) const
{
  // ln D = ln E + ln I + const, so f = dln E/dln a + a I'(a) / I(a) with
  // dln E/dln a = -(3/2) Omega_m a^-3 / E^2 and a I'(a) = 1 / (a E)^3 * a.
  RequireScaleFactor(a);
  const double e = this->E(a);
  const double dlnEdlna = -1.5 * this->OmegaMatterAt(a);
  return dlnEdlna + 1.0 / (a * a * e * e * e * this->GrowthIntegral(a));
}

double FlatLambdaCDM::GrowthSuppressionToday() const
{
  return 2.5 * this->OmegaM * this->GrowthIntegralToday;
}

// ---------------------------------------------------------------------------------------------
// EisensteinHuTransfer

EisensteinHuTransfer::EisensteinHuTransfer(
  double omegaMatter, double omegaBaryon, double hubbleParam, double tcmb)
  : HubbleParam(hubbleParam)
{
  if (!(omegaMatter > 0.0 && omegaMatter <= 1.0) ||
    !(omegaBaryon >= 0.0 && omegaBaryon < omegaMatter))
  {
    throw Error("Eisenstein & Hu transfer function: need 0 <= Omega_b < Omega_m <= 1, got "
                "Omega_m = " +
      std::to_string(omegaMatter) + ", Omega_b = " + std::to_string(omegaBaryon));
  }
  if (!(hubbleParam > 0.0) || !std::isfinite(hubbleParam) || !(tcmb > 0.0) || !std::isfinite(tcmb))
  {
    throw Error("Eisenstein & Hu transfer function: h and T_CMB must be positive, got h = " +
      std::to_string(hubbleParam) + ", T_CMB = " + std::to_string(tcmb));
  }

  // Equation numbers are those of Eisenstein & Hu 1998, ApJ 496, 605.
  const double omhh = omegaMatter * hubbleParam * hubbleParam;
  const double fb = omegaBaryon / omegaMatter;
  const double obhh = omhh * fb;
  const double theta = tcmb / 2.7;
  const double theta2 = theta * theta;
  const double theta4 = theta2 * theta2;
  this->BaryonFraction = fb;

  const double zEquality = 2.50e4 * omhh / theta4; // eq. 2, really 1 + z_eq
  this->KEquality = 0.0746 * omhh / theta2;        // eq. 3

  // Without baryons alpha_c = beta_c = 1 and the fit is the pressureless T0 alone; the
  // baryon scales (sound horizon, Silk damping) would be 0/0 there, so they are not formed.
  this->SoundHorizonMpc = 0.0;
  this->KSilk = 0.0;
  this->AlphaC = 1.0;
  this->BetaC = 1.0;
  this->AlphaB = 0.0;
  this->BetaB = 0.0;
  this->BetaNode = 0.0;
  if (fb == 0.0)
  {
    return;
  }

  const double b1 = 0.313 * std::pow(omhh, -0.419) * (1.0 + 0.607 * std::pow(omhh, 0.674));
  const double b2 = 0.238 * std::pow(omhh, 0.223);
  const double zDrag = 1291.0 * std::pow(omhh, 0.251) / (1.0 + 0.659 * std::pow(omhh, 0.828)) *
    (1.0 + b1 * std::pow(obhh, b2)); // eq. 4

  const double rDrag = 31.5 * obhh / theta4 * (1000.0 / (1.0 + zDrag)); // eq. 5
  const double rEquality = 31.5 * obhh / theta4 * (1000.0 / zEquality);
  this->SoundHorizonMpc = 2.0 / (3.0 * this->KEquality) * std::sqrt(6.0 / rEquality) *
    std::log((std::sqrt(1.0 + rDrag) + std::sqrt(rDrag + rEquality)) /
      (1.0 + std::sqrt(rEquality))); // eq. 6

  this->KSilk = 1.6 * std::pow(obhh, 0.52) * std::pow(omhh, 0.73) *
    (1.0 + std::pow(10.4 * omhh, -0.95)); // eq. 7

  const double a1 = std::pow(46.9 * omhh, 0.670) * (1.0 + std::pow(32.1 * omhh, -0.532));
  const double a2 = std::pow(12.0 * omhh, 0.424) * (1.0 + std::pow(45.0 * omhh, -0.582));
  this->AlphaC = std::pow(a1, -fb) * std::pow(a2, -fb * fb * fb); // eq. 11

  const double bc1 = 0.944 / (1.0 + std::pow(458.0 * omhh, -0.708));
  const double bc2 = std::pow(0.395 * omhh, -0.0266);
  this->BetaC = 1.0 / (1.0 + bc1 * (std::pow(1.0 - fb, bc2) - 1.0)); // eq. 12

  const double y = zEquality / (1.0 + zDrag);
  const double sqrtOnePlusY = std::sqrt(1.0 + y);
  const double g = y *
    (-6.0 * sqrtOnePlusY +
      (2.0 + 3.0 * y) * std::log((sqrtOnePlusY + 1.0) / (sqrtOnePlusY - 1.0))); // eq. 15
  this->AlphaB =
    2.07 * this->KEquality * this->SoundHorizonMpc * std::pow(1.0 + rDrag, -0.75) * g; // eq. 14

  this->BetaNode = 8.41 * std::pow(omhh, 0.435);                                         // eq. 23
  this->BetaB = 0.5 + fb + (3.0 - 2.0 * fb) * std::sqrt(std::pow(17.2 * omhh, 2) + 1.0); // eq. 24
}

double EisensteinHuTransfer::Pressureless(double q, double alphaC, double betaC)
{
  const double logarithm = std::log(std::exp(1.0) + 1.8 * betaC * q);
  const double c = 14.2 / alphaC + 386.0 / (1.0 + 69.9 * std::pow(q, 1.08)); // eq. 20
  return logarithm / (logarithm + c * q * q);
}

double EisensteinHuTransfer::operator()(double kHOverMpc) const
{
  if (kHOverMpc <= 0.0)
  {
    return 1.0;
  }
  const double k = kHOverMpc * this->HubbleParam; // Mpc^-1
  const double q = k / (13.41 * this->KEquality); // eq. 10
  if (this->BaryonFraction == 0.0)
  {
    return Pressureless(q, 1.0, 1.0);
  }

  const double ks = k * this->SoundHorizonMpc;
  const double f = 1.0 / (1.0 + std::pow(ks / 5.4, 4)); // eq. 18
  const double cdm = f * Pressureless(q, 1.0, this->BetaC) +
    (1.0 - f) * Pressureless(q, this->AlphaC, this->BetaC); // eq. 17

  const double sTilde =
    this->SoundHorizonMpc / std::cbrt(1.0 + std::pow(this->BetaNode / ks, 3)); // eq. 22
  const double baryon = (Pressureless(q, 1.0, 1.0) / (1.0 + std::pow(ks / 5.2, 2)) +
                          this->AlphaB / (1.0 + std::pow(this->BetaB / ks, 3)) *
                            std::exp(-std::pow(k / this->KSilk, 1.4))) *
    Sinc(k * sTilde); // eq. 21

  return this->BaryonFraction * baryon + (1.0 - this->BaryonFraction) * cdm; // eq. 16
}

double EisensteinHuTransfer::ZeroBaryon(
  double kHOverMpc, double omegaMatter, double hubbleParam, double tcmb)
{
  if (kHOverMpc <= 0.0)
  {
    return 1.0;
  }
  const double theta = tcmb / 2.7;
  const double q = kHOverMpc * theta * theta / (omegaMatter * hubbleParam); // eq. 28
  const double logarithm = std::log(2.0 * std::exp(1.0) + 1.8 * q);
  const double c = 14.2 + 731.0 / (1.0 + 62.5 * q);
  return logarithm / (logarithm + c * q * q); // eq. 29
}

// ---------------------------------------------------------------------------------------------
// LinearPowerSpectrumModel

LinearPowerSpectrumModel::LinearPowerSpectrumModel(double omegaMatter, double omegaBaryon,
  double hubbleParam, double tcmb, double spectralIndex, double sigma8)
  : Transfer(omegaMatter, omegaBaryon, hubbleParam, tcmb)
  , SpectralIndex(spectralIndex)
{
  if (!std::isfinite(spectralIndex))
  {
    throw Error("Linear power spectrum: the spectral index must be finite");
  }
  if (!(sigma8 > 0.0) || !std::isfinite(sigma8))
  {
    throw Error("Linear power spectrum: sigma_8 must be positive, got " + std::to_string(sigma8));
  }
  this->Amplitude = sigma8 * sigma8 / this->SigmaSquaredShape(8.0);
}

double LinearPowerSpectrumModel::TopHatWindow(double x)
{
  // sin x - x cos x loses digits as x^3 / 3 for small x; the series is exact to 1e-16 there.
  if (std::abs(x) < 1e-2)
  {
    const double x2 = x * x;
    return 1.0 - x2 / 10.0 + x2 * x2 / 280.0;
  }
  return 3.0 * (std::sin(x) - x * std::cos(x)) / (x * x * x);
}

double LinearPowerSpectrumModel::ShapeMpc(double kHOverMpc) const
{
  const double t = this->Transfer(kHOverMpc);
  return std::pow(kHOverMpc, this->SpectralIndex) * t * t;
}

double LinearPowerSpectrumModel::SigmaSquaredShape(double radiusMpcOverH) const
{
  // sigma^2 = 1/(2 pi^2) integral k^3 P(k) W(kR)^2 dln k. Below kR = 1e-4 the integrand is
  // down by (kR)^(3+ns) and above kR = 1e4 by (kR)^-5: both far below 1e-6. Panels of 0.02 in
  // ln k resolve the baryon wiggles and the window's ringing wherever they still contribute.
  const double lnKMin = std::log(1e-4 / radiusMpcOverH);
  const double lnKMax = std::log(1e4 / radiusMpcOverH);
  auto integrand = [this, radiusMpcOverH](double lnK)
  {
    const double k = std::exp(lnK);
    const double window = TopHatWindow(k * radiusMpcOverH);
    return k * k * k * this->ShapeMpc(k) * window * window;
  };
  const int panels = static_cast<int>(std::ceil((lnKMax - lnKMin) / 0.02));
  return IntegrateGaussLegendre(integrand, lnKMin, lnKMax, panels) / (2.0 * Pi * Pi);
}

double LinearPowerSpectrumModel::operator()(double kHOverKpc) const
{
  if (kHOverKpc <= 0.0)
  {
    return 0.0;
  }
  // k in h/kpc is 1000 times fewer per Mpc/h; a volume in (Mpc/h)^3 is 1e9 (kpc/h)^3.
  return 1e9 * this->Amplitude * this->ShapeMpc(1000.0 * kHOverKpc);
}

double LinearPowerSpectrumModel::Sigma(double radiusKpcOverH) const
{
  if (!(radiusKpcOverH > 0.0))
  {
    throw Error("Linear power spectrum: the top-hat radius must be positive");
  }
  return std::sqrt(this->Amplitude * this->SigmaSquaredShape(radiusKpcOverH / 1000.0));
}

} // namespace darksheet
