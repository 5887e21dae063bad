// DumpSnapshot <snapshot> <out.bin>: reads PartType1 of a snapshot with darksheet::ReadSnapshot
// and writes what it got as N (uint64), IDs (uint64[N]), positions (float64[N][3]), native
// byte order, file order. Testing/Python/TestReaderAgainstYt.py compares this with yt.
// DumpSnapshot --convert <snapshot> <out> hdf5|format2: rewrites the snapshot with our
// writer (GADGET-4 HDF5, or format 2 with the GADGET-2 header), so yt can check the writer.
#include "Core/Common/Error.h"
#include "Core/IO/SnapshotIO.h"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace
{

bool WriteAll(std::FILE* out, const void* data, std::size_t bytes)
{
  return bytes == 0 || std::fwrite(data, 1, bytes, out) == bytes;
}

bool Dump(const darksheet::ParticleSet& particles, std::FILE* out)
{
  const std::uint64_t count = particles.Size();
  std::vector<double> positions(3 * count);
  for (std::size_t i = 0; i < count; ++i)
  {
    for (int axis = 0; axis < 3; ++axis)
    {
      positions[3 * i + axis] = particles.Positions[i][axis];
    }
  }
  return WriteAll(out, &count, sizeof(count)) &&
    WriteAll(out, particles.IDs.data(), count * sizeof(std::uint64_t)) &&
    WriteAll(out, positions.data(), positions.size() * sizeof(double));
}

} // namespace

int Convert(const char* input, const char* output, const std::string& format)
{
  try
  {
    const darksheet::ParticleSet particles = darksheet::ReadSnapshot(input);
    if (format == "hdf5")
    {
      darksheet::WriteGadgetHDF5(output, particles);
    }
    else if (format == "format2")
    {
      darksheet::WriteGadgetFormat2(output, particles, darksheet::GadgetHeaderVariant::Gadget2);
    }
    else
    {
      std::fprintf(stderr, "unknown format %s\n", format.c_str());
      return 2;
    }
  }
  catch (const darksheet::Error& e)
  {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}

int main(int argc, char* argv[])
{
  if (argc == 5 && std::string(argv[1]) == "--convert")
  {
    return Convert(argv[2], argv[3], argv[4]);
  }
  if (argc != 3)
  {
    std::fprintf(stderr, "usage: %s <snapshot> <out.bin>\n", argv[0]);
    return 2;
  }
  try
  {
    const darksheet::ParticleSet particles = darksheet::ReadSnapshot(argv[1]);
    std::FILE* out = std::fopen(argv[2], "wb");
    if (!out)
    {
      std::fprintf(stderr, "%s: cannot create\n", argv[2]);
      return 1;
    }
    const bool written = Dump(particles, out);
    if (std::fclose(out) != 0 || !written)
    {
      std::fprintf(stderr, "%s: write failed\n", argv[2]);
      return 1;
    }
    std::printf(
      "%s\t%zu particles\t%s\n", argv[1], particles.Size(), particles.SourceDescription.c_str());
  }
  catch (const darksheet::Error& error)
  {
    std::fprintf(stderr, "%s\n", error.what());
    return 1;
  }
  return 0;
}
