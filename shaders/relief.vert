#version 330 compatibility
// osgRelief: the proxy volume of one relief view, in the imposter's local space.
out vec3 osgRelief_local;
void main()
{
    osgRelief_local = gl_Vertex.xyz;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
