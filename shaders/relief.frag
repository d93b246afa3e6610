#version 330 compatibility
#pragma import_defines(OSGRELIEF_METHOD, OSGRELIEF_OUTPUT_HIT, OSGRELIEF_OUTPUT_VIEW, OSGRELIEF_OUTPUT_ITERATIONS, OSGRELIEF_EXACT_DEPTH, OSGRELIEF_FROM_EYE, OSGRELIEF_SELF_SHADOW, OSGRELIEF_CROSSFADE, OSGRELIEF_NORMALS, OSGRELIEF_COLOR, OSGRELIEF_PERSPECTIVE_VIEW, OSGRELIEF_HULL, OSGRELIEF_MATERIALS, OSGRELIEF_VERTEX_COLOR, OSGRELIEF_PER_VERTEX_COLOR, OSGRELIEF_SEE_THROUGH, OSGRELIEF_CARVE, OSGRELIEF_COVER, OSGRELIEF_SEE_THROUGH_VIEWS, OSGRELIEF_SEE_THROUGH_CULLED, OSGRELIEF_VERTEX_NORMALS, OSGRELIEF_NORMALS_AGREE, OSGRELIEF_ZERO_NORMALS, OSGRELIEF_PARTITION)
// Level 0 of the max pyramid is read from the heights, four texels in one gather where it exists.
#extension GL_ARB_texture_gather : enable
#if defined(OSGRELIEF_EXACT_DEPTH) && defined(GL_ARB_conservative_depth)
#extension GL_ARB_conservative_depth : enable
// The hit is never in front of the front face drawn, so early depth testing can stay on.
layout(depth_greater) out float gl_FragDepth;
#endif
// osgRelief: ray casting of relief views per fragment (doc/design.md, "Rendering"). The same
// algorithms as the CPU reference in src/osgRelief (Intersection.cpp, RobustSearch.cpp,
// MaxMipSearch.cpp), in float. Every loop has a hard bound; every division by a ray component
// has a result for 0 and -0.
//
// One view (box, frustum, cube6): the ray is cast through this view's heightfield.
// OSGRELIEF_HULL = n: n orthographic views of the whole object, each a heightfield solid; the
// object is their intersection (the depth hull). The ray advances through each view's own
// search until a point lies inside every solid; the view that sees the hit most head-on gives
// its colour, normal and material. OSGRELIEF_PARTITION (the faces layout): the same views and
// shading, but each view holds only the pyramid from the partition box's centre to its face, and
// the ray is cast through the pyramids it crosses, each in its own view (hullCast).
// OSGRELIEF_SEE_THROUGH_VIEWS: n more views, the same hull with the mesh's glass and culled sides
// seen through, after the first n in every array and layer; a ray that meets glass or a culled
// side goes on through them to what it covers.
// Shading is OSG's fixed-function equation from baked per-texel terms (OSGRELIEF_MATERIALS):
// emission, ambient with the light model's, diffuse, specular with shininess, every enabled
// light, two-sided where the light model is, the colour mode, texture 0 and its mode.

// The OSGRELIEF_METHOD_*, OSGRELIEF_DEFAULT_METHOD, OSGRELIEF_GROUND, OSGRELIEF_ITERATION_SLACK,
// OSGRELIEF_LEVEL_CAP, OSGRELIEF_ROBUST_* and OSGRELIEF_BAYER defines come from the C++ side
// (src/osgRelief/ShaderConstants.h), put after the #version line when the source is loaded.
#ifndef OSGRELIEF_METHOD
#define OSGRELIEF_METHOD OSGRELIEF_DEFAULT_METHOD
#endif

#ifdef OSGRELIEF_HULL
#define VIEWS OSGRELIEF_HULL
#ifdef OSGRELIEF_SEE_THROUGH_VIEWS
#define LAYERS (2 * VIEWS)
#else
#define LAYERS VIEWS
#endif
uniform mat4 osgRelief_viewToNormalized[LAYERS]; // local -> view k's normalized (u, v, w), affine
uniform mat4 osgRelief_viewToLocal[LAYERS];      // their inverses
uniform sampler2DArray osgRelief_surface;       // R16 (unorm): the depth w each view sees per texel
// The first of the VIEWS views a hull cast and chooseView use: 0, or VIEWS for the see-through ones. Each
// view is named by its layer, gBase + its place (but see castLayer).
int gBase = 0;
#else
#define VIEWS 1
#define LAYERS 1
#endif
uniform mat4 osgRelief_toNormalized;  // local -> normalized (u, v, w) of the view (of view 0 in a hull)
uniform mat4 osgRelief_toLocal;       // its inverse
uniform sampler2DArray osgRelief_height;   // R16 (unorm), W x H x views
uniform sampler2DArray osgRelief_radius;   // R32F packed safety radius (robust)
uniform sampler2DArray osgRelief_pyramid;  // R16 atlas of the max pyramid's levels 1 up (maxmip)
uniform int osgRelief_levelRow[OSGRELIEF_LEVEL_CAP];    // each pyramid level's first row in the atlas (levels 1 up, stacked in one column)
uniform int osgRelief_levels;
uniform int osgRelief_linearSteps;
uniform int osgRelief_binarySteps;
uniform bool osgRelief_clampZeroRadius;
uniform sampler2DArray osgRelief_normals;  // RGBA8 snorm: world (= local) normals as the mesh has them, (0,0,0) where none
uniform sampler2DArray osgRelief_color;    // RGBA8: texture 0's colour (with materials) or the albedo, RGB premultiplied by coverage
uniform sampler2DArray osgRelief_vcolor;   // RGBA8: vertex colour (RGB, premultiplied by coverage), material index (A); R8: the index alone
#ifdef OSGRELIEF_VERTEX_NORMALS
// RGBA8, two texels per colour texel: the three vertex normals of the triangle the texel shows
// (octahedral), then the barycentric weights of the first two; 255, 255: none (ReliefView::vertexNormals).
uniform sampler2DArray osgRelief_vertexNormals;
#endif
uniform sampler2D osgRelief_materials;     // RGBA32F, 9 texels per material (row)
uniform float osgRelief_inset;        // rays keep to u, v in [inset, 1 - inset]
#ifdef OSGRELIEF_PARTITION
uniform vec3 osgRelief_partitionCentre; // the partition's box: centre and half extents (local)
uniform vec3 osgRelief_partitionHalf;
uniform int osgRelief_faceLayer[6];     // the view of face +x, -x, +y, -y, +z, -z (-1: none)
#endif
uniform float osgRelief_fade;         // cross-fade: the fraction of pixels the imposter keeps
uniform vec4 osgRelief_tint;          // multiplies the colour (1 by default; placements recolour with it)
// Set at each draw from the state the imposter is drawn in (ReliefImposter's draw callback).
uniform int osgRelief_lightMask;      // bit i: GL_LIGHTi enabled
uniform int osgRelief_lighting;       // GL_LIGHTING enabled
uniform int osgRelief_lightModel;     // bit 0 two-sided, bit 1 local viewer, bit 2 separate specular colour
uniform vec4 osgRelief_stateMaterial[9]; // the osg::Material in force, laid out as a row of osgRelief_materials

// 4x4 ordered-dither threshold in (0, 1) of a pixel. The imposter keeps a pixel where it is below
// the fade fraction; the mesh, in ReliefLOD, where it is not: complementary masks.
float osgRelief_dither(vec2 fragCoord)
{
    ivec2 p = ivec2(fragCoord) & 3;
    int bayer[16] = int[16](OSGRELIEF_BAYER);
    return (float(bayer[p.y * 4 + p.x]) + 0.5) / 16.0;
}

in vec3 osgRelief_local;
out vec4 osgRelief_fragColor;

const float INF = 1e30;
const float GROUND = OSGRELIEF_GROUND;

int gLayer = 0; // the view whose heightfield the methods read

ivec2 fieldSize() { return textureSize(osgRelief_height, 0).xy; }
int bound() { ivec2 s = fieldSize(); return 2 * (s.x + s.y) + OSGRELIEF_ITERATION_SLACK; }

float texel(int i, int j)
{
    ivec2 s = fieldSize();
    return texelFetch(osgRelief_height, ivec3(clamp(ivec2(i, j), ivec2(0), s - 1), gLayer), 0).r;
}

// The heights of texels (i, j), (i + 1, j), (i, j + 1) and (i + 1, j + 1), each clamped to the
// field as texel() clamps, as x, y, z, w: one gather at the corner the four share (half a texel
// from any texel centre, so its footprint is exactly them), else four fetches.
vec4 corners(int i, int j)
{
#ifdef GL_ARB_texture_gather
    vec4 g = textureGather(osgRelief_height, vec3(vec2(i + 1, j + 1) / vec2(fieldSize()), float(gLayer)));
    return vec4(g.w, g.z, g.x, g.y); // a gather's order: (i, j + 1), (i + 1, j + 1), (i + 1, j), (i, j)
#else
    return vec4(texel(i, j), texel(i + 1, j), texel(i, j + 1), texel(i + 1, j + 1));
#endif
}

#ifdef OSGRELIEF_CARVE
// R8: per height texel, how many steps of carveStep below its height the nearest sample (the
// largest w) in its square, one sample wider, lies (rounded down), 255 where the square holds
// nothing (Quantize.h, carveCode).
uniform sampler2DArray osgRelief_carve;
// One texel of each view's lateral size in its w, the step its carve codes count (Quantize.h,
// carveStep; the bake's own value, in double, so that the codes decode as they were made).
uniform float osgRelief_carveStep[LAYERS];
bool gCarve = true;     // false: the solids without their carve (main's last fallback cast)
bool gCover = true;     // false: the carved solids without their cover (main's first fallback)

