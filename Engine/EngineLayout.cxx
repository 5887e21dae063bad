// DarkSheet GL engine: the shaders' view of EngineLayout.h.
#include "EngineLayout.h"

#include "Core/Mesh/PhaseSpaceMesh.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace darksheet
{
namespace layout
{

std::string ShaderDefines()
{
  std::ostringstream s;
  const auto define = [&s](const char* name, auto value)
  { s << "#define " << name << ' ' << value << '\n'; };
  define("DS_BINDING_POSITIONS", BindingPositions);
  define("DS_BINDING_CONNECTIVITY", BindingConnectivity);
  define("DS_BINDING_DENSITY", BindingDensity);
  define("DS_BINDING_COUNTS", BindingCounts);
  define("DS_BINDING_EVENTS", BindingEvents);
  define("DS_BINDING_GRID", BindingGrid);
  define("DS_BINDING_DRAW_LIST", BindingDrawList);
  define("DS_BINDING_RECORDS", BindingRecords);
  define("DS_BINDING_COMMANDS", BindingCommands);
  define("DS_BINDING_BOUND_BLOCKS", BindingBoundBlocks);
  for (int part = 1; part < MaxPositionParts; ++part)
  {
    s << "#define DS_BINDING_POSITIONS_" << part << ' ' << BindingPositionParts + part - 1 << '\n';
  }
  define("DS_IMAGE_UNIT_LOCK", ImageUnitLock);
  define("DS_PASS_DEPTH_RANGE", static_cast<int>(TetPass::DepthRange));
  define("DS_PASS_KBUFFER", static_cast<int>(TetPass::KBuffer));
  define("DS_PASS_COLUMN_RAY", static_cast<int>(TetPass::ColumnRay));
  define("DS_PASS_COLUMN_PARALLEL", static_cast<int>(TetPass::ColumnParallel));
  define("DS_PASS_KBUFFER_REJECT", static_cast<int>(TetPass::KBufferReject));
  define("DS_SETUP_GROUP", SetUpGroup);
  define("DS_SETUP_COMMAND_WORDS", SetUpCommandWords);
  define("DS_COVER_CORNERS", CoverCorners);
  define("DS_COVER_INDICES", CoverIndices);
  define("DS_BINDING_COLUMN_SUMS", BindingColumnSums);
  define("DS_BINDING_COLUMN_BOUND", BindingColumnBound);
  define("DS_COLUMN_GROUP", ColumnGroup);
  define("DS_TETS_PER_CELL", TetsPerCell);
  define("DS_HIST_BINS", overflow::DepthBins);
  define("DS_COUNT_BINS", CountBins);
  define("DS_SLICE_FLOATS", overflow::FloatsPerSlice);
  define("DS_DRAW_BOTH", static_cast<int>(DrawClass::BothDraws));
  define("DS_DRAW_FIRST_ONLY", static_cast<int>(DrawClass::FirstDrawOnly));
  define("DS_DRAW_SECOND_ONLY", static_cast<int>(DrawClass::SecondDrawOnly));
  define("DS_BOUND_BLOCK", BoundBlockPixels);
  define("DS_BOUND_BLOCKS_ACROSS", MaxBoundBlocksAcross);
  define("DS_BOUND_COUNTERS", BoundBlockCounterWords);
  return s.str();
}

double CoverMargin(int subPixelBits)
{
  const int bits = std::max(subPixelBits, 4);
  return std::max(std::ldexp(8.0, -bits), 1.0 / 32.0);
}

} // namespace layout
} // namespace darksheet
