#version 330 compatibility
#pragma import_defines(OSGRELIEF_METHOD, OSGRELIEF_OUTPUT_HIT, OSGRELIEF_OUTPUT_ITERATIONS, OSGRELIEF_EXACT_DEPTH, OSGRELIEF_FROM_EYE, OSGRELIEF_SELF_SHADOW, OSGRELIEF_CROSSFADE, OSGRELIEF_NORMALS, OSGRELIEF_COLOR, OSGRELIEF_PERSPECTIVE_VIEW)
#if defined(OSGRELIEF_EXACT_DEPTH) && defined(GL_ARB_conservative_depth)
#extension GL_ARB_conservative_depth : enable
// The hit is never in front of the front face drawn, so early depth testing can stay on.
layout(depth_greater) out float gl_FragDepth;
#endif
// osgRelief: ray casting of one relief view per fragment. The same algorithms as the CPU
// reference in src/osgRelief (Intersection.cpp, RobustSearch.cpp, MaxMipSearch.cpp), in float.
// Every loop has a hard bound; every division by a ray component has a result for 0 and -0.

#ifndef OSGRELIEF_METHOD
#define OSGRELIEF_METHOD 3
#endif
// 0 binary, 1 exact, 2 robust, 3 analytic, 4 maxmip

uniform mat4 osgRelief_toNormalized;  // local -> normalized (u, v, w), homogeneous
uniform mat4 osgRelief_toLocal;       // its inverse
uniform sampler2D osgRelief_height;   // R32F, W x H
uniform sampler2D osgRelief_radius;   // R32F packed safety radius (robust)
uniform sampler2D osgRelief_pyramid;  // R32F atlas of the max pyramid (maxmip)
uniform int osgRelief_levelOffset[16];
uniform int osgRelief_levels;
uniform int osgRelief_linearSteps;
uniform int osgRelief_binarySteps;
uniform bool osgRelief_clampZeroRadius;
uniform sampler2D osgRelief_normals;  // RGB32F local-space unit normals, (0,0,0) where none
uniform sampler2D osgRelief_color;    // RGBA8 albedo
uniform float osgRelief_inset;        // rays keep to u, v in [inset, 1 - inset]
uniform float osgRelief_fade;         // cross-fade: the fraction of pixels the imposter keeps
uniform vec4 osgRelief_tint;          // multiplies the albedo (1 by default; placements recolour with it)

