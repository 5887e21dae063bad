// DarkSheet core: HDF5 snapshots as GADGET-4, AREPO (and GADGET-3) and SWIFT write them,
// single or multi-file, and a GADGET-4 style writer. HDF5 C API; every handle is owned by
// an RAII wrapper, HDF5's own error printing is off while we work and every failure turns
// into a darksheet::Error that names the file.
#include "Core/IO/SnapshotIO.h"

#include "Core/IO/GadgetIOCommon.h"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

namespace darksheet
{
namespace
{
using detail::GadgetNumTypes;

// ---------------------------------------------------------------------------------------
// RAII

class Handle
{
public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer)
    : Id(id)
    , Close(closer)
  {
  }
  ~Handle() { this->Reset(); }
  Handle(Handle&& other) noexcept
    : Id(other.Id)
    , Close(other.Close)
  {
    other.Id = -1;
  }
  Handle& operator=(Handle&& other) noexcept
  {
    if (this != &other)
    {
      this->Reset();
      this->Id = other.Id;
      this->Close = other.Close;
      other.Id = -1;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t Get() const { return this->Id; }
  bool Valid() const { return this->Id >= 0; }

private:
  void Reset()
  {
    if (this->Id >= 0 && this->Close)
    {
      this->Close(this->Id);
    }
    this->Id = -1;
  }
  hid_t Id = -1;
  Closer Close = nullptr;
};

/// Silences HDF5's automatic error stack printing for the lifetime of the object; our
/// callers get a darksheet::Error instead.
class HDF5ErrorsSilenced
{
public:
  HDF5ErrorsSilenced()
  {
    H5Eget_auto2(H5E_DEFAULT, &this->SavedFunction, &this->SavedData);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~HDF5ErrorsSilenced() { H5Eset_auto2(H5E_DEFAULT, this->SavedFunction, this->SavedData); }
  HDF5ErrorsSilenced(const HDF5ErrorsSilenced&) = delete;
  HDF5ErrorsSilenced& operator=(const HDF5ErrorsSilenced&) = delete;

private:
  H5E_auto2_t SavedFunction = nullptr;
  void* SavedData = nullptr;
};

Handle Checked(hid_t id, Handle::Closer closer, const std::string& path, const std::string& what)
{
  if (id < 0)
  {
    throw Error(path + ": HDF5 error " + what);
  }
  return Handle(id, closer);
}

void CheckStatus(herr_t status, const std::string& path, const std::string& what)
{
  if (status < 0)
  {
    throw Error(path + ": HDF5 error " + what);
  }
}

// ---------------------------------------------------------------------------------------
// Reading attributes and datasets

bool HasAttribute(hid_t object, const char* name)
{
  return H5Aexists(object, name) > 0;
}

bool HasLink(hid_t location, const char* name)
{
  return H5Lexists(location, name, H5P_DEFAULT) > 0;
}

Handle OpenGroupIfPresent(hid_t file, const char* name)
{
  if (!HasLink(file, name))
  {
    return Handle();
  }
  return Handle(H5Gopen2(file, name, H5P_DEFAULT), H5Gclose);
}

/// All values of a numeric attribute, converted to `memoryType` by HDF5.
template <typename T>
std::vector<T> ReadNumericAttribute(
  hid_t object, const char* name, hid_t memoryType, const std::string& path)
{
  const Handle attribute = Checked(
    H5Aopen(object, name, H5P_DEFAULT), H5Aclose, path, "opening attribute " + std::string(name));
  const Handle space = Checked(
    H5Aget_space(attribute.Get()), H5Sclose, path, "reading attribute " + std::string(name));
  const Handle type =
    Checked(H5Aget_type(attribute.Get()), H5Tclose, path, "reading attribute " + std::string(name));
  const H5T_class_t typeClass = H5Tget_class(type.Get());
  const hssize_t count = H5Sget_simple_extent_npoints(space.Get());
  if ((typeClass != H5T_INTEGER && typeClass != H5T_FLOAT) || count < 1 || count > 4096)
  {
    throw Error(path + ": attribute " + name + " is not a short numeric array");
  }
  std::vector<T> values(static_cast<std::size_t>(count));
  CheckStatus(H5Aread(attribute.Get(), memoryType, values.data()), path,
    "reading attribute " + std::string(name));
  return values;
}

std::vector<double> ReadDoubles(hid_t object, const char* name, const std::string& path)
{
  return ReadNumericAttribute<double>(object, name, H5T_NATIVE_DOUBLE, path);
}

double ReadDouble(hid_t object, const char* name, const std::string& path)
{
  return ReadDoubles(object, name, path).front();
}

std::optional<double> ReadOptionalDouble(hid_t object, const char* name, const std::string& path)
{
  if (object < 0 || !HasAttribute(object, name))
  {
    return std::nullopt;
  }
  return ReadDouble(object, name, path);
}

/// Exactly six per-type values of an attribute such as NumPart_ThisFile or MassTable.
template <typename T>
std::vector<T> ReadPerType(
  hid_t header, const char* name, hid_t memoryType, const std::string& path)
{
  if (!HasAttribute(header, name))
  {
    throw Error(path + ": /Header has no attribute " + name);
  }
  std::vector<T> values = ReadNumericAttribute<T>(header, name, memoryType, path);
  if (values.size() < GadgetNumTypes)
  {
    throw Error(path + ": /Header attribute " + name + " has " + std::to_string(values.size()) +
      " values, expected 6 (one per particle type)");
  }
  values.resize(GadgetNumTypes);
  return values;
}

std::string ReadStringAttribute(hid_t object, const char* name)
{
  if (object < 0 || !HasAttribute(object, name))
  {
    return std::string();
  }
  const Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  const Handle type(attribute.Valid() ? H5Aget_type(attribute.Get()) : -1, H5Tclose);
  if (!type.Valid() || H5Tget_class(type.Get()) != H5T_STRING)
  {
    return std::string();
  }
  if (H5Tis_variable_str(type.Get()) > 0)
  {
    const Handle memoryType(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(memoryType.Get(), H5T_VARIABLE);
    char* text = nullptr;
    if (H5Aread(attribute.Get(), memoryType.Get(), &text) < 0 || !text)
    {
      return std::string();
    }
    std::string result(text);
    H5free_memory(text);
    return result;
  }
  const std::size_t size = H5Tget_size(type.Get());
  if (size == 0 || size > 65536)
  {
    return std::string();
  }
  const Handle memoryType(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(memoryType.Get(), size + 1);
  std::vector<char> text(size + 1, '\0');
  if (H5Aread(attribute.Get(), memoryType.Get(), text.data()) < 0)
  {
    return std::string();
  }
  return std::string(text.data());
}

struct DatasetInfo
{
  int Rank = 0;
  hsize_t Dims[2] = { 0, 0 };
  H5T_class_t TypeClass = H5T_NO_CLASS;
  hsize_t StorageBytes = 0;
};

DatasetInfo InspectDataset(hid_t dataset, const std::string& where, const std::string& path)
{
  DatasetInfo info;
  const Handle space = Checked(H5Dget_space(dataset), H5Sclose, path, "reading " + where);
  const Handle type = Checked(H5Dget_type(dataset), H5Tclose, path, "reading " + where);
  info.Rank = H5Sget_simple_extent_ndims(space.Get());
  if (info.Rank < 1 || info.Rank > 2)
  {
    throw Error(
      path + ": dataset " + where + " has rank " + std::to_string(info.Rank) + ", expected 1 or 2");
  }
  H5Sget_simple_extent_dims(space.Get(), info.Dims, nullptr);
  info.TypeClass = H5Tget_class(type.Get());
  if (info.TypeClass != H5T_INTEGER && info.TypeClass != H5T_FLOAT)
  {
    throw Error(path + ": dataset " + where + " does not hold numbers");
  }
  info.StorageBytes = H5Dget_storage_size(dataset);
  return info;
}

std::string ShapeText(const DatasetInfo& info)
{
  std::string text = "(" + std::to_string(info.Dims[0]);
  if (info.Rank == 2)
  {
    text += ", " + std::to_string(info.Dims[1]);
  }
  return text + ")";
}

/// Opens `group/name` and checks that it holds `count` rows of `components` values.
Handle OpenParticleDataset(hid_t group, const std::string& groupName, const char* name,
  std::uint64_t count, int components, const std::string& path)
{
  const std::string where = groupName + "/" + name;
  if (!HasLink(group, name))
  {
    throw Error(path + ": has no dataset " + where);
  }
  Handle dataset = Checked(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose, path, "opening " + where);
  const DatasetInfo info = InspectDataset(dataset.Get(), where, path);
  const bool shapeMatches = info.Dims[0] == count &&
    ((components == 1 && (info.Rank == 1 || info.Dims[1] == 1)) ||
      (components > 1 && info.Rank == 2 && info.Dims[1] == hsize_t(components)));
  if (!shapeMatches)
  {
    throw Error(path + ": dataset " + where + " has shape " + ShapeText(info) + ", header says " +
      std::to_string(count) + " particles of " + std::to_string(components) + " value(s)");
  }
  return dataset;
}

/// Reads rows [firstRow, firstRow + rows) of a dataset of `columns` values per row (checked
/// by OpenParticleDataset) as a hyperslab: HDF5 reads only the chunks/bytes that hold them.
void ReadRows(hid_t dataset, hid_t memoryType, hsize_t firstRow, hsize_t rows, int columns,
  void* out, const std::string& where, const std::string& path)
{
  const Handle fileSpace = Checked(H5Dget_space(dataset), H5Sclose, path, "reading " + where);
  const int rank = H5Sget_simple_extent_ndims(fileSpace.Get());
  const hsize_t start[2] = { firstRow, 0 };
  const hsize_t count[2] = { rows, hsize_t(columns) };
  CheckStatus(H5Sselect_hyperslab(fileSpace.Get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
    path, "selecting rows of " + where);
  const Handle memorySpace =
    Checked(H5Screate_simple(rank, count, nullptr), H5Sclose, path, "reading " + where);
  CheckStatus(H5Dread(dataset, memoryType, memorySpace.Get(), fileSpace.Get(), H5P_DEFAULT, out),
    path, "reading dataset " + where + " (truncated or corrupt file?)");
}

// ---------------------------------------------------------------------------------------
// Header

struct HDF5Header
{
  std::uint64_t NumPartThisFile[GadgetNumTypes] = {};
  std::uint64_t NumPartTotal[GadgetNumTypes] = {};
  double MassTable[GadgetNumTypes] = {};
  double ScaleFactor = 1.0;
  double Redshift = 0.0;
  double BoxSize[3] = { 0.0, 0.0, 0.0 };
  int NumFiles = 1;
  bool IsSwift = false;
  std::string Code;
  Cosmology Cosmo;
  Units CodeUnits;
};

Handle OpenHDF5File(const std::string& path)
{
  if (!detail::IsRegularFile(path))
  {
    throw Error(path + ": no such file");
  }
  if (H5Fis_hdf5(path.c_str()) <= 0)
  {
    throw Error(path + ": not an HDF5 file (or a truncated or corrupt one)");
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0)
  {
    throw Error(path + ": cannot open the HDF5 file (truncated or corrupt file?)");
  }
  return Handle(file, H5Fclose);
}

/// The first of the attributes `names` found on any of `objects`.
std::optional<double> FindDouble(std::initializer_list<hid_t> objects,
  std::initializer_list<const char*> names, const std::string& path)
{
  for (hid_t object : objects)
  {
    for (const char* name : names)
    {
      if (std::optional<double> value = ReadOptionalDouble(object, name, path))
      {
        return value;
      }
    }
  }
  return std::nullopt;
}

void ReadCosmology(hid_t file, hid_t header, HDF5Header& parsed, const std::string& path)
{
  const Handle parameters = OpenGroupIfPresent(file, "Parameters");
  const Handle cosmology = OpenGroupIfPresent(file, "Cosmology"); // SWIFT
  const std::initializer_list<hid_t> places = { header, parameters.Get(), cosmology.Get() };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  parsed.Cosmo.OmegaMatter = FindDouble(places, { "Omega0", "Omega_m" }, path).value_or(nan);
  parsed.Cosmo.OmegaLambda =
    FindDouble(places, { "OmegaLambda", "Omega_lambda" }, path).value_or(nan);
  parsed.Cosmo.HubbleParam = FindDouble(places, { "HubbleParam", "h" }, path).value_or(nan);
}

void ReadUnits(hid_t file, hid_t header, HDF5Header& parsed, const std::string& path)
{
  const Handle units = OpenGroupIfPresent(file, "Units");
  const Handle parameters = OpenGroupIfPresent(file, "Parameters");
  const std::initializer_list<hid_t> places = { units.Get(), header, parameters.Get() };
  const Units defaults;
  const double length = FindDouble(places, { "UnitLength_in_cm", "Unit length in cgs (U_L)" }, path)
                          .value_or(defaults.LengthInCm);
  const double mass = FindDouble(places, { "UnitMass_in_g", "Unit mass in cgs (U_M)" }, path)
                        .value_or(defaults.MassInG);
  double velocity = FindDouble(places, { "UnitVelocity_in_cm_per_s" }, path).value_or(0.0);
  if (velocity == 0.0)
  {
    // SWIFT gives a time unit instead of a velocity unit.
    const std::optional<double> time = FindDouble(places, { "Unit time in cgs (U_t)" }, path);
    velocity = time ? length / *time : defaults.VelocityInCmPerS;
  }
  // GADGET's code units carry factors of h; SWIFT's internal units do not.
  parsed.CodeUnits = detail::MakeUnits(length, mass, velocity, !parsed.IsSwift);
}

void ReadBoxSize(hid_t header, HDF5Header& parsed, const std::string& path)
{
  if (!HasAttribute(header, "BoxSize"))
  {
    return; // non-periodic runs may omit it; BoxSize 0 means "no periodic box"
  }
  const std::vector<double> box = ReadDoubles(header, "BoxSize", path);
  for (int axis = 0; axis < 3; ++axis)
  {
    parsed.BoxSize[axis] = box.size() >= 3 ? box[axis] : box.front();
  }
}

HDF5Header ReadHDF5Header(hid_t file, const std::string& path)
{
  if (!HasLink(file, "Header"))
  {
    throw Error(path + ": HDF5 file has no /Header group (not a GADGET/AREPO/SWIFT snapshot)");
  }
  const Handle header =
    Checked(H5Gopen2(file, "Header", H5P_DEFAULT), H5Gclose, path, "opening /Header");
  HDF5Header parsed;
  const auto thisFile =
    ReadPerType<std::uint64_t>(header.Get(), "NumPart_ThisFile", H5T_NATIVE_UINT64, path);
  const auto total =
    ReadPerType<std::uint64_t>(header.Get(), "NumPart_Total", H5T_NATIVE_UINT64, path);
  std::vector<std::uint64_t> highWord(GadgetNumTypes, 0);
  if (HasAttribute(header.Get(), "NumPart_Total_HighWord"))
  {
    highWord =
      ReadPerType<std::uint64_t>(header.Get(), "NumPart_Total_HighWord", H5T_NATIVE_UINT64, path);
  }
  const auto massTable = ReadPerType<double>(header.Get(), "MassTable", H5T_NATIVE_DOUBLE, path);
  for (int t = 0; t < GadgetNumTypes; ++t)
  {
    parsed.NumPartThisFile[t] = thisFile[t];
    parsed.NumPartTotal[t] = total[t] + (highWord[t] << 32);
    parsed.MassTable[t] = massTable[t];
  }
  parsed.Code = ReadStringAttribute(header.Get(), "Code");
  parsed.IsSwift = parsed.Code.rfind("SWIFT", 0) == 0;
  // SWIFT's Time is cosmic time; its scale factor has its own attribute.
  const std::optional<double> scaleFactor =
    FindDouble({ header.Get() }, { "Scale-factor", "Time" }, path);
  if (!scaleFactor)
  {
    throw Error(path + ": /Header has no attribute Time (scale factor)");
  }
  parsed.ScaleFactor = *scaleFactor;
  parsed.Redshift =
    ReadOptionalDouble(header.Get(), "Redshift", path).value_or(1.0 / parsed.ScaleFactor - 1.0);
  ReadBoxSize(header.Get(), parsed, path);
  const double numFiles =
    ReadOptionalDouble(header.Get(), "NumFilesPerSnapshot", path).value_or(1.0);
  if (!(numFiles >= 0.0 && numFiles <= 1e6))
  {
    throw Error(path + ": /Header NumFilesPerSnapshot is " + std::to_string(numFiles));
  }
  parsed.NumFiles = std::max(1, static_cast<int>(numFiles));
  ReadCosmology(file, header.Get(), parsed, path);
  ReadUnits(file, header.Get(), parsed, path);
  return parsed;
}

// ---------------------------------------------------------------------------------------
// Particles of one file

/// What one file holds of the requested type, checked before anything is allocated.
struct HDF5FilePlan
{
  std::string Path;
  HDF5Header Header;
  std::uint64_t Count = 0;
};

std::string GroupName(int particleType)
{
  return "PartType" + std::to_string(particleType);
}

/// The PartType<t> group of a file whose header says it holds particles of the type.
Handle OpenParticleGroup(hid_t file, const HDF5FilePlan& plan, int particleType)
{
  const std::string groupName = GroupName(particleType);
  if (!HasLink(file, groupName.c_str()))
  {
    throw Error(plan.Path + ": header says " + std::to_string(plan.Count) + " particles of " +
      detail::TypeName(particleType) + " but the file has no group " + groupName);
  }
  return Checked(
    H5Gopen2(file, groupName.c_str(), H5P_DEFAULT), H5Gclose, plan.Path, "opening " + groupName);
}

/// Checks the datasets of one file against its header. Compressed data can be smaller than
/// its raw size, but Coordinates never compresses 64-fold; a larger claim is a corrupt count,
/// and refusing it keeps us from allocating memory the file cannot fill.
void CheckParticleDatasets(hid_t file, const HDF5FilePlan& plan, int particleType, bool needMasses)
{
  const std::string groupName = GroupName(particleType);
  const Handle group = OpenParticleGroup(file, plan, particleType);
  const Handle coordinates =
    OpenParticleDataset(group.Get(), groupName, "Coordinates", plan.Count, 3, plan.Path);
  const hsize_t storage = H5Dget_storage_size(coordinates.Get());
  if (storage == 0 || plan.Count * 12 / 64 > storage)
  {
    throw Error(plan.Path + ": dataset " + groupName + "/Coordinates stores only " +
      std::to_string(storage) + " bytes for " + std::to_string(plan.Count) +
      " particles (truncated or corrupt file)");
  }
  OpenParticleDataset(group.Get(), groupName, "Velocities", plan.Count, 3, plan.Path);
  OpenParticleDataset(group.Get(), groupName, "ParticleIDs", plan.Count, 1, plan.Path);
  if (needMasses)
  {
    OpenParticleDataset(group.Get(), groupName, "Masses", plan.Count, 1, plan.Path);
  }
}

/// One file's header; with `checkDatasets` also its particle datasets of the type, or, with
/// a `range`, only where the range wants particles of the file (whose first particle of the
/// type is snapshot position `firstParticle`).
HDF5FilePlan PlanFile(const std::string& path, int particleType, bool needMasses,
  const detail::ParticleRange& range, std::uint64_t firstParticle)
{
  HDF5FilePlan plan;
  plan.Path = path;
  const Handle file = OpenHDF5File(path);
  plan.Header = ReadHDF5Header(file.Get(), path);
  plan.Count = plan.Header.NumPartThisFile[particleType];
  if (detail::SliceOfFile(range, firstParticle, plan.Count).Count > 0)
  {
    CheckParticleDatasets(file.Get(), plan, particleType, needMasses);
  }
  return plan;
}

HDF5FilePlan PlanFile(
  const std::string& path, int particleType, bool needMasses, bool checkDatasets = true)
{
  return PlanFile(path, particleType, needMasses,
    checkDatasets ? detail::ParticleRange::All() : detail::ParticleRange::Of(0, 0), 0);
}

/// The factor from stored to peculiar velocity: 1 for SWIFT (peculiar already), a^a_scaling
/// for GADGET-4 (a_scaling = 0.5), sqrt(a) for GADGET-3/AREPO's u = v/sqrt(a).
double VelocityFactor(hid_t velocities, const HDF5Header& header, const std::string& path)
{
  if (header.IsSwift || HasAttribute(velocities, "a-scale exponent"))
  {
    return 1.0;
  }
  const double exponent = ReadOptionalDouble(velocities, "a_scaling", path).value_or(0.5);
  return std::pow(header.ScaleFactor, exponent);
}

/// Reads the slice of one file's particles into the arrays, as hyperslabs of its datasets.
void ReadFileParticles(const HDF5FilePlan& plan, int particleType, bool readMasses,
  const detail::FileSlice& slice, ParticleSet& particles)
{
  const std::size_t offset = slice.Offset;
  const Handle file = OpenHDF5File(plan.Path);
  const std::string groupName = GroupName(particleType);
  const Handle group = Checked(H5Gopen2(file.Get(), groupName.c_str(), H5P_DEFAULT), H5Gclose,
    plan.Path, "opening " + groupName);
  const auto open = [&](const char* name, int components)
  { return OpenParticleDataset(group.Get(), groupName, name, plan.Count, components, plan.Path); };

  const auto read =
    [&](const Handle& dataset, hid_t memoryType, int components, void* out, const char* name)
  {
    ReadRows(dataset.Get(), memoryType, slice.First, slice.Count, components, out,
      groupName + "/" + name, plan.Path);
  };

  const Handle coordinates = open("Coordinates", 3);
  read(coordinates, H5T_NATIVE_FLOAT, 3, &particles.Positions[offset][0], "Coordinates");
  const Handle velocities = open("Velocities", 3);
  read(velocities, H5T_NATIVE_FLOAT, 3, &particles.Velocities[offset][0], "Velocities");
  const double factor = VelocityFactor(velocities.Get(), plan.Header, plan.Path);
  for (std::uint64_t i = 0; i < slice.Count; ++i)
  {
    glm::vec3& v = particles.Velocities[offset + i];
    v = glm::vec3(float(v.x * factor), float(v.y * factor), float(v.z * factor));
  }
  const Handle ids = open("ParticleIDs", 1);
  read(ids, H5T_NATIVE_UINT64, 1, &particles.IDs[offset], "ParticleIDs");
  if (readMasses)
  {
    const Handle masses = open("Masses", 1);
    read(masses, H5T_NATIVE_FLOAT, 1, &particles.Masses[offset], "Masses");
  }
}

/// The masses of snapshot positions [begin, begin + count), for the mean mass of a range
/// read: the Masses datasets alone.
void ReadMasses(const std::vector<HDF5FilePlan>& plans, int particleType, std::uint64_t begin,
  std::uint64_t count, float* out)
{
  const detail::ParticleRange wanted = detail::ParticleRange::Of(begin, count);
  const std::string groupName = GroupName(particleType);
  std::uint64_t firstParticle = 0;
  for (const HDF5FilePlan& plan : plans)
  {
    const detail::FileSlice slice = detail::SliceOfFile(wanted, firstParticle, plan.Count);
    firstParticle += plan.Count;
    if (slice.Count == 0)
    {
      continue;
    }
    const Handle file = OpenHDF5File(plan.Path);
    const Handle group = OpenParticleGroup(file.Get(), plan, particleType);
    const Handle masses =
      OpenParticleDataset(group.Get(), groupName, "Masses", plan.Count, 1, plan.Path);
    ReadRows(masses.Get(), H5T_NATIVE_FLOAT, slice.First, slice.Count, 1, out + slice.Offset,
      groupName + "/Masses", plan.Path);
  }
}

/// The headers of every file of the snapshot, and the datasets of those that `range` reads
/// (every file for a whole read; ReadSnapshot checks them all).
std::vector<HDF5FilePlan> PlanAllFiles(
  const std::string& anyPath, int particleType, const detail::ParticleRange& range)
{
  HDF5FilePlan given = PlanFile(anyPath, particleType, false, range.Whole);
  const bool needMasses = given.Header.MassTable[particleType] == 0.0;
  const int numFiles = given.Header.NumFiles;
  std::vector<HDF5FilePlan> plans;
  std::uint64_t firstParticle = 0;
  for (int i = 0; i < numFiles; ++i)
  {
    const std::string path = detail::SnapshotFilePath(anyPath, i, numFiles);
    if (!detail::IsRegularFile(path))
    {
      throw Error(anyPath + ": header says the snapshot has " + std::to_string(numFiles) +
        " files, but " + path + " does not exist");
    }
    plans.push_back(PlanFile(path, particleType, needMasses, range, firstParticle));
    firstParticle += plans.back().Count;
  }
  return plans;
}

std::uint64_t CheckPlans(const std::vector<HDF5FilePlan>& plans, int particleType)
{
  const std::string& path = plans.front().Path;
  const std::uint64_t expected = plans.front().Header.NumPartTotal[particleType];
  detail::CheckHasParticles(expected, path, particleType);
  std::uint64_t sum = 0;
  for (const HDF5FilePlan& plan : plans)
  {
    sum += plan.Count;
  }
  if (sum != expected)
  {
    throw Error(path + ": the " + std::to_string(plans.size()) + " file(s) hold " +
      std::to_string(sum) + " particles of " + detail::TypeName(particleType) +
      ", header NumPart_Total says " + std::to_string(expected));
  }
  return sum;
}

std::string DescribeHDF5(const HDF5Header& header, std::size_t numFiles)
{
  std::string code = header.IsSwift ? "SWIFT" : "GADGET/AREPO";
  return "HDF5 (" + code + " layout), " + std::to_string(numFiles) +
    (numFiles == 1 ? " file" : " files");
}

/// The header of the snapshot alone: file 0's /Header (and /Parameters, /Cosmology,
/// /Units), checked as the full read checks it.
HDF5FilePlan PlanSnapshotHeader(const std::string& anyPath, int particleType)
{
  HDF5FilePlan given = PlanFile(anyPath, particleType, false, false);
  const std::string first = detail::SnapshotFilePath(anyPath, 0, given.Header.NumFiles);
  if (first == anyPath)
  {
    return given;
  }
  if (!detail::IsRegularFile(first))
  {
    throw Error(anyPath + ": header says the snapshot has " +
      std::to_string(given.Header.NumFiles) + " files, but " + first + " does not exist");
  }
  return PlanFile(first, particleType, false, false);
}

/// The header fields of the particle set from file 0's header; shared by the full and the
/// header-only read. ParticleMass is the MassTable entry (0 for per-particle masses).
void SetHeaderFields(ParticleSet& particles, const HDF5Header& header, int particleType)
{
  particles.ParticleMass = header.MassTable[particleType];
  std::copy(header.BoxSize, header.BoxSize + 3, particles.BoxSize);
  particles.ScaleFactor = header.ScaleFactor;
  particles.Redshift = header.Redshift;
  particles.Cosmo = header.Cosmo;
  particles.CodeUnits = header.CodeUnits;
  particles.SourceDescription = DescribeHDF5(header, static_cast<std::size_t>(header.NumFiles));
}

// ---------------------------------------------------------------------------------------
// Writing

void WriteAttribute(hid_t object, const char* name, hid_t fileType, hid_t memoryType,
  const void* values, hsize_t count, bool scalar, const std::string& path)
{
  const Handle space =
    Checked(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr), H5Sclose, path,
      "creating attribute " + std::string(name));
  const Handle attribute =
    Checked(H5Acreate2(object, name, fileType, space.Get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
      path, "creating attribute " + std::string(name));
  CheckStatus(
    H5Awrite(attribute.Get(), memoryType, values), path, "writing attribute " + std::string(name));
}

void WriteDoubleAttribute(hid_t object, const char* name, double value, const std::string& path)
{
  WriteAttribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, 1, true, path);
}

void WriteOptionalDoubleAttribute(
  hid_t object, const char* name, double value, const std::string& path)
{
  if (!std::isnan(value))
  {
    WriteDoubleAttribute(object, name, value, path);
  }
}

void WriteHeader(
  hid_t file, const ParticleSet& particles, int particleType, const std::string& path)
{
  const Handle header = Checked(H5Gcreate2(file, "Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
    H5Gclose, path, "creating /Header");
  std::uint64_t numPart[GadgetNumTypes] = {};
  numPart[particleType] = particles.Size();
  double massTable[GadgetNumTypes] = {};
  massTable[particleType] = particles.Masses.empty() ? particles.ParticleMass : 0.0;
  const hid_t h = header.Get();
  WriteAttribute(h, "NumPart_ThisFile", H5T_STD_U64LE, H5T_NATIVE_UINT64, numPart, 6, false, path);
  WriteAttribute(h, "NumPart_Total", H5T_STD_U64LE, H5T_NATIVE_UINT64, numPart, 6, false, path);
  WriteAttribute(h, "MassTable", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, massTable, 6, false, path);
  WriteDoubleAttribute(h, "Time", particles.ScaleFactor, path);
  WriteDoubleAttribute(h, "Redshift", particles.Redshift, path);
  const bool cubic =
    particles.BoxSize[0] == particles.BoxSize[1] && particles.BoxSize[0] == particles.BoxSize[2];
  WriteAttribute(
    h, "BoxSize", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, particles.BoxSize, cubic ? 1 : 3, cubic, path);
  const std::int32_t numFiles = 1;
  WriteAttribute(
    h, "NumFilesPerSnapshot", H5T_STD_I32LE, H5T_NATIVE_INT32, &numFiles, 1, true, path);
  WriteOptionalDoubleAttribute(h, "Omega0", particles.Cosmo.OmegaMatter, path);
  WriteOptionalDoubleAttribute(h, "OmegaLambda", particles.Cosmo.OmegaLambda, path);
  WriteOptionalDoubleAttribute(h, "HubbleParam", particles.Cosmo.HubbleParam, path);
}

void WriteParameters(hid_t file, const ParticleSet& particles, const std::string& path)
{
  const Handle parameters =
    Checked(H5Gcreate2(file, "Parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, path,
      "creating /Parameters");
  const hid_t p = parameters.Get();
  WriteDoubleAttribute(p, "UnitLength_in_cm", particles.CodeUnits.LengthInCm, path);
  WriteDoubleAttribute(p, "UnitMass_in_g", particles.CodeUnits.MassInG, path);
  WriteDoubleAttribute(p, "UnitVelocity_in_cm_per_s", particles.CodeUnits.VelocityInCmPerS, path);
  WriteDoubleAttribute(p, "BoxSize", particles.BoxSize[0], path);
  WriteOptionalDoubleAttribute(p, "Omega0", particles.Cosmo.OmegaMatter, path);
  WriteOptionalDoubleAttribute(p, "OmegaLambda", particles.Cosmo.OmegaLambda, path);
  WriteOptionalDoubleAttribute(p, "HubbleParam", particles.Cosmo.HubbleParam, path);
}

/// GADGET-4's unit attributes on a dataset: physical cgs value = stored * to_cgs *
/// a^a_scaling * h^h_scaling.
struct DatasetScaling
{
  double ToCgs, AScaling, HScaling, Length, Mass, Velocity;
};

void WriteScalingAttributes(hid_t dataset, const DatasetScaling& s, const std::string& path)
{
  WriteDoubleAttribute(dataset, "a_scaling", s.AScaling, path);
  WriteDoubleAttribute(dataset, "h_scaling", s.HScaling, path);
  WriteDoubleAttribute(dataset, "length_scaling", s.Length, path);
  WriteDoubleAttribute(dataset, "mass_scaling", s.Mass, path);
  WriteDoubleAttribute(dataset, "to_cgs", s.ToCgs, path);
  WriteDoubleAttribute(dataset, "velocity_scaling", s.Velocity, path);
}

void WriteDataset(hid_t group, const char* name, hid_t fileType, hid_t memoryType, const void* data,
  hsize_t rows, hsize_t columns, const DatasetScaling* scaling, const std::string& path)
{
  const hsize_t dims[2] = { rows, columns };
  const Handle space = Checked(H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr), H5Sclose, path,
    "creating dataset " + std::string(name));
  const Handle dataset =
    Checked(H5Dcreate2(group, name, fileType, space.Get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose, path, "creating dataset " + std::string(name));
  CheckStatus(H5Dwrite(dataset.Get(), memoryType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path,
    "writing dataset " + std::string(name));
  if (scaling)
  {
    WriteScalingAttributes(dataset.Get(), *scaling, path);
  }
}

void WriteParticles(
  hid_t file, const ParticleSet& particles, int particleType, const std::string& path)
{
  const std::string groupName = GroupName(particleType);
  const Handle group =
    Checked(H5Gcreate2(file, groupName.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
      path, "creating " + groupName);
  const hid_t g = group.Get();
  const hsize_t n = particles.Size();
  const Units& units = particles.CodeUnits;
  const DatasetScaling positionScaling{ units.LengthInCm, 1.0, -1.0, 1.0, 0.0, 0.0 };
  WriteDataset(g, "Coordinates", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, particles.Positions.data(), n, 3,
    &positionScaling, path);

  const double inverseSqrtA = 1.0 / std::sqrt(particles.ScaleFactor);
  std::vector<glm::vec3> u(particles.Velocities.size());
  for (std::size_t i = 0; i < u.size(); ++i)
  {
    const glm::vec3& v = particles.Velocities[i];
    u[i] =
      glm::vec3(float(v.x * inverseSqrtA), float(v.y * inverseSqrtA), float(v.z * inverseSqrtA));
  }
  const DatasetScaling velocityScaling{ units.VelocityInCmPerS, 0.5, 0.0, 0.0, 0.0, 1.0 };
  WriteDataset(
    g, "Velocities", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, u.data(), n, 3, &velocityScaling, path);

  const bool ids32 = detail::AllIDsFit32Bits(particles.IDs);
  WriteDataset(g, "ParticleIDs", ids32 ? H5T_STD_U32LE : H5T_STD_U64LE, H5T_NATIVE_UINT64,
    particles.IDs.data(), n, 1, nullptr, path);
  if (!particles.Masses.empty())
  {
    const DatasetScaling massScaling{ units.MassInG, 0.0, -1.0, 0.0, 1.0, 0.0 };
    WriteDataset(g, "Masses", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, particles.Masses.data(), n, 1,
      &massScaling, path);
  }
}

} // namespace

// -----------------------------------------------------------------------------------------

ParticleSet ReadGadgetHDF5(const std::string& path, const ReadOptions& options)
{
  detail::CheckParticleType(options.ParticleType, path);
  return detail::ReadGadgetHDF5Range(
    detail::ResolveFirstSnapshotFile(path), options, detail::ParticleRange::All());
}

namespace detail
{

ParticleSet ReadGadgetHDF5Range(
  const std::string& firstPath, const ReadOptions& options, const ParticleRange& range)
{
  const HDF5ErrorsSilenced silenced;
  const int type = options.ParticleType;
  CheckParticleType(type, firstPath);
  const std::vector<HDF5FilePlan> plans = PlanAllFiles(firstPath, type, range);
  const std::uint64_t total = CheckPlans(plans, type);
  CheckRange(range, total, firstPath, type);
  const HDF5Header& header = plans.front().Header;
  CheckScaleFactor(header.ScaleFactor, firstPath);

  const bool readMasses = header.MassTable[type] == 0.0;
  ParticleSet particles;
  particles.Allocate(range.Size(total), readMasses);
  std::uint64_t firstParticle = 0;
  for (std::size_t i = 0; i < plans.size(); ++i)
  {
    const FileSlice slice = SliceOfFile(range, firstParticle, plans[i].Count);
    firstParticle += plans[i].Count;
    if (slice.Count > 0)
    {
      ReadFileParticles(plans[i], type, readMasses, slice, particles);
    }
    if (options.Progress)
    {
      options.Progress(double(i + 1) / double(plans.size()));
    }
  }

  SetHeaderFields(particles, header, type);
  FinishParticleSet(particles, firstPath);
  if (readMasses && !range.Whole)
  {
    particles.ParticleMass = SnapshotMeanMass(
      range, total, particles.Masses,
      [&](std::uint64_t begin, std::uint64_t count, float* out)
      { ReadMasses(plans, type, begin, count, out); },
      firstPath);
  }
  return particles;
}

/// File 0's header plan, checked as every read checks it (type, particles of the type,
/// scale factor); the caller keeps HDF5's own error printing silenced.
HDF5FilePlan PlanCheckedHeader(const std::string& path, int type, std::string& firstPath)
{
  CheckParticleType(type, path);
  firstPath = ResolveFirstSnapshotFile(path);
  HDF5FilePlan first = PlanSnapshotHeader(firstPath, type);
  CheckHasParticles(first.Header.NumPartTotal[type], first.Path, type);
  CheckScaleFactor(first.Header.ScaleFactor, firstPath);
  return first;
}

ParticleSet ReadGadgetHDF5Header(const std::string& path, const ReadOptions& options)
{
  const HDF5ErrorsSilenced silenced;
  std::string firstPath;
  const HDF5FilePlan first = PlanCheckedHeader(path, options.ParticleType, firstPath);
  ParticleSet particles;
  SetHeaderFields(particles, first.Header, options.ParticleType);
  FinishParticleSet(particles, firstPath);
  return particles;
}

std::uint64_t CountGadgetHDF5Particles(const std::string& path, const ReadOptions& options)
{
  const HDF5ErrorsSilenced silenced;
  std::string firstPath;
  return PlanCheckedHeader(path, options.ParticleType, firstPath)
    .Header.NumPartTotal[options.ParticleType];
}

} // namespace detail

void WriteGadgetHDF5(const std::string& path, const ParticleSet& particles, int particleType)
{
  const HDF5ErrorsSilenced silenced;
  detail::CheckWritableParticleSet(particles, particleType, path);
  try
  {
    const Handle file = Checked(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
      H5Fclose, path, "creating the file");
    WriteHeader(file.Get(), particles, particleType, path);
    WriteParameters(file.Get(), particles, path);
    if (particles.Size() > 0)
    {
      WriteParticles(file.Get(), particles, particleType, path);
    }
    CheckStatus(H5Fflush(file.Get(), H5F_SCOPE_LOCAL), path, "flushing the file");
  }
  catch (const Error&)
  {
    std::remove(path.c_str()); // never leave a half-written snapshot behind
    throw;
  }
}

} // namespace darksheet
