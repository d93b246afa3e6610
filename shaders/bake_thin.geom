#version 150 compatibility
// osgRelief: the bake's geometry shader, in a hull view's lines-and-points pass only
// (src/osgRelief/ReliefBaker.cpp). Each triangle is passed on as it is; one whose footprint in
// the view is under two samples across (seen edge-on, or smaller than a sample) also hands
// bake.frag what it needs to test alpha as the view sees it: the points of the triangle that
// fall in a sample lie on a line across it, and the sample is covered if any of them is opaque.
// Along the outline alone the texture says nothing of that (a cut-out card's border is clear
// where its middle is not). The vertex shader is bake.vert with its outputs renamed osgReliefV_*.
layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;
uniform vec2 osgRelief_samples; // the pass's viewport, in samples
in vec3 osgReliefV_n[];
in vec4 osgReliefV_c[];
in vec2 osgReliefV_tc[];
in vec2 osgReliefV_tc1[];
in vec2 osgReliefV_tc2[];
in vec2 osgReliefV_tc3[];
in float osgReliefV_thin[];
in vec4 osgReliefV_thinAxis[];
in vec3 osgReliefV_thinAt[];
in vec4 osgReliefV_thinTc01[];
in vec2 osgReliefV_thinTc2[];
out vec3 osgRelief_n;
out vec4 osgRelief_c;
out vec2 osgRelief_tc;
out vec2 osgRelief_tc1;
out vec2 osgRelief_tc2;
out vec2 osgRelief_tc3;
out float osgRelief_thin;
out vec4 osgRelief_thinAxis;
out vec3 osgRelief_thinAt;
out vec4 osgRelief_thinTc01;
out vec2 osgRelief_thinTc2;
// A corner in window coordinates (samples, as gl_FragCoord).
vec2 footprint(int k)
{
    vec4 p = gl_in[k].gl_Position;
    // The hull's views are orthographic (w = 1); a w of 0 is left unscaled.
    float w = p.w != 0.0 ? p.w : 1.0;
    return (p.xy / w * 0.5 + 0.5) * osgRelief_samples;
}
void main()
{
    vec2 a = footprint(0), b = footprint(1), c = footprint(2);
    vec2 e0 = b - a, e1 = c - b, e2 = a - c;
    float l0 = length(e0), l1 = length(e1), l2 = length(e2);
    float twiceArea = abs(e0.x * e2.y - e0.y * e2.x);
    float longest = max(l0, max(l1, l2));
    // Height over the longest edge: the footprint's narrowest width (a point: 0).
    float width = longest > 0.0 ? twiceArea / longest : 0.0;
    float thin = width < 2.0 ? 1.0 : 0.0;
    // The axis the footprint lies along (the longest edge; any for a point) and where each
    // corner lies on it.
    vec2 axis = longest > 0.0 ? (l0 == longest ? e0 : (l1 == longest ? e1 : e2)) / longest : vec2(1.0, 0.0);
    vec3 at = vec3(0.0, dot(b - a, axis), dot(c - a, axis));
    for (int k = 0; k < 3; ++k)
    {
        gl_Position = gl_in[k].gl_Position;
        osgRelief_n = osgReliefV_n[k];
        osgRelief_c = osgReliefV_c[k];
        osgRelief_tc = osgReliefV_tc[k];
        osgRelief_tc1 = osgReliefV_tc1[k];
        osgRelief_tc2 = osgReliefV_tc2[k];
        osgRelief_tc3 = osgReliefV_tc3[k];
        osgRelief_thin = thin;
        osgRelief_thinAxis = vec4(a, axis);
        osgRelief_thinAt = at;
        osgRelief_thinTc01 = vec4(osgReliefV_tc[0], osgReliefV_tc[1]);
        osgRelief_thinTc2 = osgReliefV_tc[2];
        EmitVertex();
    }
    EndPrimitive();
}
