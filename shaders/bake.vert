#version 120
// osgRelief: the bake's vertex shader (src/osgRelief/BakeScene.cpp draws each view with it).
uniform bool osgRelief_useVertexColor;
uniform vec4 osgRelief_vertexColor;
varying vec3 osgRelief_n;
varying vec4 osgRelief_c;
varying vec2 osgRelief_tc;
varying vec2 osgRelief_tc1, osgRelief_tc2, osgRelief_tc3;
// Written by bake_thin.geom in the lines-and-points pass (a triangle under two samples across
// and where its texture is to be read); 0 here.
varying float osgRelief_thin;
varying vec4 osgRelief_thinAxis;
varying vec3 osgRelief_thinAt;
varying vec4 osgRelief_thinTc01;
varying vec2 osgRelief_thinTc2;
// Written by bake_vertex.geom in the vertex-normal pass (the triangle's three vertex normals and
// the barycentric weights of the first two); here, lines and points: no triangle (weights -1).
varying vec3 osgRelief_n0, osgRelief_n1, osgRelief_n2;
varying vec2 osgRelief_bary;
void main()
{
    osgRelief_n = gl_NormalMatrix * gl_Normal;
    osgRelief_c = osgRelief_useVertexColor ? gl_Color : osgRelief_vertexColor;
    osgRelief_tc = (gl_TextureMatrix[0] * gl_MultiTexCoord0).xy;
    // (A unit without coordinates of its own reads GL's current ones, (0, 0, 0, 1).)
    osgRelief_tc1 = (gl_TextureMatrix[1] * gl_MultiTexCoord1).xy;
    osgRelief_tc2 = (gl_TextureMatrix[2] * gl_MultiTexCoord2).xy;
    osgRelief_tc3 = (gl_TextureMatrix[3] * gl_MultiTexCoord3).xy;
    osgRelief_thin = 0.0;
    osgRelief_thinAxis = vec4(0.0);
    osgRelief_thinAt = vec3(0.0);
    osgRelief_thinTc01 = vec4(0.0);
    osgRelief_thinTc2 = vec2(0.0);
    osgRelief_n0 = osgRelief_n1 = osgRelief_n2 = osgRelief_n;
    osgRelief_bary = vec2(-1.0);
    gl_Position = ftransform();
}
