// DarkSheet core: GADGET legacy binary snapshots (format 1 and 2, GADGET-2's 256-byte and
// GADGET-4's 192-byte header, either byte order, single or multi-file), format detection
// and the format-2 writer.
//
// Every size in a file is checked before it is used: record markers against the file size
// and against each other, header particle counts against the file size and the block sizes.
// Nothing is allocated from a count that the file's size has not already vouched for.
#include "Core/IO/SnapshotIO.h"

#include "Core/IO/GadgetIOCommon.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace darksheet
{
namespace
{
using detail::GadgetNumTypes;

static_assert(sizeof(glm::vec3) == 3 * sizeof(float), "glm::vec3 must be three packed floats");

// ---------------------------------------------------------------------------------------
// Byte order

bool HostIsLittleEndian()
{
  const std::uint16_t one = 1;
  unsigned char firstByte = 0;
  std::memcpy(&firstByte, &one, 1);
  return firstByte == 1;
}

void SwapBytesInPlace(void* data, std::size_t count, std::size_t elementSize)
{
  unsigned char* bytes = static_cast<unsigned char*>(data);
  if (elementSize == 4)
  {
    for (std::size_t i = 0; i < count; ++i)
    {
      std::uint32_t value;
      std::memcpy(&value, bytes + 4 * i, 4);
      value = __builtin_bswap32(value);
      std::memcpy(bytes + 4 * i, &value, 4);
    }
    return;
  }
  if (elementSize == 8)
  {
    for (std::size_t i = 0; i < count; ++i)
    {
      std::uint64_t value;
      std::memcpy(&value, bytes + 8 * i, 8);
      value = __builtin_bswap64(value);
      std::memcpy(bytes + 8 * i, &value, 8);
    }
    return;
  }
  for (std::size_t i = 0; i < count; ++i)
  {
    std::reverse(bytes + elementSize * i, bytes + elementSize * (i + 1));
  }
}

template <typename T>
T SwappedIf(bool swap, T value)
{
  if (swap)
  {
    SwapBytesInPlace(&value, 1, sizeof(T));
  }
  return value;
}

// ---------------------------------------------------------------------------------------
// Input file with bounds-checked positioned reads

class InputFile
{
public:
  explicit InputFile(const std::string& path)
    : Path(path)
  {
    this->Handle = std::fopen(path.c_str(), "rb");
    if (!this->Handle)
    {
      throw Error(path + ": cannot open file (" + std::strerror(errno) + ")");
    }
    if (fseeko(this->Handle, 0, SEEK_END) != 0)
    {
      std::fclose(this->Handle);
      throw Error(path + ": cannot determine the file size");
    }
    this->FileSize = static_cast<std::uint64_t>(ftello(this->Handle));
  }
  ~InputFile() { std::fclose(this->Handle); }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  std::uint64_t Size() const { return this->FileSize; }
  const std::string& Name() const { return this->Path; }

  void ReadAt(std::uint64_t offset, void* buffer, std::uint64_t bytes) const
  {
    if (offset > this->FileSize || bytes > this->FileSize - offset)
    {
      throw Error(this->Path + ": file is truncated: need bytes " + std::to_string(offset) + ".." +
        std::to_string(offset + bytes) + " of a " + std::to_string(this->FileSize) + "-byte file");
    }
    if (bytes == 0)
    {
      return;
    }
    if (fseeko(this->Handle, static_cast<off_t>(offset), SEEK_SET) != 0 ||
      std::fread(buffer, 1, bytes, this->Handle) != bytes)
    {
      throw Error(this->Path + ": read error at byte " + std::to_string(offset));
    }
  }

private:
  std::string Path;
  std::FILE* Handle = nullptr;
  std::uint64_t FileSize = 0;
};

// ---------------------------------------------------------------------------------------
// Fortran records

struct Record
{
  std::uint64_t Offset = 0; ///< of the leading marker
  std::uint64_t PayloadOffset = 0;
  std::uint64_t Size = 0; ///< payload bytes
  std::uint64_t End() const { return this->PayloadOffset + this->Size + 4; }
};

bool IsKnownFirstMarker(std::uint32_t marker)
{
  return marker == 256 || marker == 192 || marker == 8;
}

/// Byte order of a legacy file from its first record marker (256 or 192: format 1 header;
/// 8: format 2 label). Returns false when the marker fits neither byte order.
bool DetectLegacyByteOrder(std::uint32_t rawMarker, bool& swap)
{
  if (IsKnownFirstMarker(rawMarker))
  {
    swap = false;
    return true;
  }
  if (IsKnownFirstMarker(SwappedIf(true, rawMarker)))
  {
    swap = true;
    return true;
  }
  return false;
}

Record ReadRecordAt(const InputFile& file, std::uint64_t offset, bool swap)
{
  if (offset + 4 > file.Size())
  {
    throw Error(file.Name() + ": file is truncated: record marker expected at byte " +
      std::to_string(offset) + " of a " + std::to_string(file.Size()) + "-byte file");
  }
  std::uint32_t begin = 0;
  file.ReadAt(offset, &begin, 4);
  begin = SwappedIf(swap, begin);
  Record record;
  record.Offset = offset;
  record.PayloadOffset = offset + 4;
  record.Size = begin;
  if (record.End() > file.Size())
  {
    throw Error(file.Name() + ": file is truncated: record at byte " + std::to_string(offset) +
      " holds " + std::to_string(begin) + " bytes but the file has only " +
      std::to_string(file.Size()) + " bytes (or corrupt record marker)");
  }
  std::uint32_t end = 0;
  file.ReadAt(record.PayloadOffset + record.Size, &end, 4);
  end = SwappedIf(swap, end);
  if (end != begin)
  {
    throw Error(file.Name() + ": corrupt record marker: record at byte " + std::to_string(offset) +
      " begins with size " + std::to_string(begin) + " but ends with " + std::to_string(end));
  }
  return record;
}

// ---------------------------------------------------------------------------------------
// Header

struct LegacyHeader
{
  GadgetHeaderVariant Variant = GadgetHeaderVariant::Gadget2;
  std::uint64_t NumPartThisFile[GadgetNumTypes] = {};
  std::uint64_t NumPartTotal[GadgetNumTypes] = {};
  double MassTable[GadgetNumTypes] = {};
  double Time = 0.0;
  double Redshift = 0.0;
  double BoxSize = 0.0;
  int NumFiles = 1;
  Cosmology Cosmo;
};

constexpr std::size_t Gadget2HeaderBytes = 256;
constexpr std::size_t Gadget4HeaderBytes = 192;

/// Typed little reads from a header payload in the file's byte order.
class HeaderBytes
{
public:
  HeaderBytes(std::vector<unsigned char> bytes, bool swap)
    : Bytes(std::move(bytes))
    , Swap(swap)
  {
  }
  template <typename T>
  T Get(std::size_t offset) const
  {
    T value;
    std::memcpy(&value, this->Bytes.data() + offset, sizeof(T));
    return SwappedIf(this->Swap, value);
  }

private:
  std::vector<unsigned char> Bytes;
  bool Swap;
};

std::uint64_t CheckedCount(std::int64_t count, const char* field, int type, const std::string& path)
{
  if (count < 0)
  {
    throw Error(path + ": header " + field + "[" + std::to_string(type) + "] is negative (" +
      std::to_string(count) + ")");
  }
  return static_cast<std::uint64_t>(count);
}

LegacyHeader ParseGadget2Header(const HeaderBytes& bytes, const std::string& path)
{
  LegacyHeader header;
  header.Variant = GadgetHeaderVariant::Gadget2;
  for (int t = 0; t < GadgetNumTypes; ++t)
  {
    header.NumPartThisFile[t] = CheckedCount(bytes.Get<std::int32_t>(4 * t), "npart", t, path);
    header.MassTable[t] = bytes.Get<double>(24 + 8 * t);
    const std::uint64_t low = bytes.Get<std::uint32_t>(96 + 4 * t);
    const std::uint64_t high = bytes.Get<std::uint32_t>(168 + 4 * t);
    header.NumPartTotal[t] = low | (high << 32);
  }
  header.Time = bytes.Get<double>(72);
  header.Redshift = bytes.Get<double>(80);
  header.NumFiles = bytes.Get<std::int32_t>(124);
  header.BoxSize = bytes.Get<double>(128);
  header.Cosmo.OmegaMatter = bytes.Get<double>(136);
  header.Cosmo.OmegaLambda = bytes.Get<double>(144);
  header.Cosmo.HubbleParam = bytes.Get<double>(152);
  return header;
}

LegacyHeader ParseGadget4Header(const HeaderBytes& bytes, const std::string& path)
{
  LegacyHeader header;
  header.Variant = GadgetHeaderVariant::Gadget4;
  for (int t = 0; t < GadgetNumTypes; ++t)
  {
    header.NumPartThisFile[t] = CheckedCount(bytes.Get<std::int64_t>(8 * t), "npart", t, path);
    header.NumPartTotal[t] =
      CheckedCount(bytes.Get<std::int64_t>(48 + 8 * t), "npartTotal", t, path);
    header.MassTable[t] = bytes.Get<double>(96 + 8 * t);
  }
  header.Time = bytes.Get<double>(144);
  header.Redshift = bytes.Get<double>(152);
  header.BoxSize = bytes.Get<double>(160);
  header.NumFiles = bytes.Get<std::int32_t>(168);
  // GADGET-4's own header has no cosmology; Cosmo stays NaN ("file does not say").
  return header;
}

LegacyHeader ReadHeader(const InputFile& file, const Record& record, bool swap)
{
  if (record.Size != Gadget2HeaderBytes && record.Size != Gadget4HeaderBytes)
  {
    throw Error(file.Name() + ": header block HEAD has " + std::to_string(record.Size) +
      " bytes, expected 256 (GADGET-2 header) or 192 (GADGET-4 header)");
  }
  std::vector<unsigned char> bytes(record.Size);
  file.ReadAt(record.PayloadOffset, bytes.data(), record.Size);
  const HeaderBytes header(std::move(bytes), swap);
  LegacyHeader parsed = record.Size == Gadget2HeaderBytes ? ParseGadget2Header(header, file.Name())
                                                          : ParseGadget4Header(header, file.Name());
  if (parsed.NumFiles < 0 || parsed.NumFiles > 1000000)
  {
    throw Error(file.Name() + ": header num_files is " + std::to_string(parsed.NumFiles));
  }
  // Some IC writers leave num_files 0 for a single file.
  parsed.NumFiles = std::max(parsed.NumFiles, 1);
  return parsed;
}

/// Before the blocks are used: a particle takes at least 12 bytes of POS; larger counts are
/// corrupt, and this bound keeps every later size computation far from overflow. (Not a
/// check of the header itself, so the header-only read skips it.)
void CheckCountsFitFile(const InputFile& file, const LegacyHeader& header)
{
  for (int t = 0; t < GadgetNumTypes; ++t)
  {
    if (header.NumPartThisFile[t] > file.Size() / 12)
    {
      throw Error(file.Name() + ": header says " + std::to_string(header.NumPartThisFile[t]) +
        " particles of " + detail::TypeName(t) + " but the file has only " +
        std::to_string(file.Size()) + " bytes (truncated file or corrupt header)");
    }
  }
}

// ---------------------------------------------------------------------------------------
// Block layout of one file

struct Block
{
  bool Present = false;
  std::uint64_t PayloadOffset = 0;
  std::uint64_t Size = 0;
  std::size_t ElementSize = 0; ///< bytes per scalar: 4 or 8 (float/double, 32/64-bit IDs)
};

struct LegacyFile
{
  std::string Path;
  bool Swap = false;
  bool Format2 = false;
  LegacyHeader Header;
  std::uint64_t AfterHeader = 0; ///< byte offset of the first block after HEAD
  bool BlocksLocated = false;    ///< the blocks below are located and checked
  Block Pos, Vel, Id, Mass;

  std::uint64_t ParticlesInFile() const
  {
    std::uint64_t total = 0;
    for (std::uint64_t n : this->Header.NumPartThisFile)
    {
      total += n;
    }
    return total;
  }
  bool TypeHasMassBlockEntries(int t) const
  {
    return this->Header.NumPartThisFile[t] > 0 && this->Header.MassTable[t] == 0.0;
  }
  std::uint64_t MassBlockEntries() const
  {
    std::uint64_t total = 0;
    for (int t = 0; t < GadgetNumTypes; ++t)
    {
      total += this->TypeHasMassBlockEntries(t) ? this->Header.NumPartThisFile[t] : 0;
    }
    return total;
  }
};

void AssignBlock(Block& block, const Record& record)
{
  block.Present = true;
  block.PayloadOffset = record.PayloadOffset;
  block.Size = record.Size;
}

std::string LabelName(const char* label)
{
  return std::string(label, 4);
}

/// Format 2: walk label + data record pairs until POS, VEL, ID (and MASS when needed) are
/// found; unknown blocks are skipped by their size.
void LocateFormat2Blocks(const InputFile& file, LegacyFile& layout, std::uint64_t offset)
{
  const bool needMass = layout.MassBlockEntries() > 0;
  while (offset < file.Size())
  {
    if (layout.Pos.Present && layout.Vel.Present && layout.Id.Present &&
      (layout.Mass.Present || !needMass))
    {
      return;
    }
    const Record labelRecord = ReadRecordAt(file, offset, layout.Swap);
    if (labelRecord.Size != 8)
    {
      throw Error(file.Name() + ": format 2 block label record at byte " + std::to_string(offset) +
        " has " + std::to_string(labelRecord.Size) +
        " bytes instead of 8 (corrupt file or mixed formats)");
    }
    char label[4];
    file.ReadAt(labelRecord.PayloadOffset, label, 4);
    const Record data = ReadRecordAt(file, labelRecord.End(), layout.Swap);
    const std::string name = LabelName(label);
    Block* target = name == "POS " ? &layout.Pos
      : name == "VEL "             ? &layout.Vel
      : name == "ID  "             ? &layout.Id
      : name == "MASS"             ? &layout.Mass
                                   : nullptr;
    if (target && !target->Present)
    {
      AssignBlock(*target, data);
    }
    offset = data.End();
  }
}

/// Format 1: blocks have no names, only their order HEAD, POS, VEL, ID, then MASS when some
/// type has individual masses.
void LocateFormat1Blocks(const InputFile& file, LegacyFile& layout, std::uint64_t offset)
{
  Block* order[] = { &layout.Pos, &layout.Vel, &layout.Id, &layout.Mass };
  const int blocksWanted = layout.MassBlockEntries() > 0 ? 4 : 3;
  for (int i = 0; i < blocksWanted && offset < file.Size(); ++i)
  {
    const Record record = ReadRecordAt(file, offset, layout.Swap);
    AssignBlock(*order[i], record);
    offset = record.End();
  }
}

/// Sets block.ElementSize from the block size, or throws when the size fits neither 4- nor
/// 8-byte elements for `count` particles of `components` values each.
void CheckBlockSize(
  Block& block, const char* label, std::uint64_t count, int components, const std::string& path)
{
  if (!block.Present)
  {
    throw Error(path + ": has no " + label + " block (file truncated or incomplete?)");
  }
  for (std::size_t elementSize : { std::size_t(4), std::size_t(8) })
  {
    if (block.Size == count * components * elementSize)
    {
      block.ElementSize = elementSize;
      return;
    }
  }
  throw Error(path + ": block " + label + " has " + std::to_string(block.Size) +
    " bytes, header says " + std::to_string(count) + " particles of " +
    std::to_string(4 * components) + " or " + std::to_string(8 * components) + " bytes");
}

void ValidateBlockSizes(LegacyFile& layout, int particleType)
{
  const std::uint64_t count = layout.ParticlesInFile();
  if (count == 0)
  {
    return; // a file of a multi-file snapshot may hold no particles, and then no blocks
  }
  CheckBlockSize(layout.Pos, "POS ", count, 3, layout.Path);
  CheckBlockSize(layout.Vel, "VEL ", count, 3, layout.Path);
  CheckBlockSize(layout.Id, "ID  ", count, 1, layout.Path);
  if (layout.TypeHasMassBlockEntries(particleType))
  {
    CheckBlockSize(layout.Mass, "MASS", layout.MassBlockEntries(), 1, layout.Path);
  }
}

/// Reads the byte order, the format and the HEAD record of a legacy file: everything the
/// full and the header-only read share. Blocks are not located (LocateBlocks does that).
LegacyFile ScanLegacyHeader(const InputFile& file)
{
  const std::string& path = file.Name();
  LegacyFile layout;
  layout.Path = path;
  if (file.Size() < 4)
  {
    throw Error(path + ": file is truncated (" + std::to_string(file.Size()) +
      " bytes), too short for a GADGET snapshot");
  }
  std::uint32_t firstMarker = 0;
  file.ReadAt(0, &firstMarker, 4);
  if (!DetectLegacyByteOrder(firstMarker, layout.Swap))
  {
    throw Error(path + ": not a GADGET legacy snapshot (first record marker " +
      std::to_string(firstMarker) + " is neither 256, 192 nor 8 in either byte order)");
  }
  Record headRecord = ReadRecordAt(file, 0, layout.Swap);
  layout.Format2 = headRecord.Size == 8;
  if (layout.Format2)
  {
    char label[4];
    file.ReadAt(headRecord.PayloadOffset, label, 4);
    if (LabelName(label) != "HEAD")
    {
      throw Error(
        path + ": format 2 snapshot starts with block '" + LabelName(label) + "' instead of HEAD");
    }
    headRecord = ReadRecordAt(file, headRecord.End(), layout.Swap);
  }
  layout.Header = ReadHeader(file, headRecord, layout.Swap);
  layout.AfterHeader = headRecord.End();
  return layout;
}

/// Locates and checks the POS, VEL, ID (and MASS) blocks of a file scanned so far only up
/// to its header.
void LocateBlocks(const InputFile& file, LegacyFile& layout, int particleType)
{
  CheckCountsFitFile(file, layout.Header);
  if (layout.Format2)
  {
    LocateFormat2Blocks(file, layout, layout.AfterHeader);
  }
  else
  {
    LocateFormat1Blocks(file, layout, layout.AfterHeader);
  }
  ValidateBlockSizes(layout, particleType);
  layout.BlocksLocated = true;
}

/// A file scanned up to its header: HEAD record, byte order and format.
LegacyFile ScanLegacyFileHeader(const std::string& path)
{
  const InputFile file(path);
  return ScanLegacyHeader(file);
}

/// Locates the blocks of a file scanned up to its header (opening it again).
void LocateBlocks(LegacyFile& layout, int particleType)
{
  const InputFile file(layout.Path);
  LocateBlocks(file, layout, particleType);
}

// ---------------------------------------------------------------------------------------
// Reading blocks

/// Reads `count` elements of type Source starting at element `first` of a block and stores
/// them converted to Target, in chunks so that a conversion never needs a second full-size
/// buffer.
template <typename Source, typename Target>
void ReadConverted(const InputFile& file, const Block& block, std::uint64_t first,
  std::uint64_t count, bool swap, Target* out)
{
  constexpr std::uint64_t chunk = 1 << 20;
  std::vector<Source> buffer(std::min(count, chunk));
  for (std::uint64_t done = 0; done < count; done += chunk)
  {
    const std::uint64_t n = std::min(chunk, count - done);
    file.ReadAt(
      block.PayloadOffset + (first + done) * sizeof(Source), buffer.data(), n * sizeof(Source));
    if (swap)
    {
      SwapBytesInPlace(buffer.data(), n, sizeof(Source));
    }
    for (std::uint64_t i = 0; i < n; ++i)
    {
      out[done + i] = static_cast<Target>(buffer[i]);
    }
  }
}

/// Reads `count` scalars starting at scalar `first` of a block of 4- or 8-byte elements
/// into `out`. Same-size data goes straight from one fread into the destination.
template <typename Target, typename Source4, typename Source8>
void ReadScalars(const InputFile& file, const Block& block, std::uint64_t first,
  std::uint64_t count, bool swap, Target* out)
{
  if (sizeof(Target) == block.ElementSize)
  {
    file.ReadAt(block.PayloadOffset + first * sizeof(Target), out, count * sizeof(Target));
    if (swap)
    {
      SwapBytesInPlace(out, count, sizeof(Target));
    }
  }
  else if (block.ElementSize == 4)
  {
    ReadConverted<Source4>(file, block, first, count, swap, out);
  }
  else
  {
    ReadConverted<Source8>(file, block, first, count, swap, out);
  }
}

std::uint64_t FirstOfType(const LegacyFile& layout, int particleType, bool massBlock)
{
  std::uint64_t first = 0;
  for (int t = 0; t < particleType; ++t)
  {
    if (!massBlock || layout.TypeHasMassBlockEntries(t))
    {
      first += layout.Header.NumPartThisFile[t];
    }
  }
  return first;
}

void ScaleVelocities(glm::vec3* velocities, std::uint64_t count, double factor)
{
  for (std::uint64_t i = 0; i < count; ++i)
  {
    for (int axis = 0; axis < 3; ++axis)
    {
      velocities[i][axis] = static_cast<float>(velocities[i][axis] * factor);
    }
  }
}

/// Reads the slice of this file's particles of the requested type into the arrays: seeks to
/// the slice's elements in each block, so only they are read.
void ReadLegacyFileParticles(const LegacyFile& layout, int particleType,
  const detail::FileSlice& slice, ParticleSet& particles, const std::function<void()>& blockDone)
{
  const std::uint64_t count = slice.Count;
  if (count == 0)
  {
    return;
  }
  const std::size_t offset = slice.Offset;
  const InputFile file(layout.Path);
  const std::uint64_t first = FirstOfType(layout, particleType, false) + slice.First;
  float* positions = &particles.Positions[offset][0];
  ReadScalars<float, float, double>(file, layout.Pos, 3 * first, 3 * count, layout.Swap, positions);
  blockDone();
  float* velocities = &particles.Velocities[offset][0];
  ReadScalars<float, float, double>(
    file, layout.Vel, 3 * first, 3 * count, layout.Swap, velocities);
  ScaleVelocities(&particles.Velocities[offset], count, std::sqrt(layout.Header.Time));
  blockDone();
  ReadScalars<std::uint64_t, std::uint32_t, std::uint64_t>(
    file, layout.Id, first, count, layout.Swap, &particles.IDs[offset]);
  blockDone();
  if (layout.TypeHasMassBlockEntries(particleType))
  {
    ReadScalars<float, float, double>(file, layout.Mass,
      FirstOfType(layout, particleType, true) + slice.First, count, layout.Swap,
      &particles.Masses[offset]);
    blockDone();
  }
}

std::string DescribeLegacy(const LegacyFile& layout, int numFiles)
{
  std::string text = layout.Format2 ? "GADGET format 2, " : "GADGET format 1, ";
  text += layout.Header.Variant == GadgetHeaderVariant::Gadget2 ? "GADGET-2 header, "
                                                                : "GADGET-4 header, ";
  text += (layout.Swap == HostIsLittleEndian()) ? "big-endian, " : "little-endian, ";
  if (layout.Pos.ElementSize != 0)
  {
    text += layout.Pos.ElementSize == 8 ? "double positions, " : "float positions, ";
    text += layout.Id.ElementSize == 8 ? "64-bit IDs, " : "32-bit IDs, ";
  }
  text += std::to_string(numFiles) + (numFiles == 1 ? " file" : " files");
  return text;
}

/// Cross-checks the per-file counts of one snapshot against file 0's npartTotal and returns
/// the number of particles of the type.
std::uint64_t CheckFileSet(const std::vector<LegacyFile>& files, int particleType)
{
  const LegacyHeader& first = files.front().Header;
  std::uint64_t expected = first.NumPartTotal[particleType];
  std::uint64_t sum = 0;
  for (const LegacyFile& file : files)
  {
    sum += file.Header.NumPartThisFile[particleType];
  }
  if (expected == 0)
  {
    expected = sum; // some IC writers leave npartTotal empty; the per-file counts decide
  }
  detail::CheckHasParticles(expected, files.front().Path, particleType);
  if (sum != expected)
  {
    throw Error(files.front().Path + ": the " + std::to_string(files.size()) + " file(s) hold " +
      std::to_string(sum) + " particles of " + detail::TypeName(particleType) +
      ", header npartTotal says " + std::to_string(expected));
  }
  return sum;
}

/// Which files' blocks a scan locates: none (header-only reads), or those a read of
/// `Range` needs: every file for a whole read (ReadSnapshot checks them all); else file 0
/// (its block precision is part of SourceDescription), the files the range touches, and,
/// where file 0's MassTable gives the type per-particle masses, every file (the mean mass
/// reads all MASS blocks).
struct BlockNeeds
{
  bool Any = false;
  detail::ParticleRange Range;

  static BlockNeeds None() { return BlockNeeds(); }
  static BlockNeeds ForRead(const detail::ParticleRange& range)
  {
    BlockNeeds needs;
    needs.Any = true;
    needs.Range = range;
    return needs;
  }
  bool Of(int index, const LegacyFile& file, const LegacyFile& fileZero,
    std::uint64_t firstParticle, int particleType) const
  {
    if (!this->Any)
    {
      return false;
    }
    const std::uint64_t count = file.Header.NumPartThisFile[particleType];
    return this->Range.Whole || index == 0 || fileZero.Header.MassTable[particleType] == 0.0 ||
      detail::SliceOfFile(this->Range, firstParticle, count).Count > 0;
  }
};

/// Scans files 0..`end`-1 of the snapshot whose file `anyPath` (already scanned up to its
/// header as `given`, which may be any of them) says how many files there are: their
/// headers, and the blocks of those `needs` names.
std::vector<LegacyFile> ScanFiles(
  const std::string& anyPath, LegacyFile given, int end, int particleType, const BlockNeeds& needs)
{
  const int numFiles = given.Header.NumFiles;
  std::vector<LegacyFile> files;
  std::uint64_t firstParticle = 0; // snapshot position of file i's first particle of the type
  for (int i = 0; i < end; ++i)
  {
    const std::string path = detail::SnapshotFilePath(anyPath, i, numFiles);
    if (path == anyPath)
    {
      files.push_back(std::move(given));
    }
    else if (!detail::IsRegularFile(path))
    {
      throw Error(anyPath + ": header says the snapshot has " + std::to_string(numFiles) +
        " files, but " + path + " does not exist");
    }
    else
    {
      files.push_back(ScanLegacyFileHeader(path));
    }
    LegacyFile& file = files.back();
    if (needs.Of(i, file, files.front(), firstParticle, particleType))
    {
      LocateBlocks(file, particleType);
    }
    firstParticle += file.Header.NumPartThisFile[particleType];
  }
  return files;
}

/// Scans every file of the snapshot, in file order 0..N-1 whichever of them `anyPath` names.
std::vector<LegacyFile> ScanAllFiles(
  const std::string& anyPath, int particleType, const BlockNeeds& needs)
{
  LegacyFile given = ScanLegacyFileHeader(anyPath);
  const int numFiles = given.Header.NumFiles;
  return ScanFiles(anyPath, std::move(given), numFiles, particleType, needs);
}

/// The header of the snapshot alone: file 0's HEAD record, checked as the full read checks
/// it. Returns the header-only layout of file 0; `numFiles` is the snapshot's file count and
/// `total` its number of particles of the type. The other files are read (their HEAD
/// records only) just when npartTotal of a multi-file snapshot is empty, because then only
/// their per-file counts tell the total.
LegacyFile ScanSnapshotHeader(
  const std::string& anyPath, int particleType, int& numFiles, std::uint64_t& total)
{
  LegacyFile given = ScanLegacyFileHeader(anyPath);
  numFiles = given.Header.NumFiles;
  std::vector<LegacyFile> files =
    ScanFiles(anyPath, std::move(given), 1, particleType, BlockNeeds::None());
  if (numFiles > 1)
  {
    total = files.front().Header.NumPartTotal[particleType];
    if (total != 0)
    {
      return std::move(files.front());
    }
    files = ScanAllFiles(anyPath, particleType, BlockNeeds::None());
  }
  total = CheckFileSet(files, particleType);
  return std::move(files.front());
}

/// The header fields of the particle set from file 0's header; shared by the full and the
/// header-only read. ParticleMass is the MassTable entry (0 for per-particle masses).
void SetHeaderFields(
  ParticleSet& particles, const LegacyFile& first, int numFiles, int particleType)
{
  const LegacyHeader& header = first.Header;
  particles.ParticleMass = header.MassTable[particleType];
  for (double& edge : particles.BoxSize)
  {
    edge = header.BoxSize;
  }
  particles.ScaleFactor = header.Time;
  particles.Redshift = header.Redshift;
  particles.Cosmo = header.Cosmo;
  particles.SourceDescription = DescribeLegacy(first, numFiles);
}

// ---------------------------------------------------------------------------------------
// Writing

class OutputFile
{
public:
  explicit OutputFile(const std::string& path)
    : Path(path)
  {
    this->Handle = std::fopen(path.c_str(), "wb");
    if (!this->Handle)
    {
      throw Error(path + ": cannot create file (" + std::strerror(errno) + ")");
    }
  }
  ~OutputFile()
  {
    if (this->Handle)
    {
      std::fclose(this->Handle);
      std::remove(this->Path.c_str()); // never leave a half-written snapshot behind
    }
  }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void Write(const void* data, std::size_t bytes)
  {
    if (bytes > 0 && std::fwrite(data, 1, bytes, this->Handle) != bytes)
    {
      throw Error(this->Path + ": write failed (" + std::strerror(errno) + ")");
    }
  }
  template <typename T>
  void WriteLittleEndian(T value)
  {
    if (!HostIsLittleEndian())
    {
      SwapBytesInPlace(&value, 1, sizeof(T));
    }
    this->Write(&value, sizeof(T));
  }
  void Close()
  {
    const int status = std::fclose(this->Handle);
    this->Handle = nullptr;
    if (status != 0)
    {
      std::remove(this->Path.c_str());
      throw Error(this->Path + ": write failed when closing the file");
    }
  }

private:
  std::string Path;
  std::FILE* Handle = nullptr;
};

/// Little-endian header payload under construction.
class HeaderBuilder
{
public:
  explicit HeaderBuilder(std::size_t size)
    : Bytes(size, 0)
  {
  }
  template <typename T>
  void Put(std::size_t offset, T value)
  {
    if (!HostIsLittleEndian())
    {
      SwapBytesInPlace(&value, 1, sizeof(T));
    }
    std::memcpy(this->Bytes.data() + offset, &value, sizeof(T));
  }
  const std::vector<unsigned char>& Data() const { return this->Bytes; }

private:
  std::vector<unsigned char> Bytes;
};

double ZeroIfNaN(double value)
{
  return std::isnan(value) ? 0.0 : value;
}

std::vector<unsigned char> BuildGadget2Header(
  const ParticleSet& particles, int type, double massTableEntry)
{
  const std::uint64_t count = particles.Size();
  HeaderBuilder header(Gadget2HeaderBytes);
  header.Put<std::int32_t>(4 * type, static_cast<std::int32_t>(count));
  header.Put<double>(24 + 8 * type, massTableEntry);
  header.Put<double>(72, particles.ScaleFactor);
  header.Put<double>(80, particles.Redshift);
  header.Put<std::uint32_t>(96 + 4 * type, static_cast<std::uint32_t>(count & 0xffffffffu));
  header.Put<std::int32_t>(124, 1); // num_files
  header.Put<double>(128, particles.BoxSize[0]);
  header.Put<double>(136, ZeroIfNaN(particles.Cosmo.OmegaMatter));
  header.Put<double>(144, ZeroIfNaN(particles.Cosmo.OmegaLambda));
  header.Put<double>(152, ZeroIfNaN(particles.Cosmo.HubbleParam));
  header.Put<std::uint32_t>(168 + 4 * type, static_cast<std::uint32_t>(count >> 32));
  header.Put<std::int64_t>(208 + 8 * type, static_cast<std::int64_t>(count)); // GADGET-4 fill
  return header.Data();
}

std::vector<unsigned char> BuildGadget4Header(
  const ParticleSet& particles, int type, double massTableEntry)
{
  const std::int64_t count = static_cast<std::int64_t>(particles.Size());
  HeaderBuilder header(Gadget4HeaderBytes);
  header.Put<std::int64_t>(8 * type, count);
  header.Put<std::int64_t>(48 + 8 * type, count);
  header.Put<double>(96 + 8 * type, massTableEntry);
  header.Put<double>(144, particles.ScaleFactor);
  header.Put<double>(152, particles.Redshift);
  header.Put<double>(160, particles.BoxSize[0]);
  header.Put<std::int32_t>(168, 1); // num_files
  return header.Data();
}

void WriteRecordMarker(OutputFile& out, std::uint64_t bytes)
{
  out.WriteLittleEndian<std::uint32_t>(static_cast<std::uint32_t>(bytes));
}

void WriteBlockLabel(OutputFile& out, const char* label, std::uint64_t payloadBytes)
{
  WriteRecordMarker(out, 8);
  out.Write(label, 4);
  out.WriteLittleEndian<std::int32_t>(static_cast<std::int32_t>(payloadBytes + 8));
  WriteRecordMarker(out, 8);
}

/// Writes one labelled block of `count` values produced by value(i) as type T.
template <typename T, typename ValueOf>
void WriteBlock(OutputFile& out, const char* label, std::size_t count, ValueOf value)
{
  const std::uint64_t bytes = static_cast<std::uint64_t>(count) * sizeof(T);
  WriteBlockLabel(out, label, bytes);
  WriteRecordMarker(out, bytes);
  constexpr std::size_t chunk = 1 << 18;
  std::vector<T> buffer(std::min(count, chunk));
  for (std::size_t done = 0; done < count; done += chunk)
  {
    const std::size_t n = std::min(chunk, count - done);
    for (std::size_t i = 0; i < n; ++i)
    {
      buffer[i] = value(done + i);
    }
    if (!HostIsLittleEndian())
    {
      SwapBytesInPlace(buffer.data(), n, sizeof(T));
    }
    out.Write(buffer.data(), n * sizeof(T));
  }
  WriteRecordMarker(out, bytes);
}

} // namespace

// -----------------------------------------------------------------------------------------

SnapshotFormat DetectSnapshotFormat(const std::string& path)
{
  const std::string first = detail::ResolveFirstSnapshotFile(path);
  const InputFile file(first);
  static const unsigned char hdf5Signature[8] = { 0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n' };
  // HDF5 allows a user block before the superblock, so the signature may sit at 0 or at a
  // power of two from 512 on.
  for (std::uint64_t offset = 0; offset + 8 <= file.Size(); offset = offset ? 2 * offset : 512)
  {
    unsigned char bytes[8];
    file.ReadAt(offset, bytes, 8);
    if (std::memcmp(bytes, hdf5Signature, 8) == 0)
    {
      return SnapshotFormat::HDF5;
    }
  }
  if (file.Size() >= 4)
  {
    std::uint32_t marker = 0;
    file.ReadAt(0, &marker, 4);
    bool swap = false;
    if (DetectLegacyByteOrder(marker, swap))
    {
      return SnapshotFormat::GadgetLegacy;
    }
  }
  return SnapshotFormat::Unknown;
}

namespace
{

/// Calls `legacy` or `hdf5` with the first file of `path`, by the file's content.
template <typename Legacy, typename HDF5>
auto ByFormat(const std::string& path, const Legacy& legacy, const HDF5& hdf5)
  -> decltype(legacy(path))
{
  const std::string first = detail::ResolveFirstSnapshotFile(path);
  switch (DetectSnapshotFormat(first))
  {
    case SnapshotFormat::GadgetLegacy:
      return legacy(first);
    case SnapshotFormat::HDF5:
      return hdf5(first);
    case SnapshotFormat::Unknown:
      break;
  }
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(first, error);
  if (!error && size < 4)
  {
    throw Error(first + ": file is truncated (" + std::to_string(size) +
      " bytes), too short to be a snapshot");
  }
  throw Error(first +
    ": not a recognised snapshot format (neither HDF5 nor GADGET format "
    "1/2: first record marker is not 256, 192 or 8)");
}

/// The masses of snapshot positions [begin, begin + count) of a scanned file set, for the
/// mean mass of a range read: the MASS blocks alone.
void ReadLegacyMasses(const std::vector<LegacyFile>& files, int particleType, std::uint64_t begin,
  std::uint64_t count, float* out)
{
  const detail::ParticleRange wanted = detail::ParticleRange::Of(begin, count);
  std::uint64_t firstParticle = 0;
  for (const LegacyFile& layout : files)
  {
    const std::uint64_t inFile = layout.Header.NumPartThisFile[particleType];
    const detail::FileSlice slice = detail::SliceOfFile(wanted, firstParticle, inFile);
    firstParticle += inFile;
    if (slice.Count == 0)
    {
      continue;
    }
    if (!layout.TypeHasMassBlockEntries(particleType))
    {
      std::fill(out + slice.Offset, out + slice.Offset + slice.Count, 0.0f); // as a full read
      continue;
    }
    const InputFile file(layout.Path);
    ReadScalars<float, float, double>(file, layout.Mass,
      FirstOfType(layout, particleType, true) + slice.First, slice.Count, layout.Swap,
      out + slice.Offset);
  }
}

std::size_t FilesWithParticlesIn(
  const std::vector<LegacyFile>& files, int particleType, const detail::ParticleRange& range)
{
  std::size_t touched = 0;
  std::uint64_t firstParticle = 0;
  for (const LegacyFile& file : files)
  {
    const std::uint64_t inFile = file.Header.NumPartThisFile[particleType];
    touched += detail::SliceOfFile(range, firstParticle, inFile).Count > 0;
    firstParticle += inFile;
  }
  return touched;
}

} // namespace

ParticleSet ReadSnapshot(const std::string& path, const ReadOptions& options)
{
  return ByFormat(
    path, [&](const std::string& first) { return ReadGadgetLegacy(first, options); },
    [&](const std::string& first) { return ReadGadgetHDF5(first, options); });
}

ParticleSet ReadSnapshotHeader(const std::string& path, const ReadOptions& options)
{
  return ByFormat(
    path, [&](const std::string& first) { return detail::ReadGadgetLegacyHeader(first, options); },
    [&](const std::string& first) { return detail::ReadGadgetHDF5Header(first, options); });
}

std::uint64_t ReadSnapshotParticleCount(const std::string& path, const ReadOptions& options)
{
  return ByFormat(
    path,
    [&](const std::string& first) { return detail::CountGadgetLegacyParticles(first, options); },
    [&](const std::string& first) { return detail::CountGadgetHDF5Particles(first, options); });
}

ParticleSet ReadSnapshotRange(
  const std::string& path, const ReadOptions& options, std::uint64_t begin, std::uint64_t count)
{
  const detail::ParticleRange range = detail::ParticleRange::Of(begin, count);
  return ByFormat(
    path,
    [&](const std::string& first) { return detail::ReadGadgetLegacyRange(first, options, range); },
    [&](const std::string& first) { return detail::ReadGadgetHDF5Range(first, options, range); });
}

ParticleSet ReadGadgetLegacy(const std::string& path, const ReadOptions& options)
{
  detail::CheckParticleType(options.ParticleType, path);
  return detail::ReadGadgetLegacyRange(
    detail::ResolveFirstSnapshotFile(path), options, detail::ParticleRange::All());
}

namespace detail
{

ParticleSet ReadGadgetLegacyRange(
  const std::string& firstPath, const ReadOptions& options, const ParticleRange& range)
{
  const int type = options.ParticleType;
  CheckParticleType(type, firstPath);
  const std::vector<LegacyFile> files = ScanAllFiles(firstPath, type, BlockNeeds::ForRead(range));
  const std::uint64_t total = CheckFileSet(files, type);
  CheckRange(range, total, firstPath, type);
  const LegacyHeader& header = files.front().Header;
  CheckScaleFactor(header.Time, firstPath);

  const bool individualMasses = header.MassTable[type] == 0.0;
  ParticleSet particles;
  particles.Allocate(range.Size(total), individualMasses);
  const std::size_t blocksPerFile = individualMasses ? 4 : 3;
  const std::size_t filesToRead =
    range.Whole ? files.size() : FilesWithParticlesIn(files, type, range);
  std::size_t blocksDone = 0;
  const auto blockDone = [&]()
  {
    ++blocksDone;
    if (options.Progress)
    {
      options.Progress(double(blocksDone) / double(blocksPerFile * filesToRead));
    }
  };
  std::uint64_t firstParticle = 0;
  for (const LegacyFile& file : files)
  {
    const std::uint64_t inFile = file.Header.NumPartThisFile[type];
    ReadLegacyFileParticles(
      file, type, SliceOfFile(range, firstParticle, inFile), particles, blockDone);
    firstParticle += inFile;
  }

  SetHeaderFields(particles, files.front(), static_cast<int>(files.size()), type);
  FinishParticleSet(particles, firstPath);
  if (individualMasses && !range.Whole)
  {
    particles.ParticleMass = SnapshotMeanMass(
      range, total, particles.Masses,
      [&](std::uint64_t begin, std::uint64_t count, float* out)
      { ReadLegacyMasses(files, type, begin, count, out); },
      firstPath);
  }
  if (options.Progress)
  {
    options.Progress(1.0);
  }
  return particles;
}

/// File 0's header, checked as every read checks it (type, records, scale factor), with
/// the set's file count and particle total.
struct CheckedLegacyHeader
{
  std::string FirstPath;
  LegacyFile First;
  int NumFiles = 1;
  std::uint64_t Total = 0;
};

CheckedLegacyHeader ReadCheckedLegacyHeader(const std::string& path, int type)
{
  CheckParticleType(type, path);
  CheckedLegacyHeader header;
  header.FirstPath = ResolveFirstSnapshotFile(path);
  header.First = ScanSnapshotHeader(header.FirstPath, type, header.NumFiles, header.Total);
  CheckScaleFactor(header.First.Header.Time, header.FirstPath);
  return header;
}

ParticleSet ReadGadgetLegacyHeader(const std::string& path, const ReadOptions& options)
{
  const CheckedLegacyHeader header = ReadCheckedLegacyHeader(path, options.ParticleType);
  ParticleSet particles;
  SetHeaderFields(particles, header.First, header.NumFiles, options.ParticleType);
  FinishParticleSet(particles, header.FirstPath);
  return particles;
}

std::uint64_t CountGadgetLegacyParticles(const std::string& path, const ReadOptions& options)
{
  return ReadCheckedLegacyHeader(path, options.ParticleType).Total;
}

} // namespace detail

void WriteGadgetFormat2(const std::string& path, const ParticleSet& particles,
  GadgetHeaderVariant headerVariant, int particleType)
{
  detail::CheckWritableParticleSet(particles, particleType, path);
  const std::size_t count = particles.Size();
  // Fortran record markers are 32-bit: a POS block must stay below 4 GiB.
  if (count > (0x7fffffffull - 8) / 12)
  {
    throw Error(path + ": " + std::to_string(count) +
      " particles do not fit in one legacy GADGET file (record size limit)");
  }
  const bool individualMasses = !particles.Masses.empty();
  const double massTableEntry = individualMasses ? 0.0 : particles.ParticleMass;
  const std::vector<unsigned char> header = headerVariant == GadgetHeaderVariant::Gadget2
    ? BuildGadget2Header(particles, particleType, massTableEntry)
    : BuildGadget4Header(particles, particleType, massTableEntry);

  OutputFile out(path);
  WriteBlockLabel(out, "HEAD", header.size());
  WriteRecordMarker(out, header.size());
  out.Write(header.data(), header.size());
  WriteRecordMarker(out, header.size());

  const auto& positions = particles.Positions;
  WriteBlock<float>(out, "POS ", 3 * count, [&](std::size_t i) { return positions[i / 3][i % 3]; });
  const double inverseSqrtA = 1.0 / std::sqrt(particles.ScaleFactor);
  const auto& velocities = particles.Velocities;
  WriteBlock<float>(out, "VEL ", 3 * count,
    [&](std::size_t i) { return static_cast<float>(velocities[i / 3][i % 3] * inverseSqrtA); });
  const auto& ids = particles.IDs;
  if (detail::AllIDsFit32Bits(ids))
  {
    WriteBlock<std::uint32_t>(
      out, "ID  ", count, [&](std::size_t i) { return static_cast<std::uint32_t>(ids[i]); });
  }
  else
  {
    WriteBlock<std::uint64_t>(out, "ID  ", count, [&](std::size_t i) { return ids[i]; });
  }
  if (individualMasses && count > 0)
  {
    const auto& masses = particles.Masses;
    WriteBlock<float>(out, "MASS", count, [&](std::size_t i) { return masses[i]; });
  }
  out.Close();
}

} // namespace darksheet
