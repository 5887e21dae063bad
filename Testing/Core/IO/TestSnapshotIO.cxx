// Tests of the snapshot readers and writers (Core/IO/GadgetLegacyIO.cxx, Core/IO/GadgetHDF5IO.cxx)
// against the real GADGET-4 files in Testing/Data/gadget4-n32 (see its README.md) and
// against variants made from them here: byte-swapped, label-stripped, split into files,
// re-precisioned, rewritten, and broken in the ways real files break.
//
// The byte-level helpers below parse and build GADGET files independently of the reader,
// so that a shared misunderstanding cannot make both sides agree.
#include "Core/Common/Error.h"
#include "Core/IO/SnapshotIO.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include <unistd.h>

#ifndef DARKSHEET_TEST_DATA_DIR
#error "DARKSHEET_TEST_DATA_DIR must be defined"
#endif

namespace
{
namespace fs = std::filesystem;
using darksheet::GadgetHeaderVariant;
using darksheet::ParticleSet;
using darksheet::ReadOptions;
using darksheet::SnapshotFormat;
using Bytes = std::vector<unsigned char>;

constexpr std::size_t RealCount = 32768;
constexpr double RealMass = 31.75450602357227; // MassTable[1] (README rounds it)
const char* const Variants[] = { "hdf5", "format2", "format2_gadget2header" };

std::string DataDir()
{
  return std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32";
}

std::string RealSnapshot(const std::string& variant, int index)
{
  const std::string name = "snapshot_00" + std::to_string(index);
  return DataDir() + "/" + variant + "/" + name + (variant == "hdf5" ? ".hdf5" : "");
}

// ---------------------------------------------------------------------------------------
// Files and bytes

Bytes ReadFileBytes(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteFileBytes(const std::string& path, const Bytes& bytes)
{
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

template <typename T>
T Get(const Bytes& bytes, std::size_t offset)
{
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));
  return value;
}

template <typename T>
void Put(Bytes& bytes, std::size_t offset, T value)
{
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

template <typename T>
void Append(Bytes& bytes, T value)
{
  const std::size_t at = bytes.size();
  bytes.resize(at + sizeof(T));
  Put(bytes, at, value);
}

void AppendBytes(Bytes& bytes, const Bytes& more)
{
  bytes.insert(bytes.end(), more.begin(), more.end());
}

/// A fresh directory per test, removed afterwards.
class SnapshotIOTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    static std::atomic<int> counter{ 0 };
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    this->Dir = fs::temp_directory_path() /
      ("darksheet_snapio_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
        info->name());
    fs::create_directories(this->Dir);
  }
  void TearDown() override
  {
    std::error_code ignored;
    fs::remove_all(this->Dir, ignored);
  }
  std::string Temp(const std::string& name) const { return (this->Dir / name).string(); }

  fs::path Dir;
};

// ---------------------------------------------------------------------------------------
// An independent little GADGET record parser and builder (little-endian)

struct RawRecord
{
  std::size_t Offset; ///< leading marker
  std::size_t PayloadOffset;
  std::uint32_t Size;
  std::size_t End() const { return this->PayloadOffset + this->Size + 4; }
};

std::vector<RawRecord> ParseRecords(const Bytes& bytes)
{
  std::vector<RawRecord> records;
  for (std::size_t offset = 0; offset + 4 <= bytes.size();)
  {
    const std::uint32_t size = Get<std::uint32_t>(bytes, offset);
    records.push_back({ offset, offset + 4, size });
    offset += size + 8;
  }
  return records;
}

/// Format 2: the data record labelled `label` ("POS ", ...).
RawRecord FindBlock(const Bytes& bytes, const std::string& label)
{
  const std::vector<RawRecord> records = ParseRecords(bytes);
  for (std::size_t i = 0; i + 1 < records.size(); i += 2)
  {
    if (std::string(reinterpret_cast<const char*>(&bytes[records[i].PayloadOffset]), 4) == label)
    {
      return records[i + 1];
    }
  }
  ADD_FAILURE() << "no block " << label;
  return records.front();
}

Bytes Record(const Bytes& payload)
{
  Bytes bytes;
  Append<std::uint32_t>(bytes, std::uint32_t(payload.size()));
  AppendBytes(bytes, payload);
  Append<std::uint32_t>(bytes, std::uint32_t(payload.size()));
  return bytes;
}

Bytes LabelledBlock(const char* label, const Bytes& payload)
{
  Bytes labelPayload(label, label + 4);
  Append<std::int32_t>(labelPayload, std::int32_t(payload.size() + 8));
  Bytes bytes = Record(labelPayload);
  AppendBytes(bytes, Record(payload));
  return bytes;
}

template <typename T>
Bytes PayloadOf(const std::vector<T>& values)
{
  Bytes bytes(values.size() * sizeof(T));
  std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

/// What goes into a GADGET-2-header file built by the test.
struct LegacySpec
{
  std::uint32_t NumPart[6] = {};
  std::uint64_t NumPartTotal[6] = {};
  double Mass[6] = {};
  double Time = 0.5;
  double Redshift = 1.0;
  double BoxSize = 100.0;
  std::int32_t NumFiles = 1;
  bool Format2 = true;
  std::vector<std::pair<std::string, Bytes>> Blocks; ///< label, payload, in file order
};

Bytes Gadget2HeaderPayload(const LegacySpec& spec)
{
  Bytes header(256, 0);
  for (int t = 0; t < 6; ++t)
  {
    Put<std::int32_t>(header, 4 * t, std::int32_t(spec.NumPart[t]));
    Put<double>(header, 24 + 8 * t, spec.Mass[t]);
    Put<std::uint32_t>(header, 96 + 4 * t, std::uint32_t(spec.NumPartTotal[t] & 0xffffffffu));
    Put<std::uint32_t>(header, 168 + 4 * t, std::uint32_t(spec.NumPartTotal[t] >> 32));
  }
  Put<double>(header, 72, spec.Time);
  Put<double>(header, 80, spec.Redshift);
  Put<std::int32_t>(header, 124, spec.NumFiles);
  Put<double>(header, 128, spec.BoxSize);
  Put<double>(header, 136, 0.3);
  Put<double>(header, 144, 0.7);
  Put<double>(header, 152, 0.7);
  return header;
}

Bytes BuildLegacyFile(const LegacySpec& spec)
{
  Bytes file;
  const auto add = [&](const std::string& label, const Bytes& payload)
  { AppendBytes(file, spec.Format2 ? LabelledBlock(label.c_str(), payload) : Record(payload)); };
  add("HEAD", Gadget2HeaderPayload(spec));
  for (const auto& block : spec.Blocks)
  {
    add(block.first, block.second);
  }
  return file;
}

// Byte-swapped (big-endian) copy of a little-endian format-2 file with float32 data.
void SwapField(Bytes& bytes, std::size_t offset, std::size_t size)
{
  std::reverse(bytes.begin() + offset, bytes.begin() + offset + size);
}

void SwapFields(Bytes& bytes, std::size_t offset, std::size_t fieldSize, std::size_t count)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    SwapField(bytes, offset + i * fieldSize, fieldSize);
  }
}

void SwapHeaderFields(Bytes& bytes, std::size_t at, std::uint32_t headerSize)
{
  if (headerSize == 192)
  {
    SwapFields(bytes, at, 8, 21);      // npart, npartTotal, mass, time, redshift, BoxSize
    SwapFields(bytes, at + 168, 4, 2); // num_files, padding
    SwapFields(bytes, at + 176, 8, 2); // Ntrees, TotNtrees
    return;
  }
  SwapFields(bytes, at, 4, 6);        // npart
  SwapFields(bytes, at + 24, 8, 8);   // mass, time, redshift
  SwapFields(bytes, at + 88, 4, 10);  // flags, npartTotal, flag_cooling, num_files
  SwapFields(bytes, at + 128, 8, 5);  // BoxSize, Omega0, OmegaLambda, HubbleParam, Hubble
  SwapFields(bytes, at + 168, 4, 10); // npartTotalHighWord, flags, lpt_scalingfactor
  SwapFields(bytes, at + 208, 8, 6);  // 64-bit npartTotal
}

Bytes ByteSwappedCopy(const Bytes& little)
{
  Bytes big = little;
  const std::vector<RawRecord> records = ParseRecords(little);
  for (std::size_t i = 0; i < records.size(); ++i)
  {
    const RawRecord& r = records[i];
    SwapField(big, r.Offset, 4);
    SwapField(big, r.PayloadOffset + r.Size, 4);
    if (i % 2 == 0)
    {
      SwapField(big, r.PayloadOffset + 4, 4); // label record: nextsize
    }
    else if (i == 1)
    {
      SwapHeaderFields(big, r.PayloadOffset, r.Size);
    }
    else
    {
      SwapFields(big, r.PayloadOffset, 4, r.Size / 4); // float32 / uint32 data
    }
  }
  return big;
}

/// Format 1 copy of a format 2 file: the label records dropped.
Bytes WithoutLabels(const Bytes& format2)
{
  Bytes format1;
  const std::vector<RawRecord> records = ParseRecords(format2);
  for (std::size_t i = 1; i < records.size(); i += 2)
  {
    format1.insert(
      format1.end(), format2.begin() + records[i].Offset, format2.begin() + records[i].End());
  }
  return format1;
}

// ---------------------------------------------------------------------------------------
// Expectations

void ExpectSameHeader(const ParticleSet& a, const ParticleSet& b)
{
  EXPECT_EQ(a.Size(), b.Size());
  EXPECT_EQ(a.ScaleFactor, b.ScaleFactor);
  EXPECT_EQ(a.Redshift, b.Redshift);
  EXPECT_EQ(a.ParticleMass, b.ParticleMass);
  for (int axis = 0; axis < 3; ++axis)
  {
    EXPECT_EQ(a.BoxSize[axis], b.BoxSize[axis]);
  }
}

/// Same particles in the same order. Velocities compare to within `velocityUlps` float
/// ulps (0: bitwise), positions within `positionTolerance` absolute (0: bitwise).
void ExpectSameParticles(const ParticleSet& a, const ParticleSet& b, double positionTolerance = 0.0,
  double velocityRelative = 0.0)
{
  ExpectSameHeader(a, b);
  ASSERT_EQ(a.Size(), b.Size());
  ASSERT_EQ(a.IDs.size(), b.IDs.size());
  std::size_t idMismatches = 0, positionMismatches = 0, velocityMismatches = 0;
  for (std::size_t i = 0; i < a.Size(); ++i)
  {
    idMismatches += a.IDs[i] != b.IDs[i];
    for (int axis = 0; axis < 3; ++axis)
    {
      positionMismatches +=
        std::abs(double(a.Positions[i][axis]) - double(b.Positions[i][axis])) > positionTolerance;
      const double va = a.Velocities[i][axis], vb = b.Velocities[i][axis];
      velocityMismatches += std::abs(va - vb) > velocityRelative * std::abs(va);
    }
  }
  EXPECT_EQ(idMismatches, 0u);
  EXPECT_EQ(positionMismatches, 0u);
  EXPECT_EQ(velocityMismatches, 0u);
  EXPECT_EQ(a.Masses, b.Masses);
}

/// Runs `read` and expects a darksheet::Error whose message names `file` and says `phrase`.
void ExpectError(
  const std::function<void()>& read, const std::string& file, const std::string& phrase)
{
  try
  {
    read();
    ADD_FAILURE() << "no error for " << file << " (expected '" << phrase << "')";
  }
  catch (const darksheet::Error& error)
  {
    const std::string message = error.what();
    EXPECT_NE(message.find(fs::path(file).filename().string()), std::string::npos)
      << "message does not name the file: " << message;
    EXPECT_NE(message.find(phrase), std::string::npos)
      << "message lacks '" << phrase << "': " << message;
  }
  catch (const std::exception& error)
  {
    ADD_FAILURE() << "not a darksheet::Error: " << error.what();
  }
}

