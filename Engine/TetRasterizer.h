// DarkSheet GL engine: the tets of one tile onto the raster, behind one Draw. Per tile,
// Plan picks the tets (the whole mesh, the level-of-detail draw list culled to the tile,
// or the Lagrangian boxes culled to the tile) and the way they are built: the set-up
// pre-pass (a compute pass builds each tet once per batch and draws the ones covering a
// pixel centre as coverage polygons) or the geometry shader (one point per tet).
// Documentation/engine.md, "Set-up pre-pass" and "Level of detail", explains both.
#pragma once

#include "Core/Mesh/BoxLod.h"
#include "Core/Mesh/LagrangianLod.h"
#include "Core/Render/Camera.h"
#include "EngineContext.h"
#include "FramePlan.h"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace darksheet
{

class TetGeometry;

/// Which cells a tile's tets are (uDrawList in tetsetup.glsl): the whole mesh, the draw
/// list of level-of-detail nodes, the draw list of Lagrangian boxes, or that of the nodes of
/// the boxes' octrees (Core/Mesh/BoxLod.h).
enum class DrawList : int
{
  WholeMesh = 0,
  LodNodes = 1,
  Boxes = 2,
  BoxLodNodes = 3
};

/// How a draw of the k-buffer pass sorts the set-up records between its two draws
/// (drawsplit.comp): the sorting program, current-ready with its frame uniforms set (the
/// camera's tile and the slices' depth scale), or null for a draw that sorts nothing (every
/// other pass); and whether it sorts every batch (the first draw) or only the batches it
/// sets up again (the second: held records keep the first draw's classes).
struct RecordSplit
{
  const ShaderProgram* Sorter = nullptr;
  bool SortHeld = false;
};

/// What a tile draws.
struct TileDraw
{
  DrawList List = DrawList::WholeMesh;
  std::size_t Tets = 0; ///< tets submitted
  bool PrePass = false; ///< the ray passes go through the set-up pre-pass
  /// The k-buffer pass's first draw: the build with the list in registers for this K
  /// (layout::RegisterListSlots), 0 for the shifting insertion.
  int ListSlots = 0;
  /// The depth-range pass walks the set-up records in compute (depthrange.comp) instead of
  /// rasterising them (WalksDepthRange).
  bool WalkDepthRange = false;
};

/// Whether a tile's depth-range pass walks its set-up records (GPURenderSettings::
/// DepthRange; Automatic: where the GL is a software rasterizer).
bool WalksDepthRange(DepthRangePath path, const TileDraw& draw, const GLCapabilities& caps);

class TetRasterizer
{
public:
  TetRasterizer(EngineContext& context, const TetGeometry& geometry);

  /// The tile's tets and how they are built; counts them into `tetsPerLevel`. `lod`: draw
  /// `lodItems` (the frame's levels, SelectLod) culled to the tile. A mesh of Lagrangian
  /// boxes draws its boxes culled to the tile, or with `lod` and a box tree (SetBoxLod) the
  /// `lodItems` of that tree culled to the tile. `prePass`:
  /// the settings ask for the pre-pass (and rectangle coverage); `columnParallel`: the
  /// parallel column pass, a compute pass indexing the tets as the geometry shader's
  /// points do (ColumnPass, BindTetList). False with `error` when
  /// the tets exceed the shaders' index range or the pre-pass's buffers cannot be made.
  bool Plan(bool lod, const std::vector<LodDrawItem>& lodItems, const CameraFrame& frame,
    const Tile& tile, bool prePass, bool columnParallel, std::vector<std::size_t>& tetsPerLevel,
    TileDraw& draw, std::string& error);
  /// The k-buffer list's build for `k` events a pixel in `draw` (ListSlots: registers when
  /// `registerList` and layout::RegisterListSlots allow, else the shifting insertion),
  /// compiled now if no frame has asked for it yet. False with `error` if it does not link.
  bool ChooseListBuild(int k, bool registerList, TileDraw& draw, std::string& error) const;
  /// The program that draws `pass` for this tile (a ray pass: the parallel column pass is
  /// ColumnPass's compute shader, and asking for it throws std::logic_error).
  const ShaderProgram& Program(layout::TetPass pass, const TileDraw& draw) const;
  /// The tile's tets through Program(pass, draw) (current, its frame uniforms set).
  /// reuseRecords: the previous Draw of this tile set up the same tets, so the batches it
  /// kept (SetSpareSetUpBytes) still hold their records. `split`: the k-buffer pass's
  /// sorting of the records (the pre-pass only; the geometry shader's tets have none).
  void Draw(layout::TetPass pass, const TileDraw& draw, const CameraFrame& frame, const Tile& tile,
    bool reuseRecords, const RecordSplit& split = RecordSplit()) const;
  /// For a compute pass that indexes the tile's tets itself (0 .. draw.Tets - 1, as the
  /// geometry shader's points): binds the tile's draw list and sets uDrawList / uDrawItems
  /// (both 0 for the whole mesh) on `program` (current).
  void BindTetList(const ShaderProgram& program, const TileDraw& draw) const;
  /// The tile's set-up records (draw.PrePass) through `program`, a program of the records'
  /// vertex stage (tetquad.vert) other than the passes' (the floor calibration), current
  /// with its uniforms set; reuseRecords as for Draw.
  void DrawRecordsWith(const ShaderProgram& program, const TileDraw& draw, const CameraFrame& frame,
    const Tile& tile, bool reuseRecords) const
  {
    this->DrawSetUp(&program, draw, frame, tile, reuseRecords, RecordSplit());
  }
  /// The tile's set-up records through `walker`, a compute program run with one work group
  /// per set-up work group instead of a draw (depthrange.comp, floor_walk.comp: both
  /// include recordwalk.glsl), current-ready with its uniforms set; reuseRecords as for Draw.
  void WalkRecordsWith(const ShaderProgram& walker, const TileDraw& draw, const CameraFrame& frame,
    const Tile& tile, bool reuseRecords) const
  {
    this->DrawSetUp(nullptr, draw, frame, tile, reuseRecords, RecordSplit(), &walker);
  }
  /// Only the set-up pre-pass's dispatches of the tile (draw.PrePass), no draw: what the
  /// set-up costs a pass (the floor calibration times it).
  void SetUpOnly(const TileDraw& draw, const CameraFrame& frame, const Tile& tile) const;
  /// Bytes of one set-up batch (held whatever the image where the GL has the pre-pass).
  std::size_t SetUpBytes() const;
  /// Room in the memory budget for set-up batches beyond the one SetUpBytes counts. With
  /// room for every batch of the mesh, a tile's later tet draws (the k-buffer pass's two)
  /// draw the records the depth-range pass set up, instead of setting each batch up again;
  /// with room for some, they keep the first batches. Takes effect at the next Plan.
  void SetSpareSetUpBytes(std::size_t bytes) { this->SpareSetUpBytes = bytes; }
  /// Set-up batches dispatched since ResetSetUpDispatches (GPUFrameStats::SetUpBatchesRun).
  std::size_t SetUpDispatches() const { return this->Dispatches; }
  void ResetSetUpDispatches() { this->Dispatches = 0; }
  /// Bytes of the draw list a frame holds whatever its image size, 32 per item: a mesh of
  /// Lagrangian boxes' (a box each) or the frame's `lodItems` (the levels of detail that
  /// SelectLod chose, or a grid's full-resolution items), whichever are more. Each tile
  /// uploads the items that may touch it, and the buffer never holds more than this.
  std::size_t DrawListBytes(std::size_t lodItems) const;
  void ReleaseSetUp();
  /// The octree of the geometry's Lagrangian boxes (BuildBoxLodTree of the set it holds), or
  /// null: their level of detail. Viewed, not copied: it must outlive its use here.
  void SetBoxLod(const BoxLodTree* tree) { this->BoxLod = tree; }

private:
  /// Which build of which program draws a ray pass for `draw` (ShaderLibrary::Get's key).
  struct ProgramBuild
  {
    ProgramKind Kind;
    MeshKind Mesh;
    int ListSlots;
  };
  ProgramBuild BuildFor(layout::TetPass pass, const TileDraw& draw) const;
  std::size_t TetsPerItem() const;
  std::size_t PlanLod(const std::vector<LodDrawItem>& items, const CameraFrame& frame,
    const Tile& tile, std::vector<std::size_t>& tetsPerLevel);
  std::size_t PlanBoxes(const CameraFrame& frame, const Tile& tile);
  std::size_t PlanBoxLod(const std::vector<LodDrawItem>& items, const CameraFrame& frame,
    const Tile& tile, std::vector<std::size_t>& tetsPerLevel);
  /// The tile's list into the draw-list buffer, which is freed first when it holds more than
  /// DrawListBytes(`frameItems`) (a bigger list of an earlier frame or mesh).
  void UploadDrawList(
    const std::vector<std::uint32_t>& list, std::size_t tets, std::size_t frameItems);
  /// Binds the draw list and sets uDrawList / uDrawItems on `program` (current).
  void UseDrawList(const ShaderProgram& program, const TileDraw& draw) const;
  /// The index buffer and at least one batch; as many more as SetSpareSetUpBytes allows.
  bool EnsureSetUp(std::string& error);
  /// One more batch of SetUpRecordBytes and SetUpCommandBytes.
  bool AddSetUpBatch(std::string& error);
  void DrawPoints(const ShaderProgram& program, const TileDraw& draw) const;
  /// quads null: the set-up alone, or with `walker` the set-up and the walk.
  void DrawSetUp(const ShaderProgram* quads, const TileDraw& draw, const CameraFrame& frame,
    const Tile& tile, bool reuseRecords, const RecordSplit& split,
    const ShaderProgram* walker = nullptr) const;

  EngineContext& Context;
  const TetGeometry& Geometry;
  /// The tile's draw list (tetsetup.glsl, uDrawList): per LOD node uvec4(origin, stride),
  /// uvec4(cells at the level, first tet); per box uvec4(cell origin, first point),
  /// uvec4(cells, first tet in the list); per box octree node uvec4(stride, the box's y and z
  /// cells, the node's first point), uvec4(cells at the level, first tet).
  GLBuffer DrawListItems;
  const BoxLodTree* BoxLod = nullptr;
  int DrawListCount = 0;
  /// One set-up batch's records and draw commands.
  struct SetUpBatch
  {
    explicit SetUpBatch(GLResourceRegistry& registry)
      : Records(registry)
      , Commands(registry)
    {
    }
    GLBuffer Records, Commands;
  };
  /// The batches held (at least one once EnsureSetUp succeeded): batch b of a draw goes to
  /// buffer min(b, size - 1), so all but the last keep their records from draw to draw, and
  /// the last too when the draw has no more batches than buffers (RecordsHold).
  std::vector<std::unique_ptr<SetUpBatch>> SetUpBatches;
  GLBuffer SetUpIndices;
  std::size_t SetUpRecordBytes = 0, SetUpCommandBytes = 0; ///< what they were made for
  std::size_t SpareSetUpBytes = 0;
  mutable std::size_t Dispatches = 0;
  /// Whether batch `b` of `batches` still holds the records of the previous draw.
  bool RecordsHold(std::size_t b, std::size_t batches) const;
};

} // namespace darksheet
