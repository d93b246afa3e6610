#version 120
#extension GL_ARB_shader_texture_lod : enable
// osgRelief: the bake's fragment shader: pass 0 writes the normal, pass 1 the texture colour,
// the vertex colour with the material index, and the normal. GL's alpha functions: NEVER
// 0x0200 .. ALWAYS 0x0207.
uniform int osgRelief_pass;
uniform float osgRelief_materialIndex;
// Faces the mesh culls (1 back, 2 front, 3 both): seen from that side the texel names the
// material's hidden twin. osgRelief_mirrored: the pass's projection turns the winding over.
uniform int osgRelief_cull;
uniform float osgRelief_hiddenIndex;
uniform bool osgRelief_mirrored;
uniform bool osgRelief_useTexture;
uniform int osgRelief_textureMode;
uniform sampler2D osgRelief_texture;
uniform bool osgRelief_useTexture1, osgRelief_useTexture2, osgRelief_useTexture3;
uniform sampler2D osgRelief_texture1, osgRelief_texture2, osgRelief_texture3;
varying vec2 osgRelief_tc1, osgRelief_tc2, osgRelief_tc3;
uniform int osgRelief_alphaSource;
uniform float osgRelief_diffuseAlpha;
uniform int osgRelief_alphaFunc;
uniform float osgRelief_alphaRef;
uniform bool osgRelief_blend;
uniform float osgRelief_blendThreshold;
// The see-through views (doc/design.md, "Behind glass and culled sides"): glass (translucent
// parts) and the sides the mesh culls are seen through.
uniform bool osgRelief_seeThroughPass;
// The hull's own views where there are see-through views: glass under the threshold is kept too
// (the imposter draws it with its alpha over what those views find), its texture's holes not.
uniform bool osgRelief_keepFaintGlass;
uniform bool osgRelief_normalize;
varying vec3 osgRelief_n;
varying vec4 osgRelief_c;
varying vec2 osgRelief_tc;
// bake_thin.geom, the lines-and-points pass: 1 for a triangle under two samples across, whose
// texture 0 alpha is then the largest over the line of its points that fall in this sample
// (thinAxis: a corner and the footprint's axis, in window coordinates; thinAt: each corner's
// place on the axis; thinTc01, thinTc2: the corners' texture coordinates).
varying float osgRelief_thin;
varying vec4 osgRelief_thinAxis;
varying vec3 osgRelief_thinAt;
varying vec4 osgRelief_thinTc01;
varying vec2 osgRelief_thinTc2;
#ifndef OSGRELIEF_THIN_PASS
// The vertex-normal pass (2): bake_vertex.geom's, or bake.vert's for lines and points.
varying vec3 osgRelief_n0, osgRelief_n1, osgRelief_n2;
varying vec2 osgRelief_bary;
#endif
const int THIN_SAMPLES = 16;
float thinAlpha()
{
    float s = dot(gl_FragCoord.xy - osgRelief_thinAxis.xy, osgRelief_thinAxis.zw);
    vec3 at = osgRelief_thinAt;
    s = clamp(s, min(at.x, min(at.y, at.z)), max(at.x, max(at.y, at.z)));
    vec2 tc[3];
    tc[0] = osgRelief_thinTc01.xy;
    tc[1] = osgRelief_thinTc01.zw;
    tc[2] = osgRelief_thinTc2;
    // Where the level s crosses the triangle's edges: the ends of the line across it.
    vec2 ends[2];
    ends[0] = tc[0];
    ends[1] = tc[0];
    int found = 0;
    for (int k = 0; k < 3; ++k)
    {
        int j = k == 2 ? 0 : k + 1;
        float sk = at[k], sj = at[j];
        if (found < 2 && s >= min(sk, sj) && s <= max(sk, sj))
        {
            float f = sj != sk ? (s - sk) / (sj - sk) : 0.0;
            ends[found] = mix(tc[k], tc[j], f);
            ++found;
        }
    }
    if (found == 1) ends[1] = ends[0];
    float a = 0.0;
    for (int i = 0; i < THIN_SAMPLES; ++i)
    {
        vec2 tc = mix(ends[0], ends[1], (float(i) + 0.5) / float(THIN_SAMPLES));
#ifdef GL_ARB_shader_texture_lod
        a = max(a, texture2DLod(osgRelief_texture, tc, 0.0).a); // the finest level: a line has no footprint
#else
        a = max(a, texture2D(osgRelief_texture, tc).a);
#endif
    }
    return a;
}
bool passes(float a)
{
    if (osgRelief_alphaFunc == 0x0200) return false;
    if (osgRelief_alphaFunc == 0x0201) return a < osgRelief_alphaRef;
    if (osgRelief_alphaFunc == 0x0202) return a == osgRelief_alphaRef;
    if (osgRelief_alphaFunc == 0x0203) return a <= osgRelief_alphaRef;
    if (osgRelief_alphaFunc == 0x0204) return a > osgRelief_alphaRef;
    if (osgRelief_alphaFunc == 0x0205) return a != osgRelief_alphaRef;
    if (osgRelief_alphaFunc == 0x0206) return a >= osgRelief_alphaRef;
    return true;
}
void main()
{
    vec4 t = osgRelief_useTexture ? texture2D(osgRelief_texture, osgRelief_tc) : vec4(1.0);
    float a = osgRelief_alphaSource == 1 ? osgRelief_c.a : osgRelief_diffuseAlpha;
    // Glass: a blended part whose material (or vertex colour) is translucent, whatever its texture.
    float primary = a;
    if (osgRelief_seeThroughPass && osgRelief_blend && primary < 1.0) discard;
#ifndef OSGRELIEF_THIN_PASS
    if (osgRelief_seeThroughPass && osgRelief_cull != 0)
    {
        bool frontSide = gl_FrontFacing != osgRelief_mirrored;
        if (osgRelief_cull == 3 || (osgRelief_cull == 1 && !frontSide) || (osgRelief_cull == 2 && frontSide)) discard;
    }
#endif
    if (osgRelief_textureMode != 3) a *= osgRelief_useTexture && osgRelief_thin > 0.5 ? thinAlpha() : t.a; // DECAL keeps the primary alpha
    // Units 1 to 3, MODULATE: colour and alpha multiplied.
    vec4 u = vec4(1.0);
    if (osgRelief_useTexture1) u *= texture2D(osgRelief_texture1, osgRelief_tc1);
    if (osgRelief_useTexture2) u *= texture2D(osgRelief_texture2, osgRelief_tc2);
    if (osgRelief_useTexture3) u *= texture2D(osgRelief_texture3, osgRelief_tc3);
    t.rgb *= u.rgb;
    a *= u.a;
    if (osgRelief_alphaFunc != 0 && !passes(a)) discard;
    // A blended surface below the threshold is seen through, not drawn. An object all of glass
    // keeps its faint glass (the threshold is then 1/255), but its textures' holes go all the
    // same: where the part itself is opaque (a cut-out card, blended as AC3D's reader blends every
    // texture with alpha) texels under half opacity are holes, as on any other object.
    float threshold = primary < 1.0 ? osgRelief_blendThreshold : 0.5;
    if (osgRelief_blend && a < threshold &&
        !(osgRelief_keepFaintGlass && primary < 1.0 && a >= 1.0 / 255.0 && a >= primary * threshold))
        discard;
    // The normal as fixed function lights with it: not normalized (a zero one stays zero) unless
    // the mesh's state asks for it.
    vec3 n = osgRelief_n;
    if (osgRelief_normalize && length(n) > 0.0) n = normalize(n);
    if (osgRelief_pass == 0)
        gl_FragData[0] = vec4(n, 1.0);
#ifndef OSGRELIEF_THIN_PASS
    else if (osgRelief_pass == 2)
    {
        // Fixed function normalizes each vertex's normal (GL_NORMALIZE), not the interpolation.
        vec3 n0 = osgRelief_n0, n1 = osgRelief_n1, n2 = osgRelief_n2;
        if (osgRelief_normalize)
        {
            if (length(n0) > 0.0) n0 = normalize(n0);
            if (length(n1) > 0.0) n1 = normalize(n1);
            if (length(n2) > 0.0) n2 = normalize(n2);
        }
        gl_FragData[0] = vec4(n0, osgRelief_bary.x);
        gl_FragData[1] = vec4(n1, osgRelief_bary.y);
        gl_FragData[2] = vec4(n2, 1.0);
    }
#endif
    else
    {
        gl_FragData[0] = vec4(t.rgb, 1.0);
#ifdef OSGRELIEF_THIN_PASS
        bool front = true; // the thin pass's lines and points (with gl_FrontFacing read, Mesa drew none of them)
#else
        bool front = gl_FrontFacing != osgRelief_mirrored;
#endif
        bool culled = osgRelief_cull == 3 || (osgRelief_cull == 1 && !front) || (osgRelief_cull == 2 && front);
        gl_FragData[1] = vec4(osgRelief_c.rgb, (culled ? osgRelief_hiddenIndex : osgRelief_materialIndex) / 255.0);
        gl_FragData[2] = vec4(n, 1.0);
    }
}
