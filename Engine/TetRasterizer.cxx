// DarkSheet GL engine: see TetRasterizer.h.
#include "TetRasterizer.h"

#include "Core/Mesh/PhaseSpaceMesh.h"
#include "FrameUniforms.h"
#include "GL/ShaderLibrary.h"
#include "TetGeometry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <stdexcept>

namespace darksheet
{
namespace
{

/// Smallest depth (distance along the view direction) of the box's corners, and whether
/// its screen rectangle (pixel units of the whole image) may touch the tile's pixel
/// centres. Corners behind the eye make it conservatively visible unless all are.
bool BoxVisible(const glm::dvec3& lo, const glm::dvec3& hi, const CameraFrame& f, const Tile& tile)
{
  glm::dvec2 pixelLo(1e300), pixelHi(-1e300);
  int behind = 0;
  for (int c = 0; c < 8; ++c)
  {
    const glm::dvec3 corner((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
    const glm::dvec3 r = corner - f.Eye;
    const double w = glm::dot(r, f.Forward);
    if (!f.Parallel && w <= 0.0)
    {
      ++behind;
      continue;
    }
    const double scale = f.Parallel ? 1.0 : 1.0 / w;
    const glm::dvec2 ndc(
      glm::dot(r, f.Right) * scale / f.HalfWidth, glm::dot(r, f.Up) * scale / f.HalfHeight);
    const glm::dvec2 pixel = (ndc + 1.0) * 0.5 * glm::dvec2(f.Width, f.Height);
    pixelLo = glm::min(pixelLo, pixel);
    pixelHi = glm::max(pixelHi, pixel);
  }
  if (behind == 8)
  {
    return false;
  }
  if (behind > 0)
  {
    return true;
  }
  // Pixel centres of the tile: [x0 + 0.5, x0 + w - 0.5]; one pixel of margin.
  return pixelHi.x >= tile.X - 0.5 && pixelLo.x <= tile.X + tile.Width + 0.5 &&
    pixelHi.y >= tile.Y - 0.5 && pixelLo.y <= tile.Y + tile.Height + 0.5;
}

/// Draws points [first, first + count) in chunks: gl_VertexID includes the chunk's first,
/// so big meshes need no offset uniform.
void DrawPointRange(std::size_t count)
{
  const std::size_t chunk = std::size_t(1) << 28;
  for (std::size_t first = 0; first < count; first += chunk)
  {
    glDrawArrays(
      GL_POINTS, static_cast<GLint>(first), static_cast<GLsizei>(std::min(chunk, count - first)));
  }
}

/// The set-up draws' index buffer: records 0 .. records - 1 of a group, each the fan
/// (0, 1, 2), (0, 2, 3) of its DS_COVER_CORNERS polygon corners (tetquad.vert).
std::vector<GLuint> CoverFanIndices(std::size_t records)
{
  static_assert(layout::CoverCorners == 4 && layout::CoverIndices == 6,
    "the fan below is that of a quadrilateral");
  std::vector<GLuint> indices;
  indices.reserve(layout::CoverIndices * records);
  for (std::size_t r = 0; r < records; ++r)
  {
    const GLuint first = static_cast<GLuint>(layout::CoverCorners * r);
    for (const GLuint corner : { 0u, 1u, 2u, 0u, 2u, 3u })
    {
      indices.push_back(first + corner);
    }
  }
  return indices;
}

/// Bytes of that index buffer for groups of `tetsPerItem` * DS_SETUP_GROUP records.
std::size_t CoverFanBytes(std::size_t tetsPerItem)
{
  return layout::CoverIndices * tetsPerItem * layout::SetUpGroup * sizeof(GLuint);
}

} // namespace

TetRasterizer::TetRasterizer(EngineContext& context, const TetGeometry& geometry)
  : Context(context)
  , Geometry(geometry)
  , DrawListItems(context.Registry)
  , SetUpIndices(context.Registry)
{
}

std::size_t TetRasterizer::TetsPerItem() const
{
  return this->Geometry.Lagrangian() ? TetsPerCell : 1;
}

std::size_t TetRasterizer::SetUpBytes() const
{
  std::size_t records = 0, commands = 0;
  SetUpBatchBytes(this->TetsPerItem(), this->Geometry.NumberOfTets(), this->Context.BlockLimit(),
    records, commands);
  return records + commands + CoverFanBytes(this->TetsPerItem());
}

void TetRasterizer::ReleaseSetUp()
{
  this->SetUpBatches.clear();
  this->SetUpIndices.Release();
  this->SetUpRecordBytes = this->SetUpCommandBytes = 0;
}

/// The camera-only choice of levels (SelectLod), or the full-resolution items, culled to the
/// tile: uploads the tile's draw list and returns its number of tets.
std::size_t TetRasterizer::PlanLod(const std::vector<LodDrawItem>& items, const CameraFrame& frame,
  const Tile& tile, std::vector<std::size_t>& tetsPerLevel)
{
  std::vector<std::uint32_t> list;
  std::size_t tets = 0;
  const LodTree& tree = this->Geometry.Lod();
  for (const LodDrawItem& item : items)
  {
    const LodNode& node = tree.Nodes[item.Node];
    if (!BoxVisible(glm::dvec3(node.Lo), glm::dvec3(node.Hi), frame, tile))
    {
      continue;
    }
    const int stride = 1 << item.Level;
    const std::uint32_t cells[3] = { static_cast<std::uint32_t>(node.Cells[0] / stride),
      static_cast<std::uint32_t>(node.Cells[1] / stride),
      static_cast<std::uint32_t>(node.Cells[2] / stride) };
    list.insert(list.end(),
      { static_cast<std::uint32_t>(node.Origin[0]), static_cast<std::uint32_t>(node.Origin[1]),
        static_cast<std::uint32_t>(node.Origin[2]), static_cast<std::uint32_t>(stride), cells[0],
        cells[1], cells[2], static_cast<std::uint32_t>(tets) });
    const std::size_t count = TetsPerCell * cells[0] * cells[1] * cells[2];
    tets += count;
    tetsPerLevel[item.Level] += count;
  }
  this->UploadDrawList(list, tets, items.size());
  return tets;
}

/// The boxes whose unwrapped bounds may touch the tile, as the tile's draw list (first tets
/// renumbered over the list); returns their number of tets.
std::size_t TetRasterizer::PlanBoxes(const CameraFrame& frame, const Tile& tile)
{
  std::vector<std::uint32_t> list;
  std::size_t tets = 0;
  for (const BoxTableEntry& box : this->Geometry.Boxes())
  {
    if (!BoxVisible(box.Lo, box.Hi, frame, tile))
    {
      continue;
    }
    // 32-bit first points and tets: IndicesFit (Plan) rejects frames past that range.
    list.insert(list.end(),
      { static_cast<std::uint32_t>(box.CellOrigin[0]), static_cast<std::uint32_t>(box.CellOrigin[1]),
        static_cast<std::uint32_t>(box.CellOrigin[2]), static_cast<std::uint32_t>(box.FirstPoint),
        static_cast<std::uint32_t>(box.Cells[0]), static_cast<std::uint32_t>(box.Cells[1]),
        static_cast<std::uint32_t>(box.Cells[2]), static_cast<std::uint32_t>(tets) });
    tets += TetsPerCell * static_cast<std::size_t>(box.Cells[0]) * box.Cells[1] * box.Cells[2];
  }
  // The buffer is held at exactly DrawListBytes(0) (counted in the budget's fixed bytes):
  // the list padded to every box.
  const std::size_t items = list.size() / 8;
  list.resize(8 * this->Geometry.Boxes().size(), 0u);
  this->UploadDrawList(list, tets, 0);
  this->DrawListCount = static_cast<int>(items);
  return tets;
}

/// The nodes of the boxes' octrees chosen for the frame (SelectLod over BoxLod's tree)
/// culled to the tile, as the tile's draw list; returns their number of tets.
std::size_t TetRasterizer::PlanBoxLod(const std::vector<LodDrawItem>& items,
  const CameraFrame& frame, const Tile& tile, std::vector<std::size_t>& tetsPerLevel)
{
  std::vector<std::uint32_t> list;
  std::size_t tets = 0;
  const std::vector<BoxTableEntry>& boxes = this->Geometry.Boxes();
  for (const LodDrawItem& item : items)
  {
    const std::size_t n = static_cast<std::size_t>(item.Node);
    const LodNode& node = this->BoxLod->Tree.Nodes[n];
    if (!BoxVisible(glm::dvec3(node.Lo), glm::dvec3(node.Hi), frame, tile))
    {
      continue;
    }
    const BoxTableEntry& box = boxes[this->BoxLod->BoxOf(n)];
    // The node's first cell in its box, and its base point in the box's point order.
    const std::uint64_t i = static_cast<std::uint64_t>(node.Origin[0] - box.CellOrigin[0]);
    const std::uint64_t j = static_cast<std::uint64_t>(node.Origin[1] - box.CellOrigin[1]);
    const std::uint64_t k = static_cast<std::uint64_t>(node.Origin[2] - box.CellOrigin[2]);
    const std::uint64_t firstPoint =
      box.FirstPoint + (i * (box.Cells[1] + 1) + j) * (box.Cells[2] + 1) + k;
    const int stride = 1 << item.Level;
    const std::uint32_t cells[3] = { static_cast<std::uint32_t>(node.Cells[0] / stride),
      static_cast<std::uint32_t>(node.Cells[1] / stride),
      static_cast<std::uint32_t>(node.Cells[2] / stride) };
    // 32-bit points and tets: IndicesFit (Plan) rejects frames past that range.
    list.insert(list.end(),
      { static_cast<std::uint32_t>(stride), static_cast<std::uint32_t>(box.Cells[1]),
        static_cast<std::uint32_t>(box.Cells[2]), static_cast<std::uint32_t>(firstPoint),
        cells[0], cells[1], cells[2], static_cast<std::uint32_t>(tets) });
    const std::size_t count = TetsPerCell * cells[0] * cells[1] * cells[2];
    tets += count;
    tetsPerLevel[item.Level] += count;
  }
  this->UploadDrawList(list, tets, items.size());
  return tets;
}

std::size_t TetRasterizer::DrawListBytes(std::size_t lodItems) const
{
  const std::size_t boxes = this->Geometry.HasBoxes() ? this->Geometry.Boxes().size() : 0;
  return 8 * sizeof(std::uint32_t) * std::max(boxes, lodItems);
}

void TetRasterizer::UploadDrawList(
  const std::vector<std::uint32_t>& list, std::size_t tets, std::size_t frameItems)
{
  if (this->DrawListItems.Bytes() > this->DrawListBytes(frameItems))
  {
    this->DrawListItems.Release();
  }
  if (tets > 0)
  {
    // Grows only (the list is small: 32 bytes per node or box drawn).
    this->DrawListItems.Write(list.data(), list.size() * sizeof(std::uint32_t), GL_DYNAMIC_DRAW);
  }
  this->DrawListCount = static_cast<int>(list.size() / 8);
}

void TetRasterizer::UseDrawList(const ShaderProgram& program, const TileDraw& draw) const
{
  if (draw.List != DrawList::WholeMesh)
  {
    glBindBufferBase(
      GL_SHADER_STORAGE_BUFFER, layout::BindingDrawList, this->DrawListItems.Name());
  }
  glUniform1i(program.Uniform("uDrawList"), static_cast<int>(draw.List));
  glUniform1i(
    program.Uniform("uDrawItems"), draw.List != DrawList::WholeMesh ? this->DrawListCount : 0);
}

bool TetRasterizer::EnsureSetUp(std::string& error)
{
  std::size_t records = 0, commands = 0;
  SetUpBatchBytes(this->TetsPerItem(), this->Geometry.NumberOfTets(), this->Context.BlockLimit(),
    records, commands);
  if (this->SetUpBatches.empty() || this->SetUpRecordBytes != records ||
    this->SetUpCommandBytes != commands ||
    this->SetUpIndices.Bytes() != CoverFanBytes(this->TetsPerItem()))
  {
    this->ReleaseSetUp();
    this->SetUpRecordBytes = records;
    this->SetUpCommandBytes = commands;
    const std::vector<GLuint> fan = CoverFanIndices(this->TetsPerItem() * layout::SetUpGroup);
    if (!this->SetUpIndices.AllocateStorage(fan.size() * sizeof(GLuint), fan.data(),
          this->Context.BlockLimit(), "set-up pre-pass index buffer", error) ||
      !this->AddSetUpBatch(error))
    {
      this->ReleaseSetUp();
      return false;
    }
  }
  // The extra batches the budget has room for, up to every batch of the whole mesh (no
  // tile draws more).
  const std::size_t items = this->Geometry.NumberOfTets() / this->TetsPerItem();
  const std::size_t batch =
    SetUpBatchItems(this->TetsPerItem(), this->Geometry.NumberOfTets(), this->Context.BlockLimit());
  const std::size_t batches = std::max<std::size_t>(1, (items + batch - 1) / batch);
  const std::size_t wanted =
    1 + std::min(batches - 1, this->SpareSetUpBytes / (records + commands));
  if (this->SetUpBatches.size() > wanted)
  {
    this->SetUpBatches.resize(wanted);
  }
  while (this->SetUpBatches.size() < wanted)
  {
    std::string ignored;
    if (!this->AddSetUpBatch(ignored))
    {
      break; // the GL has less room than the budget: fewer batches kept, set up again
    }
  }
  return true;
}

bool TetRasterizer::AddSetUpBatch(std::string& error)
{
  auto batch = std::make_unique<SetUpBatch>(this->Context.Registry);
  if (!batch->Records.AllocateStorage(this->SetUpRecordBytes, nullptr, this->Context.BlockLimit(),
        "set-up pre-pass records", error) ||
    !batch->Commands.AllocateStorage(this->SetUpCommandBytes, nullptr, this->Context.BlockLimit(),
      "set-up pre-pass draw commands", error))
  {
    return false;
  }
  this->SetUpBatches.push_back(std::move(batch));
  return true;
}

bool TetRasterizer::RecordsHold(std::size_t b, std::size_t batches) const
{
  const std::size_t held = this->SetUpBatches.size();
  return b + 1 < held || batches <= held;
}

bool TetRasterizer::Plan(bool lod, const std::vector<LodDrawItem>& lodItems,
  const CameraFrame& frame, const Tile& tile, bool prePass, bool columnParallel,
  std::vector<std::size_t>& tetsPerLevel, TileDraw& draw, std::string& error)
{
  draw = TileDraw();
  if (this->Geometry.HasBoxes() && lod && this->BoxLod)
  {
    draw.List = DrawList::BoxLodNodes;
    draw.Tets = this->PlanBoxLod(lodItems, frame, tile, tetsPerLevel);
  }
  else if (this->Geometry.HasBoxes())
  {
    draw.List = DrawList::Boxes;
    draw.Tets = this->PlanBoxes(frame, tile);
    tetsPerLevel[0] += draw.Tets;
  }
  else if (lod)
  {
    draw.List = DrawList::LodNodes;
    draw.Tets = this->PlanLod(lodItems, frame, tile, tetsPerLevel);
  }
  else
  {
    draw.Tets = this->Geometry.NumberOfTets();
    tetsPerLevel[0] += draw.Tets;
  }
  // The pre-pass needs one work group's records in a storage buffer (144 KiB for a
  // Lagrangian mesh); only an artificially small SetMaximumStorageBufferBytes prevents it.
  draw.PrePass = prePass && this->Context.Caps.SetUpPrePass &&
    SetUpGroupFits(this->TetsPerItem(), this->Context.BlockLimit());
  const bool geometryShader = !draw.PrePass || columnParallel;
  if (!IndicesFit(this->Geometry.Lagrangian(), this->Geometry.NumberOfParticles(), draw.Tets,
        geometryShader, this->Context.IndexRange, error))
  {
    const std::size_t lodHint = error.find("; a level of detail");
    if (this->Geometry.HasBoxes() && lodHint != std::string::npos)
    {
      // Boxes: a level of detail, or fewer boxes per frame.
      error = error.substr(0, lodHint) +
        "; a level of detail (LodPixelError > 0) or fewer boxes per frame (more ranks) draw "
        "fewer";
    }
    return false;
  }
  return !draw.PrePass || this->EnsureSetUp(error);
}

bool WalksDepthRange(DepthRangePath path, const TileDraw& draw, const GLCapabilities& caps)
{
  return draw.PrePass &&
    (path == DepthRangePath::Walk ||
      (path == DepthRangePath::Automatic && caps.SoftwareRasterizer));
}

bool TetRasterizer::ChooseListBuild(
  int k, bool registerList, TileDraw& draw, std::string& error) const
{
  draw.ListSlots = registerList ? layout::RegisterListSlots(k) : 0;
  const ProgramBuild build = this->BuildFor(layout::TetPass::KBuffer, draw);
  return this->Context.Shaders.Ensure(build.Kind, build.Mesh, error, build.ListSlots);
}

TetRasterizer::ProgramBuild TetRasterizer::BuildFor(
  layout::TetPass pass, const TileDraw& draw) const
{
  // The set-up pre-pass's programs draw records, the same for every mesh: one build each.
  const MeshKind mesh = draw.PrePass ? MeshKind::Generic
    : this->Geometry.Lagrangian()    ? MeshKind::Lagrangian
                                     : MeshKind::Generic;
  switch (pass)
  {
    case layout::TetPass::DepthRange:
      return { draw.PrePass ? ProgramKind::QuadDepthRange : ProgramKind::TetDepthRange, mesh, 0 };
    case layout::TetPass::KBuffer:
      return { draw.PrePass ? ProgramKind::QuadKBuffer : ProgramKind::TetKBuffer, mesh,
        draw.ListSlots };
    case layout::TetPass::KBufferReject:
      return { draw.PrePass ? ProgramKind::QuadKBufferReject : ProgramKind::TetKBufferReject, mesh,
        0 };
    case layout::TetPass::ColumnRay:
      return { draw.PrePass ? ProgramKind::QuadColumnRay : ProgramKind::TetColumnRay, mesh, 0 };
    case layout::TetPass::ColumnParallel:
      break;
  }
  throw std::logic_error("PhaseSpaceGLEngine: the parallel column pass is a compute pass "
                         "(ColumnPass), not a raster pass");
}

const ShaderProgram& TetRasterizer::Program(layout::TetPass pass, const TileDraw& draw) const
{
  const ProgramBuild build = this->BuildFor(pass, draw);
  return this->Context.Shaders.Get(build.Kind, build.Mesh, build.ListSlots);
}

void TetRasterizer::BindTetList(const ShaderProgram& program, const TileDraw& draw) const
{
  this->UseDrawList(program, draw);
}

void TetRasterizer::Draw(layout::TetPass pass, const TileDraw& draw, const CameraFrame& frame,
  const Tile& tile, bool reuseRecords, const RecordSplit& split) const
{
  const ShaderProgram& program = this->Program(pass, draw);
  if (draw.PrePass && pass != layout::TetPass::ColumnParallel)
  {
    this->DrawSetUp(&program, draw, frame, tile, reuseRecords, split);
  }
  else
  {
    this->DrawPoints(program, draw);
  }
}

void TetRasterizer::SetUpOnly(
  const TileDraw& draw, const CameraFrame& frame, const Tile& tile) const
{
  this->DrawSetUp(nullptr, draw, frame, tile, false, RecordSplit());
}

/// The geometry shader's path: one point per tet; with a draw list (LOD nodes, boxes), one
/// draw over the tile's list, the geometry shader finding each tet's item by binary search.
void TetRasterizer::DrawPoints(const ShaderProgram& program, const TileDraw& draw) const
{
  if (draw.List == DrawList::WholeMesh)
  {
    DrawPointRange(this->Geometry.NumberOfTets());
    return;
  }
  this->UseDrawList(program, draw);
  DrawPointRange(draw.Tets);
  glUniform1i(program.Uniform("uDrawList"), 0);
}

/// The set-up pre-pass's path (Documentation/engine.md, "Set-up pre-pass"): per batch, one
/// compute dispatch sets up the batch's tets into records, in tet order within each work
/// group, and writes a draw command per group; one glMultiDrawElementsIndirect then draws a
/// polygon per record, groups in order: the geometry shader's fragments in its order. A
/// batch whose records still hold (reuseRecords, RecordsHold) is drawn without its dispatch.
/// With a split (the k-buffer pass), a dispatch of the sorter classes the batch's records
/// before its draw.
void TetRasterizer::DrawSetUp(const ShaderProgram* quads, const TileDraw& draw,
  const CameraFrame& frame, const Tile& tile, bool reuseRecords, const RecordSplit& split,
  const ShaderProgram* walker) const
{
  const std::size_t perItem = this->TetsPerItem();
  const std::size_t batch =
    SetUpBatchItems(perItem, this->Geometry.NumberOfTets(), this->Context.BlockLimit());
  const std::size_t items = draw.Tets / perItem; // Lagrangian draws are whole cells
  const std::size_t batches = (items + batch - 1) / batch;
  const ShaderProgram& setUp = this->Context.Shaders.Get(
    ProgramKind::SetUp, this->Geometry.Lagrangian() ? MeshKind::Lagrangian : MeshKind::Generic);
  const auto setUpAgain = [&](std::size_t b)
  { return !(reuseRecords && this->RecordsHold(b, batches)); };
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, this->SetUpIndices.Name());
  if (batches > 0 && setUpAgain(batches - 1))
  {
    // The frame's uniforms, once; the batches differ only in their range (the last batch
    // is the one set up again if any is).
    setUp.Use();
    SetCameraUniforms(setUp, frame, tile);
    this->Geometry.SetUniforms(setUp);
    if (draw.List != DrawList::WholeMesh)
    {
      this->UseDrawList(setUp, draw);
    }
  }
  for (std::size_t b = 0; b < batches; ++b)
  {
    const std::size_t first = b * batch;
    const std::size_t count = std::min(batch, items - first);
    const GLsizei groups =
      static_cast<GLsizei>((count + layout::SetUpGroup - 1) / layout::SetUpGroup);
    const SetUpBatch& buffers = *this->SetUpBatches[std::min(b, this->SetUpBatches.size() - 1)];
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingRecords, buffers.Records.Name());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingCommands, buffers.Commands.Name());
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, buffers.Commands.Name());
    if (setUpAgain(b))
    {
      setUp.Use();
      glUniform1ui(setUp.Uniform("uBatchFirst"), static_cast<GLuint>(first));
      glUniform1ui(setUp.Uniform("uBatchCount"), static_cast<GLuint>(count));
      glDispatchCompute(static_cast<GLuint>(groups), 1, 1);
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_COMMAND_BARRIER_BIT);
      ++this->Dispatches;
    }
    if (split.Sorter && quads && (split.SortHeld || setUpAgain(b)))
    {
      // Work group g sorts the records set-up group g wrote (its draw command's count).
      split.Sorter->Use();
      glUniform1ui(
        split.Sorter->Uniform("uGroupRecords"), static_cast<GLuint>(layout::SetUpGroup * perItem));
      // Counted once per record: in the first draw's sort (a second sorts again only the
      // batches it sets up again).
      glUniform1i(split.Sorter->Uniform("uCountClasses"), split.SortHeld ? 1 : 0);
      glDispatchCompute(static_cast<GLuint>(groups), 1, 1);
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    if (walker)
    {
      walker->Use();
      glUniform1ui(
        walker->Uniform("uGroupRecords"), static_cast<GLuint>(layout::SetUpGroup * perItem));
      glDispatchCompute(static_cast<GLuint>(groups), 1, 1);
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
      continue;
    }
    if (!quads)
    {
      continue; // set-up only (SetUpOnly)
    }
    quads->Use();
    glMultiDrawElementsIndirect(GL_TRIANGLES, GL_UNSIGNED_INT, nullptr, groups, 0);
    // The next batch's set-up must not overwrite records this draw still reads.
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  }
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
}

} // namespace darksheet
