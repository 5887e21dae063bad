// Magnify: draws the reduced-resolution frame (GPURenderSettings::ImageReduction) over the
// output viewport. Output pixel centre p (relative to the viewport) sits at reduced pixel
// coordinate (p + uOffset) / uReduction, where uOffset is the half of the reduced image's
// overhang (it covers uReducedSize * uReduction >= the viewport, centred on it); bilinear
// filtering of the premultiplied colour, then blended with (ONE, ONE_MINUS_SRC_ALPHA).
layout(location = 0) out vec4 outColor;

uniform sampler2D uReduced;
uniform ivec2 uViewportOrigin;
uniform vec2 uOffset;
uniform float uReduction;
uniform ivec2 uReducedSize;

void main()
{
  vec2 p = gl_FragCoord.xy - vec2(uViewportOrigin);
  vec2 uv = (p + uOffset) / (uReduction * vec2(uReducedSize));
  outColor = texture(uReduced, uv);
}
