// DarkSheet core, private: helpers shared by the GADGET legacy and HDF5 snapshot readers
// and writers (file names of multi-file snapshots, unit names, final checks of a particle
// set) and the header-only readers. Not installed; include only from Core/IO/Gadget*.cxx.
#pragma once

#include "Core/Common/Error.h"
#include "Core/IO/ParticleSet.h"
#include "Core/IO/SnapshotIO.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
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

/// Adds `count` masses to `sum` one after the other (the order fixes the rounding, so every
/// reader sums in snapshot file order). Returns the index of the first mass that is
/// non-finite or negative, at which it stops, or `count`.
inline std::size_t AddMasses(const float* masses, std::size_t count, double& sum)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    if (!std::isfinite(masses[i]) || masses[i] < 0.0f)
    {
      return i;
    }
    sum += masses[i];
  }
  return count;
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
    const std::size_t bad = AddMasses(particles.Masses.data(), particles.Masses.size(), sum);
    if (bad < particles.Masses.size())
    {
      throw Error(path + ": particle ID " + std::to_string(particles.IDs[bad]) +
        " has a non-finite or negative mass");
    }
    particles.ParticleMass = sum / static_cast<double>(particles.Masses.size());
  }
}

// ---------------------------------------------------------------------------------------
// Ranges of particles (ReadSnapshotRange)

/// The particles a read wants, as positions in the snapshot's file order (file 0's particles
/// of the type, then file 1's, ...): [Begin, Begin + Count), or the whole snapshot. A whole
/// read (ReadSnapshot) also checks the blocks/datasets of every file; a range read checks
/// only those of the files it reads from (and file 0, whose blocks the description needs).
struct ParticleRange
{
  bool Whole = true;
  std::uint64_t Begin = 0;
  std::uint64_t Count = 0;

  static ParticleRange All() { return ParticleRange(); }
  static ParticleRange Of(std::uint64_t begin, std::uint64_t count)
  {
    ParticleRange range;
    range.Whole = false;
    range.Begin = begin;
    range.Count = count;
    return range;
  }
  /// How many particles the read returns from a snapshot of `total`.
  std::uint64_t Size(std::uint64_t total) const { return this->Whole ? total : this->Count; }
};

/// What a range wants of one file whose particles of the type are the snapshot positions
/// [fileBegin, fileBegin + fileCount): Count particles from the file's First onwards, to be
/// stored from position Offset of the result.
struct FileSlice
{
  std::uint64_t First = 0;
  std::uint64_t Count = 0;
  std::uint64_t Offset = 0;
};

inline FileSlice SliceOfFile(
  const ParticleRange& range, std::uint64_t fileBegin, std::uint64_t fileCount)
{
  if (range.Whole)
  {
    return FileSlice{ 0, fileCount, fileBegin };
  }
  const std::uint64_t low = std::max(range.Begin, fileBegin);
  const std::uint64_t high = std::min(range.Begin + range.Count, fileBegin + fileCount);
  if (high <= low)
  {
    return FileSlice();
  }
  return FileSlice{ low - fileBegin, high - low, low - range.Begin };
}

/// A range must lie inside the snapshot's `total` particles of the type.
inline void CheckRange(
  const ParticleRange& range, std::uint64_t total, const std::string& path, int particleType)
{
  if (!range.Whole && (range.Begin > total || range.Count > total - range.Begin))
  {
    throw Error(path + ": particle range [" + std::to_string(range.Begin) + ", " +
      std::to_string(range.Begin) + " + " + std::to_string(range.Count) +
      ") lies beyond the snapshot's " + std::to_string(total) + " particles of " +
      TypeName(particleType));
  }
}

/// Reads the masses of snapshot positions [begin, begin + count) into `out` (0 for a file
/// whose MassTable gives the type a mass, as the full read leaves them).
using MassReader = std::function<void(std::uint64_t begin, std::uint64_t count, float* out)>;

/// ParticleMass of a range read of a type with per-particle masses: the mean over the WHOLE
/// snapshot, as a full read gives it (MeanDensity depends on it, and every rank must agree).
/// The sum runs in file order over the range's own masses (already checked by
/// FinishParticleSet) and those outside it, read in chunks of the mass block/dataset alone
/// (4 bytes a particle of the 32 that a full read reads), so the value is bitwise the
/// full read's. A bad mass outside the range is named by its position, not its ID, which
/// this read does not have.
inline double SnapshotMeanMass(const ParticleRange& range, std::uint64_t total,
  const std::vector<float>& rangeMasses, const MassReader& readMasses, const std::string& path)
{
  constexpr std::uint64_t chunk = std::uint64_t(1) << 22;
  double sum = 0.0;
  std::vector<float> buffer;
  const auto addFromFiles = [&](std::uint64_t begin, std::uint64_t end)
  {
    for (std::uint64_t at = begin; at < end; at += chunk)
    {
      const std::uint64_t n = std::min(chunk, end - at);
      buffer.resize(n);
      readMasses(at, n, buffer.data());
      const std::size_t bad = AddMasses(buffer.data(), n, sum);
      if (bad < n)
      {
        throw Error(path + ": particle number " + std::to_string(at + bad) +
          " (in file order) has a non-finite or negative mass");
      }
    }
  };
  addFromFiles(0, range.Begin);
  AddMasses(rangeMasses.data(), rangeMasses.size(), sum);
  addFromFiles(range.Begin + range.Count, total);
  return sum / static_cast<double>(total);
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

/// The readers behind ReadSnapshot (range All) and ReadSnapshotRange: `path` is a resolved
/// first file.
ParticleSet ReadGadgetLegacyRange(
  const std::string& path, const ReadOptions& options, const ParticleRange& range);
ParticleSet ReadGadgetHDF5Range(
  const std::string& path, const ReadOptions& options, const ParticleRange& range);

/// The counts behind ReadSnapshotParticleCount, from the headers as ReadSnapshotHeader
/// reads and checks them.
std::uint64_t CountGadgetLegacyParticles(const std::string& path, const ReadOptions& options);
std::uint64_t CountGadgetHDF5Particles(const std::string& path, const ReadOptions& options);

} // namespace detail
} // namespace darksheet
