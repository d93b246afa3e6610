#version 330 compatibility
// osgRelief's example city: its meshes' vertex shader (scenes/City.cpp).
out vec3 cityNormal;
out vec4 cityColor;
out vec3 cityEye;
void main()
{
    vec4 e = gl_ModelViewMatrix * gl_Vertex;
    cityEye = e.xyz;
    cityNormal = gl_NormalMatrix * gl_Normal;
    cityColor = gl_Color;
    gl_Position = gl_ProjectionMatrix * e;
}
