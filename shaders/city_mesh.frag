#version 330 compatibility
// osgRelief's example city: its meshes drawn with the imposter's lighting of relief.frag
// (ambient of the light model and light 0, diffuse of light 0, the normal turned to face the
// viewer), so that the city's switch compares like with like.
uniform vec4 osgRelief_tint;
in vec3 cityNormal;
in vec4 cityColor;
in vec3 cityEye;
out vec4 cityOut;
void main()
{
    vec3 n = normalize(cityNormal);
    vec3 l = gl_LightSource[0].position.w == 0.0 ? normalize(gl_LightSource[0].position.xyz)
                                                 : normalize(gl_LightSource[0].position.xyz - cityEye);
    if (dot(n, -cityEye) < 0.0) n = -n;
    vec3 albedo = cityColor.rgb * osgRelief_tint.rgb;
    cityOut = vec4(albedo * (gl_LightModel.ambient.rgb + gl_LightSource[0].ambient.rgb +
                             gl_LightSource[0].diffuse.rgb * max(dot(n, l), 0.0)), 1.0);
}
