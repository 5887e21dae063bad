// DarkSheet core: reading and writing N-body snapshots (GADGET legacy formats 1 and 2,
// GADGET-4 / AREPO / SWIFT HDF5). Every reader returns particles in FILE order; putting
// them on the Lagrangian grid is LagrangianGrid's job.
#pragma once

#include "Core/IO/ParticleSet.h"

#include <cstdint>
#include <functional>
#include <string>

namespace darksheet
{

struct ReadOptions
{
  int ParticleType = 1; ///< GADGET particle type 0..5; 1 is the (high-res) dark matter
  /// Called with the fraction done in [0,1]; may be empty.
  std::function<void(double)> Progress;
};

enum class SnapshotFormat
{
  Unknown,
  GadgetLegacy, ///< Fortran-record binary, format 1 or 2, either header, either byte order
  HDF5
};

enum class GadgetHeaderVariant
{
  Gadget2, ///< 256-byte header of GADGET-2/3 (and GADGET-4 built with GADGET2_HEADER)
  Gadget4  ///< GADGET-4's native 192-byte header
};

/// Looks at the first bytes of the file (of file ".0" for a multi-file snapshot).
SnapshotFormat DetectSnapshotFormat(const std::string& path);

/// Reads one particle type of a snapshot in any supported format. `path` may name a single
/// file, the first file of a multi-file snapshot ("snap.0", "snap.0.hdf5") or its base name
/// ("snap", "snap.hdf5" when only "snap.0.hdf5"... exist). Throws darksheet::Error naming
/// the file and the problem.
ParticleSet ReadSnapshot(const std::string& path, const ReadOptions& options = {});

/// Reads only the header of a snapshot: the returned set has no particles but its box,
/// scale factor, redshift, cosmology, units, particle mass and SourceDescription are set,
/// as ReadSnapshot would set them. Legacy files: only the HEAD record of file 0 is read
/// (npartTotal gives the count; only where a multi-file snapshot leaves it empty are the
/// other files' HEAD records read too). HDF5: only the attributes of /Header, /Parameters,
/// /Cosmology and /Units of file 0. What the header holds is checked as ReadSnapshot
/// checks it (a missing file, bad record markers, no particles of the type, a scale factor
/// <= 0 throw darksheet::Error naming the file); the particle data are not looked at, so a
/// legacy file truncated after its header still gives its header. (A truncated HDF5 file
/// does not: HDF5 refuses to open it.) Differences from ReadSnapshot:
/// - ParticleMass is the MassTable entry, so 0 where the type has per-particle masses
///   (ReadSnapshot gives their mean, which needs the masses).
/// - For legacy files SourceDescription leaves out the precision of the blocks ("float
///   positions, 32-bit IDs"), which only the blocks after the header tell.
ParticleSet ReadSnapshotHeader(const std::string& path, const ReadOptions& options = {});

/// Number of particles of options.ParticleType in the whole snapshot (all files of a
/// multi-file set), from the headers only: npartTotal / NumPart_Total of file 0 (for a
/// legacy set whose npartTotal is empty, the sum of every file's npart). It is the Size()
/// ReadSnapshot gives whenever ReadSnapshot succeeds. The header is checked as
/// ReadSnapshotHeader checks it; a snapshot without particles of the type throws (as
/// ReadSnapshot does) rather than giving 0.
std::uint64_t ReadSnapshotParticleCount(const std::string& path, const ReadOptions& options = {});

/// Particles [begin, begin + count) of the snapshot's FILE order (file 0's particles in
/// file order, then file 1's, ...): exactly the same values, in the same order, as
/// ReadSnapshot(path, options) gives at those positions, with the same metadata (box,
/// scale factor, cosmology, units, ParticleMass, SourceDescription...). Only the files and
/// byte/hyperslab ranges that hold them are read (HDF5 hyperslabs of single files; whole
/// files skipped in multi-file sets; seeks in legacy format 1/2 files). count 0 gives an
/// empty set with the metadata. A range beyond the total throws darksheet::Error.
///
/// What is read besides the range itself: the header of every file (their particle counts
/// place the range); the block layout (record markers) of file 0 and of the files the range
/// touches, checked as ReadSnapshot checks it, so a truncated or corrupt file among those
/// throws the same error naming it; HDF5 dataset shapes of the files the range touches.
/// Files the range does not touch are not checked beyond their header, so an error there
/// shows only in the reads that touch them.
/// Where the type has per-particle masses, Masses holds the range's masses and
/// ParticleMass is still the mean over ALL particles, bitwise as ReadSnapshot gives it: the
/// mass block/dataset (alone) of the rest of the snapshot is read for it. Options.Progress
/// reports the range's blocks/files.
ParticleSet ReadSnapshotRange(
  const std::string& path, const ReadOptions& options, std::uint64_t begin, std::uint64_t count);

ParticleSet ReadGadgetLegacy(const std::string& path, const ReadOptions& options = {});
ParticleSet ReadGadgetHDF5(const std::string& path, const ReadOptions& options = {});

/// Writes the particles as particle type `particleType` of a single-file snapshot in
/// legacy format 2 (little-endian, float positions and velocities, 32-bit IDs when they
/// fit, else 64-bit), with velocities in GADGET's u = v/sqrt(a) convention.
void WriteGadgetFormat2(const std::string& path, const ParticleSet& particles,
  GadgetHeaderVariant header = GadgetHeaderVariant::Gadget2, int particleType = 1);

/// Writes a GADGET-4 style HDF5 snapshot (Header attributes, PartType<t>/Coordinates,
/// Velocities, ParticleIDs, and Masses only when masses differ).
void WriteGadgetHDF5(const std::string& path, const ParticleSet& particles, int particleType = 1);

} // namespace darksheet
