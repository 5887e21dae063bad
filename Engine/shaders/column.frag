// ColumnDensity mode, perspective (DS_PASS_COLUMN_RAY): rho * chord of the ray through the
// pixel centre, added into an R32F target with glBlendFunc(ONE, ONE) (the blender orders
// the additions, so no synchronisation is needed; the float sum's order is the only
// nondeterminism on GPUs that blend out of primitive order). Parallel cameras take the
// exact pixel-column masses of columnmass.comp instead.
layout(location = 0) out vec4 outColumn;

flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

void main()
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(gl_FragCoord.xy), origin, direction);
  float tIn, tOut, chord;
  if (!ClipRay(gPlane, gCorner0, origin, direction, tIn, tOut, chord))
  {
    discard;
  }
  outColumn = vec4(gRho * chord, 0.0, 0.0, 0.0);
}
