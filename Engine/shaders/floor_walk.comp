// Floor calibration (Passes/FloorCalibration.h), the floor of a pass that walks the set-up
// records in compute instead of rasterising them (recordwalk.glsl): the additive floor's
// work, the exact chord test and one integer atomic add per hit, without the rasteriser.
// Its hits must be the additive floor's (the same chords).
layout(local_size_x = DS_SETUP_GROUP) in;

layout(std430, binding = DS_BINDING_GRID) coherent buffer FloorSums { uint floorSums[]; };

#pragma darksheet include recordwalk.glsl

void VisitPixel(vec2 fragCoord, TetRecord record)
{
  float tIn, tOut, chord;
  if (RecordChord(fragCoord, record, tIn, tOut, chord))
  {
    atomicAdd(floorSums[2u * TilePixel(fragCoord) + 1u], 1u);
  }
}

void main()
{
  WalkGroupRecords();
}
