// Depth-range pass over the set-up pre-pass's records, walked in compute (recordwalk.glsl)
// instead of rasterised (GPURenderSettings::DepthRange): the same chords, each adding
// the same count and mass bins as depthrange.frag does (depthbins.glsl), so the same sums.
layout(local_size_x = DS_SETUP_GROUP) in;

#pragma darksheet include depthbins.glsl
#pragma darksheet include recordwalk.glsl

void VisitPixel(vec2 fragCoord, TetRecord record)
{
  float tIn, tOut, chord;
  if (RecordChord(fragCoord, record, tIn, tOut, chord))
  {
    AddChordToBins(TilePixel(fragCoord), tIn, tOut, chord, record.corner0Rho.w);
  }
}

void main()
{
  WalkGroupRecords();
}
