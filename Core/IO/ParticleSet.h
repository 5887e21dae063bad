// DarkSheet core: particles as read from a snapshot or made by the Zel'dovich generator.
#pragma once

#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace darksheet
{

/// Code units of a snapshot, as GADGET's UnitLength_in_cm etc. Defaults are GADGET's:
/// kpc/h, 1e10 Msun/h, km/s.
struct Units
{
  double LengthInCm = 3.085678e21;
  double MassInG = 1.989e43;
  double VelocityInCmPerS = 1e5;
  std::string LengthName = "kpc/h"; ///< human-readable, for field data and labels
  std::string MassName = "1e10 Msun/h";
  std::string VelocityName = "km/s";
};

/// Cosmological parameters, NaN where a file does not say.
struct Cosmology
{
  double OmegaMatter = std::numeric_limits<double>::quiet_NaN();
  double OmegaLambda = std::numeric_limits<double>::quiet_NaN();
  double HubbleParam = std::numeric_limits<double>::quiet_NaN(); ///< little h
};

/// One particle type of one snapshot (all files of a multi-file snapshot together).
///
/// Positions are comoving, in code length units, wrapped into [0, BoxSize).
/// Velocities are PECULIAR velocities in km/s: GADGET's u = v/sqrt(a) convention is
/// already undone by the readers.
struct ParticleSet
{
  std::vector<glm::vec3> Positions;
  std::vector<glm::vec3> Velocities;
  std::vector<std::uint64_t> IDs;
  /// Per-particle masses; empty when all particles have the mass ParticleMass.
  std::vector<float> Masses;
  double ParticleMass = 0.0; ///< code mass units; the mean mass when Masses is set

  double BoxSize[3] = { 0.0, 0.0, 0.0 }; ///< periodic box edges, code length units
  double ScaleFactor = 1.0;
  double Redshift = 0.0;
  Cosmology Cosmo;
  Units CodeUnits;
  std::string SourceDescription; ///< e.g. "GADGET format 2 (GADGET-4 header), 1 file"

  std::size_t Size() const { return this->Positions.size(); }

  /// Sizes the per-particle arrays for `count` particles (Masses only when the snapshot
  /// stores individual masses), as the readers fill them in place.
  void Allocate(std::size_t count, bool individualMasses)
  {
    this->Positions.resize(count);
    this->Velocities.resize(count);
    this->IDs.resize(count);
    this->Masses.resize(individualMasses ? count : 0);
  }
};

} // namespace darksheet
