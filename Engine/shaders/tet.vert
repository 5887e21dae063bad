// One GL_POINT per tet; the geometry shader does all the work.
flat out uint vTet;

void main()
{
  vTet = uint(gl_VertexID);
  gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}