void ExpectReadError(const std::string& file, const std::string& phrase, int type = 1)
{
  ReadOptions options;
  options.ParticleType = type;
  ExpectError([&]() { darksheet::ReadSnapshot(file, options); }, file, phrase);
}

void ExpectHeaderError(const std::string& file, const std::string& phrase, int type = 1)
{
  ReadOptions options;
  options.ParticleType = type;
  ExpectError([&]() { darksheet::ReadSnapshotHeader(file, options); }, file, phrase);
}

bool SameOrBothNaN(double a, double b)
{
  return a == b || (std::isnan(a) && std::isnan(b));
}

/// The header fields a partial read must give exactly as the full read: cosmology (NaN
/// where the file has none) and code units.
void ExpectSameCosmologyAndUnits(const ParticleSet& a, const ParticleSet& full)
{
  EXPECT_TRUE(SameOrBothNaN(a.Cosmo.OmegaMatter, full.Cosmo.OmegaMatter));
  EXPECT_TRUE(SameOrBothNaN(a.Cosmo.OmegaLambda, full.Cosmo.OmegaLambda));
  EXPECT_TRUE(SameOrBothNaN(a.Cosmo.HubbleParam, full.Cosmo.HubbleParam));
  EXPECT_EQ(a.CodeUnits.LengthInCm, full.CodeUnits.LengthInCm);
  EXPECT_EQ(a.CodeUnits.MassInG, full.CodeUnits.MassInG);
  EXPECT_EQ(a.CodeUnits.VelocityInCmPerS, full.CodeUnits.VelocityInCmPerS);
  EXPECT_EQ(a.CodeUnits.LengthName, full.CodeUnits.LengthName);
  EXPECT_EQ(a.CodeUnits.MassName, full.CodeUnits.MassName);
  EXPECT_EQ(a.CodeUnits.VelocityName, full.CodeUnits.VelocityName);
}

/// A header-only read `h` against the full read `full` of the same snapshot: every header
/// field equal, no particles. For legacy files the description lacks the block precision
/// (SnapshotIO.h); a type with per-particle masses has ParticleMass 0.
void ExpectHeaderOf(const ParticleSet& h, const ParticleSet& full)
{
  EXPECT_TRUE(h.Positions.empty());
  EXPECT_TRUE(h.Velocities.empty());
  EXPECT_TRUE(h.IDs.empty());
  EXPECT_TRUE(h.Masses.empty());
  EXPECT_EQ(h.ScaleFactor, full.ScaleFactor);
  EXPECT_EQ(h.Redshift, full.Redshift);
  for (int axis = 0; axis < 3; ++axis)
  {
    EXPECT_EQ(h.BoxSize[axis], full.BoxSize[axis]);
  }
  EXPECT_EQ(h.ParticleMass, full.Masses.empty() ? full.ParticleMass : 0.0);
  ExpectSameCosmologyAndUnits(h, full);
  std::string expected = full.SourceDescription;
  if (expected.rfind("GADGET format", 0) == 0)
  {
    for (const char* precision :
      { "float positions, ", "double positions, ", "32-bit IDs, ", "64-bit IDs, " })
    {
      const std::size_t at = expected.find(precision);
      if (at != std::string::npos)
      {
        expected.erase(at, std::strlen(precision));
      }
    }
  }
  EXPECT_EQ(h.SourceDescription, expected);
}

ParticleSet HeaderOf(const std::string& path, int type = 1)
{
  ReadOptions options;
  options.ParticleType = type;
  return darksheet::ReadSnapshotHeader(path, options);
}

// One shared read of the real files (they are small but read by many tests).
const ParticleSet& Real(const std::string& variant, int index)
{
  static std::map<std::string, ParticleSet> cache;
  const std::string path = RealSnapshot(variant, index);
  auto found = cache.find(path);
  if (found == cache.end())
  {
    found = cache.emplace(path, darksheet::ReadSnapshot(path)).first;
  }
  return found->second;
}

// ---------------------------------------------------------------------------------------
// The real files

TEST(SnapshotIO, DetectsFormatsByContent)
{
  for (int i = 0; i < 4; ++i)
  {
    EXPECT_EQ(darksheet::DetectSnapshotFormat(RealSnapshot("hdf5", i)), SnapshotFormat::HDF5);
    EXPECT_EQ(
      darksheet::DetectSnapshotFormat(RealSnapshot("format2", i)), SnapshotFormat::GadgetLegacy);
    EXPECT_EQ(darksheet::DetectSnapshotFormat(RealSnapshot("format2_gadget2header", i)),
      SnapshotFormat::GadgetLegacy);
  }
  EXPECT_EQ(darksheet::DetectSnapshotFormat(DataDir() + "/README.md"), SnapshotFormat::Unknown);
}

TEST(SnapshotIO, RealSnapshotsMatchTheirHeaders)
{
  const double expectedA[] = { 0.02, 0.25083466607680804, 0.4989242672157673, 0.9999999999999999 };
  for (int index = 0; index < 4; ++index)
  {
    for (const char* variant : Variants)
    {
      SCOPED_TRACE(RealSnapshot(variant, index));
      const ParticleSet& p = Real(variant, index);
      ASSERT_EQ(p.Size(), RealCount);
      EXPECT_EQ(p.ParticleMass, RealMass);
      EXPECT_TRUE(p.Masses.empty());
      EXPECT_EQ(p.ScaleFactor, expectedA[index]);
      for (double edge : p.BoxSize)
      {
        EXPECT_EQ(edge, 50000.0);
      }
      // IDs are 1..N (N-GenIC's CREATE_GRID), in the code's order, not sorted.
      std::vector<std::uint64_t> ids = p.IDs;
      EXPECT_FALSE(std::is_sorted(ids.begin(), ids.end()));
      std::sort(ids.begin(), ids.end());
      EXPECT_EQ(ids.front(), 1u);
      EXPECT_EQ(ids.back(), RealCount);
      EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end());
      for (const glm::vec3& x : p.Positions)
      {
        for (int axis = 0; axis < 3; ++axis)
        {
          ASSERT_TRUE(x[axis] >= 0.0f && x[axis] < 50000.0f);
        }
      }
      EXPECT_EQ(p.CodeUnits.LengthName, "kpc/h");
      EXPECT_EQ(p.CodeUnits.MassName, "1e10 Msun/h");
      EXPECT_EQ(p.CodeUnits.VelocityName, "km/s");
    }
  }
}

TEST(SnapshotIO, ThreeVariantsOfEachSnapshotAgree)
{
  for (int index = 0; index < 4; ++index)
  {
    SCOPED_TRACE(index);
    const ParticleSet& hdf5 = Real("hdf5", index);
    // README: the format-2 files went through GADGET-4's integer position grid; values
    // below ~256 kpc/h differ by up to 1.53e-5 kpc/h. Velocities and IDs are identical.
    ExpectSameParticles(hdf5, Real("format2", index), 2e-5);
    ExpectSameParticles(hdf5, Real("format2_gadget2header", index), 2e-5);
    ExpectSameParticles(Real("format2", index), Real("format2_gadget2header", index));
  }
}

TEST(SnapshotIO, HeaderDetailsPerVariant)
{
  const ParticleSet& hdf5 = Real("hdf5", 1);
  const ParticleSet& g4 = Real("format2", 1);
  const ParticleSet& g2 = Real("format2_gadget2header", 1);
  EXPECT_EQ(hdf5.Redshift, 2.9866897811237547);
  EXPECT_EQ(g2.Redshift, 2.9866897811237547);
  // Cosmology: HDF5 has it in /Parameters, the GADGET-2 header has it, GADGET-4's does not.
  EXPECT_EQ(hdf5.Cosmo.OmegaMatter, 0.3);
  EXPECT_EQ(hdf5.Cosmo.OmegaLambda, 0.7);
  EXPECT_EQ(hdf5.Cosmo.HubbleParam, 0.7);
  EXPECT_EQ(g2.Cosmo.OmegaMatter, 0.3);
  EXPECT_EQ(g2.Cosmo.HubbleParam, 0.7);
  EXPECT_TRUE(std::isnan(g4.Cosmo.OmegaMatter));
  EXPECT_EQ(g4.SourceDescription,
    "GADGET format 2, GADGET-4 header, little-endian, float positions, 32-bit IDs, 1 file");
  EXPECT_EQ(g2.SourceDescription,
    "GADGET format 2, GADGET-2 header, little-endian, float positions, 32-bit IDs, 1 file");
  EXPECT_NE(hdf5.SourceDescription.find("HDF5"), std::string::npos);
}

TEST(SnapshotIO, VelocitiesArePeculiarUTimesSqrtA)
{
  // Parse the raw file by hand: a from the GADGET-2 header, u of particle 5 from VEL.
  const std::string path = RealSnapshot("format2_gadget2header", 1);
  const Bytes bytes = ReadFileBytes(path);
  const RawRecord head = FindBlock(bytes, "HEAD");
  ASSERT_EQ(head.Size, 256u);
  const double a = Get<double>(bytes, head.PayloadOffset + 72);
  ASSERT_EQ(a, 0.25083466607680804);
  EXPECT_EQ(Real("format2_gadget2header", 1).ParticleMass,
    Get<double>(bytes, head.PayloadOffset + 24 + 8)); // MassTable[1]
  const RawRecord vel = FindBlock(bytes, "VEL ");
  const RawRecord ids = FindBlock(bytes, "ID  ");
  const ParticleSet& p = Real("format2_gadget2header", 1);
  for (std::size_t i : { std::size_t(0), std::size_t(5), RealCount - 1 })
  {
    EXPECT_EQ(p.IDs[i], Get<std::uint32_t>(bytes, ids.PayloadOffset + 4 * i));
    for (int axis = 0; axis < 3; ++axis)
    {
      const float u = Get<float>(bytes, vel.PayloadOffset + 4 * (3 * i + axis));
      EXPECT_EQ(p.Velocities[i][axis], float(double(u) * std::sqrt(a)));
      EXPECT_NE(p.Velocities[i][axis], u);
    }
  }
  // The HDF5 file holds the same u (README: bitwise identical velocities).
  EXPECT_EQ(Real("hdf5", 1).Velocities[5], p.Velocities[5]);
}

TEST(SnapshotIO, ReportsProgress)
{
  for (const char* variant : Variants)
  {
    std::vector<double> reported;
    ReadOptions options;
    options.Progress = [&](double f) { reported.push_back(f); };
    darksheet::ReadSnapshot(RealSnapshot(variant, 0), options);
    ASSERT_FALSE(reported.empty()) << variant;
    EXPECT_TRUE(std::is_sorted(reported.begin(), reported.end()));
    EXPECT_EQ(reported.back(), 1.0);
  }
}

// ---------------------------------------------------------------------------------------
// Synthetic variants of the real files

TEST_F(SnapshotIOTest, BigEndianCopiesReadIdentically)
{
  for (const char* variant : { "format2", "format2_gadget2header" })
  {
    const std::string big = this->Temp(std::string(variant) + "_big");
    WriteFileBytes(big, ByteSwappedCopy(ReadFileBytes(RealSnapshot(variant, 2))));
    const ParticleSet swapped = darksheet::ReadSnapshot(big);
    ExpectSameParticles(swapped, Real(variant, 2));
    EXPECT_NE(swapped.SourceDescription.find("big-endian"), std::string::npos);
    if (std::string(variant) == "format2_gadget2header")
    {
      EXPECT_EQ(swapped.Cosmo.OmegaLambda, 0.7);
    }
  }
}

