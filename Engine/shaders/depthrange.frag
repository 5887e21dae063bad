// Depth-range pass, rasterised: the geometry shader's path, and the set-up pre-pass's when
// GPURenderSettings::DepthRange says so (else depthrange.comp walks the records, with
// the same sums). Each chord's count and mass bins (depthbins.glsl); no colour output.
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

#pragma darksheet include depthbins.glsl

void main()
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(gl_FragCoord.xy), origin, direction);
  float tIn, tOut, chord;
  if (ClipRay(gPlane, gCorner0, origin, direction, tIn, tOut, chord))
  {
    AddChordToBins(TilePixel(gl_FragCoord.xy), tIn, tOut, chord, gRho);
  }
}