// The carve of texel q (in the field) whose height h the caller has fetched already. A point's
// carve is that of the texel whose square holds it (texel i spans x in [i - 0.5, i + 0.5]),
// clamped to the edge texels (carveInCell).
float carveOf(ivec2 q, float h)
{
    float code = floor(texelFetch(osgRelief_carve, ivec3(q, gLayer), 0).r * 255.0 + 0.5);
    return code > 254.0 ? 0.0 : max(0.0, h - code * osgRelief_carveStep[gLayer]);
}
// The carve at p of the cell from texel (i, j) whose corner heights h (corners()) the caller
// has: p's texel, the one whose square holds it clamped to the field, is one of those corners.
float carveInCell(vec2 p, int i, int j, vec4 h)
{
    ivec2 q = clamp(ivec2(floor(p + 0.5)), ivec2(0), fieldSize() - 1);
    ivec2 n = ivec2(q.x > i ? 1 : 0, q.y > j ? 1 : 0);
    return carveOf(clamp(ivec2(i, j) + n, ivec2(0), fieldSize() - 1), n.y == 0 ? (n.x == 0 ? h.x : h.y) : (n.x == 0 ? h.z : h.w));
}
#endif

#ifdef OSGRELIEF_COVER
// RG8: per height texel which of its 4 x 4 sub-squares hold anything the view met (bit 4 b + a
// for sub-square a across, b up; low byte red), ReliefView::cover.
uniform sampler2DArray osgRelief_cover;
#endif

// Bilinear at continuous texel coordinates, clamped to the edge texels (Heightfield::sample);
// in a carved hull no higher than the carve of the texel the point lies in (the solid is
// w <= min(bilinear, carve): doc/design.md, "The hull").
// The cell (its lower-left texel) that texel-space point c, clamped to the field, lies in.
ivec2 cellOf(vec2 c)
{
    ivec2 s = fieldSize();
    return ivec2(min(int(c.x), max(s.x - 2, 0)), min(int(c.y), max(s.y - 2, 0)));
}

float sampleH(vec2 p)
{
    ivec2 s = fieldSize();
    vec2 c = clamp(p, vec2(0.0), vec2(s - 1));
    ivec2 cell = cellOf(c);
    int i = cell.x, j = cell.y;
    vec2 f = c - vec2(i, j);
    vec4 h = corners(i, j);
    float a = mix(h.x, h.y, f.x), b = mix(h.z, h.w, f.x);
#ifdef OSGRELIEF_CARVE
    if (!gCarve) return mix(a, b, f.y);
    return min(mix(a, b, f.y), carveInCell(p, i, j, h));
#else
    return mix(a, b, f.y);
#endif
}

// The ray in texel space: x = u W - 0.5, y = v H - 0.5, w unchanged.
vec3 O, D;
int iterations = 0; // loop iterations of the method, for the debug output
vec3 at(float t) { return O + t * D; }
float gap(float t) { vec3 p = at(t); return p.z - sampleH(p.xy); }
float crossingT(float o, float d, float c) { return d == 0.0 ? INF : (c - o) / d; }
int cellAhead(float c, float d) { float f = floor(c); if (d < 0.0 && f == c) f -= 1.0; return int(f); }

#ifdef OSGRELIEF_COVER
// Whether sub-square c (4 per texel each way: c = floor(4 (x + 0.5)) in texel space) of view
// gLayer holds anything; clamped to the edge texels as the heights are (Quantize.h, coveredAt).
bool coveredCell(ivec2 c)
{
    ivec2 q = clamp(c >> 2, ivec2(0), fieldSize() - 1); // (>> on int keeps the sign: floor)
    vec2 rg = texelFetch(osgRelief_cover, ivec3(q, gLayer), 0).rg;
    int bits = int(rg.r * 255.0 + 0.5) | (int(rg.g * 255.0 + 0.5) << 8);
    ivec2 a = clamp(c - 4 * q, ivec2(0), ivec2(3));
    return ((bits >> (4 * a.y + a.x)) & 1) != 0;
}

// The first t at or after t where the ray (O, D) lies in a covered sub-square, stepping across
// at most 16 empty ones (4 texels); INF where it runs past t1 first or straight down an empty
// column (no lateral motion: D.x and D.y 0 or -0, whose crossings are INF). After the bound, the
// t reached: the hull's cast goes on from there and comes back. `across`: the texel-space axis of
// the last sub-square side crossed, facing back along the ray ((0, 0) where none was): the
// normal of the wall the hull has there.
float coverEnter(float t, float t1, out vec2 across)
{
    vec2 o = (O.xy + 0.5) * 4.0, d = D.xy * 4.0;
    across = vec2(0.0);
    for (int step = 0; step < 16; ++step)
    {
        if (t > t1) return INF;
        vec2 g = o + t * d;
        ivec2 c = ivec2(cellAhead(g.x, d.x), cellAhead(g.y, d.y));
        if (coveredCell(c)) return t;
        float tx = crossingT(o.x, d.x, float(d.x > 0.0 ? c.x + 1 : c.x)), ty = crossingT(o.y, d.y, float(d.y > 0.0 ? c.y + 1 : c.y));
        float tn = min(tx, ty);
        if (!(tn < INF)) return INF;
        across = tx <= ty ? vec2(d.x > 0.0 ? -1.0 : 1.0, 0.0) : vec2(0.0, d.y > 0.0 ? -1.0 : 1.0);
        t = max(t, tn);
    }
    return t > t1 ? INF : t;
}
#endif

