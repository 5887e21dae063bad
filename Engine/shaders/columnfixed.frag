// The parallel column pass's fixed-point sums (columnfixed.glsl) as the R32F column image:
// one full-screen triangle over the tile's raster.
layout(location = 0) out vec4 outColumn;

#pragma darksheet include columnfixed.glsl

void main()
{
  uint pixel = TilePixel(gl_FragCoord.xy);
  uvec2 sum = uvec2(sums[2u * pixel], sums[2u * pixel + 1u]);
  double unit = double(ldexp(1.0, boundExponent - 60));
  outColumn = vec4(float(FromFixed(sum) * unit), 0.0, 0.0, 0.0);
}
