// Set-up pre-pass of the ray passes (PhaseSpaceGLEngine.cxx, "Set-up pre-pass"). One
// invocation per item of a batch: a cell of a Lagrangian mesh (its six tets share the
// fetch, unwrapping and view transform of the cube's corners) or a tet of a generic mesh.
// It builds the tets with the geometry shader's own functions (tetsetup.glsl), so the
// results are the same bit for bit, and keeps those that cover a pixel centre of the tile
// as records; each work group writes the draw command of its records. tetquad.vert then
// draws each record's coverage polygon (CoveragePolygon in tetsetup.glsl).
//
// Order and determinism: a group's kept tets are packed by a prefix sum over the group, in
// tet order, into the group's own range of records [group * DS_SETUP_GROUP * tets per
// item, ...), and the draw commands run in group order; so the polygons are drawn in
// the tets' order, as the geometry shader draws them, with no atomic counter whose order
// could vary between runs.
layout(local_size_x = DS_SETUP_GROUP) in;

#pragma darksheet include tetsetup.glsl

// Items: Lagrangian meshes set up a cell (its six tets) per invocation, generic meshes a tet.
#if DS_LAGRANGIAN
#define DS_TETS_PER_ITEM DS_TETS_PER_CELL
#else
#define DS_TETS_PER_ITEM 1
#endif

layout(std430, binding = DS_BINDING_RECORDS) writeonly buffer Records { TetRecord records[]; };
// DrawElementsIndirectCommand per group (DS_SETUP_COMMAND_WORDS words): count,
// instanceCount, firstIndex, baseVertex, baseInstance. The index buffer
// (TetRasterizer::EnsureSetUp) holds the fan of the group's records 0, 1, ...; baseVertex
// moves it to the group's first record.
layout(std430, binding = DS_BINDING_COMMANDS) writeonly buffer Commands { uint commands[]; };

uniform uint uBatchFirst; // first item of the batch (cell, or tet, of the mesh or LOD list)
uniform uint uBatchCount; // items in the batch

shared uint sPrefix[DS_SETUP_GROUP];

void main()
{
  uint local = gl_LocalInvocationID.x;
  uint slot = gl_GlobalInvocationID.x;
  TetRecord kept[DS_TETS_PER_ITEM];
  uint count = 0u;
  if (slot < uBatchCount)
  {
#if DS_LAGRANGIAN
    count = SetUpCell(uBatchFirst + slot, kept);
#else
    count = SetUpTet(uBatchFirst + slot, kept[0]) ? 1u : 0u;
#endif
  }
  // Inclusive prefix sum of the kept counts (Hillis-Steele).
  sPrefix[local] = count;
  barrier();
  for (uint offset = 1u; offset < uint(DS_SETUP_GROUP); offset <<= 1)
  {
    uint add = local >= offset ? sPrefix[local - offset] : 0u;
    barrier();
    sPrefix[local] += add;
    barrier();
  }
  uint groupFirst = gl_WorkGroupID.x * uint(DS_SETUP_GROUP * DS_TETS_PER_ITEM);
  uint at = groupFirst + sPrefix[local] - count;
  for (uint n = 0u; n < count; ++n)
  {
    records[at + n] = kept[n];
  }
  if (local == uint(DS_SETUP_GROUP) - 1u)
  {
    uint c = uint(DS_SETUP_COMMAND_WORDS) * gl_WorkGroupID.x;
    commands[c] = uint(DS_COVER_INDICES) * sPrefix[local]; // two triangles per record
    commands[c + 1u] = 1u;
    commands[c + 2u] = 0u;
    commands[c + 3u] = uint(DS_COVER_CORNERS) * groupFirst;
    commands[c + 4u] = 0u;
  }
}
