// Draws the set-up pre-pass's records (tetsetup.comp) as their coverage polygons, a fan of
// two triangles (six vertices) per record: vertex gl_VertexID is corner (0, 1, 2, 0, 2,
// 3)[id % 6] of record id / 6 (gl_VertexID counts from the draw command's `first`, the
// group's first record); the second triangle is empty when the polygon is a triangle. The
// fan's shared edge is the same two vertices in both triangles, so the rasteriser's tie
// rule gives each pixel centre one fragment. The polygon lies at the depth of the tet's
// entry bound (CoverDepth), which only the k-buffer pass's depth test reads. The outputs
// are those of the geometry shader, so the ray passes' fragment shaders serve both.
layout(std430, binding = DS_BINDING_RECORDS) readonly buffer Records { TetRecord records[]; };

flat out vec4 gPlane[4];
flat out vec3 gCorner0;
flat out float gRho;

void main()
{
  const int corners[6] = int[6](0, 1, 2, 0, 2, 3);
  uint id = uint(gl_VertexID);
  uint at = id / 6u;
  int v = corners[id - 6u * at];
  TetRecord record = records[at];
  gPlane = record.plane;
  gCorner0 = record.corner0Rho.xyz;
  gRho = record.corner0Rho.w;
  gl_Position = CoverCorner(record.cover, v, CoverDepth(record.depth.x));
}