// First t in [ta, tb] at or below the bilinear patch of cell (cx, cy); INF if none.
float bilinearRootOf(float h00, float h10, float h01, float h11, int cx, int cy, float ta, float tb)
{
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

float bilinearFirstRoot(int cx, int cy, float ta, float tb)
{
    vec4 h = corners(cx, cy);
    return bilinearRootOf(h.x, h.y, h.z, h.w, cx, cy, ta, tb);
}

// First t in [ta, tb] at or below the surface in cell (cx, cy): the bilinear patch, and in a
// carved hull also at or below the carve, which is constant in each quarter of the cell (the
// four texels' squares meet at its midlines). The ray crosses the midlines at most once each,
// so [ta, tb] splits into at most three pieces, each in one quarter: in each, the part at or
// below that quarter's carve (w is linear in t), searched against the bilinear patch.
float cellFirstRoot(int cx, int cy, float ta, float tb)
{
#ifdef OSGRELIEF_CARVE
    if (!gCarve) return bilinearFirstRoot(cx, cy, ta, tb);
    // The corner heights once for the three pieces (each piece's carve is one corner's).
    vec4 h = corners(cx, cy);
    float mx = crossingT(O.x, D.x, float(cx) + 0.5), my = crossingT(O.y, D.y, float(cy) + 0.5);
    float cuts[4] = float[4](ta, clamp(min(mx, my), ta, tb), clamp(max(mx, my), ta, tb), tb);
    for (int piece = 0; piece < 3; ++piece)
    {
        float a = cuts[piece], b = cuts[piece + 1];
        if (b < a) continue;
        float c = carveInCell(at(0.5 * (a + b)).xy, cx, cy, h);
        // w(t) = O.z + t D.z <= c; a level ray (D.z 0 or -0) is below everywhere or nowhere.
        if (D.z == 0.0) { if (at(a).z > c) continue; }
        else if (D.z < 0.0) a = max(a, (c - O.z) / D.z);
        else b = min(b, (c - O.z) / D.z);
        if (b < a) continue;
        float r = bilinearRootOf(h.x, h.y, h.z, h.w, cx, cy, a, b);
        if (r < INF) return r;
    }
    return INF;
#else
    return bilinearFirstRoot(cx, cy, ta, tb);
#endif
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
        ivec2 rs = textureSize(osgRelief_radius, 0).xy; // 1 x 1 (0: exact steps) when the asset has no radii
        int step = int(texelFetch(osgRelief_radius, ivec3(clamp(xMajor ? ivec2(ci, cj) : ivec2(cj, ci), ivec2(0), rs - 1), gLayer), 0).r + 0.5);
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
            for (int b = 0; b < OSGRELIEF_ROBUST_BINARY_STEPS && (hi - lo) * abs(dm) > OSGRELIEF_ROBUST_TOLERANCE; ++b)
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

// The max over node (i, j) of a pyramid level. Level 0's node covers cell (i - 1, j - 1): the
// largest of its four corner heights, clamped at the edges as MinMaxPyramid's are; a gather at
// the corner they share (u = i / W, half a texel from any texel centre) returns exactly those.
float pyramidMax(int level, int i, int j)
{
    if (level == 0)
    {
#ifdef GL_ARB_texture_gather
        vec4 g = textureGather(osgRelief_height, vec3(vec2(i, j) / vec2(fieldSize()), float(gLayer)));
        return max(max(g.x, g.y), max(g.z, g.w));
#else
        return max(max(texel(i - 1, j - 1), texel(i, j - 1)), max(texel(i - 1, j), texel(i, j)));
#endif
    }
    return texelFetch(osgRelief_pyramid, ivec3(i, osgRelief_levelRow[level] + j, gLayer), 0).r;
}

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

// The configured method from t0 to t1 on the current view.
float search(float t0, float t1)
{
#if OSGRELIEF_METHOD == OSGRELIEF_METHOD_BINARY
    return intersectBinary(t0, t1);
#elif OSGRELIEF_METHOD == OSGRELIEF_METHOD_EXACT
    return intersectExact(t0, t1);
#elif OSGRELIEF_METHOD == OSGRELIEF_METHOD_ROBUST
    return intersectRobust(t0, t1);
#elif OSGRELIEF_METHOD == OSGRELIEF_METHOD_MAXMIP
    return intersectMaxMip(t0, t1);
#else
    return analyticSegment(t0, t1);
#endif
}

// Clip to the view's box [inset, 1 - inset]^2 x [0, 1] for t >= 0 (the eye may be inside);
// false when it misses.
bool clipUnitBox(vec3 o, vec3 d, float inset, out float t0, out float t1)
{
    t0 = 0.0;
    t1 = INF;
    for (int a = 0; a < 3; ++a)
    {
        float lo = a < 2 ? inset : 0.0, hi = a < 2 ? 1.0 - inset : 1.0;
        if (d[a] == 0.0) { if (o[a] < lo || o[a] > hi) return false; continue; }
        float ta = (lo - o[a]) / d[a], tb = (hi - o[a]) / d[a];
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    return t0 <= t1;
}

// Sets the methods' ray (O, D, gLayer) to a normalized line of one view.
void useView(int layer, vec3 no, vec3 nd)
{
    ivec2 sz = fieldSize();
    gLayer = layer;
    O = vec3(no.x * float(sz.x) - 0.5, no.y * float(sz.y) - 0.5, no.z);
    D = vec3(nd.x * float(sz.x), nd.y * float(sz.y), nd.z);
}

#ifdef OSGRELIEF_HULL
vec3 viewPoint(int k, vec3 local) { return (osgRelief_viewToNormalized[k] * vec4(local, 1.0)).xyz; }
vec3 viewDirection(int k, vec3 local) { return (osgRelief_viewToNormalized[k] * vec4(local, 0.0)).xyz; }

// The first t in [t0, t1] where the local ray lo + t ld lies inside every view's solid; INF if
// none. `owner`: the view whose search gave the last advance (the hull's surface is its there);
// `wall`: where that advance was the cover's, the local normal of the side of the owner's empty
// column the ray came through, else (0, 0, 0) (the surface is the owner's heights).
// The views are visited in turn, steep ones first (their searches are short, the others mostly
// confirm); a view outside its solid at t moves t to where the ray enters it; the ray has hit
// when every view in a row finds t inside. Bounded: each view at most a few times.
vec3 hullO[LAYERS], hullD[LAYERS]; // each view's ray in its texel space, for useView

// The layer a hull cast reads for its j-th view. A see-through view of a mesh that culls faces
// has the sides that face away from it seen through: true for a ray that looks the same way,
// but a ray from the other side sees those sides (the cap on a motor that is open below, seen
// from above, which the view from below looks through). Such a view would cut away what the
// ray sees, so a ray that does not look its way casts the hull's own view there: its solid
// holds every surface (glass too), never less than the mesh (doc/design.md, "Behind glass and
// culled sides").
int castLayer(int j, vec3 ld)
{
#if defined(OSGRELIEF_SEE_THROUGH_VIEWS) && defined(OSGRELIEF_SEE_THROUGH_CULLED)
    if (gBase != 0 && !(dot((osgRelief_viewToLocal[gBase + j] * vec4(0.0, 0.0, 1.0, 0.0)).xyz, ld) < 0.0)) return j;
#endif
    return gBase + j;
}
bool gCoverMoved = false; // whether the last hullCast moved on through an empty sub-square
// Where it first did: up to there the cast was the one without the cover, step for step, so a
// cast without the cover may start there instead of at the entry (main's first fallback).
float gCoverFrom = INF;
int gCoverFromOwner = -1; // and the view that owned the cast there
int gStartOwner = -1;     // a cast that resumes another: its owner at the start (-1: none)
#ifdef OSGRELIEF_PARTITION
// The face whose pyramid holds local point p: that of its largest offset from the partition
// box's centre, in half extents.
int partitionFaceAt(vec3 p)
{
    vec3 d = (p - osgRelief_partitionCentre) / osgRelief_partitionHalf;
    vec3 a = abs(d);
    int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
    return 2 * axis + (d[axis] < 0.0 ? 1 : 0);
}

// Where the local ray lo + t ld leaves face f's pyramid: the four planes s d[axis] = +-d[b] (b
// the other two axes), each linear in t; INF where it never does. A direction parallel to a
// plane (0 or -0) divides nothing.
float partitionExit(int f, vec3 lo, vec3 ld)
{
    int axis = f / 2;
    float s = f % 2 == 0 ? 1.0 : -1.0;
    vec3 d0 = (lo - osgRelief_partitionCentre) / osgRelief_partitionHalf, d1 = ld / osgRelief_partitionHalf;
    float tOut = INF;
    for (int b = 0; b < 3; ++b)
    {
        if (b == axis) continue;
        for (int sb = -1; sb <= 1; sb += 2)
        {
            float g0 = s * d0[axis] - float(sb) * d0[b], g1 = s * d1[axis] - float(sb) * d1[b];
            if (g1 < 0.0) tOut = min(tOut, -g0 / g1);
        }
    }
    return tOut;
}

float intersectionCast(vec3 lo, vec3 ld, float t0, float t1, out int owner, out vec3 wall);

// Whether local point p lies in every view's solid to a texel across: under the largest of
// the four heights around it in each (a surface another view sees edge-on lies within a texel
// of the cliff that view's bilinear heights make of it).
bool insideEveryView(vec3 p)
{
    ivec2 sz = fieldSize();
    for (int k = 0; k < VIEWS; ++k)
    {
        vec3 no = viewPoint(k, p);
        gLayer = k;
        ivec2 cell = cellOf(clamp(vec2(no.x * float(sz.x) - 0.5, no.y * float(sz.y) - 0.5), vec2(0.0), vec2(sz - 1)));
        vec4 h = corners(cell.x, cell.y);
        if (no.z > max(max(h.x, h.y), max(h.z, h.w)) + 1e-3) return false;
    }
    return true;
}

// The partition's cast: through the pyramids the ray crosses, in order (a line crosses each
// convex one at most once, so six segments at most), each cast in the view of its face. A hit
// that some other view's solid leaves out is no surface of the object (the top of a parapet's
// slab in the side view's pyramid, above a roof the top view sees lower): from there the depth
// hull's cast, the intersection of every view, finds the surface instead.
float hullCast(vec3 lo, vec3 ld, float t0, float t1, out int owner, out vec3 wall)
{
    wall = vec3(0.0);
    gCoverMoved = false;
    gCoverFrom = INF;
    owner = 0; // (set with every hit; a miss returns INF)
    float t = t0;
    for (int segment = 0; segment < 8 && t <= t1; ++segment)
    {
        // The face a little into the segment decides it (at its start the point is on a plane).
        float span = t1 - t;
        int f = partitionFaceAt(lo + (t + 1e-4 * span) * ld);
        float te = min(max(partitionExit(f, lo + t * ld, ld) + t, t), t1);
        int k = osgRelief_faceLayer[f];
        if (k >= 0)
        {
            useView(k, viewPoint(k, lo), viewDirection(k, ld));
            // Entering the pyramid inside its view's solid: the hit is there.
            float tk = gap(t) <= 1e-5 ? t : search(t, te);
            if (tk < INF && at(tk).z > GROUND)
            {
                if (insideEveryView(lo + tk * ld))
                {
                    owner = k;
                    return tk;
                }
                return intersectionCast(lo, ld, tk, t1, owner, wall);
            }
        }
        // On past the exit (at least a little, so that rounding cannot hold the walk in place).
        t = max(te, t + 1e-4 * span);
    }
    return INF;
}

float intersectionCast(vec3 lo, vec3 ld, float t0, float t1, out int owner, out vec3 wall)
#else
float hullCast(vec3 lo, vec3 ld, float t0, float t1, out int owner, out vec3 wall)
#endif
{
    wall = vec3(0.0);
    gCoverMoved = false;
    gCoverFrom = INF;
    ivec2 sz = fieldSize();
    int order[VIEWS];
    float steep[LAYERS];
    for (int j = 0; j < VIEWS; ++j)
    {
        int k = castLayer(j, ld);
        vec3 no = viewPoint(k, lo), nd = viewDirection(k, ld);
        hullO[k] = vec3(no.x * float(sz.x) - 0.5, no.y * float(sz.y) - 0.5, no.z);
        hullD[k] = vec3(nd.x * float(sz.x), nd.y * float(sz.y), nd.z);
        steep[k] = abs(nd.z);
        int q = j;
        while (q > 0 && steep[order[q - 1]] < steep[k]) { order[q] = order[q - 1]; --q; }
        order[q] = k;
    }
    owner = gStartOwner >= 0 ? gStartOwner : order[0];
    float t = t0;
    int insideInARow = 0, q = 0;
    vec2 wallAcross = vec2(0.0); // the side the last cover advance crossed, (0, 0) if none
    for (int step = 0; step < 4 * VIEWS * VIEWS && insideInARow < VIEWS; ++step)
    {
        int k = order[q];
        gLayer = k;
        O = hullO[k];
        D = hullD[k];
        if (gap(t) <= 1e-5) ++insideInARow; // inside this solid already
        else
        {
            float tk = search(t, t1);
            if (!(tk < INF) || !(at(tk).z > GROUND)) return INF;
            if (tk > t) { t = tk; owner = k; wallAcross = vec2(0.0); }
            insideInARow = 1;
        }
#ifdef OSGRELIEF_COVER
        // Inside the heights' solid but in a column of this view that holds nothing: on to the
        // next covered sub-square along the ray, and this view again from there (not in the
        // casts main falls back to).
        vec2 across = vec2(0.0);
        float tc = gCarve && gCover ? coverEnter(t, t1, across) : t;
        if (!(tc < INF)) return INF;
        if (tc > t)
        {
            if (!gCoverMoved) { gCoverFrom = t; gCoverFromOwner = owner; }
            t = tc;
            owner = k;
            gCoverMoved = true;
            wallAcross = across;
            insideInARow = 0;
            continue;
        }
#endif
        q = q + 1 == VIEWS ? 0 : q + 1;
    }
    if (wallAcross != vec2(0.0))
    {
        // The side's normal: the gradient of the owner's texel coordinate it keeps constant.
        mat4 m = osgRelief_viewToNormalized[owner];
        wall = normalize(wallAcross.x * vec3(m[0][0], m[1][0], m[2][0]) + wallAcross.y * vec3(m[0][1], m[1][1], m[2][1]));
    }
    return t; // every view inside (or the bound reached: the last point found)
}

// Two texels of view k's lateral size, in its w: how far a depth may be off and still be the same
// surface.
float twoTexelsDeep(int k)
{
    ivec2 sz = fieldSize();
    return 2.0 * length((osgRelief_viewToLocal[k] * vec4(1.0 / float(sz.x), 0.0, 0.0, 0.0)).xyz) /
           max(length((osgRelief_viewToLocal[k] * vec4(0.0, 0.0, 1.0, 0.0)).xyz), 1e-30);
}

// The normal (local space) of view k's bilinear surface at a point on it: the hull's own normal
// where k is the view whose surface the hull is.
vec3 viewSurfaceNormal(int k, vec3 localPoint)
{
    ivec2 sz = fieldSize();
    int saved = gLayer;
    gLayer = k;
    vec3 h = viewPoint(k, localPoint);
    vec2 p = clamp(vec2(h.x * float(sz.x) - 0.5, h.y * float(sz.y) - 0.5), vec2(-1.0), vec2(sz));
    ivec2 cell = ivec2(floor(p));
    vec2 fr = p - vec2(cell);
    float c00 = texel(cell.x, cell.y), c10 = texel(cell.x + 1, cell.y), c01 = texel(cell.x, cell.y + 1), c11 = texel(cell.x + 1, cell.y + 1);
    gLayer = saved;
    vec3 g = vec3(-((c10 - c00) * (1.0 - fr.y) + (c11 - c01) * fr.y) * float(sz.x), -((c01 - c00) * (1.0 - fr.x) + (c11 - c10) * fr.x) * float(sz.y), 1.0);
    mat4 m = osgRelief_viewToNormalized[k];
    vec3 n = vec3(0.0);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) n[j] += m[j][i] * g[i];
    return normalize(n);
}
#endif

// Fixed-function lighting of one point (OpenGL 2.1 section 2.14.1), in eye space. `n` faces the
// side lit; the material terms already hold the vertex colour where the colour mode puts it.
struct Material { vec4 emission, ambient, diffuse, specular; float shininess; };

// The length of the mesh's normal in the texels at the hit (shadeHit), 1 where the baked normal
// is a vertex's own or the vertices' agree. The bake keeps the normal as the rasterizer
// interpolates it across a triangle, unnormalized: where the vertex normals disagree (a box whose
// corners the reader smoothed, a curve coarser than its triangles) it is shorter, and the mesh,
// lit per vertex, shows there the interpolation of the vertices' highlights: lower and wider
// than one highlight at the mean normal (doc/design.md, "Lit as the mesh is lit, per vertex":
// for assets without the vertex normals).
float gNormalSpread = 1.0;

// Lit per vertex (doc/design.md, "Lit as the mesh is lit, per vertex"): the vertex normals of the
// triangles at the hit (local, unit) and their weights (the texels' bilinear weights times their
// barycentric ones, summing to 1), equal normals merged; gVertexCount 0: light the blended normal.
const int VERTEX_NORMALS = 12;
vec3 gVertexNormal[VERTEX_NORMALS];
float gVertexWeight[VERTEX_NORMALS];
int gVertexCount = 0;

#ifdef OSGRELIEF_VERTEX_NORMALS
// The unit direction of two octahedral components (Quantize.h, octahedral8).
vec3 octahedralDecode(vec2 e)
{
#ifdef OSGRELIEF_ZERO_NORMALS
    // The code (0, 255) is a zero normal (ReliefAsset::zeroNormalCode): lit with the emission
    // and ambient terms only, as fixed function lights a vertex whose normal is zero.
    if (e.x < 0.5 / 255.0 && e.y > 254.5 / 255.0) return vec3(0.0);
#endif
    vec2 f = e * 2.0 - 1.0;
    vec3 n = vec3(f, 1.0 - abs(f.x) - abs(f.y));
    if (n.z < 0.0)
    {
        vec2 s = vec2(f.x >= 0.0 ? 1.0 : -1.0, f.y >= 0.0 ? 1.0 : -1.0);
        n.xy = (1.0 - abs(f.yx)) * s;
    }
    return normalize(n);
}

// Adds normal n with weight w to the list, merged with an equal one.
void addVertexNormal(vec3 n, float w)
{
    if (!(w > 0.0)) return;
    for (int k = 0; k < VERTEX_NORMALS; ++k)
    {
        if (k >= gVertexCount) break;
        if (all(equal(gVertexNormal[k], n)))
        {
            gVertexWeight[k] += w;
            return;
        }
    }
    if (gVertexCount < VERTEX_NORMALS)
    {
        gVertexNormal[gVertexCount] = n;
        gVertexWeight[gVertexCount] = w;
        ++gVertexCount;
    }
}

// Texel q's triangle (of layer `layer`, at the normal resolution nsz; vsz the vertex normals'
// size in colour texels) with bilinear weight w, or false where it names none. (A texel that two faces share names the one that covers most of it;
// lighting it from the texel's mean normal instead where the two disagree measured the same on
// the corpus, 28 models: +1.69 against +1.62 dB a direction.)
bool addVertexNormals(ivec2 q, ivec2 nsz, ivec2 vsz, int layer, float w)
{
    ivec2 p = clamp(ivec2((vec2(q) + 0.5) / vec2(nsz) * vec2(vsz)), ivec2(0), vsz - 1);
    vec4 a = texelFetch(osgRelief_vertexNormals, ivec3(2 * p.x, p.y, layer), 0);
    vec4 b = texelFetch(osgRelief_vertexNormals, ivec3(2 * p.x + 1, p.y, layer), 0);
    if (b.z > 0.999 && b.w > 0.999) return false;
    float b0 = b.z, b1 = b.w, b2 = max(1.0 - b0 - b1, 0.0);
    addVertexNormal(octahedralDecode(a.xy), w * b0);
    addVertexNormal(octahedralDecode(a.zw), w * b1);
    addVertexNormal(octahedralDecode(b.xy), w * b2);
    return true;
}
#endif

// The highlight of normals that agree to `gNormalSpread` = a (Toksvig, "Mipmapping normal
// maps", 2005): the exponent s lowered to s' = s a / (a + s (1 - a)), the lobe scaled by
// (1 + s') / (1 + s) so that it keeps its energy, around the mean normal (nh / a); a = 1 gives
// fixed function's pow(nh, s).
float highlight(float nh, float s)
{
    float a = clamp(gNormalSpread, 1e-3, 1.0);
    if (a >= 1.0) return pow(nh, s);
    float s2 = s * a / (a + s * (1.0 - a));
    return (1.0 + s2) / (1.0 + s) * pow(min(nh / a, 1.0), s2);
}

void lightPoint(vec3 n, vec3 eyePos, Material m, out vec4 primary, out vec3 specularSum)
{
    vec3 c = m.emission.rgb + gl_LightModel.ambient.rgb * m.ambient.rgb;
    specularSum = vec3(0.0);
    bool localViewer = (osgRelief_lightModel & 2) != 0;
    vec3 toEye = localViewer ? normalize(-eyePos) : vec3(0.0, 0.0, 1.0);
    for (int i = 0; i < 8; ++i)
    {
        if ((osgRelief_lightMask >> i) == 0) break; // no enabled light beyond
        if ((osgRelief_lightMask & (1 << i)) == 0) continue;
        vec4 pos = gl_LightSource[i].position;
        vec3 L;
        float attenuation = 1.0;
        if (pos.w == 0.0) L = normalize(pos.xyz);
        else
        {
            vec3 v = pos.xyz / pos.w - eyePos;
            float d = length(v);
            L = d > 0.0 ? v / d : vec3(0.0, 0.0, 1.0);
            float k = gl_LightSource[i].constantAttenuation + d * (gl_LightSource[i].linearAttenuation + d * gl_LightSource[i].quadraticAttenuation);
            attenuation = k > 0.0 ? 1.0 / k : 1.0;
            if (gl_LightSource[i].spotCutoff <= 90.0)
            {
                float s = dot(-L, normalize(gl_LightSource[i].spotDirection));
                attenuation *= s >= gl_LightSource[i].spotCosCutoff ? pow(max(s, 0.0), gl_LightSource[i].spotExponent) : 0.0;
            }
        }
        float nl = dot(n, L);
        vec3 term = gl_LightSource[i].ambient.rgb * m.ambient.rgb;
        if (nl > 0.0)
        {
            term += nl * gl_LightSource[i].diffuse.rgb * m.diffuse.rgb;
            float nh = max(dot(n, normalize(L + toEye)), 0.0);
            float f = m.shininess > 0.0 ? highlight(nh, m.shininess) : 1.0;
            specularSum += attenuation * f * gl_LightSource[i].specular.rgb * m.specular.rgb;
        }
        c += attenuation * term;
    }
    primary = vec4(c, m.diffuse.a);
}

vec4 fetchMaterial(int index, int texelIndex) { return texelFetch(osgRelief_materials, ivec2(texelIndex, index), 0); }

struct Shaded { vec3 rgb; float alpha; };
// Shading what lies behind a culled side (main()).
bool gBehindCulled = false;
// Whether shadeHit found the hit in an opening into a culled shell (drawn as nothing).
bool gInOpening = false;

// The colour of a surface point: its baked terms (albedo or texture colour, vertex colour,
// material) lit as the mesh is (doc/design.md, "Shading"). n: the mesh's normal there (local);
// nFacing: whether to turn it toward the viewer first (version 1 assets, whose normals are baked
// facing their view); lit: the shadow factor of light 0's diffuse.
Shaded shade(vec3 localHit, vec3 nLocal, vec4 texColor, vec4 vertexColor, int materialIndex, bool flipToViewer, float lit)
{
    vec4 eyePos4 = gl_ModelViewMatrix * vec4(localHit, 1.0);
    vec3 eyePos = eyePos4.xyz / eyePos4.w;
    vec3 n = gl_NormalMatrix * nLocal; // not normalized: as fixed function does without GL_NORMALIZE
    float side = 1.0; // the turns below, for the vertex normals too
    if (flipToViewer && dot(n, -eyePos) < 0.0) side = -side;
    n *= side;
#ifdef OSGRELIEF_MATERIALS
    vec4 f0 = fetchMaterial(materialIndex, 0); // (inherit, colour mode, lighting, texture)
    bool inherit = f0.x > 0.5;
    int colorMode = int(f0.y + 0.5), lighting = int(f0.z + 0.5), textureMode = int(f0.w + 0.5);
    bool blend = fetchMaterial(materialIndex, 9).x > 0.5;
    // The mesh sets no material: it takes the one in force where it is drawn, OSG's default
    // (ambient and diffuse from the vertex colour) unless a parent sets another.
    if (inherit) colorMode = int(osgRelief_stateMaterial[0].y + 0.5);
    // A part with no colours (alpha -1, BakeScene.cpp) that inherits draws with the GL state
    // where it is drawn: the material as the driver holds it, the current colour as OSG's
    // material set it.
    bool noColor = inherit && fetchMaterial(materialIndex, 10).a < 0.0;
#else
    bool inherit = false, blend = false, noColor = false;
    int colorMode = 5, lighting = 0, textureMode = 0; // the albedo stands for ambient and diffuse
#endif
    bool twoSided = (osgRelief_lightModel & 1) != 0;
    bool back = twoSided && dot(n, -eyePos) < 0.0;
    if (back)
    {
        n = -n;
        side = -side;
    }
    vec4 c;
    vec3 secondary = vec3(0.0);
    bool lightingOn = lighting == 1 || (lighting == 0 && osgRelief_lighting != 0);
    if (!lightingOn)
    {
        c = vertexColor;
        if (noColor)
        {
            // What osg::Material::apply put in the current colour: its colour mode's term.
            int i = colorMode == 1 ? 2 : colorMode == 3 ? 4 : colorMode == 4 ? 1 : 3;
            c = colorMode == 3 ? vec4(osgRelief_stateMaterial[4].rgb, 1.0) : osgRelief_stateMaterial[i];
        }
    }
    else
    {
        Material m;
        if (noColor)
        {
            m.emission = back ? gl_BackMaterial.emission : gl_FrontMaterial.emission;
            m.ambient = back ? gl_BackMaterial.ambient : gl_FrontMaterial.ambient;
            m.diffuse = back ? gl_BackMaterial.diffuse : gl_FrontMaterial.diffuse;
            m.specular = vec4((back ? gl_BackMaterial.specular : gl_FrontMaterial.specular).rgb, 1.0);
            m.shininess = back ? gl_BackMaterial.shininess : gl_FrontMaterial.shininess;
        }
        else if (inherit)
        {
            int b = back ? 4 : 0;
            m.emission = osgRelief_stateMaterial[1 + b];
            m.ambient = osgRelief_stateMaterial[2 + b];
            m.diffuse = osgRelief_stateMaterial[3 + b];
            m.specular = vec4(osgRelief_stateMaterial[4 + b].rgb, 1.0);
            m.shininess = osgRelief_stateMaterial[4 + b].a;
        }
        else
        {
#ifdef OSGRELIEF_MATERIALS
            int b = back ? 4 : 0;
            m.emission = fetchMaterial(materialIndex, 1 + b);
            m.ambient = fetchMaterial(materialIndex, 2 + b);
            m.diffuse = fetchMaterial(materialIndex, 3 + b);
            vec4 s = fetchMaterial(materialIndex, 4 + b);
            m.specular = vec4(s.rgb, 1.0);
            m.shininess = s.a;
#else
            m.emission = vec4(0.0, 0.0, 0.0, 1.0);
            m.ambient = m.diffuse = vec4(0.8, 0.8, 0.8, 1.0);
            m.specular = vec4(0.0, 0.0, 0.0, 1.0);
            m.shininess = 0.0;
#endif
        }
        if (!noColor)
        {
            if (colorMode == 1 || colorMode == 5) m.ambient = vertexColor;
            if (colorMode == 2 || colorMode == 5) m.diffuse = vertexColor;
            if (colorMode == 3) m.specular = vertexColor;
            if (colorMode == 4) m.emission = vertexColor;
        }
        // GL_SEPARATE_SPECULAR_COLOR adds the specular after texturing.
        bool separate = (osgRelief_lightModel & 4) != 0;
        // Per vertex where the texels name their triangles' vertex normals: each one lit and
        // clamped as fixed function lights a vertex, the colours mixed by the weights as it
        // interpolates them; else the blended normal lit once.
        int count = max(gVertexCount, 1);
        c = vec4(0.0);
        for (int k = 0; k < VERTEX_NORMALS; ++k)
        {
            if (k >= count) break;
            vec3 nk = gVertexCount > 0 ? side * (gl_NormalMatrix * gVertexNormal[k]) : n;
            float wk = gVertexCount > 0 ? gVertexWeight[k] : 1.0;
            vec4 primary;
            vec3 specularSum;
            lightPoint(nk, eyePos, m, primary, specularSum);
            // Self-shadow: light 0's diffuse taken back out where its light is blocked.
            if (lit < 1.0 && (osgRelief_lightMask & 1) != 0)
            {
                vec3 L0 = gl_LightSource[0].position.w == 0.0 ? normalize(gl_LightSource[0].position.xyz) : normalize(gl_LightSource[0].position.xyz - eyePos);
                primary.rgb -= (1.0 - lit) * max(dot(nk, L0), 0.0) * gl_LightSource[0].diffuse.rgb * m.diffuse.rgb;
            }
            c += wk * vec4(clamp(primary.rgb + (separate ? vec3(0.0) : specularSum), 0.0, 1.0), primary.a);
            if (separate) secondary += wk * clamp(specularSum, 0.0, 1.0);
        }
    }
    // Texture 0 by its mode (1 modulate, 2 replace, 3 decal: opaque textures replace, 4 blend with
    // a black environment colour, 5 add); the albedo of version 1 assets is in vertexColour.
    vec3 rgb = c.rgb;
    if (textureMode == 1) rgb *= texColor.rgb;
    else if (textureMode == 2 || textureMode == 3) rgb = texColor.rgb;
    else if (textureMode == 4) rgb *= 1.0 - texColor.rgb;
    else if (textureMode == 5) rgb = clamp(rgb + texColor.rgb, 0.0, 1.0);
    Shaded result;
    result.rgb = clamp(rgb + secondary, 0.0, 1.0) * osgRelief_tint.rgb;
    // Blended materials keep their alpha (the diffuse one, or the vertex colour's where it
    // stands for the diffuse or lighting is off); the imposter is then drawn blended.
    result.alpha = blend ? clamp(c.a, 0.0, 1.0) : 1.0;
#ifdef OSGRELIEF_MATERIALS
    // The side of a surface the mesh culls: not drawn (a hull looks through it, main()). Behind
    // it, a texel that names one again is a surface only the culled side covers in every view
    // that could see it, whose own colour no view holds: it takes the covering surface's terms.
#ifdef OSGRELIEF_HULL
    if (fetchMaterial(materialIndex, 9).y > 0.5 && !gBehindCulled) result.alpha = 0.0;
#endif
#endif
    return result;
}

// The baked colour terms of view `layer` at (u, v): texture colour, vertex colour, material.
// The material index of view `layer`'s texel at (u, v): the alpha of the vertex colours, or the
// R8 texture that holds the index alone; 0 where the asset keeps no indices (one material).
int materialIndexAt(vec2 uv, int layer)
{
#if defined(OSGRELIEF_COLOR) && defined(OSGRELIEF_MATERIALS) && defined(OSGRELIEF_VERTEX_COLOR)
    ivec3 sz = textureSize(osgRelief_vcolor, 0);
    vec4 texel = texelFetch(osgRelief_vcolor, ivec3(clamp(ivec2(uv * vec2(sz.xy)), ivec2(0), sz.xy - 1), layer), 0);
#ifdef OSGRELIEF_PER_VERTEX_COLOR
    return int(texel.a * 255.0 + 0.5);
#else
    return int(texel.r * 255.0 + 0.5);
#endif
#else
    return 0;
#endif
}

// Whether view `layer`'s texel at (u, v) saw the side of a surface the mesh culls
// (ReliefMaterial::hidden); false without materials.
bool culledAt(vec2 uv, int layer)
{
#ifdef OSGRELIEF_MATERIALS
    return fetchMaterial(materialIndexAt(uv, layer), 9).y > 0.5;
#else
    return false;
#endif
}

void bakedTerms(vec2 uv, vec2 footprintX, vec2 footprintY, int layer, out vec4 texColor, out vec4 vertexColor, out int materialIndex)
{
    texColor = vec4(1.0);
    vertexColor = vec4(1.0);
    materialIndex = 0;
#ifdef OSGRELIEF_COLOR
    // Mipmapped, premultiplied by coverage: the mean over the covered texels only.
    vec4 sampled = textureGrad(osgRelief_color, vec3(uv, float(layer)), footprintX, footprintY);
    vec4 color = sampled.a > 0.0 ? vec4(sampled.rgb / sampled.a, 1.0) : vec4(0.8, 0.8, 0.8, 1.0);
#ifdef OSGRELIEF_MATERIALS
    texColor = color;
#ifdef OSGRELIEF_VERTEX_COLOR
    // The material index per texel, and the vertex colour (RGB) where parts have one per vertex;
    // otherwise the part's one colour is its material's.
    materialIndex = materialIndexAt(uv, layer);
#ifdef OSGRELIEF_PER_VERTEX_COLOR
    vec4 vc = textureGrad(osgRelief_vcolor, vec3(uv, float(layer)), footprintX, footprintY);
    vertexColor = sampled.a > 0.0 ? vec4(vc.rgb / sampled.a, 1.0) : vec4(1.0);
#else
    vertexColor = fetchMaterial(materialIndex, 10);
#endif
#else
    vertexColor = fetchMaterial(0, 10);
#endif
#else
    vertexColor = color; // version 1: the albedo, for ambient and diffuse
#endif
#else
    vertexColor = vec4(0.8, 0.8, 0.8, 1.0);
#endif
}

// Which texture says whether a normal texel holds geometry (normals are at the colour
// resolution, or the height one): 0 the hull's surface, 1 the colour's coverage, 2 the heights,
// 3 none (every texel does). Decided once per fragment, not per texel.
int normalCoverSource(ivec2 nsz)
{
#ifdef OSGRELIEF_HULL
    return 0;
#else
#ifdef OSGRELIEF_COLOR
    if (textureSize(osgRelief_color, 0).xy == nsz) return 1;
#endif
    return fieldSize() == nsz ? 2 : 3;
#endif
}

bool normalCovered(ivec2 q, int layer, int source)
{
#ifdef OSGRELIEF_HULL
    return texelFetch(osgRelief_surface, ivec3(q, layer), 0).r > GROUND;
#else
#ifdef OSGRELIEF_COLOR
    if (source == 1) return texelFetch(osgRelief_color, ivec3(q, layer), 0).a > 0.0;
#endif
    if (source == 2) return texelFetch(osgRelief_height, ivec3(q, layer), 0).r > GROUND;
    return true;
#endif
}

// The corner of a bilinear cell with the largest height (clamped to the field): the top of the
// cliff a steep cell's wall hangs from, whose colour the wall takes.
ivec2 cliffTop(ivec2 cell, float c00, float c10, float c01, float c11, ivec2 sz)
{
    ivec2 corner = cell;
    float top = c00;
    if (c10 > top) { top = c10; corner = cell + ivec2(1, 0); }
    if (c01 > top) { top = c01; corner = cell + ivec2(0, 1); }
    if (c11 > top) { corner = cell + ivec2(1, 1); }
    return clamp(corner, ivec2(0), sz - 1);
}

#ifdef OSGRELIEF_HULL
// The view that gives the hit its terms: one that sees it (the depth it sees there is the
// hit's, within two of its texels), and of those the one that looks most as the viewer
// does (it then sees what the viewer sees, in front and behind) and sees the surface from
// the viewer's side, head-on: (n.axis)(n.toEye) is positive when both see the same side,
// whichever way the mesh's normal points. Where every view has the hit hidden behind
// something else: the view nearest the viewer's direction, penalised by how far off its
// depth is; the normal is then the hull's own.
// And the surface a view sees there must be the hull's surface: its normal agrees with the
// hull's (at an edge of the mesh a view seeing the next face lies within the tolerance too).
int chooseView(vec3 localHit, vec3 toEye, int owner, vec3 wall, out float chosenError)
{
    ivec2 sz = fieldSize();
    vec3 hullN = dot(wall, wall) > 0.0 ? wall : viewSurfaceNormal(owner, localHit);
    int chosen = owner;
    float best = -1e30;
    chosenError = 1e30;
    for (int j = 0; j < VIEWS; ++j)
    {
        int k = gBase + j;
        vec3 axis = normalize((osgRelief_viewToLocal[k] * vec4(0.0, 0.0, 1.0, 0.0)).xyz);
        float facing = dot(axis, toEye);
        vec3 p = viewPoint(k, localHit);
        ivec2 ssz = textureSize(osgRelief_surface, 0).xy; // the normals' size too
        ivec2 q = clamp(ivec2(p.xy * vec2(ssz)), ivec2(0), ssz - 1);
        float seen = texelFetch(osgRelief_surface, ivec3(q, k), 0).r;
        if (!(seen > GROUND)) continue;
        float tolerance = twoTexelsDeep(k);
#ifdef OSGRELIEF_NORMALS
        vec3 nk = texelFetch(osgRelief_normals, ivec3(q, k), 0).xyz;
#else
        vec3 nk = vec3(0.0);
#endif
        // The depth difference measured across the surface, not along the view: on a slope the
        // view sees steeply, a texel sideways is many texels deep (at most 5 of them).
        float slope = 1.0, sameSide = facing * abs(facing), agree = 0.5;
        if (length(nk) > 0.0)
        {
            nk = normalize(nk);
            sameSide = dot(nk, axis) * dot(nk, toEye);
            slope = max(abs(dot(nk, axis)), 0.2);
            agree = abs(dot(nk, hullN));
        }
        float error = abs(p.z - seen) * slope / tolerance;
#ifdef OSGRELIEF_PARTITION
        // A partition's hit lies on its owner's surface, the first the owner meets along its
        // axis: the owner sees it, though its surface texel (at the colour resolution, the
        // deepest of the texel) may hold the wall behind a ledge.
        if (k == owner) error = 0.0;
#endif
        float score = error <= 1.0 ? 4.0 + facing + sameSide + 2.0 * agree : facing - 2.0 * (error - 1.0);
        if (score > best) { best = score; chosen = k; chosenError = error; }
    }
    return chosen;
}
#endif

// The shaded colour of a hit: `localHit` in local space, `hit` in view 0's normalized
// coordinates; in a hull `owner` is the view whose surface the hull is there, `chosen` and
// `chosenError` what chooseView says of the hit (unused in a single view). `lo`, `ld`: the
// ray; `localX`, `localY`: the entry point's screen derivatives (the colour's footprint in a
// hull), `entryFootprint*` the single view's.
Shaded shadeHit(vec3 lo, vec3 ld, vec3 localHit, vec3 hit, int owner, int chosen, float chosenError, vec3 localX, vec3 localY, vec2 entryFootprintX, vec2 entryFootprintY)
{
    ivec2 sz = fieldSize();
    gNormalSpread = 1.0;
    gVertexCount = 0;
#ifdef OSGRELIEF_HULL
    bool hullNormal = !(chosenError <= 1.0);
#ifdef OSGRELIEF_NORMALS
    // No view sees the hit, and the owner saw the back of a surface there (the mesh's normal in
    // the texel faces away from it; a back the mesh draws), which faces away from the viewer
    // too: the viewer looks at that back as the owner did (into a building with no floor, the
    // underside of its roof; the inside of an open shell), and the mesh draws it lit as its
    // front, facing away: dark, or as its back where the light model is two-sided. The owner's
    // own terms there say so. The hull's normal faces the viewer and lit it as a front, in the
    // nearest view's colour (the wall outside: bright patches under a city archetype, 23.0 ->
    // 26.0 dB from below). Where the owner saw a front (a hollow between fruit that the hull
    // fills), the rule below stays: the mesh shows something else there, lit.
    if (hullNormal)
    {
        ivec2 nsz = textureSize(osgRelief_normals, 0).xy;
        ivec2 q = clamp(ivec2(viewPoint(owner, localHit).xy * vec2(nsz)), ivec2(0), nsz - 1);
        vec3 ownerNormal = texelFetch(osgRelief_normals, ivec3(q, owner), 0).xyz;
        vec3 ownerAxis = (osgRelief_viewToLocal[owner] * vec4(0.0, 0.0, 1.0, 0.0)).xyz;
        // (A back the mesh culls is not drawn: an opening into a one-sided shell, below.)
        if (texelFetch(osgRelief_surface, ivec3(q, owner), 0).r > GROUND && dot(ownerNormal, ld) > 0.0 &&
            dot(ownerNormal, ownerAxis) < 0.0 && !culledAt((vec2(q) + 0.5) / vec2(nsz), owner))
        {
            hullNormal = false;
            chosen = owner;
        }
    }
#endif
#ifdef OSGRELIEF_OUTPUT_VIEW
    // debug: which view gives the terms (+x red, -x dark red, +y green, -y dark green, +z blue,
    // -z dark blue), white where none sees the hit and the owner's are taken.
    vec3 palette[6] = vec3[6](vec3(1, 0, 0), vec3(0.4, 0, 0), vec3(0, 1, 0), vec3(0, 0.4, 0), vec3(0, 0, 1), vec3(0, 0, 0.4));
    Shaded debug;
    debug.rgb = chosenError > 1.0 ? vec3(1.0) : palette[chosen % 6];
    debug.alpha = 1.0;
    return debug;
#endif
    vec3 pc = viewPoint(chosen, localHit);
    vec2 colorUV = pc.xy;
    vec2 footprintX = viewDirection(chosen, localX).xy, footprintY = viewDirection(chosen, localY).xy;
    int layer = chosen;
    // The normal: the chosen view's baked one, or the hull's own (the gradient of the view whose
    // surface the hull is at the hit).
    int normalView = hullNormal ? owner : chosen;
    useView(normalView, viewPoint(normalView, lo), viewDirection(normalView, ld));
    vec3 hitView = viewPoint(normalView, localHit);
    mat4 toNormalizedView = osgRelief_viewToNormalized[normalView];
#else
    vec2 colorUV = hit.xy;
    vec2 footprintX = entryFootprintX, footprintY = entryFootprintY;
    int layer = 0;
    vec3 hitView = hit;
    mat4 toNormalizedView = osgRelief_toNormalized;
#endif
    // The surface drawn is the bilinear heightfield: its normal is the gradient of w - h(u, v)
    // (the bilinear's own derivative in the hit's cell), carried to local space by the
    // transposed Jacobian of the local -> normalized map.
    vec2 p = clamp(vec2(hitView.x * float(sz.x) - 0.5, hitView.y * float(sz.y) - 0.5), vec2(-1.0), vec2(sz));
    ivec2 cell = ivec2(floor(p));
    vec2 fr = p - vec2(cell);
    float c00 = texel(cell.x, cell.y), c10 = texel(cell.x + 1, cell.y), c01 = texel(cell.x, cell.y + 1), c11 = texel(cell.x + 1, cell.y + 1);
    vec3 gradN = vec3(-((c10 - c00) * (1.0 - fr.y) + (c11 - c01) * fr.y) * float(sz.x),
                      -((c01 - c00) * (1.0 - fr.x) + (c11 - c10) * fr.x) * float(sz.y), 1.0);
    vec4 Yh = toNormalizedView * vec4(localHit, 1.0);
    vec3 f = Yh.xyz / Yh.w, geometric = vec3(0.0);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
            geometric[j] += (toNormalizedView[j][i] - f[i] * toNormalizedView[j][3]) / Yh.w * gradN[i];
    geometric = normalize(geometric);
    bool wall = false;
#ifdef OSGRELIEF_HULL
    wall = hullNormal; // the geometric normal, not a baked one
    if (hullNormal)
    {
        // No view sees the hit: it lies on a cliff of the owner's heightfield (a window's reveal,
        // the inside of a fold), a surface every view sees edge-on or not at all. It takes the
        // terms of the cliff's top, where the owner does see the mesh (the wall the reveal is cut
        // into), not those of what the nearest view sees beyond it (the pane at the bottom). Where
        // the owner sees nothing at the top (the hull's margin around a silhouette), or where the
        // cliff is deep (over a 16th of the view's width: a hollow the hull fills, where the mesh
        // shows what lies behind it, between a statue's legs, inside a slipper), the rule above.
        ivec2 top = cliffTop(cell, c00, c10, c01, c11, sz);
        ivec2 ssz = textureSize(osgRelief_surface, 0).xy;
        ivec2 q = clamp(ivec2((vec2(top) + 0.5) / vec2(sz) * vec2(ssz)), ivec2(0), ssz - 1);
        float seen = texelFetch(osgRelief_surface, ivec3(q, owner), 0).r;
        float lowest = min(min(c00, c10), min(c01, c11)), sameSurface = twoTexelsDeep(owner);
        ivec2 low = c00 == lowest ? cell : c10 == lowest ? cell + ivec2(1, 0) : c01 == lowest ? cell + ivec2(0, 1) : cell + ivec2(1, 1);
        bool deep = !(texel(top.x, top.y) - lowest <= 0.5 * sameSurface * float(sz.x) / 16.0);
#if defined(OSGRELIEF_SEE_THROUGH) && defined(OSGRELIEF_MATERIALS)
        // A cliff down to a side the owner sees culled: the owner looks through an opening into a
        // one-sided shell (the gap round a teapot's lid, an open motor can), whose inside the mesh
        // does not draw. Its walls are the hull's filling of the opening, not a surface: not
        // drawn, and nothing behind them either (main()): the see-through views' solids hold the
        // shell's inside under every side that faces them (the lid), and a cast on through them
        // drew that inside, lit as if it faced the viewer.
        if (!gBehindCulled)
        {
            if (culledAt((vec2(clamp(low, ivec2(0), sz - 1)) + 0.5) / vec2(sz), owner))
            {
                Shaded none;
                gInOpening = true;
                none.rgb = vec3(0.0);
                none.alpha = 0.0;
                return none;
            }
        }
#endif
        if (seen > GROUND && abs(texel(top.x, top.y) - seen) <= sameSurface && !deep)
        {
            layer = owner;
            // One colour texel clear of the edge: the texel at the top itself mixes the wall with
            // what lies below the cliff.
            int clear = 1;
#ifdef OSGRELIEF_COLOR
            clear = max(1, sz.x / max(textureSize(osgRelief_color, 0).x, 1));
#endif
            ivec2 away = clamp(top + clear * (top - low), ivec2(0), sz - 1);
            ivec2 qa = clamp(ivec2((vec2(away) + 0.5) / vec2(sz) * vec2(ssz)), ivec2(0), ssz - 1);
            if (!(abs(texelFetch(osgRelief_surface, ivec3(qa, owner), 0).r - seen) <= sameSurface)) away = top;
            colorUV = (vec2(away) + 0.5) / vec2(sz);
            footprintX = viewDirection(owner, localX).xy;
            footprintY = viewDirection(owner, localY).xy;
        }
    }
#else
    // One view: the baked normal is the mesh's on top of each texel; on a wall between texels (a
    // cell whose height range spans, in local space, more than two texel widths) the
    // heightfield's own normal is the one to use, and the colour that of the cell's highest
    // corner, whose top the wall hangs from.
    float range = max(max(c00, c10), max(c01, c11)) - min(min(c00, c10), min(c01, c11));
    vec4 a0 = osgRelief_toLocal * vec4(hit, 1.0), a1 = osgRelief_toLocal * vec4(hit + vec3(1.0 / float(sz.x), 0.0, 0.0), 1.0);
    vec4 a2 = osgRelief_toLocal * vec4(hit + vec3(0.0, 0.0, range), 1.0);
    wall = length(a2.xyz / a2.w - a0.xyz / a0.w) > 2.0 * length(a1.xyz / a1.w - a0.xyz / a0.w);
    if (wall) colorUV = (vec2(cliffTop(cell, c00, c10, c01, c11, sz)) + 0.5) / vec2(sz);
#endif
    vec3 nLocal = geometric;
#ifdef OSGRELIEF_NORMALS
    // Bilinear over the normal texels that hold geometry only (the mesh's normal there, even a
    // zero one, as fixed function lights with it); the heightfield's own where none does.
    if (!wall)
    {
        ivec2 nsz = textureSize(osgRelief_normals, 0).xy;
        vec2 pn = clamp(hitView.xy * vec2(nsz) - 0.5, vec2(-1.0), vec2(nsz));
        ivec2 cn = ivec2(floor(pn));
        vec2 fn = pn - vec2(cn);
        vec3 sum = vec3(0.0);
        float weight = 0.0, lengths = 0.0;
        int coverSource = normalCoverSource(nsz);
#ifdef OSGRELIEF_VERTEX_NORMALS
        ivec2 vsz = textureSize(osgRelief_vertexNormals, 0).xy / ivec2(2, 1);
#endif
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
            {
                ivec2 q = clamp(cn + ivec2(i, j), ivec2(0), nsz - 1);
                float w = (i == 1 ? fn.x : 1.0 - fn.x) * (j == 1 ? fn.y : 1.0 - fn.y);
                if (w > 0.0 && normalCovered(q, layer, coverSource))
                {
                    vec3 nq = texelFetch(osgRelief_normals, ivec3(q, layer), 0).xyz;
                    sum += w * nq;
                    weight += w;
                    lengths += w * length(nq);
#ifdef OSGRELIEF_VERTEX_NORMALS
                    // A texel that names no triangle (a line's) keeps its own normal.
                    if (!addVertexNormals(q, nsz, vsz, layer, w)) addVertexNormal(nq, w);
#endif
                }
            }
        // The spread: the texels' own lengths, not the blend's (blending texels across a crease,
        // a fin's side and top, shortens the normal too, where the mesh shows each face's own
        // highlight). A unit normal stored in 8-bit components is up to about 1% off in length.
        if (weight > 0.0)
        {
            nLocal = sum / weight;
            gNormalSpread = min(1.0, lengths / weight + 0.01);
#ifdef OSGRELIEF_VERTEX_NORMALS
            // The vertices' own normals: each highlight is fixed function's own.
            for (int k = 0; k < VERTEX_NORMALS; ++k)
            {
                if (k >= gVertexCount) break;
                gVertexWeight[k] /= weight;
            }
            gNormalSpread = 1.0;
#endif
#ifdef OSGRELIEF_NORMALS_AGREE
            // The baker found every triangle's vertex normals in agreement: a short normal here
            // is faces averaged across a crease, each lit with its own highlight.
            gNormalSpread = 1.0;
#endif
        }
        else gVertexCount = 0;
    }
#endif
    vec4 texColor, vertexColor;
    int materialIndex;
    bakedTerms(colorUV, footprintX, footprintY, layer, texColor, vertexColor, materialIndex);
    float lit = 1.0;
#ifdef OSGRELIEF_SELF_SHADOW
    // A second ray, from the hit toward light 0, through the same heightfield (or hull).
    {
        vec4 eyeHit = gl_ModelViewMatrix * vec4(localHit, 1.0);
        vec3 l = gl_LightSource[0].position.w == 0.0 ? normalize(gl_LightSource[0].position.xyz)
                                                     : normalize(gl_LightSource[0].position.xyz - eyeHit.xyz / eyeHit.w);
        vec3 lightLocal = (gl_ModelViewMatrixInverse * vec4(l, 0.0)).xyz;
#ifdef OSGRELIEF_HULL
        // Start half a texel out along the light so the ray does not find the surface it leaves.
        float texelLocal = length((osgRelief_viewToLocal[0] * vec4(1.0 / float(sz.x), 0.0, 0.0, 0.0)).xyz);
        vec3 so = localHit + normalize(lightLocal) * texelLocal;
        float s0, s1;
        int ignored;
        vec3 ignoredWall;
        if (clipUnitBox(viewPoint(0, so), viewDirection(0, lightLocal), 0.0, s0, s1) && hullCast(so, lightLocal, s0, s1, ignored, ignoredWall) < INF) lit = 0.0;
#else
        vec4 Ys = osgRelief_toNormalized * vec4(localHit, 1.0), Zs = osgRelief_toNormalized * vec4(lightLocal, 0.0);
        vec3 sd = (Zs.xyz * Ys.w - Ys.xyz * Zs.w) / (Ys.w * Ys.w);
        // Start a little above the surface (half a texel along the normalized w) so the ray
        // does not find the surface it leaves.
        vec3 so = hit + vec3(0.0, 0.0, 0.5 / float(max(sz.x, sz.y)));
        float s0, s1;
        if (sd.z > 0.0 && clipUnitBox(so, sd, 0.0, s0, s1))
        {
            useView(0, so, sd);
            float ts = analyticSegment(s0, s1);
            if (ts < INF && (so + ts * sd).z > GROUND) lit = 0.0;
        }
#endif
    }
#endif
#ifdef OSGRELIEF_MATERIALS
    bool flipToViewer = false; // the mesh's own normals, lit one-sided unless the light model says two
#else
    bool flipToViewer = true;  // version 1 assets: normals baked facing their view
#endif
    return shade(localHit, nLocal, texColor, vertexColor, materialIndex, flipToViewer, lit);
}

#if defined(OSGRELIEF_HULL) && defined(OSGRELIEF_SEE_THROUGH)
// From a hit on a blended surface (glass), the first t beyond it outside some view's solid: a
// pane is a sheet a few texels thick in the hull, and what lies behind it (the far side of a
// window's frame, a car's seats) is the hull's next entry. INF when the ray stays inside for
// 16 half-texel steps (the glass closes a solid: a tumbler) or leaves the box.
float leaveSheet(vec3 lo, vec3 ld, float t, float t1)
{
    ivec2 sz = fieldSize();
    float texelLocal = length((osgRelief_viewToLocal[0] * vec4(1.0 / float(sz.x), 0.0, 0.0, 0.0)).xyz);
    float dt = 0.5 * texelLocal / max(length(ld), 1e-30);
    for (int step = 1; step <= 16; ++step)
    {
        float tt = t + float(step) * dt;
        if (tt >= t1) return INF;
        for (int k = 0; k < VIEWS; ++k)
        {
            vec3 no = viewPoint(k, lo), nd = viewDirection(k, ld);
            gLayer = k;
            O = vec3(no.x * float(sz.x) - 0.5, no.y * float(sz.y) - 0.5, no.z);
            D = vec3(nd.x * float(sz.x), nd.y * float(sz.y), nd.z);
            if (gap(tt) > 1e-5) return tt;
        }
    }
    return INF;
}
#endif

// The window depth of a local point, as the fixed-function pipeline gives a vertex there.
float depthOf(vec3 localPoint)
{
    vec4 clip = gl_ModelViewProjectionMatrix * vec4(localPoint, 1.0);
    return 0.5 * (clip.z / clip.w) * (gl_DepthRange.far - gl_DepthRange.near) + 0.5 * (gl_DepthRange.near + gl_DepthRange.far);
}

void main()
{
    // The colour's filter footprint: derivatives of the entry point, taken here, before any
    // discard, in uniform control flow (the hit's own (u, v) jumps at every wall).
    vec3 localX = dFdx(osgRelief_local), localY = dFdy(osgRelief_local);
#ifndef OSGRELIEF_HULL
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
    ivec2 sz = fieldSize();
#ifdef OSGRELIEF_HULL
    // Every view's volume is the same box: clip in view 0's coordinates.
    float t0, t1;
    if (!clipUnitBox(viewPoint(0, lo), viewDirection(0, ld), 0.0, t0, t1)) discard;
    int owner;
    vec3 wall;
    float t = hullCast(lo, ld, t0, t1, owner, wall);
    if (!(t < INF)) discard;
    vec3 localHit = lo + t * ld;
    // Towards the eye: along the ray back (perspective) or the view direction (orthographic).
    vec3 toEye = normalize(ortho ? (gl_ModelViewMatrixInverse * vec4(0.0, 0.0, 1.0, 0.0)).xyz : -ld);
    float chosenError;
    // A hit the cover exposed (the cast went on through an empty sub-square to reach it) counts
    // as seen only within a quarter of a view's tolerance, half a texel: the cover resolves the
    // solid four times finer than the heights, and in a gap it opens (between a radiator's
    // fins) a view that looks across sees the next fin within the whole tolerance.
    const float coverSeen = 0.25;
    bool exposed = gCoverMoved;
    float coverFrom = gCoverFrom; // (INF without a cover advance)
    int coverFromOwner = gCoverFromOwner;
    int chosen = chooseView(localHit, toEye, owner, wall, chosenError);
#ifdef OSGRELIEF_CARVE
    if (!(chosenError <= (exposed ? coverSeen : 1.0)))
    {
        // The carve and the cover only narrow what the views see: a hit no view sees (the sides
        // of a hollow they open, between a radiator's fins) would take the hull's own normal
        // there, flat where the solid is cut and lit, where the mesh shows something else. There
        // the hit of the solids without the cover, where a view sees that one; else that of the
        // solids without the carve either, shaded as before them (doc/design.md, "The hull's
        // heights are conservative"); where those miss, the carved hit.
#ifdef OSGRELIEF_COVER
        // Without a cover advance the carved cast without the cover is the first one again.
        int firstFallback = exposed ? 0 : 1;
#else
        const int firstFallback = 1;
#endif
        for (int stage = firstFallback; stage < 2; ++stage)
        {
            gCover = false;
            gCarve = stage == 0;
            int fallbackOwner;
            vec3 fallbackWall;
            // Without the cover: the same cast up to where the cover first moved it on.
            bool resume = stage == 0 && coverFrom < INF;
            gStartOwner = resume ? coverFromOwner : -1;
            float tf = hullCast(lo, ld, resume ? coverFrom : t0, t1, fallbackOwner, fallbackWall);
            gStartOwner = -1;
            gCarve = true;
            gCover = true;
            if (!(tf < INF)) continue;
            vec3 fallbackHit = lo + tf * ld;
            float fallbackError;
            int fallbackChosen = chooseView(fallbackHit, toEye, fallbackOwner, fallbackWall, fallbackError);
            if (fallbackError <= 1.0 || stage == 1)
            {
                t = tf;
                owner = fallbackOwner;
                wall = fallbackWall;
                localHit = fallbackHit;
                chosen = fallbackChosen;
                chosenError = fallbackError;
                break;
            }
        }
    }
#endif
    vec3 hit = viewPoint(0, localHit);
#else
    vec4 Y = osgRelief_toNormalized * vec4(lo, 1.0), Z = osgRelief_toNormalized * vec4(ld, 0.0);
#ifdef OSGRELIEF_PERSPECTIVE_VIEW
    // A reverse-perspective view: the normalized line is the derivative of the projective map.
    if (abs(Y.w) < 1e-20) discard;
    vec3 no = Y.xyz / Y.w, nd = (Z.xyz * Y.w - Y.xyz * Z.w) / (Y.w * Y.w);
#else
    vec3 no = Y.xyz, nd = Z.xyz; // orthographic: affine
#endif
    float t0, t1;
    if (!clipUnitBox(no, nd, osgRelief_inset, t0, t1)) discard;
    useView(0, no, nd);
    float t = search(t0, t1);
    if (!(t < INF)) discard;
    vec3 hit = no + t * nd;
    if (!(hit.z > GROUND)) discard;
    vec4 local = osgRelief_toLocal * vec4(hit, 1.0);
    vec3 localHit = local.xyz / local.w;
#endif
#ifdef OSGRELIEF_EXACT_DEPTH
    gl_FragDepth = depthOf(localHit);
#endif
    // Otherwise the proxy face's own depth: conservative (never behind the hit), discard on miss.
#if defined(OSGRELIEF_OUTPUT_ITERATIONS)
    osgRelief_fragColor = vec4(float(iterations), 0.0, 0.0, 1.0); // debug: the methods' loop count
#elif defined(OSGRELIEF_OUTPUT_HIT)
    osgRelief_fragColor = vec4(hit, 1.0); // debug: the hit in normalized coordinates (view 0's in a hull)
#else
    vec2 noFootprint = vec2(0.0);
#ifdef OSGRELIEF_HULL
    Shaded shaded = shadeHit(lo, ld, localHit, hit, owner, chosen, chosenError, localX, localY, noFootprint, noFootprint);
#ifdef OSGRELIEF_SEE_THROUGH
    if (shaded.alpha < 1.0 && !gInOpening)
    {
        // Glass: what lies behind it inside the object, blended under it as the mesh blends it.
        int behindOwner;
        vec3 behindWall;
        float t2 = INF;
#ifdef OSGRELIEF_SEE_THROUGH_VIEWS
        // Through the see-through views, from the glass or the culled side on: what it covers,
        // even where glass closes a solid (a cab, a case) or it stands on a culled floor.
        gBase = VIEWS;
        t2 = hullCast(lo, ld, t, t1, behindOwner, behindWall);
#else
        float tb = leaveSheet(lo, ld, t, t1);
        t2 = tb < INF ? hullCast(lo, ld, tb, t1, behindOwner, behindWall) : INF;
#endif
        if (t2 < INF)
        {
            vec3 behindLocal = lo + t2 * ld;
            float behindError;
            int behindChosen = chooseView(behindLocal, toEye, behindOwner, behindWall, behindError);
            gBehindCulled = shaded.alpha <= 0.0;
            Shaded behind = shadeHit(lo, ld, behindLocal, viewPoint(0, behindLocal), behindOwner, behindChosen, behindError,
                                     localX, localY, noFootprint, noFootprint);
            // Only an opaque surface behind: one whose terms are glass again is a surface every
            // view sees through the glass only, whose own colour no view holds.
            if (behind.alpha >= 1.0)
            {
#ifdef OSGRELIEF_EXACT_DEPTH
                // A culled side (alpha 0) shows only what is behind it, at that depth (without
                // exact depth the proxy face's stands, on every path).
                if (shaded.alpha <= 0.0) gl_FragDepth = depthOf(behindLocal);
#endif
                shaded.rgb = shaded.rgb * shaded.alpha + behind.rgb * (1.0 - shaded.alpha);
                shaded.alpha = 1.0;
            }
        }
        gBase = 0;
    }
#endif
#else
    Shaded shaded = shadeHit(lo, ld, localHit, hit, 0, 0, 0.0, localX, localY, footprintX, footprintY);
#endif
    // Nothing drawn: a culled side with nothing opaque behind it (or glass of no opacity).
    if (shaded.alpha <= 0.0) discard;
    osgRelief_fragColor = vec4(shaded.rgb, shaded.alpha);
#endif
}