// 4x4 ordered-dither threshold in (0, 1) of a pixel. The imposter keeps a pixel where it is below
// the fade fraction; the mesh, in ReliefLOD, where it is not: complementary masks.
float osgRelief_dither(vec2 fragCoord)
{
    ivec2 p = ivec2(fragCoord) & 3;
    int bayer[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
    return (float(bayer[p.y * 4 + p.x]) + 0.5) / 16.0;
}

in vec3 osgRelief_local;
out vec4 osgRelief_colour;

const float INF = 1e30;
const float GROUND = 1e-4;

ivec2 fieldSize() { return textureSize(osgRelief_height, 0); }
int bound() { ivec2 s = fieldSize(); return 2 * (s.x + s.y) + 16; }

float texel(int i, int j)
{
    ivec2 s = fieldSize();
    return texelFetch(osgRelief_height, clamp(ivec2(i, j), ivec2(0), s - 1), 0).r;
}

// Bilinear at continuous texel coordinates, clamped to the edge texels (Heightfield::sample).
float sampleH(vec2 p)
{
    ivec2 s = fieldSize();
    vec2 c = clamp(p, vec2(0.0), vec2(s - 1));
    int i = min(int(c.x), max(s.x - 2, 0)), j = min(int(c.y), max(s.y - 2, 0));
    vec2 f = c - vec2(i, j);
    float a = mix(texel(i, j), texel(i + 1, j), f.x), b = mix(texel(i, j + 1), texel(i + 1, j + 1), f.x);
    return mix(a, b, f.y);
}

// The ray in texel space: x = u W - 0.5, y = v H - 0.5, w unchanged.
vec3 O, D;
int iterations = 0; // loop iterations of the method, for the debug output
vec3 at(float t) { return O + t * D; }
float gap(float t) { vec3 p = at(t); return p.z - sampleH(p.xy); }
float crossingT(float o, float d, float c) { return d == 0.0 ? INF : (c - o) / d; }
int cellAhead(float c, float d) { float f = floor(c); if (d < 0.0 && f == c) f -= 1.0; return int(f); }

// First t in [ta, tb] at or below the bilinear patch of cell (cx, cy); INF if none.
float cellFirstRoot(int cx, int cy, float ta, float tb)
{
    float h00 = texel(cx, cy), h10 = texel(cx + 1, cy), h01 = texel(cx, cy + 1), h11 = texel(cx + 1, cy + 1);
    float a = h10 - h00, b = h01 - h00, c = h00 - h10 - h01 + h11;
    vec3 p = at(ta);
    float fx = p.x - float(cx), fy = p.y - float(cy);
    float C = p.z - (h00 + a * fx + b * fy + c * fx * fy);
    float B = D.z - (a * D.x + b * D.y + c * (fx * D.y + fy * D.x));
    float A = -c * D.x * D.y;
    float L = tb - ta;
    if (C <= 0.0) return ta;
    float s = INF;
    if (A == 0.0) { if (B < 0.0) s = -C / B; }
    else
    {
        float disc = B * B - 4.0 * A * C;
        if (disc >= 0.0)
        {
            float q = -0.5 * (B + (B >= 0.0 ? sqrt(disc) : -sqrt(disc)));
            float r1 = q / A, r2 = q != 0.0 ? C / q : INF;
            if (r1 > 0.0) s = min(s, r1);
            if (r2 > 0.0) s = min(s, r2);
        }
    }
    if (s <= L) return ta + s;
    if (C + L * (B + L * A) <= 0.0) return tb;
    return INF;
}

float analyticSegment(float ta, float tb)
{
    ivec2 sz = fieldSize();
    int cx = clamp(cellAhead(at(ta).x, D.x), -1, sz.x - 1), cy = clamp(cellAhead(at(ta).y, D.y), -1, sz.y - 1);
    int sx = D.x > 0.0 ? 1 : -1, sy = D.y > 0.0 ? 1 : -1;
    float tMaxX = D.x == 0.0 ? INF : crossingT(O.x, D.x, float(D.x > 0.0 ? cx + 1 : cx));
    float tMaxY = D.y == 0.0 ? INF : crossingT(O.y, D.y, float(D.y > 0.0 ? cy + 1 : cy));
    float t = ta;
    int n = bound();
    for (int k = 0; k < n; ++k)
    {
        ++iterations;
        float tEnd = min(min(tMaxX, tMaxY), tb);
        float root = cellFirstRoot(cx, cy, t, max(t, tEnd));
        if (root < INF) return root;
        if (tEnd >= tb) return INF;
        bool stepX = tMaxX <= tMaxY, stepY = tMaxY <= tMaxX;
        if (stepX) { cx += sx; tMaxX = crossingT(O.x, D.x, float(D.x > 0.0 ? cx + 1 : cx)); }
        if (stepY) { cy += sy; tMaxY = crossingT(O.y, D.y, float(D.y > 0.0 ? cy + 1 : cy)); }
        t = tEnd;
    }
    return INF;
}

float intersectBinary(float t0, float t1)
{
    int linear = clamp(osgRelief_linearSteps, 1, 4096), binary = clamp(osgRelief_binarySteps, 0, 64);
    float dt = (t1 - t0) / float(linear);
    float lo = t0, hi = INF;
    for (int k = 1; k <= linear; ++k)
    {
        ++iterations;
        float t = k == linear ? t1 : t0 + float(k) * dt;
        if (gap(t) <= 0.0) { hi = t; break; }
        lo = t;
    }
    if (hi == INF) return INF;
    for (int k = 0; k < binary; ++k)
    {
        ++iterations;
        float mid = 0.5 * (lo + hi);
        if (gap(mid) <= 0.0) hi = mid; else lo = mid;
    }
    return 0.5 * (lo + hi);
}

float intersectExact(float t0, float t1)
{
    float kx = D.x > 0.0 ? floor(at(t0).x) + 1.0 : ceil(at(t0).x) - 1.0;
    float ky = D.y > 0.0 ? floor(at(t0).y) + 1.0 : ceil(at(t0).y) - 1.0;
    float sx = D.x > 0.0 ? 1.0 : -1.0, sy = D.y > 0.0 ? 1.0 : -1.0;
    float tMaxX = crossingT(O.x, D.x, kx), tMaxY = crossingT(O.y, D.y, ky);
    float t = t0, gPrev = gap(t);
    if (gPrev <= 0.0) return t;
    int n = bound();
    for (int k = 0; k < n; ++k)
    {
        ++iterations;
        float tn = min(min(tMaxX, tMaxY), t1);
        float g = gap(tn);
        if (g <= 0.0) return gPrev > g ? t + (tn - t) * gPrev / (gPrev - g) : t;
        if (tn >= t1) return INF;
        bool stepX = tMaxX <= tMaxY, stepY = tMaxY <= tMaxX;
        if (stepX) { kx += sx; tMaxX = crossingT(O.x, D.x, kx); }
        if (stepY) { ky += sy; tMaxY = crossingT(O.y, D.y, ky); }
        t = tn;
        gPrev = g;
    }
    return INF;
}

float intersectRobust(float t0, float t1)
{
    ivec2 sz = fieldSize();
    bool xMajor = abs(D.x) >= abs(D.y);
    float om = xMajor ? O.x : O.y, dm = xMajor ? D.x : D.y;
    float on = xMajor ? O.y : O.x, dn = xMajor ? D.y : D.x;
    float sgn = dm > 0.0 ? 1.0 : -1.0;
    int majorSize = xMajor ? sz.x : sz.y, minorSize = xMajor ? sz.y : sz.x;
    if (dm == 0.0) return analyticSegment(t0, t1);
    float m0 = om + t0 * dm;
    float c = sgn > 0.0 ? floor(m0) + 1.0 : ceil(m0) - 1.0;
    float t = crossingT(om, dm, c);
    if (!(t < t1)) return analyticSegment(t0, t1);
    float root = analyticSegment(t0, t);
    if (root < INF) return root;
    float gAt = gap(t);
    int n = bound();
    for (int k = 0; k < n; ++k)
    {
        ++iterations;
        int ci = clamp(int(c), 0, majorSize - 1);
        int cj = clamp(int(floor(on + t * dn)), 0, minorSize - 1);
        int step = int(texelFetch(osgRelief_radius, xMajor ? ivec2(ci, cj) : ivec2(cj, ci), 0).r + 0.5);
        if (step == 0)
        {
            if (osgRelief_clampZeroRadius) step = 1;
            else
            {
                float cn = c + sgn;
                float tn = min(crossingT(om, dm, cn), t1);
                float r = analyticSegment(t, tn);
                if (r < INF) return r;
                if (tn >= t1) return INF;
                c = cn;
                t = tn;
                gAt = gap(t);
                continue;
            }
        }
        float cn = c + sgn * float(step);
        float tn = crossingT(om, dm, cn);
        bool atExit = !(tn < t1);
        if (atExit) tn = t1;
        float g = gap(tn);
        if (g <= 0.0)
        {
            float lo = t, hi = tn, gLo = gAt, gHi = g;
            for (int b = 0; b < 20 && (hi - lo) * abs(dm) > 1.0 / 64.0; ++b)
            {
                ++iterations;
                float mid = 0.5 * (lo + hi), gm = gap(mid);
                if (gm <= 0.0) { hi = mid; gHi = gm; } else { lo = mid; gLo = gm; }
            }
            return gLo > gHi ? lo + (hi - lo) * gLo / (gLo - gHi) : hi;
        }
        if (atExit) return INF;
        c = cn;
        t = tn;
        gAt = g;
    }
    return INF;
}

float pyramidMax(int level, int i, int j) { return texelFetch(osgRelief_pyramid, ivec2(osgRelief_levelOffset[level] + i, j), 0).r; }

float intersectMaxMip(float t0, float t1)
{
    ivec2 sz = fieldSize();
    vec2 OI = O.xy + 1.0; // pyramid index space: cell cx at X = cx + 1
    int top = osgRelief_levels - 1;
    int sx = D.x > 0.0 ? 1 : -1, sy = D.y > 0.0 ? 1 : -1;
    int level = top, nx = 0, ny = 0;
    float t = t0;
    int n = bound() * (top + 2);
    for (int k = 0; k < n; ++k)
    {
        ++iterations;
        float size = float(1 << level);
        int nodesX = ((sz.x + 1) + (1 << level) - 1) >> level, nodesY = ((sz.y + 1) + (1 << level) - 1) >> level;
        float exitX = D.x == 0.0 ? INF : crossingT(OI.x, D.x, float(D.x > 0.0 ? nx + 1 : nx) * size);
        float exitY = D.y == 0.0 ? INF : crossingT(OI.y, D.y, float(D.y > 0.0 ? ny + 1 : ny) * size);
        float tEnd = min(min(exitX, exitY), t1);
        float wMin = min(at(t).z, at(max(t, tEnd)).z);
        bool advance = wMin > pyramidMax(level, nx, ny);
        if (!advance && level == 0)
        {
            float root = cellFirstRoot(nx - 1, ny - 1, t, max(t, tEnd));
            if (root < INF) return root;
            advance = true;
        }
        if (!advance)
        {
            --level;
            float child = float(1 << level);
            int cx = clamp(int(floor((OI.x + t * D.x) / child)), 2 * nx, 2 * nx + 1);
            int cy = clamp(int(floor((OI.y + t * D.y) / child)), 2 * ny, 2 * ny + 1);
            int childX = ((sz.x + 1) + (1 << level) - 1) >> level, childY = ((sz.y + 1) + (1 << level) - 1) >> level;
            nx = min(cx, childX - 1);
            ny = min(cy, childY - 1);
            continue;
        }
        if (tEnd >= t1) return INF;
        int px = nx >> 1, py = ny >> 1;
        if (exitX <= exitY) nx += sx;
        if (exitY <= exitX) ny += sy;
        t = tEnd;
        if (nx < 0 || ny < 0 || nx >= nodesX || ny >= nodesY) return INF;
        if (level < top && ((nx >> 1) != px || (ny >> 1) != py)) { ++level; nx >>= 1; ny >>= 1; }
    }
    return INF;
}

// Clip to the view's box [inset, 1 - inset]^2 x [0, 1] for t >= 0 (the eye may be inside);
// false when it misses.
bool clipUnitBox(vec3 o, vec3 d, out float t0, out float t1)
{
    t0 = 0.0;
    t1 = INF;
    for (int a = 0; a < 3; ++a)
    {
        float lo = a < 2 ? osgRelief_inset : 0.0, hi = a < 2 ? 1.0 - osgRelief_inset : 1.0;
        if (d[a] == 0.0) { if (o[a] < lo || o[a] > hi) return false; continue; }
        float ta = (lo - o[a]) / d[a], tb = (hi - o[a]) / d[a];
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    return t0 <= t1;
}

void main()
{
#ifdef OSGRELIEF_COLOR
    // The colour's filter footprint: the derivatives of the entry point's (u, v), taken here,
    // before any discard, in uniform control flow. The hit's own (u, v) jumps at every wall.
    vec4 entryN = osgRelief_toNormalized * vec4(osgRelief_local, 1.0);
    vec2 entryUV = entryN.xy / entryN.w;
    vec2 footprintX = dFdx(entryUV), footprintY = dFdy(entryUV);
#endif
#ifdef OSGRELIEF_CROSSFADE
    if (!(osgRelief_dither(gl_FragCoord.xy) < osgRelief_fade)) discard;
#endif
    // The viewing ray through this fragment, in local space, in the direction away from the eye
    // (perspective) or along the view direction (orthographic). It starts at the fragment, on
    // the face where it enters the volume, so an eye on or behind a frustum's apex plane (where
    // the projective map has no finite image) does no harm; from the eye itself only when the
    // back faces are drawn because the eye is inside.
    vec4 e = gl_ModelViewMatrix * vec4(osgRelief_local, 1.0);
    bool ortho = gl_ProjectionMatrix[2][3] == 0.0;
    vec3 ld = (gl_ModelViewMatrixInverse * vec4(ortho ? vec3(0.0, 0.0, -1.0) : e.xyz, 0.0)).xyz;
#ifdef OSGRELIEF_FROM_EYE
    vec3 lo = (gl_ModelViewMatrixInverse * vec4(ortho ? vec3(e.xy, 0.0) : vec3(0.0), 1.0)).xyz;
#else
    vec3 lo = osgRelief_local;
#endif
    vec4 Y = osgRelief_toNormalized * vec4(lo, 1.0), Z = osgRelief_toNormalized * vec4(ld, 0.0);
#ifdef OSGRELIEF_PERSPECTIVE_VIEW
    // A reverse-perspective view: the normalized line is the derivative of the projective map.
    if (abs(Y.w) < 1e-20) discard;
    vec3 no = Y.xyz / Y.w, nd = (Z.xyz * Y.w - Y.xyz * Z.w) / (Y.w * Y.w);
#else
    vec3 no = Y.xyz, nd = Z.xyz; // orthographic: affine
#endif
    float t0, t1;
    if (!clipUnitBox(no, nd, t0, t1)) discard;
    ivec2 sz = fieldSize();
    O = vec3(no.x * float(sz.x) - 0.5, no.y * float(sz.y) - 0.5, no.z);
    D = vec3(nd.x * float(sz.x), nd.y * float(sz.y), nd.z);
#if OSGRELIEF_METHOD == 0
    float t = intersectBinary(t0, t1);
#elif OSGRELIEF_METHOD == 1
    float t = intersectExact(t0, t1);
#elif OSGRELIEF_METHOD == 2
    float t = intersectRobust(t0, t1);
#elif OSGRELIEF_METHOD == 4
    float t = intersectMaxMip(t0, t1);
#else
    float t = analyticSegment(t0, t1);
#endif
    if (!(t < INF)) discard;
    vec3 hit = no + t * nd;
    if (!(hit.z > GROUND)) discard;
    vec4 local = osgRelief_toLocal * vec4(hit, 1.0);
#ifdef OSGRELIEF_EXACT_DEPTH
    vec4 clip = gl_ModelViewProjectionMatrix * vec4(local.xyz / local.w, 1.0);
    gl_FragDepth = 0.5 * (clip.z / clip.w) * (gl_DepthRange.far - gl_DepthRange.near) + 0.5 * (gl_DepthRange.near + gl_DepthRange.far);
#endif
    // Otherwise the proxy face's own depth: conservative (never behind the hit), discard on miss.
#if defined(OSGRELIEF_OUTPUT_ITERATIONS)
    osgRelief_colour = vec4(float(iterations), 0.0, 0.0, 1.0); // debug: the method's loop count
#elif defined(OSGRELIEF_OUTPUT_HIT)
    osgRelief_colour = vec4(hit, 1.0); // debug: the hit in normalized coordinates
#else
    // Phong with OpenGL's light 0 and light model, as fixed-function lighting of the mesh:
    // the baked colour stands for the material's ambient and diffuse colours.
    // The surface drawn is the bilinear heightfield: its normal is the gradient of w - h(u, v)
    // (the bilinear's own derivative in the hit's cell), carried to local space by the
    // transposed Jacobian of the local -> normalized map.
    vec2 p = clamp(vec2(hit.x * float(sz.x) - 0.5, hit.y * float(sz.y) - 0.5), vec2(-1.0), vec2(sz));
    ivec2 cell = ivec2(floor(p));
    vec2 fr = p - vec2(cell);
    float c00 = texel(cell.x, cell.y), c10 = texel(cell.x + 1, cell.y), c01 = texel(cell.x, cell.y + 1), c11 = texel(cell.x + 1, cell.y + 1);
    vec3 gradN = vec3(-((c10 - c00) * (1.0 - fr.y) + (c11 - c01) * fr.y) * float(sz.x),
                      -((c01 - c00) * (1.0 - fr.x) + (c11 - c10) * fr.x) * float(sz.y), 1.0);
    vec3 localHit = local.xyz / local.w;
    vec4 Yh = osgRelief_toNormalized * vec4(localHit, 1.0);
    vec3 f = Yh.xyz / Yh.w, geometric = vec3(0.0);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
            geometric[j] += (osgRelief_toNormalized[j][i] - f[i] * osgRelief_toNormalized[j][3]) / Yh.w * gradN[i];
    geometric = normalize(geometric);
    // The baked normal is the mesh's on top of each texel; on a wall between texels (a cell
    // whose height range spans, in local space, more than two texel widths) the heightfield's
    // own normal is the one to use.
    float range = max(max(c00, c10), max(c01, c11)) - min(min(c00, c10), min(c01, c11));
    vec4 a0 = osgRelief_toLocal * vec4(hit, 1.0), a1 = osgRelief_toLocal * vec4(hit + vec3(1.0 / float(sz.x), 0.0, 0.0), 1.0);
    vec4 a2 = osgRelief_toLocal * vec4(hit + vec3(0.0, 0.0, range), 1.0);
    bool wall = length(a2.xyz / a2.w - a0.xyz / a0.w) > 2.0 * length(a1.xyz / a1.w - a0.xyz / a0.w);
#ifdef OSGRELIEF_NORMALS
    vec3 baked = texture(osgRelief_normals, hit.xy).xyz;
#else
    vec3 baked = vec3(0.0);
#endif
    // Colour: the filtered colour over the covered texels only (alpha is coverage); on a wall,
    // the colour of the cell's highest corner, whose top the wall hangs from.
    vec2 colourUV = hit.xy;
    if (wall)
    {
        ivec2 topCorner = cell;
        float best = c00;
        if (c10 > best) { best = c10; topCorner = cell + ivec2(1, 0); }
        if (c01 > best) { best = c01; topCorner = cell + ivec2(0, 1); }
        if (c11 > best) { best = c11; topCorner = cell + ivec2(1, 1); }
        colourUV = (vec2(clamp(topCorner, ivec2(0), sz - 1)) + 0.5) / vec2(sz);
    }
#ifdef OSGRELIEF_COLOR
    vec4 sampled = textureGrad(osgRelief_color, colourUV, footprintX, footprintY); // mipmapped, premultiplied by coverage
    vec4 albedo = sampled.a > 0.0 ? vec4(sampled.rgb / sampled.a, 1.0) : vec4(0.8, 0.8, 0.8, 1.0);
#else
    vec4 albedo = vec4(0.8, 0.8, 0.8, 1.0);
#endif
    albedo.rgb *= osgRelief_tint.rgb;
    vec3 n = !wall && length(baked) > 0.0 ? normalize(baked) : geometric;
    n = normalize(gl_NormalMatrix * n);
    vec4 eyePos = gl_ModelViewMatrix * vec4(localHit, 1.0);
    vec3 l = gl_LightSource[0].position.w == 0.0 ? normalize(gl_LightSource[0].position.xyz)
                                                 : normalize(gl_LightSource[0].position.xyz - eyePos.xyz / eyePos.w);
    if (dot(n, -eyePos.xyz) < 0.0) n = -n; // face the viewer
    float lit = 1.0;
#ifdef OSGRELIEF_SELF_SHADOW
    // A second ray, from the hit toward the light, through the same heightfield (exact method).
    {
        vec3 lightLocal = (gl_ModelViewMatrixInverse * vec4(l, 0.0)).xyz;
        vec4 Ys = osgRelief_toNormalized * vec4(localHit, 1.0), Zs = osgRelief_toNormalized * vec4(lightLocal, 0.0);
        vec3 sd = (Zs.xyz * Ys.w - Ys.xyz * Zs.w) / (Ys.w * Ys.w);
        // Start a little above the surface (half a texel along the normalized w) so the ray
        // does not find the surface it leaves.
        vec3 so = hit + vec3(0.0, 0.0, 0.5 / float(max(sz.x, sz.y)));
        float s0, s1;
        if (sd.z > 0.0 && clipUnitBox(so, sd, s0, s1))
        {
            O = vec3(so.x * float(sz.x) - 0.5, so.y * float(sz.y) - 0.5, so.z);
            D = vec3(sd.x * float(sz.x), sd.y * float(sz.y), sd.z);
            float ts = analyticSegment(s0, s1);
            if (ts < INF && (so + ts * sd).z > GROUND) lit = 0.0;
        }
    }
#endif
    vec3 c = albedo.rgb * (gl_LightModel.ambient.rgb + gl_LightSource[0].ambient.rgb + lit * gl_LightSource[0].diffuse.rgb * max(dot(n, l), 0.0));
    osgRelief_colour = vec4(c, 1.0);
#endif
}
