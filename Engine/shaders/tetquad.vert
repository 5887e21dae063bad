// Draws the set-up pre-pass's records (tetsetup.comp) as their coverage polygons: record r
// is vertices DS_COVER_CORNERS r .. + 3, its polygon's corners, drawn as the fan of two
// triangles (0, 1, 2), (0, 2, 3) by the index buffer (TetRasterizer::EnsureSetUp; the
// draw command's baseVertex, part of gl_VertexID, selects the group's first record). The
// second triangle is empty when the polygon is a triangle. Indexed, the vertex stage runs
// once per corner, four times per record, not six: the shared vertices come from the
// post-transform cache. The fan's shared edge is the same two vertices in both triangles,
// so the rasteriser's tie rule gives each pixel centre one fragment. The polygon lies at
// the depth of the tet's entry bound (CoverDepth), which only the k-buffer pass's depth
// test reads. The outputs are those of the geometry shader, so the ray passes' fragment
// shaders serve both.
layout(std430, binding = DS_BINDING_RECORDS) readonly buffer Records { TetRecord records[]; };

// The k-buffer pass's draws leave out the records drawsplit.comp gave to the other draw
// alone (DS_DRAW_*, in the record's depth.y); DS_DRAW_BOTH, what every other pass leaves
// it at, leaves out none.
uniform int uSkipClass;

flat out vec4 gPlane[4];
flat out vec3 gCorner0;
flat out float gRho;

void main()
{
  uint id = uint(gl_VertexID);
  uint at = id / uint(DS_COVER_CORNERS);
  int v = int(id - uint(DS_COVER_CORNERS) * at);
  TetRecord record = records[at];
  gPlane = record.plane;
  gCorner0 = record.corner0Rho.xyz;
  gRho = record.corner0Rho.w;
  gl_Position = CoverCorner(record.cover, v, CoverDepth(record.depth.x));
  if (uSkipClass != DS_DRAW_BOTH && int(record.depth.y) == uSkipClass)
  {
    // All four corners on one point outside the clip volume: the polygon is culled before
    // the rasteriser sets it up.
    gl_Position = vec4(2.0, 2.0, 0.0, 1.0);
  }
}