TEST_F(SnapshotIOTest, Format1CopiesReadIdentically)
{
  for (const char* variant : { "format2", "format2_gadget2header" })
  {
    const Bytes format1 = WithoutLabels(ReadFileBytes(RealSnapshot(variant, 3)));
    const std::string little = this->Temp(std::string(variant) + "_fmt1");
    WriteFileBytes(little, format1);
    const ParticleSet p = darksheet::ReadSnapshot(little);
    ExpectSameParticles(p, Real(variant, 3));
    EXPECT_EQ(p.SourceDescription.rfind("GADGET format 1", 0), 0u) << p.SourceDescription;

    // Format 1 and big-endian together: swap markers and data of the label-free file.
    Bytes big = format1;
    const std::vector<RawRecord> records = ParseRecords(format1);
    for (std::size_t i = 0; i < records.size(); ++i)
    {
      SwapField(big, records[i].Offset, 4);
      SwapField(big, records[i].PayloadOffset + records[i].Size, 4);
      if (i == 0)
      {
        SwapHeaderFields(big, records[i].PayloadOffset, records[i].Size);
      }
      else
      {
        SwapFields(big, records[i].PayloadOffset, 4, records[i].Size / 4);
      }
    }
    const std::string bigPath = this->Temp(std::string(variant) + "_fmt1_big");
    WriteFileBytes(bigPath, big);
    ExpectSameParticles(darksheet::ReadSnapshot(bigPath), Real(variant, 3));
  }
}

/// A GADGET-2-header file of three types around the real particles: 5 type-0 particles
/// and the type-1 particles with individual masses (MASS block), 3 type-2 particles with a
/// MassTable mass; double positions and velocities, 64-bit IDs beyond 2^32.
struct MixedFile
{
  LegacySpec Spec;
  std::vector<double> Positions, Velocities, Masses; ///< all particles, file order
  std::vector<std::uint64_t> IDs;
  std::size_t Count[3] = { 5, 1000, 3 };
};

MixedFile MakeMixedFile(const ParticleSet& real, bool format2)
{
  MixedFile m;
  const std::size_t total = m.Count[0] + m.Count[1] + m.Count[2];
  for (std::size_t i = 0; i < total; ++i)
  {
    const std::size_t source = (i * 7) % real.Size();
    for (int axis = 0; axis < 3; ++axis)
    {
      // 1/3 kpc/h offsets: not representable in float, so the double path is exercised.
      const double x = real.Positions[source][axis];
      m.Positions.push_back(x < 25000.0 ? x + 1.0 / 3.0 : x - 1.0 / 3.0);
      m.Velocities.push_back(double(real.Velocities[source][axis]) + 0.1);
    }
    m.IDs.push_back(real.IDs[source] + (std::uint64_t(1) << 40));
    if (i < m.Count[0] + m.Count[1])
    {
      m.Masses.push_back(RealMass * (1.0 + 0.001 * double(i % 10)));
    }
  }
  for (int t = 0; t < 3; ++t)
  {
    m.Spec.NumPart[t] = std::uint32_t(m.Count[t]);
    m.Spec.NumPartTotal[t] = m.Count[t];
  }
  m.Spec.Mass[2] = 2.0;
  m.Spec.Time = 0.25;
  m.Spec.Redshift = 3.0;
  m.Spec.BoxSize = 50000.0;
  m.Spec.Format2 = format2;
  m.Spec.Blocks = { { "POS ", PayloadOf(m.Positions) }, { "VEL ", PayloadOf(m.Velocities) },
    { "ID  ", PayloadOf(m.IDs) }, { "MASS", PayloadOf(m.Masses) } };
  return m;
}

void ExpectMixedType(const MixedFile& m, const std::string& path, int type)
{
  SCOPED_TRACE("type " + std::to_string(type));
  ReadOptions options;
  options.ParticleType = type;
  const ParticleSet p = darksheet::ReadSnapshot(path, options);
  std::size_t first = 0;
  for (int t = 0; t < type; ++t)
  {
    first += m.Count[t];
  }
  ASSERT_EQ(p.Size(), m.Count[type]);
  for (std::size_t i = 0; i < p.Size(); ++i)
  {
    const std::size_t k = first + i;
    EXPECT_EQ(p.IDs[i], m.IDs[k]);
    for (int axis = 0; axis < 3; ++axis)
    {
      EXPECT_EQ(p.Positions[i][axis], float(m.Positions[3 * k + axis]));
      EXPECT_EQ(p.Velocities[i][axis], float(m.Velocities[3 * k + axis] * std::sqrt(0.25)));
    }
  }
  if (type == 2)
  {
    EXPECT_TRUE(p.Masses.empty());
    EXPECT_EQ(p.ParticleMass, 2.0);
    return;
  }
  ASSERT_EQ(p.Masses.size(), p.Size());
  double sum = 0.0;
  for (std::size_t i = 0; i < p.Size(); ++i)
  {
    EXPECT_EQ(p.Masses[i], float(m.Masses[first + i]));
    sum += p.Masses[i];
  }
  EXPECT_NEAR(p.ParticleMass, sum / double(p.Size()), 1e-12 * sum);
}

TEST_F(SnapshotIOTest, DoublePrecision64BitIDsAndMassBlock)
{
  for (bool format2 : { true, false })
  {
    const MixedFile m = MakeMixedFile(Real("format2_gadget2header", 1), format2);
    const std::string path = this->Temp(format2 ? "mixed_fmt2" : "mixed_fmt1");
    WriteFileBytes(path, BuildLegacyFile(m.Spec));
    for (int type : { 0, 1, 2 })
    {
      ExpectMixedType(m, path, type);
    }
    const ParticleSet p = darksheet::ReadSnapshot(path);
    EXPECT_NE(p.SourceDescription.find("double positions, 64-bit IDs"), std::string::npos)
      << p.SourceDescription;
    ExpectReadError(path, "contains no particles of type 4 (PartType4)", 4);
  }
}

TEST_F(SnapshotIOTest, Format2SkipsUnknownBlocksAndFindsByLabel)
{
  MixedFile m = MakeMixedFile(Real("format2_gadget2header", 1), true);
  // Unknown blocks before and between, MASS before ID: format 2 finds blocks by label.
  auto& blocks = m.Spec.Blocks;
  std::swap(blocks[2], blocks[3]);
  blocks.insert(blocks.begin(), { "XTRA", Bytes(40, 7) });
  blocks.insert(blocks.begin() + 3, { "U   ", Bytes(12, 1) });
  const std::string path = this->Temp("labels");
  WriteFileBytes(path, BuildLegacyFile(m.Spec));
  ExpectMixedType(m, path, 1);
}

/// The real snapshot as a two-file GADGET-2-header snapshot, split at `split`.
void WriteSplitLegacy(const ParticleSet& p, const std::string& base, std::size_t split)
{
  const double sqrtA = std::sqrt(p.ScaleFactor);
  for (int file = 0; file < 2; ++file)
  {
    const std::size_t begin = file == 0 ? 0 : split;
    const std::size_t end = file == 0 ? split : p.Size();
    LegacySpec spec;
    spec.NumPart[1] = std::uint32_t(end - begin);
    spec.NumPartTotal[1] = p.Size();
    spec.Mass[1] = p.ParticleMass;
    spec.Time = p.ScaleFactor;
    spec.Redshift = p.Redshift;
    spec.BoxSize = p.BoxSize[0];
    spec.NumFiles = 2;
    std::vector<float> x, u;
    std::vector<std::uint32_t> ids;
    for (std::size_t i = begin; i < end; ++i)
    {
      for (int axis = 0; axis < 3; ++axis)
      {
        x.push_back(p.Positions[i][axis]);
        u.push_back(float(p.Velocities[i][axis] / sqrtA));
      }
      ids.push_back(std::uint32_t(p.IDs[i]));
    }
    spec.Blocks = { { "POS ", PayloadOf(x) }, { "VEL ", PayloadOf(u) },
      { "ID  ", PayloadOf(ids) } };
    WriteFileBytes(base + "." + std::to_string(file), BuildLegacyFile(spec));
  }
}

TEST_F(SnapshotIOTest, MultiFileLegacySnapshot)
{
  const ParticleSet& real = Real("format2_gadget2header", 2);
  const std::string base = this->Temp("split");
  WriteSplitLegacy(real, base, 12345);
  const ParticleSet viaFirst = darksheet::ReadSnapshot(base + ".0");
  const ParticleSet viaBase = darksheet::ReadSnapshot(base);
  const ParticleSet viaSecond = darksheet::ReadSnapshot(base + ".1");
  // Velocities went through u = v/sqrt(a) in float here: allow an ulp.
  ExpectSameParticles(viaFirst, real, 0.0, 2.5e-7);
  ExpectSameParticles(viaBase, viaFirst);
  ExpectSameParticles(viaSecond, viaFirst);
  EXPECT_NE(viaFirst.SourceDescription.find("2 files"), std::string::npos);

  fs::remove(base + ".1");
  ExpectReadError(base + ".0", "split.1 does not exist");
}

// Rewrites the /Header attributes that make a single-file HDF5 snapshot one part of a
// multi-file one.
void MakePartOfMultiFile(const std::string& path, std::uint64_t total, int numFiles, int type = 1)
{
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t header = H5Gopen2(file, "Header", H5P_DEFAULT);
  std::uint64_t totals[6] = {};
  totals[type] = total;
  hid_t attribute = H5Aopen(header, "NumPart_Total", H5P_DEFAULT);
  EXPECT_GE(H5Awrite(attribute, H5T_NATIVE_UINT64, totals), 0);
  H5Aclose(attribute);
  attribute = H5Aopen(header, "NumFilesPerSnapshot", H5P_DEFAULT);
  EXPECT_GE(H5Awrite(attribute, H5T_NATIVE_INT, &numFiles), 0);
  H5Aclose(attribute);
  H5Gclose(header);
  H5Fclose(file);
}

ParticleSet Slice(const ParticleSet& p, std::size_t begin, std::size_t end)
{
  ParticleSet part = p;
  part.Positions.assign(p.Positions.begin() + begin, p.Positions.begin() + end);
  part.Velocities.assign(p.Velocities.begin() + begin, p.Velocities.begin() + end);
  part.IDs.assign(p.IDs.begin() + begin, p.IDs.begin() + end);
  if (!p.Masses.empty())
  {
    part.Masses.assign(p.Masses.begin() + begin, p.Masses.begin() + end);
  }
  return part;
}

TEST_F(SnapshotIOTest, MultiFileHDF5Snapshot)
{
  const ParticleSet& real = Real("hdf5", 2);
  const std::string single = this->Temp("single.hdf5");
  darksheet::WriteGadgetHDF5(single, real);
  const ParticleSet reference = darksheet::ReadSnapshot(single);
  const std::size_t split = 20000;
  darksheet::WriteGadgetHDF5(this->Temp("multi.0.hdf5"), Slice(real, 0, split));
  darksheet::WriteGadgetHDF5(this->Temp("multi.1.hdf5"), Slice(real, split, real.Size()));
  MakePartOfMultiFile(this->Temp("multi.0.hdf5"), real.Size(), 2);
  MakePartOfMultiFile(this->Temp("multi.1.hdf5"), real.Size(), 2);
  ExpectSameParticles(darksheet::ReadSnapshot(this->Temp("multi.0.hdf5")), reference);
  ExpectSameParticles(darksheet::ReadSnapshot(this->Temp("multi.hdf5")), reference);
  ExpectSameParticles(darksheet::ReadSnapshot(this->Temp("multi")), reference);
}

