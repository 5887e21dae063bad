// Included (ShaderSources.cxx, ExpandIncludes) by the compute passes that walk the set-up
// pre-pass's records instead of drawing them, depthrange.comp and floor_walk.comp, which
// define VisitPixel. Why: on llvmpipe an invocation that walks a record's pixels runs the
// chord test and an atomic per hit in 0.68-0.70 s where the rasteriser's fragments take
// 1.42 s (64^3 at 512^2, the floor calibration; Documentation/benchmarks.md, thirteenth
// round): no triangle set-up, binning or fragment launch per polygon.
//
// One work group per set-up work group (TetRasterizer::WalkRecordsWith), whose records lie
// at [group * uGroupRecords, ...), as many as its draw command draws; each invocation takes
// every DS_SETUP_GROUP-th of them. A record's pixels are those whose centre lies in its
// coverage polygon's span on the centre's row, widened by 2^-10 pixel against the
// intersections' rounding: every pixel centre whose ray meets the tet lies inside the
// polygon by its margin (at least 1/32 pixel, CoveragePolygon), so the walk meets every
// chord the rasteriser's fragments meet, and the pixels it adds near the edges are misses,
// which the chord test drops: the same chords, each once (the floor calibration's test
// counts them).
layout(std430, binding = DS_BINDING_RECORDS) readonly buffer Records { TetRecord records[]; };
layout(std430, binding = DS_BINDING_COMMANDS) readonly buffer Commands { uint commands[]; };

uniform uint uGroupRecords; // records per set-up work group: DS_SETUP_GROUP x tets per item

// The includer's work at one pixel centre (fragCoord: tile raster pixel + 0.5) of a record.
void VisitPixel(vec2 fragCoord, TetRecord record);

// The record's chord on the ray of pixel centre fragCoord (ClipRay, as the rasterised
// passes' fragments clip it); false when the ray misses the tet.
bool RecordChord(vec2 fragCoord, TetRecord record, out float tIn, out float tOut, out float chord)
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(fragCoord), origin, direction);
  return ClipRay(record.plane, record.corner0Rho.xyz, origin, direction, tIn, tOut, chord);
}

// A record's coverage polygon as the bounds its edges put on x along a row: edge e bounds
// x at xe(y) = origin[e].x + (y - origin[e].y) * slope[e], from above where side[e] > 0, from
// below where side[e] < 0, not at all where 0 (a horizontal edge, or the repeated corner of
// a triangle: the rows already lie within the polygon's y extent). The polygon is convex
// (the outline of a tet's projection), so on a row inside its y extent these bounds are its
// span; the slopes are divided once per record, not once per row.
struct PolygonEdges
{
  vec4 originX;
  vec4 originY;
  vec4 slope;
  vec4 side;
};

PolygonEdges EdgesOf(vec2 corner[4])
{
  PolygonEdges edges;
  float area = 0.0;
  for (int e = 0; e < 4; ++e)
  {
    vec2 a = corner[e];
    vec2 b = corner[(e + 1) & 3];
    area += a.x * b.y - a.y * b.x;
  }
  // Counter-clockwise (area > 0): an edge going up (+y) is on the right, so bounds from above.
  float orientation = sign(area);
  for (int e = 0; e < 4; ++e)
  {
    vec2 a = corner[e];
    vec2 b = corner[(e + 1) & 3];
    float dy = b.y - a.y;
    edges.originX[e] = a.x;
    edges.originY[e] = a.y;
    edges.slope[e] = dy != 0.0 ? (b.x - a.x) / dy : 0.0;
    edges.side[e] = dy != 0.0 ? orientation * sign(dy) : 0.0;
  }
  return edges;
}

// The polygon's extent [left, right] on the row whose centre is at y = yc.
void PolygonSpan(PolygonEdges edges, float yc, out float left, out float right)
{
  vec4 x = edges.originX + (yc - edges.originY) * edges.slope;
  left = -3.0e38;
  right = 3.0e38;
  for (int e = 0; e < 4; ++e)
  {
    left = edges.side[e] < 0.0 ? max(left, x[e]) : left;
    right = edges.side[e] > 0.0 ? min(right, x[e]) : right;
  }
}

void WalkRecord(TetRecord record)
{
  vec2 corner[4] = vec2[4](
    record.cover[0].xy, record.cover[0].zw, record.cover[1].xy, record.cover[1].zw);
  float loY = min(min(corner[0].y, corner[1].y), min(corner[2].y, corner[3].y));
  float hiY = max(max(corner[0].y, corner[1].y), max(corner[2].y, corner[3].y));
  int firstRow = max(int(ceil(loY - 0.5)), 0);
  int lastRow = min(int(floor(hiY - 0.5)), uTileSize.y - 1);
  PolygonEdges edges = EdgesOf(corner);
  // One loop over the polygon's pixels, row after row, so that the invocations of a SIMD
  // vector run as many visits as the largest polygon has pixels (nested loops over rows and
  // then x run the sum over rows of the widest row's pixels).
  int y = firstRow - 1;
  int x = 0;
  int last = -1;
  while (true)
  {
    while (x > last && y < lastRow)
    {
      ++y;
      float left, right;
      PolygonSpan(edges, float(y) + 0.5, left, right);
      // Clamped before the conversions: an edge-free side (a bound of +-3e38) is no int.
      x = int(ceil(clamp(left - 0.5 - 1.0 / 1024.0, 0.0, float(uTileSize.x))));
      last = int(floor(clamp(right - 0.5 + 1.0 / 1024.0, -1.0, float(uTileSize.x - 1))));
    }
    if (x > last)
    {
      break;
    }
    VisitPixel(vec2(x, y) + 0.5, record);
    ++x;
  }
}

void WalkGroupRecords()
{
  uint group = gl_WorkGroupID.x;
  uint kept = commands[uint(DS_SETUP_COMMAND_WORDS) * group] / uint(DS_COVER_INDICES);
  for (uint r = gl_LocalInvocationID.x; r < kept; r += uint(DS_SETUP_GROUP))
  {
    WalkRecord(records[group * uGroupRecords + r]);
  }
}
