// Included (ShaderSources.cxx, ExpandIncludes) by the compute passes that walk the set-up
// pre-pass's records instead of drawing them, depthrange.comp and floor_walk.comp, which
// define VisitPixel. Why: on llvmpipe an invocation that walks a record's pixels runs the
// chord test and an atomic per hit in 0.88 s where the rasteriser's fragments take 1.45 s
// (64^3 at 512^2, the floor calibration; Documentation/benchmarks.md, twelfth round): no
// triangle set-up, binning or fragment launch per polygon.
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

// The polygon's extent [left, right] on the horizontal line y = yc (empty: left > right).
void PolygonSpan(vec2 corner[4], float yc, out float left, out float right)
{
  left = 3.0e38;
  right = -3.0e38;
  for (int e = 0; e < 4; ++e)
  {
    vec2 a = corner[e];
    vec2 b = corner[(e + 1) & 3];
    bool crosses = (a.y - yc) * (b.y - yc) <= 0.0;
    // A horizontal edge on the line adds both its ends.
    float x = a.y != b.y ? a.x + (yc - a.y) * (b.x - a.x) / (b.y - a.y) : a.x;
    float x2 = a.y != b.y ? x : b.x;
    left = crosses ? min(left, min(x, x2)) : left;
    right = crosses ? max(right, max(x, x2)) : right;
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
  for (int y = firstRow; y <= lastRow; ++y)
  {
    float left, right;
    PolygonSpan(corner, float(y) + 0.5, left, right);
    int first = max(int(ceil(left - 0.5 - 1.0 / 1024.0)), 0);
    int last = min(int(floor(right - 0.5 + 1.0 / 1024.0)), uTileSize.x - 1);
    for (int x = first; x <= last; ++x)
    {
      VisitPixel(vec2(x, y) + 0.5, record);
    }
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
