// DarkSheet core, private: helpers shared by the GADGET legacy and HDF5 snapshot readers
// and writers (file names of multi-file snapshots, unit names, final checks of a particle
// set) and the header-only readers. Not installed; include only from Core/IO/Gadget*.cxx.
#pragma once

#include "Core/Common/Error.h"
#include "Core/IO/ParticleSet.h"
#include "Core/IO/SnapshotIO.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace darksheet
{
namespace detail
{

constexpr int GadgetNumTypes = 6;

inline std::string TypeName(int particleType)
{
  return "type " + std::to_string(particleType) + " (PartType" + std::to_string(particleType) + ")";
}

inline void CheckParticleType(int particleType, const std::string& path)
{
  if (particleType < 0 || particleType >= GadgetNumTypes)
  {
    throw Error(path + ": particle type " + std::to_string(particleType) +
      " is outside the GADGET range 0..5");
  }
}

/// Every reader, full or header-only, refuses a snapshot without particles of the type.
inline void CheckHasParticles(std::uint64_t count, const std::string& path, int particleType)
{
  if (count == 0)
  {
    throw Error(path + ": snapshot contains no particles of " + TypeName(particleType));
  }
}

inline bool IsRegularFile(const std::string& path)
{
  std::error_code error;
  return std::filesystem::is_regular_file(path, error);
}

/// A file name split as "<Stem>.<Index><Suffix>", e.g. "snap_003" . 0 ".hdf5"; the form
/// GADGET, AREPO and SWIFT give the files of a multi-file snapshot.
struct MultiFileName
{
  bool HasIndex = false;
  std::string Stem;
  std::string Suffix;
};

inline bool EndsWith(const std::string& text, const std::string& end)
{
  return text.size() >= end.size() && text.compare(text.size() - end.size(), end.size(), end) == 0;
}

inline std::string HDF5SuffixOf(const std::string& path)
{
  for (const char* suffix : { ".hdf5", ".h5" })
  {
    if (EndsWith(path, suffix))
    {
      return suffix;
    }
  }
  return std::string();
}

inline MultiFileName SplitMultiFileName(const std::string& path)
{
  MultiFileName name;
  name.Suffix = HDF5SuffixOf(path);
  const std::string withoutSuffix = path.substr(0, path.size() - name.Suffix.size());
  const std::size_t dot = withoutSuffix.find_last_of('.');
  const std::size_t slash = withoutSuffix.find_last_of('/');
  if (dot == std::string::npos || dot + 1 == withoutSuffix.size() ||
    (slash != std::string::npos && slash > dot))
  {
    return name;
  }
  for (std::size_t i = dot + 1; i < withoutSuffix.size(); ++i)
  {
    if (withoutSuffix[i] < '0' || withoutSuffix[i] > '9')
    {
      return name;
    }
  }
  name.HasIndex = true;
  name.Stem = withoutSuffix.substr(0, dot);
  return name;
}

/// The path of file `index` of a snapshot whose first (or any) file is `anyFile`.
inline std::string SnapshotFilePath(const std::string& anyFile, int index, int numFiles)
{
  if (numFiles <= 1)
  {
    return anyFile;
  }
  const MultiFileName name = SplitMultiFileName(anyFile);
  if (!name.HasIndex)
  {
    throw Error(anyFile + ": header says the snapshot has " + std::to_string(numFiles) +
      " files, but the name does not end in a file number (\".0\", \".0.hdf5\")");
  }
  return name.Stem + "." + std::to_string(index) + name.Suffix;
}

/// The file to open for `path`: the file itself, or the first file "name.0" / "name.0.hdf5"
/// of a multi-file snapshot named by its base.
inline std::string ResolveFirstSnapshotFile(const std::string& path)
{
  if (IsRegularFile(path))
  {
    return path;
  }
  std::vector<std::string> candidates{ path + ".0", path + ".0.hdf5" };
  const std::string suffix = HDF5SuffixOf(path);
  if (!suffix.empty())
  {
    candidates.insert(
      candidates.begin(), path.substr(0, path.size() - suffix.size()) + ".0" + suffix);
  }
  for (const std::string& candidate : candidates)
  {
    if (IsRegularFile(candidate))
    {
      return candidate;
    }
  }
  std::string tried;
  for (const std::string& candidate : candidates)
  {
    tried += (tried.empty() ? "" : ", ") + candidate;
  }
  throw Error(path + ": no such file (also tried " + tried + ")");
}

/// A readable name for a unit given in cgs: the usual GADGET/SWIFT choices by name, anything
/// else as "<value> <cgs unit>". `perH` appends "/h" (GADGET's units carry h, SWIFT's not).
inline std::string UnitName(double valueInCgs, const char* cgsName,
  const std::vector<std::pair<double, std::string>>& knownUnits, bool perH)
{
  for (const auto& known : knownUnits)
  {
    if (std::abs(valueInCgs / known.first - 1.0) < 1e-3)
    {
      return known.second + (perH ? "/h" : "");
    }
  }
  std::ostringstream name;
  name.precision(7);
  name << valueInCgs << " " << cgsName;
  return name.str();
}

inline Units MakeUnits(double lengthInCm, double massInG, double velocityInCmPerS, bool perH)
{
  Units units;
  units.LengthInCm = lengthInCm;
  units.MassInG = massInG;
  units.VelocityInCmPerS = velocityInCmPerS;
  units.LengthName = UnitName(lengthInCm, "cm",
    { { 3.085678e18, "pc" }, { 3.085678e21, "kpc" }, { 3.085678e24, "Mpc" } }, perH);
  units.MassName =
    UnitName(massInG, "g", { { 1.989e33, "Msun" }, { 1.989e43, "1e10 Msun" } }, perH);
  units.VelocityName = UnitName(velocityInCmPerS, "cm/s", { { 1e5, "km/s" } }, false);
  return units;
}

/// Final checks every reader applies: finite positions and velocities (named by particle
/// ID), positions wrapped into [0, BoxSize) where the box is known, the mass summary.
inline void FinishParticleSet(ParticleSet& particles, const std::string& path)
{
  for (int axis = 0; axis < 3; ++axis)
  {
    if (!std::isfinite(particles.BoxSize[axis]) || particles.BoxSize[axis] < 0.0)
    {
      throw Error(path + ": header BoxSize " + std::to_string(particles.BoxSize[axis]) +
        " is not a finite non-negative length");
    }
  }
  const std::size_t count = particles.Positions.size();
  for (std::size_t i = 0; i < count; ++i)
  {
    glm::vec3& position = particles.Positions[i];
    const glm::vec3& velocity = particles.Velocities[i];
    for (int axis = 0; axis < 3; ++axis)
    {
      if (!std::isfinite(position[axis]))
      {
        throw Error(path + ": particle ID " + std::to_string(particles.IDs[i]) +
          " has a non-finite position");
      }
      if (!std::isfinite(velocity[axis]))
      {
        throw Error(path + ": particle ID " + std::to_string(particles.IDs[i]) +
          " has a non-finite velocity");
      }
      const float box = static_cast<float>(particles.BoxSize[axis]);
      // GADGET wraps its output already; this only catches writers that do not (or a
      // coordinate that rounds up to BoxSize), so real files come through bit-identical.
      if (box > 0.0f && (position[axis] < 0.0f || position[axis] >= box))
      {
        float wrapped = position[axis] - box * std::floor(position[axis] / box);
        position[axis] = (wrapped >= box || wrapped < 0.0f) ? 0.0f : wrapped;
      }
    }
  }
  if (!particles.Masses.empty())
  {
    double sum = 0.0;
    for (std::size_t i = 0; i < particles.Masses.size(); ++i)
    {
      if (!std::isfinite(particles.Masses[i]) || particles.Masses[i] < 0.0f)
      {
        throw Error(path + ": particle ID " + std::to_string(particles.IDs[i]) +
          " has a non-finite or negative mass");
      }
      sum += particles.Masses[i];
    }
    particles.ParticleMass = sum / static_cast<double>(particles.Masses.size());
  }
}

/// GADGET's velocity convention u = v_pec / sqrt(a) needs a real scale factor.
inline void CheckScaleFactor(double scaleFactor, const std::string& path)
{
  if (!std::isfinite(scaleFactor) || scaleFactor <= 0.0)
  {
    throw Error(path + ": header Time (scale factor a) is " + std::to_string(scaleFactor) +
      "; a cosmological snapshot needs a > 0");
  }
}

/// Writers store IDs in 32 bits when every ID fits, as GADGET does.
inline bool AllIDsFit32Bits(const std::vector<std::uint64_t>& ids)
{
  for (std::uint64_t id : ids)
  {
    if (id > 0xffffffffull)
    {
      return false;
    }
  }
  return true;
}

inline void CheckWritableParticleSet(
  const ParticleSet& particles, int particleType, const std::string& path)
{
  CheckParticleType(particleType, path);
  const std::size_t count = particles.Positions.size();
  if (particles.Velocities.size() != count || particles.IDs.size() != count ||
    (!particles.Masses.empty() && particles.Masses.size() != count))
  {
    throw Error(path + ": cannot write particles with " + std::to_string(count) +
      " positions but " + std::to_string(particles.Velocities.size()) + " velocities, " +
      std::to_string(particles.IDs.size()) + " IDs and " + std::to_string(particles.Masses.size()) +
      " masses");
  }
  if (!std::isfinite(particles.ScaleFactor) || particles.ScaleFactor <= 0.0)
  {
    throw Error(path + ": cannot write a snapshot with scale factor " +
      std::to_string(particles.ScaleFactor) + " (need a > 0 for u = v/sqrt(a))");
  }
}

/// The header-only readers behind ReadSnapshotHeader (GadgetLegacyIO.cxx, GadgetHDF5IO.cxx):
/// `path` is a resolved first file; the result has no particles.
ParticleSet ReadGadgetLegacyHeader(const std::string& path, const ReadOptions& options);
ParticleSet ReadGadgetHDF5Header(const std::string& path, const ReadOptions& options);

} // namespace detail
} // namespace darksheet
