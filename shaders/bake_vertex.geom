#version 150 compatibility
// osgRelief: the bake's geometry shader of the vertex-normal pass (src/osgRelief/ReliefBaker.cpp,
// osgRelief_pass 2). Each triangle is passed on as it is, and every one of its fragments is handed
// the triangle's three vertex normals and its barycentric weights, so that the imposter can light
// the texel as fixed function lights the triangle: at its vertices, the colours mixed (doc/design.md,
// "Lit as the mesh is lit, per vertex"). The vertex shader is bake.vert with its outputs renamed
// osgReliefV_*.
layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;
in vec3 osgReliefV_n[];
in vec4 osgReliefV_c[];
in vec2 osgReliefV_tc[];
in vec2 osgReliefV_tc1[];
in vec2 osgReliefV_tc2[];
in vec2 osgReliefV_tc3[];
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
out vec3 osgRelief_n0, osgRelief_n1, osgRelief_n2;
out vec2 osgRelief_bary;
void main()
{
    for (int k = 0; k < 3; ++k)
    {
        gl_Position = gl_in[k].gl_Position;
        osgRelief_n = osgReliefV_n[k];
        osgRelief_c = osgReliefV_c[k];
        osgRelief_tc = osgReliefV_tc[k];
        osgRelief_tc1 = osgReliefV_tc1[k];
        osgRelief_tc2 = osgReliefV_tc2[k];
        osgRelief_tc3 = osgReliefV_tc3[k];
        osgRelief_thin = 0.0;
        osgRelief_thinAxis = vec4(0.0);
        osgRelief_thinAt = vec3(0.0);
        osgRelief_thinTc01 = vec4(0.0);
        osgRelief_thinTc2 = vec2(0.0);
        osgRelief_n0 = osgReliefV_n[0];
        osgRelief_n1 = osgReliefV_n[1];
        osgRelief_n2 = osgReliefV_n[2];
        osgRelief_bary = k == 0 ? vec2(1.0, 0.0) : k == 1 ? vec2(0.0, 1.0) : vec2(0.0);
        EmitVertex();
    }
    EndPrimitive();
}