TEST_F(SnapshotIOTest, WriterRoundTrips)
{
  const ParticleSet& real = Real("hdf5", 1);
  const std::string g2 = this->Temp("g2"), g4 = this->Temp("g4"), h5 = this->Temp("h5.hdf5");
  darksheet::WriteGadgetFormat2(g2, real, GadgetHeaderVariant::Gadget2);
  darksheet::WriteGadgetFormat2(g4, real, GadgetHeaderVariant::Gadget4);
  darksheet::WriteGadgetHDF5(h5, real);
  EXPECT_EQ(fs::file_size(g2), 352 + 28 * RealCount); // README: sizes of GADGET-4's files
  EXPECT_EQ(fs::file_size(g4), 288 + 28 * RealCount);
  for (const std::string& path : { g2, g4, h5 })
  {
    SCOPED_TRACE(path);
    const ParticleSet back = darksheet::ReadSnapshot(path);
    // Positions and IDs are stored as read; v -> u = v/sqrt(a) -> v may move by an ulp.
    ExpectSameParticles(back, real, 0.0, 2.5e-7);
    EXPECT_EQ(back.Redshift, real.Redshift);
  }
  EXPECT_EQ(darksheet::ReadSnapshot(g2).Cosmo.OmegaMatter, 0.3);
  EXPECT_EQ(darksheet::ReadSnapshot(h5).Cosmo.HubbleParam, 0.7);
  EXPECT_EQ(darksheet::ReadSnapshot(h5).CodeUnits.LengthName, "kpc/h");

  // Stored velocities are u, bit for bit what GADGET-4 wrote at a = 1 (sqrt(a) rounds to 1).
  const ParticleSet& last = Real("format2", 3);
  const std::string g4last = this->Temp("g4last");
  darksheet::WriteGadgetFormat2(g4last, last, GadgetHeaderVariant::Gadget4);
  const Bytes original = ReadFileBytes(RealSnapshot("format2", 3));
  const Bytes rewritten = ReadFileBytes(g4last);
  const RawRecord vel = FindBlock(original, "VEL ");
  ASSERT_EQ(rewritten.size(), original.size());
  EXPECT_TRUE(std::equal(original.begin() + vel.PayloadOffset, original.begin() + vel.End(),
    rewritten.begin() + vel.PayloadOffset));
}

TEST_F(SnapshotIOTest, WriterKeepsMassesAndLargeIDs)
{
  ParticleSet p = Slice(Real("hdf5", 0), 0, 500);
  for (std::size_t i = 0; i < p.Size(); ++i)
  {
    p.IDs[i] += std::uint64_t(5) << 33;
    p.Masses.push_back(float(1.0 + 0.01 * double(i % 7)));
  }
  const std::string legacy = this->Temp("masses"), h5 = this->Temp("masses.hdf5");
  darksheet::WriteGadgetFormat2(legacy, p, GadgetHeaderVariant::Gadget4, 2);
  darksheet::WriteGadgetHDF5(h5, p, 2);
  for (const std::string& path : { legacy, h5 })
  {
    SCOPED_TRACE(path);
    ReadOptions options;
    options.ParticleType = 2;
    const ParticleSet back = darksheet::ReadSnapshot(path, options);
    EXPECT_EQ(back.IDs, p.IDs);
    EXPECT_EQ(back.Masses, p.Masses);
    EXPECT_NEAR(back.ParticleMass, 1.03, 0.01);
    ExpectReadError(path, "contains no particles of type 1 (PartType1)");
  }
}

// A SWIFT-style file: peculiar velocities, Scale-factor attribute, 3-vector BoxSize,
// /Cosmology and SWIFT /Units names, double Coordinates, uint64 IDs, a Masses dataset.
void WriteSwiftLikeFile(const std::string& path, const ParticleSet& p)
{
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const auto attribute =
    [](hid_t object, const char* name, hid_t type, const void* data, hsize_t count)
  {
    const hid_t space = count == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr);
    const hid_t a = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, data);
    H5Aclose(a);
    H5Sclose(space);
  };
  const hid_t header = H5Gcreate2(file, "Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const unsigned int numPart[6] = { 0, unsigned(p.Size()), 0, 0, 0, 0 };
  const unsigned int zeros[6] = {};
  const double massTable[6] = {};
  const double box[3] = { 50.0, 50.0, 50.0 };
  const double scaleFactor = 0.5, redshift = 1.0, cosmicTime = 0.0123;
  const int numFiles = 1;
  attribute(header, "NumPart_ThisFile", H5T_NATIVE_UINT, numPart, 6);
  attribute(header, "NumPart_Total", H5T_NATIVE_UINT, numPart, 6);
  attribute(header, "NumPart_Total_HighWord", H5T_NATIVE_UINT, zeros, 6);
  attribute(header, "MassTable", H5T_NATIVE_DOUBLE, massTable, 6);
  attribute(header, "BoxSize", H5T_NATIVE_DOUBLE, box, 3);
  attribute(header, "Time", H5T_NATIVE_DOUBLE, &cosmicTime, 1);
  attribute(header, "Scale-factor", H5T_NATIVE_DOUBLE, &scaleFactor, 1);
  attribute(header, "Redshift", H5T_NATIVE_DOUBLE, &redshift, 1);
  attribute(header, "NumFilesPerSnapshot", H5T_NATIVE_INT, &numFiles, 1);
  const hid_t stringType = H5Tcopy(H5T_C_S1);
  H5Tset_size(stringType, 5);
  attribute(header, "Code", stringType, "SWIFT", 1);
  H5Tclose(stringType);
  H5Gclose(header);

  const hid_t cosmology = H5Gcreate2(file, "Cosmology", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const double omegaM = 0.31, omegaL = 0.69, h = 0.68;
  attribute(cosmology, "Omega_m", H5T_NATIVE_DOUBLE, &omegaM, 1);
  attribute(cosmology, "Omega_lambda", H5T_NATIVE_DOUBLE, &omegaL, 1);
  attribute(cosmology, "h", H5T_NATIVE_DOUBLE, &h, 1);
  H5Gclose(cosmology);
  const hid_t units = H5Gcreate2(file, "Units", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const double length = 3.08567758e24, mass = 1.98841e43, time = 3.08567758e19;
  attribute(units, "Unit length in cgs (U_L)", H5T_NATIVE_DOUBLE, &length, 1);
  attribute(units, "Unit mass in cgs (U_M)", H5T_NATIVE_DOUBLE, &mass, 1);
  attribute(units, "Unit time in cgs (U_t)", H5T_NATIVE_DOUBLE, &time, 1);
  H5Gclose(units);

  const hid_t group = H5Gcreate2(file, "PartType1", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const auto dataset = [&](const char* name, hid_t type, const void* data, int columns)
  {
    const hsize_t dims[2] = { p.Size(), hsize_t(columns) };
    const hid_t space = H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr);
    const hid_t d = H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    const double exponent = 0.0;
    attribute(d, "a-scale exponent", H5T_NATIVE_DOUBLE, &exponent, 1);
    H5Dclose(d);
    H5Sclose(space);
  };
  std::vector<double> x, v, m;
  for (std::size_t i = 0; i < p.Size(); ++i)
  {
    for (int axis = 0; axis < 3; ++axis)
    {
      x.push_back(p.Positions[i][axis] / 1000.0); // SWIFT lengths: Mpc
      v.push_back(p.Velocities[i][axis]);
    }
    m.push_back(0.5 + 0.001 * double(i % 3));
  }
  dataset("Coordinates", H5T_NATIVE_DOUBLE, x.data(), 3);
  dataset("Velocities", H5T_NATIVE_DOUBLE, v.data(), 3);
  dataset("ParticleIDs", H5T_NATIVE_UINT64, p.IDs.data(), 1);
  dataset("Masses", H5T_NATIVE_DOUBLE, m.data(), 1);
  H5Gclose(group);
  H5Fclose(file);
}

TEST_F(SnapshotIOTest, SwiftLayout)
{
  const ParticleSet source = Slice(Real("hdf5", 1), 0, 2000);
  const std::string path = this->Temp("swift.hdf5");
  WriteSwiftLikeFile(path, source);
  const ParticleSet p = darksheet::ReadSnapshot(path);
  ASSERT_EQ(p.Size(), source.Size());
  EXPECT_EQ(p.ScaleFactor, 0.5); // Scale-factor, not SWIFT's Time (cosmic time)
  EXPECT_EQ(p.Redshift, 1.0);
  EXPECT_EQ(p.BoxSize[2], 50.0);
  EXPECT_EQ(p.Cosmo.OmegaMatter, 0.31);
  EXPECT_EQ(p.Cosmo.OmegaLambda, 0.69);
  EXPECT_EQ(p.Cosmo.HubbleParam, 0.68);
  EXPECT_EQ(p.CodeUnits.LengthName, "Mpc");
  EXPECT_EQ(p.CodeUnits.MassName, "1e10 Msun");
  EXPECT_EQ(p.CodeUnits.VelocityName, "km/s");
  EXPECT_EQ(p.IDs, source.IDs);
  EXPECT_EQ(p.Velocities, source.Velocities); // peculiar already: no sqrt(a)
  EXPECT_EQ(p.Positions[7].y, float(double(source.Positions[7].y) / 1000.0));
  ASSERT_EQ(p.Masses.size(), p.Size());
  EXPECT_NEAR(p.ParticleMass, 0.501, 1e-6);
}

TEST_F(SnapshotIOTest, LargeSnapshotsRoundTrip)
{
  // 128^3 particles (2.1 M): block sizes beyond 2^31 bits and the bulk read path. Speed is
  // measured by Utilities/benchmark-read-mesh.sh, not asserted here.
  ParticleSet p;
  const std::size_t n = std::size_t(1) << 21;
  p.Positions.resize(n);
  p.Velocities.resize(n);
  p.IDs.resize(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    p.Positions[i] = glm::vec3(float(i % 128), float((i / 128) % 128), float(i / 16384)) * 100.f;
    p.Velocities[i] = glm::vec3(1.0f, -2.0f, float(i % 1000));
    p.IDs[i] = i + 1;
  }
  p.BoxSize[0] = p.BoxSize[1] = p.BoxSize[2] = 12800.0;
  p.ParticleMass = 1.0;
  p.ScaleFactor = 0.5;
  const std::string legacy = this->Temp("big"), h5 = this->Temp("big.hdf5");
  darksheet::WriteGadgetFormat2(legacy, p);
  darksheet::WriteGadgetHDF5(h5, p);
  for (const std::string& path : { legacy, h5 })
  {
    const ParticleSet back = darksheet::ReadSnapshot(path);
    EXPECT_EQ(back.Size(), n);
    EXPECT_EQ(back.Positions, p.Positions);
    EXPECT_EQ(back.IDs, p.IDs);
  }
}

// ---------------------------------------------------------------------------------------
// Bad input

TEST_F(SnapshotIOTest, TruncatedLegacyFiles)
{
  for (const char* variant : { "format2", "format2_gadget2header" })
  {
    const Bytes bytes = ReadFileBytes(RealSnapshot(variant, 0));
    const std::size_t pos = FindBlock(bytes, "POS ").PayloadOffset;
    for (std::size_t size : { std::size_t(0), std::size_t(3), std::size_t(10), std::size_t(100),
           pos + 1000, bytes.size() / 2, bytes.size() - 1 })
    {
      SCOPED_TRACE(size);
      const std::string path = this->Temp(std::string(variant) + "_cut" + std::to_string(size));
      WriteFileBytes(path, Bytes(bytes.begin(), bytes.begin() + size));
      ExpectReadError(path, "truncated");
    }
  }
  // Format 1, cut exactly between two blocks: the ID block is simply missing.
  const Bytes format1 = WithoutLabels(ReadFileBytes(RealSnapshot("format2", 0)));
  const std::vector<RawRecord> records = ParseRecords(format1);
  const std::string path = this->Temp("fmt1_noid");
  WriteFileBytes(path, Bytes(format1.begin(), format1.begin() + records[2].End()));
  ExpectReadError(path, "has no ID   block");
}

TEST_F(SnapshotIOTest, TruncatedHDF5File)
{
  const Bytes bytes = ReadFileBytes(RealSnapshot("hdf5", 0));
  for (std::size_t size :
    { std::size_t(10), std::size_t(5000), bytes.size() / 2, bytes.size() - 1 })
  {
    SCOPED_TRACE(size);
    const std::string path = this->Temp("cut" + std::to_string(size) + ".hdf5");
    WriteFileBytes(path, Bytes(bytes.begin(), bytes.begin() + size));
    ExpectReadError(path, "truncated or corrupt");
  }
}

TEST_F(SnapshotIOTest, CorruptRecordMarker)
{
  Bytes bytes = ReadFileBytes(RealSnapshot("format2", 1));
  const RawRecord pos = FindBlock(bytes, "POS ");
  Put<std::uint32_t>(bytes, pos.PayloadOffset + pos.Size, pos.Size - 12);
  const std::string path = this->Temp("badmarker");
  WriteFileBytes(path, bytes);
  ExpectReadError(path, "corrupt record marker");

  // A begin marker far beyond the end of the file.
  bytes = ReadFileBytes(RealSnapshot("format2", 1));
  Put<std::uint32_t>(bytes, FindBlock(bytes, "VEL ").Offset, 0x7fffff00u);
  WriteFileBytes(path, bytes);
  ExpectReadError(path, "truncated");
}

TEST_F(SnapshotIOTest, HeaderCountsDisagreeingWithBlocks)
{
  Bytes bytes = ReadFileBytes(RealSnapshot("format2_gadget2header", 1));
  const std::size_t head = FindBlock(bytes, "HEAD").PayloadOffset;
  Put<std::int32_t>(bytes, head + 4, 32767);       // npart[1]
  Put<std::uint32_t>(bytes, head + 96 + 4, 32767); // npartTotal[1]
  const std::string path = this->Temp("snapshot_001");
  WriteFileBytes(path, bytes);
  ExpectReadError(path, "block POS  has 393216 bytes, header says 32767 particles");

  // GADGET-4 header claiming 2^40 particles: rejected before any allocation.
  bytes = ReadFileBytes(RealSnapshot("format2", 1));
  const std::size_t head4 = FindBlock(bytes, "HEAD").PayloadOffset;
  Put<std::int64_t>(bytes, head4 + 8, std::int64_t(1) << 40);
  Put<std::int64_t>(bytes, head4 + 48 + 8, std::int64_t(1) << 40);
  WriteFileBytes(path, bytes);
  ExpectReadError(path, "header says 1099511627776 particles of type 1");

  // Header and blocks agree with each other but not npartTotal.
  bytes = ReadFileBytes(RealSnapshot("format2", 1));
  Put<std::int64_t>(bytes, head4 + 48 + 8, 40000);
  WriteFileBytes(path, bytes);
  ExpectReadError(path, "header npartTotal says 40000");

  // A HEAD record of a size no GADGET writes.
  bytes = ReadFileBytes(RealSnapshot("format2", 1));
  const RawRecord headRecord = FindBlock(bytes, "HEAD");
  Bytes odd = LabelledBlock("HEAD", Bytes(200, 0));
  odd.insert(odd.end(), bytes.begin() + headRecord.End(), bytes.end());
  WriteFileBytes(path, odd);
  ExpectReadError(path, "header block HEAD has 200 bytes");
}

TEST_F(SnapshotIOTest, NonFiniteValues)
{
  const Bytes original = ReadFileBytes(RealSnapshot("format2", 2));
  const RawRecord pos = FindBlock(original, "POS ");
  const RawRecord vel = FindBlock(original, "VEL ");
  const RawRecord ids = FindBlock(original, "ID  ");
  const std::uint32_t id = Get<std::uint32_t>(original, ids.PayloadOffset + 4 * 123);
  const std::string path = this->Temp("nan");

  Bytes bytes = original;
  Put<float>(bytes, pos.PayloadOffset + 4 * (3 * 123 + 1), std::numeric_limits<float>::quiet_NaN());
  WriteFileBytes(path, bytes);
  ExpectReadError(path, "particle ID " + std::to_string(id) + " has a non-finite position");

  bytes = original;
  Put<float>(bytes, vel.PayloadOffset + 4 * (3 * 123 + 2), std::numeric_limits<float>::infinity());
  WriteFileBytes(path, bytes);
  ExpectReadError(path, "particle ID " + std::to_string(id) + " has a non-finite velocity");
}

TEST_F(SnapshotIOTest, MissingParticleTypesAndFiles)
{
  ExpectReadError(RealSnapshot("format2", 0), "contains no particles of type 3 (PartType3)", 3);
  ExpectReadError(RealSnapshot("format2_gadget2header", 0), "contains no particles of type 0", 0);
  ExpectReadError(RealSnapshot("hdf5", 0), "contains no particles of type 3 (PartType3)", 3);
  ExpectReadError(RealSnapshot("hdf5", 0), "particle type 7 is outside", 7);
  ExpectReadError(RealSnapshot("format2", 0), "particle type -1 is outside", -1);
  ExpectReadError(this->Temp("snapshot_999"), "no such file");
  ExpectError([&]() { darksheet::DetectSnapshotFormat(this->Temp("nothing.hdf5")); },
    "nothing.hdf5", "no such file");
}

TEST_F(SnapshotIOTest, HDF5WithoutPartType1)
{
  // Header says there are no type-1 particles.
  const ParticleSet gas = Slice(Real("hdf5", 0), 0, 100);
  const std::string gasOnly = this->Temp("gas_only.hdf5");
  darksheet::WriteGadgetHDF5(gasOnly, gas, 0);
  ExpectReadError(gasOnly, "contains no particles of type 1 (PartType1)");
  EXPECT_EQ(darksheet::ReadSnapshot(gasOnly, ReadOptions{ 0, {} }).Size(), 100u);

  // Header says there are, but the group is gone.
  const std::string noGroup = this->Temp("no_group.hdf5");
  darksheet::WriteGadgetHDF5(noGroup, gas, 1);
  const hid_t file = H5Fopen(noGroup.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(H5Ldelete(file, "PartType1", H5P_DEFAULT), 0);
  H5Fclose(file);
  ExpectReadError(noGroup, "has no group PartType1");

  // A dataset of the wrong length.
  const std::string shortIDs = this->Temp("short_ids.hdf5");
  darksheet::WriteGadgetHDF5(shortIDs, gas, 1);
  const hid_t file2 = H5Fopen(shortIDs.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(H5Ldelete(file2, "PartType1/ParticleIDs", H5P_DEFAULT), 0);
  const hsize_t dims = 99;
  const hid_t space = H5Screate_simple(1, &dims, nullptr);
  const hid_t dataset = H5Dcreate2(
    file2, "PartType1/ParticleIDs", H5T_STD_U32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<std::uint32_t> ids(99, 1);
  H5Dwrite(dataset, H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, ids.data());
  H5Dclose(dataset);
  H5Sclose(space);
  H5Fclose(file2);
  ExpectReadError(shortIDs, "PartType1/ParticleIDs has shape (99), header says 100 particles");

  // An HDF5 file that is no snapshot at all.
  const std::string empty = this->Temp("empty.hdf5");
  H5Fclose(H5Fcreate(empty.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  ExpectReadError(empty, "has no /Header group");
}

TEST_F(SnapshotIOTest, GarbageFiles)
{
  Bytes garbage(5000);
  std::uint32_t state = 12345;
  for (unsigned char& byte : garbage)
  {
    state = state * 1664525u + 1013904223u;
    byte = static_cast<unsigned char>(state >> 24);
  }
  const std::string path = this->Temp("garbage.bin");
  WriteFileBytes(path, garbage);
  EXPECT_EQ(darksheet::DetectSnapshotFormat(path), SnapshotFormat::Unknown);
  ExpectReadError(path, "not a recognised snapshot format");
  ExpectReadError(DataDir() + "/README.md", "not a recognised snapshot format");

  // Garbage behind a valid-looking first marker must still fail cleanly.
  Put<std::uint32_t>(garbage, 0, 8);
  WriteFileBytes(path, garbage);
  ExpectReadError(path, "garbage.bin");
  Put<std::uint32_t>(garbage, 0, 256);
  WriteFileBytes(path, garbage);
  ExpectReadError(path, "garbage.bin");
}

TEST_F(SnapshotIOTest, RandomCorruptionNeverCrashes)
{
  // Flip bytes all over a real file; every read must either succeed or throw Error.
  const Bytes original = ReadFileBytes(RealSnapshot("format2_gadget2header", 0));
  const std::vector<RawRecord> records = ParseRecords(original);
  std::uint32_t state = 99;
  const std::string path = this->Temp("flipped");
  for (int trial = 0; trial < 200; ++trial)
  {
    Bytes bytes = original;
    for (int k = 0; k < 4; ++k)
    {
      state = state * 1664525u + 1013904223u;
      // Mostly hit the markers and the header, where corruption matters.
      const std::size_t region = trial % 2 ? 400 : bytes.size();
      const std::size_t at =
        (trial % 4 == 3) ? records[(state >> 8) % records.size()].Offset : (state >> 4) % region;
      bytes[at] ^= static_cast<unsigned char>(1u << (state % 8));
    }
    WriteFileBytes(path, bytes);
    try
    {
      darksheet::ReadSnapshot(path);
    }
    catch (const darksheet::Error& error)
    {
      EXPECT_NE(std::string(error.what()).find("flipped"), std::string::npos) << error.what();
    }
  }
}

// ---------------------------------------------------------------------------------------
// Header-only reads (ReadSnapshotHeader)

TEST(SnapshotIO, HeaderReadMatchesFullReadOfRealSnapshots)
{
  for (int index = 0; index < 4; ++index)
  {
    for (const char* variant : Variants)
    {
      SCOPED_TRACE(RealSnapshot(variant, index));
      const ParticleSet h = HeaderOf(RealSnapshot(variant, index));
      ExpectHeaderOf(h, Real(variant, index));
      EXPECT_EQ(h.ParticleMass, RealMass);
    }
  }
  const ParticleSet g4 = HeaderOf(RealSnapshot("format2", 1));
  EXPECT_EQ(g4.SourceDescription, "GADGET format 2, GADGET-4 header, little-endian, 1 file");
  EXPECT_TRUE(std::isnan(g4.Cosmo.OmegaMatter));
  const ParticleSet g2 = HeaderOf(RealSnapshot("format2_gadget2header", 1));
  EXPECT_EQ(g2.Cosmo.OmegaLambda, 0.7);
  EXPECT_EQ(HeaderOf(RealSnapshot("hdf5", 1)).SourceDescription, Real("hdf5", 1).SourceDescription);
}

TEST_F(SnapshotIOTest, HeaderReadMatchesFullReadOfVariants)
{
  for (const char* variant : { "format2", "format2_gadget2header" })
  {
    SCOPED_TRACE(variant);
    const Bytes original = ReadFileBytes(RealSnapshot(variant, 2));
    const std::string big = this->Temp(std::string(variant) + "_big");
    WriteFileBytes(big, ByteSwappedCopy(original));
    const ParticleSet bigHeader = HeaderOf(big);
    ExpectHeaderOf(bigHeader, darksheet::ReadSnapshot(big));
    EXPECT_NE(bigHeader.SourceDescription.find("big-endian"), std::string::npos);
    const std::string format1 = this->Temp(std::string(variant) + "_fmt1");
    WriteFileBytes(format1, WithoutLabels(original));
    const ParticleSet format1Header = HeaderOf(format1);
    ExpectHeaderOf(format1Header, darksheet::ReadSnapshot(format1));
    EXPECT_EQ(format1Header.SourceDescription.rfind("GADGET format 1", 0), 0u);
  }

  // Several types, double precision, 64-bit IDs, per-particle masses (ParticleMass 0 in
  // the header) and a MassTable mass.
  for (bool format2 : { true, false })
  {
    const MixedFile m = MakeMixedFile(Real("format2_gadget2header", 1), format2);
    const std::string path = this->Temp(format2 ? "mixed_fmt2" : "mixed_fmt1");
    WriteFileBytes(path, BuildLegacyFile(m.Spec));
    for (int type : { 0, 1, 2 })
    {
      SCOPED_TRACE(type);
      ReadOptions options;
      options.ParticleType = type;
      const ParticleSet h = HeaderOf(path, type);
      ExpectHeaderOf(h, darksheet::ReadSnapshot(path, options));
      EXPECT_EQ(h.ParticleMass, type == 2 ? 2.0 : 0.0);
    }
    ExpectHeaderError(path, "contains no particles of type 4 (PartType4)", 4);
  }

  // HDF5 as we write it, with per-particle masses, and SWIFT's layout.
  ParticleSet withMasses = Slice(Real("hdf5", 0), 0, 500);
  withMasses.Masses.assign(500, 1.5f);
  const std::string h5 = this->Temp("masses.hdf5");
  darksheet::WriteGadgetHDF5(h5, withMasses, 2);
  ExpectHeaderOf(HeaderOf(h5, 2), darksheet::ReadSnapshot(h5, ReadOptions{ 2, {} }));
  EXPECT_EQ(HeaderOf(h5, 2).ParticleMass, 0.0);
  ExpectHeaderError(h5, "contains no particles of type 1 (PartType1)");
  const std::string swift = this->Temp("swift.hdf5");
  WriteSwiftLikeFile(swift, Slice(Real("hdf5", 1), 0, 2000));
  const ParticleSet swiftHeader = HeaderOf(swift);
  ExpectHeaderOf(swiftHeader, darksheet::ReadSnapshot(swift));
  EXPECT_EQ(swiftHeader.ScaleFactor, 0.5);
  EXPECT_EQ(swiftHeader.Cosmo.HubbleParam, 0.68);
  EXPECT_EQ(swiftHeader.CodeUnits.LengthName, "Mpc");
}

TEST_F(SnapshotIOTest, HeaderReadOfMultiFileSnapshots)
{
  // Legacy: file 0's header, by whichever name; the other files are not needed.
  const ParticleSet& real = Real("format2_gadget2header", 2);
  const std::string base = this->Temp("split");
  WriteSplitLegacy(real, base, 12345);
  const ParticleSet full = darksheet::ReadSnapshot(base);
  for (const std::string& name : { base + ".0", base, base + ".1" })
  {
    SCOPED_TRACE(name);
    const ParticleSet h = HeaderOf(name);
    ExpectHeaderOf(h, full);
    EXPECT_EQ(h.SourceDescription, "GADGET format 2, GADGET-2 header, little-endian, 2 files");
  }
  const Bytes secondFile = ReadFileBytes(base + ".1");
  fs::remove(base + ".1");
  ExpectHeaderOf(HeaderOf(base + ".0"), full);
  ExpectReadError(base + ".0", "split.1 does not exist");

  // With npartTotal left empty only the per-file counts tell the total: then the other
  // files' headers are read, and a missing one is an error.
  WriteFileBytes(base + ".1", secondFile);
  for (const std::string& name : { base + ".0", base + ".1" })
  {
    Bytes bytes = ReadFileBytes(name);
    Put<std::uint32_t>(bytes, FindBlock(bytes, "HEAD").PayloadOffset + 96 + 4, 0);
    WriteFileBytes(name, bytes);
  }
  ExpectHeaderOf(HeaderOf(base + ".0"), darksheet::ReadSnapshot(base + ".0"));
  fs::remove(base + ".1");
  ExpectHeaderError(base + ".0", "split.1 does not exist");

  // HDF5: by any name; file 0 must exist.
  const ParticleSet& realHDF5 = Real("hdf5", 2);
  darksheet::WriteGadgetHDF5(this->Temp("multi.0.hdf5"), Slice(realHDF5, 0, 20000));
  darksheet::WriteGadgetHDF5(this->Temp("multi.1.hdf5"), Slice(realHDF5, 20000, realHDF5.Size()));
  MakePartOfMultiFile(this->Temp("multi.0.hdf5"), realHDF5.Size(), 2);
  MakePartOfMultiFile(this->Temp("multi.1.hdf5"), realHDF5.Size(), 2);
  const ParticleSet fullHDF5 = darksheet::ReadSnapshot(this->Temp("multi.hdf5"));
  for (const char* name : { "multi.0.hdf5", "multi.hdf5", "multi", "multi.1.hdf5" })
  {
    SCOPED_TRACE(name);
    const ParticleSet h = HeaderOf(this->Temp(name));
    ExpectHeaderOf(h, fullHDF5);
    EXPECT_NE(h.SourceDescription.find("2 files"), std::string::npos) << h.SourceDescription;
  }
  fs::remove(this->Temp("multi.1.hdf5"));
  ExpectHeaderOf(HeaderOf(this->Temp("multi.0.hdf5")), fullHDF5);
  fs::rename(this->Temp("multi.0.hdf5"), this->Temp("multi.1.hdf5"));
  ExpectHeaderError(this->Temp("multi.1.hdf5"), "multi.0.hdf5 does not exist");
}

TEST_F(SnapshotIOTest, HeaderOfFileTruncatedAfterHeader)
{
  for (const char* variant : { "format2", "format2_gadget2header" })
  {
    SCOPED_TRACE(variant);
    const Bytes format2 = ReadFileBytes(RealSnapshot(variant, 1));
    const Bytes format1 = WithoutLabels(format2);
    const std::string whole1 = this->Temp(std::string(variant) + "_fmt1");
    WriteFileBytes(whole1, format1);
    const ParticleSet full2 = Real(variant, 1), full1 = darksheet::ReadSnapshot(whole1);
    const std::size_t headEnd2 = FindBlock(format2, "HEAD").End();
    const std::size_t headEnd1 = ParseRecords(format1).front().End();
    const std::size_t pos = FindBlock(format2, "POS ").PayloadOffset;
    struct Cut
    {
      const Bytes* Whole;
      std::size_t Size;
      const ParticleSet* Full;
    };
    const Cut cuts[] = { { &format2, headEnd2, &full2 }, { &format2, headEnd2 + 10, &full2 },
      { &format2, pos + 1000, &full2 }, { &format2, format2.size() - 1, &full2 },
      { &format1, headEnd1, &full1 }, { &format1, headEnd1 + 7, &full1 } };
    for (const Cut& cut : cuts)
    {
      SCOPED_TRACE(cut.Size);
      const std::string path = this->Temp(std::string(variant) + "_cut" + std::to_string(cut.Size));
      WriteFileBytes(path, Bytes(cut.Whole->begin(), cut.Whole->begin() + cut.Size));
      ExpectHeaderOf(HeaderOf(path), *cut.Full);
      ExpectReadError(path, "truncated");
    }
    // Cut inside the header: no header either.
    const std::string path = this->Temp(std::string(variant) + "_cut_head");
    WriteFileBytes(path, Bytes(format2.begin(), format2.begin() + headEnd2 - 1));
    ExpectHeaderError(path, "truncated");
  }

  // HDF5 cannot open a truncated file at all (its superblock records the end of file), so
  // the HDF5 counterpart is a header without its particle datasets.
  const ParticleSet part = Slice(Real("hdf5", 0), 0, 100);
  const std::string noGroup = this->Temp("no_group.hdf5");
  darksheet::WriteGadgetHDF5(noGroup, part, 1);
  const hid_t file = H5Fopen(noGroup.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(H5Ldelete(file, "PartType1", H5P_DEFAULT), 0);
  H5Fclose(file);
  ExpectHeaderOf(HeaderOf(noGroup), part);
  ExpectReadError(noGroup, "has no group PartType1");
  const Bytes bytes = ReadFileBytes(RealSnapshot("hdf5", 0));
  const std::string cut = this->Temp("cut.hdf5");
  WriteFileBytes(cut, Bytes(bytes.begin(), bytes.begin() + bytes.size() / 2));
  ExpectHeaderError(cut, "truncated or corrupt");
}

TEST_F(SnapshotIOTest, HeaderReadRejectsBadHeaders)
{
  ExpectHeaderError(this->Temp("snapshot_999"), "no such file");
  ExpectHeaderError(this->Temp("nothing.hdf5"), "no such file");
  for (const char* variant : Variants)
  {
    SCOPED_TRACE(variant);
    ExpectHeaderError(RealSnapshot(variant, 0), "contains no particles of type 3 (PartType3)", 3);
    ExpectHeaderError(RealSnapshot(variant, 0), "particle type 7 is outside", 7);
  }
  ExpectHeaderError(DataDir() + "/README.md", "not a recognised snapshot format");
  const std::string empty = this->Temp("empty.hdf5");
  H5Fclose(H5Fcreate(empty.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  ExpectHeaderError(empty, "has no /Header group");

  const Bytes original = ReadFileBytes(RealSnapshot("format2", 1));
  const RawRecord head = FindBlock(original, "HEAD");
  const std::string path = this->Temp("snapshot_001");
  // Bad markers around the header.
  Bytes bytes = original;
  Put<std::uint32_t>(bytes, head.PayloadOffset + head.Size, 191);
  WriteFileBytes(path, bytes);
  ExpectHeaderError(path, "corrupt record marker");
  bytes = original;
  Put<std::uint32_t>(bytes, 0, 9);
  WriteFileBytes(path, bytes);
  ExpectHeaderError(path, "not a recognised snapshot format");
  // A HEAD record of a size no GADGET writes.
  Bytes odd = LabelledBlock("HEAD", Bytes(200, 0));
  odd.insert(odd.end(), original.begin() + head.End(), original.end());
  WriteFileBytes(path, odd);
  ExpectHeaderError(path, "header block HEAD has 200 bytes");
  // Per-file and total counts that disagree in a single-file snapshot.
  bytes = original;
  Put<std::int64_t>(bytes, head.PayloadOffset + 48 + 8, 40000);
  WriteFileBytes(path, bytes);
  ExpectHeaderError(path, "header npartTotal says 40000");
  // A negative count, a scale factor of 0.
  bytes = original;
  Put<std::int64_t>(bytes, head.PayloadOffset + 8, -5);
  WriteFileBytes(path, bytes);
  ExpectHeaderError(path, "is negative");
  bytes = original;
  Put<double>(bytes, head.PayloadOffset + 144, 0.0);
  WriteFileBytes(path, bytes);
  ExpectHeaderError(path, "scale factor");
  ExpectReadError(path, "scale factor");
}

// ---------------------------------------------------------------------------------------
// Range reads (ReadSnapshotRange, ReadSnapshotParticleCount): what a rank of a parallel
// reader reads. Every range must give exactly the full read's values at its positions and
// the full read's metadata, whatever the format, header, byte order or file split.

/// Every metadata field of a range read equal to the full read's, bitwise.
void ExpectSameMetadata(const ParticleSet& range, const ParticleSet& full)
{
  EXPECT_EQ(range.ParticleMass, full.ParticleMass);
  EXPECT_EQ(range.ScaleFactor, full.ScaleFactor);
  EXPECT_EQ(range.Redshift, full.Redshift);
  for (int axis = 0; axis < 3; ++axis)
  {
    EXPECT_EQ(range.BoxSize[axis], full.BoxSize[axis]);
  }
  ExpectSameCosmologyAndUnits(range, full);
  EXPECT_EQ(range.SourceDescription, full.SourceDescription);
}

ParticleSet RangeOf(const std::string& path, std::uint64_t begin, std::uint64_t count, int type = 1)
{
  ReadOptions options;
  options.ParticleType = type;
  return darksheet::ReadSnapshotRange(path, options, begin, count);
}

/// Appends a range read's particles to `joined`.
void AppendParticles(ParticleSet& joined, const ParticleSet& piece)
{
  joined.Positions.insert(joined.Positions.end(), piece.Positions.begin(), piece.Positions.end());
  joined.Velocities.insert(
    joined.Velocities.end(), piece.Velocities.begin(), piece.Velocities.end());
  joined.IDs.insert(joined.IDs.end(), piece.IDs.begin(), piece.IDs.end());
  joined.Masses.insert(joined.Masses.end(), piece.Masses.begin(), piece.Masses.end());
}

/// The range [begin, begin + count) of `path` against the full read `full`: same metadata,
/// and bitwise the full read's particles at those positions.
void ExpectRangeOfFullRead(const std::string& path, const ParticleSet& full, std::uint64_t begin,
  std::uint64_t count, int type = 1)
{
  SCOPED_TRACE("range [" + std::to_string(begin) + ", +" + std::to_string(count) + ")");
  const ParticleSet piece = RangeOf(path, begin, count, type);
  ExpectSameMetadata(piece, full);
  ASSERT_EQ(piece.Size(), count);
  ASSERT_EQ(piece.Velocities.size(), count);
  ASSERT_EQ(piece.IDs.size(), count);
  ASSERT_EQ(piece.Masses.size(), full.Masses.empty() ? 0 : count);
  ParticleSet expected = Slice(full, begin, begin + count);
  EXPECT_EQ(piece.Positions, expected.Positions);
  EXPECT_EQ(piece.Velocities, expected.Velocities);
  EXPECT_EQ(piece.IDs, expected.IDs);
  EXPECT_EQ(piece.Masses, expected.Masses);
}

/// The snapshot split into 1, 2, 3 and 7 near-equal ranges, as ranks split it: every piece
/// has the full read's metadata, and the pieces concatenate to exactly the full read.
/// Also: the header count is the full read's size, and empty ranges (at the start, in the
/// middle, at the end) carry the metadata. Returns the full read.
ParticleSet ExpectSplitsMakeFullRead(const std::string& path, int type = 1)
{
  SCOPED_TRACE(path);
  ReadOptions options;
  options.ParticleType = type;
  const ParticleSet full = darksheet::ReadSnapshot(path, options);
  const std::uint64_t total = full.Size();
  EXPECT_EQ(darksheet::ReadSnapshotParticleCount(path, options), total);
  for (std::uint64_t parts : { 1, 2, 3, 7 })
  {
    SCOPED_TRACE(std::to_string(parts) + " ranges");
    ParticleSet joined;
    for (std::uint64_t k = 0; k < parts; ++k)
    {
      const std::uint64_t begin = total * k / parts, end = total * (k + 1) / parts;
      const ParticleSet piece = darksheet::ReadSnapshotRange(path, options, begin, end - begin);
      ExpectSameMetadata(piece, full);
      EXPECT_EQ(piece.Size(), end - begin);
      EXPECT_EQ(piece.Masses.size(), full.Masses.empty() ? 0 : end - begin);
      AppendParticles(joined, piece);
    }
    EXPECT_EQ(joined.Positions, full.Positions);
    EXPECT_EQ(joined.Velocities, full.Velocities);
    EXPECT_EQ(joined.IDs, full.IDs);
    EXPECT_EQ(joined.Masses, full.Masses);
  }
  for (std::uint64_t begin : { std::uint64_t(0), total / 2, total })
  {
    ExpectRangeOfFullRead(path, full, begin, 0, type);
  }
  return full;
}

TEST(SnapshotRange, RealSnapshotsSplitIntoRangesMakeTheFullRead)
{
  for (int index = 0; index < 4; ++index)
  {
    for (const char* variant : Variants)
    {
      const ParticleSet full = ExpectSplitsMakeFullRead(RealSnapshot(variant, index));
      EXPECT_EQ(full.Size(), RealCount);
      EXPECT_EQ(full.ParticleMass, RealMass);
    }
  }
  // Odd ranges: one particle at either end, a range starting mid-way.
  const std::string path = RealSnapshot("format2", 2);
  for (const auto& range : { std::make_pair(0, 1), std::make_pair(32767, 1),
         std::make_pair(12345, 6789), std::make_pair(1, 32767) })
  {
    ExpectRangeOfFullRead(path, Real("format2", 2), range.first, range.second);
    ExpectRangeOfFullRead(RealSnapshot("hdf5", 2), Real("hdf5", 2), range.first, range.second);
  }
}

TEST_F(SnapshotIOTest, RangesOfByteSwappedAndFormat1Copies)
{
  for (const char* variant : { "format2", "format2_gadget2header" })
  {
    SCOPED_TRACE(variant);
    const Bytes original = ReadFileBytes(RealSnapshot(variant, 1));
    const std::string big = this->Temp(std::string(variant) + "_big");
    WriteFileBytes(big, ByteSwappedCopy(original));
    const ParticleSet bigFull = ExpectSplitsMakeFullRead(big);
    EXPECT_NE(bigFull.SourceDescription.find("big-endian"), std::string::npos);
    const std::string format1 = this->Temp(std::string(variant) + "_fmt1");
    WriteFileBytes(format1, WithoutLabels(original));
    ExpectSplitsMakeFullRead(format1);
  }
  // Three types in one file (ranges of type 1 and 2 start after type 0's elements in every
  // block), double precision, 64-bit IDs, a MASS block for types 0 and 1 only.
  for (bool format2 : { true, false })
  {
    const MixedFile m = MakeMixedFile(Real("format2_gadget2header", 1), format2);
    const std::string path = this->Temp(format2 ? "mixed_fmt2" : "mixed_fmt1");
    WriteFileBytes(path, BuildLegacyFile(m.Spec));
    for (int type : { 0, 1, 2 })
    {
      SCOPED_TRACE(type);
      const ParticleSet full = ExpectSplitsMakeFullRead(path, type);
      EXPECT_EQ(full.Masses.empty(), type == 2);
      // A piece of type 1 has its own masses but the snapshot's mean mass.
      if (type == 1)
      {
        const ParticleSet piece = RangeOf(path, 10, 3, 1);
        EXPECT_EQ(
          piece.Masses, std::vector<float>(full.Masses.begin() + 10, full.Masses.begin() + 13));
        EXPECT_EQ(piece.ParticleMass, full.ParticleMass);
        EXPECT_NE(double(piece.Masses[0]), full.ParticleMass);
      }
    }
  }
}

/// How GADGET writes file i of an N-file snapshot: npart of this file, npartTotal of the
/// whole snapshot, num_files N (format 2: both header variants patched in place).
void MakePartOfMultiFileLegacy(
  const std::string& path, std::uint64_t total, int numFiles, GadgetHeaderVariant header, int type)
{
  Bytes bytes = ReadFileBytes(path);
  const std::size_t at = FindBlock(bytes, "HEAD").PayloadOffset;
  if (header == GadgetHeaderVariant::Gadget2)
  {
    Put<std::uint32_t>(bytes, at + 96 + 4 * type, std::uint32_t(total & 0xffffffffu));
    Put<std::uint32_t>(bytes, at + 168 + 4 * type, std::uint32_t(total >> 32));
    Put<std::int32_t>(bytes, at + 124, numFiles);
    Put<std::int64_t>(bytes, at + 208 + 8 * type, std::int64_t(total)); // GADGET-4's fill
  }
  else
  {
    Put<std::int64_t>(bytes, at + 48 + 8 * type, std::int64_t(total));
    Put<std::int32_t>(bytes, at + 168, numFiles);
  }
  WriteFileBytes(path, bytes);
}

/// What a multi-file snapshot is made of in these tests.
enum class MultiFileKind
{
  HDF5,
  Format2,
  Format2BigEndian,
  Format1
};

/// `p` as a multi-file snapshot "<base>.<i>[.hdf5]", file i holding particles
/// [splits[i], splits[i+1]): our writers write each file, then its header is made what
/// GADGET writes (NumPart_Total / npartTotal of the whole set, NumFilesPerSnapshot /
/// num_files). Returns the name of file 0.
std::string WriteMultiFile(const ParticleSet& p, const std::string& base,
  const std::vector<std::size_t>& splits, MultiFileKind kind,
  GadgetHeaderVariant header = GadgetHeaderVariant::Gadget2, int type = 1)
{
  const int numFiles = int(splits.size()) - 1;
  for (int i = 0; i < numFiles; ++i)
  {
    const ParticleSet part = Slice(p, splits[i], splits[i + 1]);
    const std::string path =
      base + "." + std::to_string(i) + (kind == MultiFileKind::HDF5 ? ".hdf5" : "");
    if (kind == MultiFileKind::HDF5)
    {
      darksheet::WriteGadgetHDF5(path, part, type);
      MakePartOfMultiFile(path, p.Size(), numFiles, type);
      continue;
    }
    darksheet::WriteGadgetFormat2(path, part, header, type);
    MakePartOfMultiFileLegacy(path, p.Size(), numFiles, header, type);
    if (kind == MultiFileKind::Format2BigEndian)
    {
      WriteFileBytes(path, ByteSwappedCopy(ReadFileBytes(path)));
    }
    else if (kind == MultiFileKind::Format1)
    {
      WriteFileBytes(path, WithoutLabels(ReadFileBytes(path)));
    }
  }
  return base + ".0" + (kind == MultiFileKind::HDF5 ? ".hdf5" : "");
}

/// The ranges a parallel reader gets around the file boundaries of a multi-file set: a
/// particle either side of each boundary, empty ranges at each, one range over all files.
void ExpectRangesAcrossFileBoundaries(const std::string& path, const ParticleSet& full,
  const std::vector<std::size_t>& splits, int type = 1)
{
  for (std::size_t i = 1; i + 1 < splits.size(); ++i)
  {
    const std::size_t boundary = splits[i];
    if (boundary > 0)
    {
      ExpectRangeOfFullRead(path, full, boundary - 1, 2, type);
      ExpectRangeOfFullRead(path, full, boundary - 1, 1, type);
    }
    ExpectRangeOfFullRead(path, full, boundary, 0, type);
    ExpectRangeOfFullRead(path, full, boundary, 1, type);
  }
  ExpectRangeOfFullRead(path, full, 1, full.Size() - 2, type);
}

TEST_F(SnapshotIOTest, RangesOfMultiFileSnapshots)
{
  const ParticleSet& real = Real("hdf5", 2);
  const std::size_t n = real.Size();
  const std::vector<std::vector<std::size_t>> splits = { { 0, 12345, n }, { 0, 9000, 9001, n },
    { 0, n / 3, n / 3, n } }; // the last: an empty middle file
  const struct
  {
    MultiFileKind Kind;
    GadgetHeaderVariant Header;
    const char* Name;
    const char* Description;
  } kinds[] = {
    { MultiFileKind::HDF5, GadgetHeaderVariant::Gadget2, "h5", "HDF5 (GADGET/AREPO layout)" },
    { MultiFileKind::Format2, GadgetHeaderVariant::Gadget2, "g2",
      "GADGET format 2, GADGET-2 header, little" },
    { MultiFileKind::Format2, GadgetHeaderVariant::Gadget4, "g4",
      "GADGET format 2, GADGET-4 header, little" },
    { MultiFileKind::Format2BigEndian, GadgetHeaderVariant::Gadget2, "g2big",
      "GADGET-2 header, big-endian" },
    { MultiFileKind::Format2BigEndian, GadgetHeaderVariant::Gadget4, "g4big",
      "GADGET-4 header, big-endian" },
    { MultiFileKind::Format1, GadgetHeaderVariant::Gadget2, "g2fmt1", "GADGET format 1, GADGET-2" },
    { MultiFileKind::Format1, GadgetHeaderVariant::Gadget4, "g4fmt1", "GADGET format 1, GADGET-4" },
  };
  for (const auto& kind : kinds)
  {
    for (std::size_t s = 0; s < splits.size(); ++s)
    {
      const std::vector<std::size_t>& split = splits[s];
      const std::string base =
        this->Temp(std::string(kind.Name) + "_" + std::to_string(s) + "_snap");
      const std::string first = WriteMultiFile(real, base, split, kind.Kind, kind.Header);
      const ParticleSet full = ExpectSplitsMakeFullRead(first);
      // The written set is the real snapshot again (v -> u -> v may move velocities an ulp).
      ExpectSameParticles(full, real, 0.0, 2.5e-7);
      const std::string files = std::to_string(split.size() - 1) + " files";
      EXPECT_NE(full.SourceDescription.find(kind.Description), std::string::npos)
        << full.SourceDescription;
      EXPECT_NE(full.SourceDescription.find(files), std::string::npos) << full.SourceDescription;
      ExpectRangesAcrossFileBoundaries(first, full, split);
      EXPECT_EQ(darksheet::ReadSnapshotParticleCount(base), n); // by the base name too
      ExpectRangeOfFullRead(base, full, 100, 20000);
    }
  }
}

TEST_F(SnapshotIOTest, RangesOfMultiFileSnapshotsWithMassesAnd64BitIDs)
{
  // Per-particle masses: each range has its own masses and the mean over the whole set.
  ParticleSet p = Real("hdf5", 3);
  for (std::size_t i = 0; i < p.Size(); ++i)
  {
    p.IDs[i] += std::uint64_t(3) << 40;
    p.Masses.push_back(float(RealMass * (1.0 + 0.25 * std::sin(double(i)))));
  }
  const std::vector<std::size_t> split = { 0, 10000, 10001, p.Size() };
  for (int type : { 1, 2 })
  {
    SCOPED_TRACE(type);
    for (const auto& kind : { std::make_pair(MultiFileKind::HDF5, GadgetHeaderVariant::Gadget2),
           std::make_pair(MultiFileKind::Format2, GadgetHeaderVariant::Gadget2),
           std::make_pair(MultiFileKind::Format2, GadgetHeaderVariant::Gadget4),
           std::make_pair(MultiFileKind::Format1, GadgetHeaderVariant::Gadget4) })
    {
      const std::string base = this->Temp("m" + std::to_string(int(kind.first)) +
        std::to_string(int(kind.second)) + "t" + std::to_string(type));
      const std::string first = WriteMultiFile(p, base, split, kind.first, kind.second, type);
      const ParticleSet full = ExpectSplitsMakeFullRead(first, type);
      EXPECT_EQ(full.IDs, p.IDs);
      EXPECT_EQ(full.Masses, p.Masses);
      ExpectRangesAcrossFileBoundaries(first, full, split, type);
      // The mean is the whole set's, not the range's: the ranges' own means differ.
      const ParticleSet piece = RangeOf(first, 5000, 100, type);
      double sum = 0.0;
      for (float m : piece.Masses)
      {
        sum += m;
      }
      EXPECT_NE(sum / 100.0, full.ParticleMass);
      EXPECT_EQ(piece.ParticleMass, full.ParticleMass);
      if (kind.first != MultiFileKind::HDF5)
      {
        EXPECT_NE(full.SourceDescription.find("64-bit IDs"), std::string::npos);
      }
    }
  }
}

TEST_F(SnapshotIOTest, RangeBeyondTheSnapshotThrows)
{
  const std::uint64_t n = RealCount, huge = std::numeric_limits<std::uint64_t>::max();
  for (const char* variant : Variants)
  {
    SCOPED_TRACE(variant);
    const std::string path = RealSnapshot(variant, 0);
    for (const auto& range : { std::make_pair(n, std::uint64_t(1)),
           std::make_pair(n + 1, std::uint64_t(0)), std::make_pair(std::uint64_t(0), n + 1),
           std::make_pair(huge, std::uint64_t(2)), std::make_pair(std::uint64_t(1), huge) })
    {
      ExpectError([&]() { RangeOf(path, range.first, range.second); }, path,
        "lies beyond the snapshot's 32768 particles of type 1 (PartType1)");
    }
    ExpectError([&]() { RangeOf(path, 0, 0, 3); }, path, "contains no particles of type 3");
    ExpectError([&]() { RangeOf(path, 0, 1, 7); }, path, "particle type 7 is outside");
    ExpectError(
      [&]() {
        darksheet::ReadSnapshotParticleCount(path, ReadOptions{ 3, {} });
      },
      path, "contains no particles of type 3");
  }
  const std::string base = this->Temp("split");
  WriteMultiFile(Real("format2", 0), base, { 0, 20000, RealCount }, MultiFileKind::Format2);
  ExpectError([&]() { RangeOf(base, 20000, n - 20000 + 1); }, base, "lies beyond");
  ExpectError([&]() { RangeOf(this->Temp("nothing"), 0, 1); }, "nothing", "no such file");
}

TEST_F(SnapshotIOTest, RangeOfTruncatedFileThrowsNamingIt)
{
  // A range read locates the blocks of the file it reads as the full read does, so a file
  // cut anywhere after (or inside) its header throws the same error, also for a range
  // that lies in the part that is still there.
  for (const char* variant : { "format2", "format2_gadget2header" })
  {
    const Bytes bytes = ReadFileBytes(RealSnapshot(variant, 0));
    const std::size_t pos = FindBlock(bytes, "POS ").PayloadOffset;
    for (std::size_t size :
      { std::size_t(3), std::size_t(100), pos + 1000, bytes.size() / 2, bytes.size() - 1 })
    {
      SCOPED_TRACE(size);
      const std::string path = this->Temp(std::string(variant) + "_cut" + std::to_string(size));
      WriteFileBytes(path, Bytes(bytes.begin(), bytes.begin() + size));
      ExpectError([&]() { RangeOf(path, 0, 10); }, path, "truncated");
      ExpectError([&]() { RangeOf(path, RealCount - 10, 10); }, path, "truncated");
    }
  }
  const Bytes h5 = ReadFileBytes(RealSnapshot("hdf5", 0));
  const std::string cut = this->Temp("cut.hdf5");
  WriteFileBytes(cut, Bytes(h5.begin(), h5.begin() + h5.size() / 2));
  ExpectError([&]() { RangeOf(cut, 0, 10); }, cut, "truncated or corrupt");

  // Multi-file: a range that reads the cut file names it; a range in the intact file 0
  // alone does not read file 1's blocks, so it still gives its particles (the parallel
  // reader sees the error on the rank that reads file 1).
  const ParticleSet& real = Real("format2_gadget2header", 0);
  for (MultiFileKind kind : { MultiFileKind::Format2, MultiFileKind::HDF5 })
  {
    const std::string base = this->Temp(kind == MultiFileKind::HDF5 ? "hsplit" : "split");
    const std::string first = WriteMultiFile(real, base, { 0, 20000, RealCount }, kind);
    const ParticleSet full = darksheet::ReadSnapshot(first);
    const std::string second = base + ".1" + (kind == MultiFileKind::HDF5 ? ".hdf5" : "");
    const Bytes secondBytes = ReadFileBytes(second);
    WriteFileBytes(second, Bytes(secondBytes.begin(), secondBytes.end() - 100));
    const std::string phrase = kind == MultiFileKind::HDF5 ? "truncated or corrupt" : "truncated";
    ExpectError([&]() { RangeOf(first, 25000, 10); }, second, phrase);
    ExpectError([&]() { RangeOf(first, 19990, 20); }, second, phrase);
    ExpectError([&]() { darksheet::ReadSnapshot(first); }, second, phrase);
    if (kind == MultiFileKind::Format2)
    {
      ExpectRangeOfFullRead(first, full, 0, 20000);
    }
    else
    {
      // HDF5 must open every file for its header, which a truncated file refuses.
      ExpectError([&]() { RangeOf(first, 0, 20000); }, second, phrase);
    }
  }
}

TEST(SnapshotRange, ReportsProgress)
{
  for (const char* variant : Variants)
  {
    std::vector<double> reported;
    ReadOptions options;
    options.Progress = [&](double f) { reported.push_back(f); };
    darksheet::ReadSnapshotRange(RealSnapshot(variant, 0), options, 1000, 5000);
    ASSERT_FALSE(reported.empty()) << variant;
    EXPECT_TRUE(std::is_sorted(reported.begin(), reported.end()));
    EXPECT_EQ(reported.back(), 1.0);
  }
}

/// Bytes this process has read through read(2) and friends so far (Linux /proc/self/io
/// "rchar": every byte a read call returned, page cache or not).
std::uint64_t BytesReadSoFar()
{
  std::ifstream io("/proc/self/io");
  std::string key;
  std::uint64_t value = 0;
  while (io >> key >> value)
  {
    if (key == "rchar:")
    {
      return value;
    }
  }
  return 0;
}

struct ReadCost
{
  std::uint64_t Bytes = 0;
  double Seconds = 0.0;
};

ReadCost CostOf(const std::function<void()>& read)
{
  const std::uint64_t before = BytesReadSoFar();
  const auto start = std::chrono::steady_clock::now();
  read();
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  return ReadCost{ BytesReadSoFar() - before, elapsed.count() };
}

TEST_F(SnapshotIOTest, RangeReadReadsOnlyItsPart)
{
  if (BytesReadSoFar() == 0)
  {
    GTEST_SKIP() << "/proc/self/io is not available";
  }
  // 2^20 particles, as single files and as an 8-file set: each of 8 ranks' ranges reads
  // about 1/8 of the bytes of the full read. Bytes are exact and asserted; times are
  // printed only (they depend on the machine and the page cache).
  const std::size_t n = std::size_t(1) << 20;
  ParticleSet p;
  p.Allocate(n, false);
  for (std::size_t i = 0; i < n; ++i)
  {
    p.Positions[i] = glm::vec3(float(i % 128), float((i / 128) % 128), float(i / 16384)) * 100.f;
    p.Velocities[i] = glm::vec3(1.0f, -2.0f, float(i % 1000));
    p.IDs[i] = i + 1;
  }
  p.BoxSize[0] = p.BoxSize[1] = p.BoxSize[2] = 12800.0;
  p.ParticleMass = 1.0;
  p.ScaleFactor = 0.5;
  ParticleSet withMasses = p;
  withMasses.Masses.assign(n, 1.0f);
  std::vector<std::size_t> eighths;
  for (std::size_t k = 0; k <= 8; ++k)
  {
    eighths.push_back(n * k / 8);
  }
  const std::string legacy = this->Temp("big"), h5 = this->Temp("big.hdf5");
  const std::string h5Masses = this->Temp("big_masses.hdf5"),
                    legacyMasses = this->Temp("big_masses");
  darksheet::WriteGadgetFormat2(legacy, p);
  darksheet::WriteGadgetHDF5(h5, p);
  darksheet::WriteGadgetFormat2(legacyMasses, withMasses);
  darksheet::WriteGadgetHDF5(h5Masses, withMasses);
  const std::string legacySet =
    WriteMultiFile(p, this->Temp("set"), eighths, MultiFileKind::Format2);
  const std::string h5Set = WriteMultiFile(p, this->Temp("hset"), eighths, MultiFileKind::HDF5);
  const struct
  {
    std::string Path;
    bool Masses;
  } cases[] = { { legacy, false }, { h5, false }, { legacySet, false }, { h5Set, false },
    { legacyMasses, true }, { h5Masses, true } };
  for (const auto& c : cases)
  {
    SCOPED_TRACE(c.Path);
    ParticleSet full;
    const ReadCost whole = CostOf([&]() { full = darksheet::ReadSnapshot(c.Path); });
    ASSERT_EQ(full.Size(), n);
    ReadCost worst;
    for (std::size_t k = 0; k < 8; ++k)
    {
      ParticleSet piece;
      const ReadCost part =
        CostOf([&]() { piece = RangeOf(c.Path, eighths[k], eighths[k + 1] - eighths[k]); });
      ASSERT_EQ(piece.Size(), eighths[k + 1] - eighths[k]);
      EXPECT_EQ(piece.IDs.front(), full.IDs[eighths[k]]);
      worst.Bytes = std::max(worst.Bytes, part.Bytes);
      worst.Seconds = std::max(worst.Seconds, part.Seconds);
    }
    std::printf("[ range I/O ] %-22s full read %10llu bytes %7.4f s | largest 1/8 range %9llu "
                "bytes (%.3f of full) %7.4f s\n",
      fs::path(c.Path).filename().c_str(), static_cast<unsigned long long>(whole.Bytes),
      whole.Seconds, static_cast<unsigned long long>(worst.Bytes),
      double(worst.Bytes) / double(whole.Bytes), worst.Seconds);
    // Without masses a range reads its 1/8 and headers; with per-particle masses also the
    // other 7/8 of the mass block for the mean (4 of 32 bytes a particle): ~0.23.
    const double bound = c.Masses ? 0.3 : 0.15;
    EXPECT_LT(double(worst.Bytes), bound * double(whole.Bytes));
  }
}

} // namespace
