#include <osgRelief/ReliefAsset>
#include "Quantize.h"

#include <osg/Notify>

#include <zlib.h>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <unistd.h>

namespace osgRelief {

// File layout, version 2, little-endian (README "The .relief asset"):
//   "OSGRLF\r\n", u32 version, then chunks: 4-byte tag, u32 length, payload.
//   ASET  u32 flags (bit 0: 8-bit heights, surfaces and normals; bit 1: the views intersect, a
//         depth hull; bit 2: 16-bit heights and surfaces; bit 3: 8-bit normals; bit 5, version 7:
//         the second half of the hull's views is its see-through views; bit 6, version 8: the
//         vertex normals were checked, ReliefAsset::vertexNormalsChecked; bit 7, version 9: the
//         vertex normals' code (0, 255) is a zero normal, ReliefAsset::zeroNormalCode; bit 8,
//         version 10, without bits 1 and 5: a partition, ReliefAsset::Combine::Partition),
//         source (u32 length + bytes), f64 x3 bounds min, f64 x3 bounds max, u32 method count,
//         u8 methods; with bit 8, f64 x3 the partition box's min, f64 x3 its max
//   MATL  u32 count, per material: u8 inherit, u8 colour mode, u8 lighting, u8 texture, u8 flags
//         (bit 0: blended; bit 1, version 6: hidden, a side the mesh culls), then for front and back: f32 x4 emission, ambient, diffuse, specular,
//         f32 shininess; then f32 x4 the part's one vertex colour
//   VIEW  u32 index, u32 kind, f64 x16 world-to-normalized (column-major), u32 width, u32 height,
//         f64 texel size, f64 max discrepancy, f64 radius epsilon, f64 inset, u32 parts (1 normals,
//         2 radius, 4 colour, 8 surface, 16 vertex colour, 32 material index, 64 carve (version 4),
//         128 cover (version 5), 256 vertex normals (version 8)),
//         u32 colour width,
//         u32 colour height,
//         u32 normal width, u32 normal height (normals and surface; 0 = the height resolution)
//   HGHT  u32 index, heights (f32, u16 unorm rounded up, or u8 unorm) row by row
//   NORM  u32 index, normals (f32 x3 or s8 x3) at the normal resolution
//   RADI  u32 index, u8 radii
//   COLR  u32 index, u8 RGBA
//   SURF  u32 index, surface depths (as the heights, rounded to nearest) at the normal resolution
//   VCOL  u32 index, u8 RGB vertex colour + u8 material index, at the colour resolution
//   MIDX  u32 index, u8 material index at the colour resolution (no vertex colours)
//   CARV  u32 index, u8 carve code (Quantize.h, carveCode: how many steps of one texel's lateral
//         size the largest depth in a hull view's height texel's own square lies below its
//         height, 255 empty) at the height resolution; version 4 and later
//   COVR  u32 index, u16 cover (each height texel's 4 x 4 sub-squares that hold anything, bit
//         4 b + a) at the height resolution; version 5 and later, only with CARV
//   VNRM  u32 index, per colour texel 8 bytes: the three vertex normals of the triangle the texel
//         shows, octahedral u8 x2 each, then u8 x2 its barycentric weights of the first two
//         (the third is 255 minus both); 255, 255: none (a line, or no triangle); version 8 and
//         later, only with COLR
//   LITE  u32 count (1 to 8), per light: u8 number (GL_LIGHT0 + it), f32 x4 ambient, diffuse,
//         specular, f64 x4 position, f32 x3 spot direction, f32 constant, linear and quadratic
//         attenuation, spot exponent, spot cutoff; version 6 and later, the mesh's own lights
//   END   u32 CRC-32 of every byte before this chunk
// Version 1 is version 2 without MATL, SURF, VCOL, the normal size and ASET flag bits 1 to 3.
// Version 3: "OSGRLF\r\n", u32 3, then one chunk
//   DEFL  u32 inflated size, a zlib stream
// whose inflated bytes are a version 2 file with version 3 in its header (its END checksum over
// those bytes) and ASET flag bit 4 allowed: each texel array (every part after its u32 view
// index) filtered before deflate. The filter, per component: the value minus the gradient
// prediction left + above - above left (modulo 2^bits, 0 outside the array), the residuals
// stored as byte planes (every residual's low byte, then the next byte up), components one
// after another. Planar faces give runs of zeros; deflate takes the rest.
// Version 4 is version 3 with the CARV part (parts bit 64) allowed; its inflated content says 4
// too. Version 5 is version 4 with the COVR part (parts bit 128) allowed. Version 6 is version 5
// with the LITE chunk and MATL flag bit 1 allowed. Version 7 is version 6
// with ASET flag bit 5 allowed. Version 8 is version 7 with the VNRM part
// (parts bit 256) allowed. Version 9 allows ASET flag bit 7; version 10 (written by default)
// bit 8, Combine::Partition (the faces layout), with neither bit 1 nor bit 5.
namespace {

const char kMagic[8] = {'O', 'S', 'G', 'R', 'L', 'F', '\r', '\n'};
constexpr std::uint32_t kQuantized = 1u, kIntersection = 2u, kHeights16 = 4u, kNormals8 = 8u, kFiltered = 16u, kBehindGlass = 32u,
                        kNormalsChecked = 64u, kZeroNormals = 128u, kPartition = 256u;
// The first deflated version; with CARV; with COVR; with LITE; with ASET bit 5; with VNRM; with
// ASET bit 7; with ASET bit 8.
constexpr std::uint32_t kVersionDeflated = 3, kVersionCarve = 4, kVersionCover = 5, kVersionLights = 6, kVersionBehindGlass = 7,
                        kVersionVertexNormals = 8, kVersionZeroNormals = 9, kVersionPartition = 10;
constexpr std::size_t kMaxLights = 8;
constexpr std::uint32_t kHasNormals = 1u, kHasRadius = 2u, kHasColor = 4u, kHasSurface = 8u, kHasVertexColor = 16u, kHasMaterialIndex = 32u,
                        kHasCarve = 64u, kHasCover = 128u, kHasVertexNormals = 256u;
constexpr std::uint32_t kMaxMaterials = 256;
constexpr std::uint32_t kMaxSize = 16384;
constexpr std::uint32_t kMaxSource = 4096;

std::uint32_t crc32(const std::uint8_t* data, std::size_t n)
{
    // Built once, thread-safely, on first use.
    static const std::vector<std::uint32_t> table = [] {
        std::vector<std::uint32_t> t(256);
        for (std::uint32_t i = 0; i < 256; ++i)
        {
            std::uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
            t[i] = c;
        }
        return t;
    }();
    std::uint32_t c = 0xffffffffu;
    for (std::size_t i = 0; i < n; ++i) c = table[(c ^ data[i]) & 0xffu] ^ (c >> 8);
    return c ^ 0xffffffffu;
}

// The version 3 texel-array filter (see the layout above) on `p`: w x h texels of `comps`
// components of `size` bytes (1, 2 or 4), little-endian. forward: values to byte planes of
// residuals; otherwise back. Exact both ways for any bytes.
void filterTexels(std::uint8_t* p, std::size_t w, std::size_t h, int comps, int size, bool forward)
{
    const std::size_t texels = w * h;
    if (texels == 0) return;
    const std::uint32_t mask = size >= 4 ? 0xffffffffu : (1u << (8 * size)) - 1u;
    std::vector<std::uint32_t> v(texels), r(texels);
    std::vector<std::uint8_t> out(texels * std::size_t(comps) * std::size_t(size));
    auto predict = [&](const std::vector<std::uint32_t>& x, std::size_t i, std::size_t j) {
        const std::uint32_t left = i ? x[j * w + i - 1] : 0u, up = j ? x[(j - 1) * w + i] : 0u,
                            upLeft = i && j ? x[(j - 1) * w + i - 1] : 0u;
        return (left + up - upLeft) & mask;
    };
    for (int c = 0; c < comps; ++c)
    {
        // Component c's plane set: byte b of residual t at planes + b * texels + t.
        const std::size_t planes = std::size_t(c) * size * texels;
        if (forward)
        {
            for (std::size_t t = 0; t < texels; ++t)
            {
                std::uint32_t x = 0;
                for (int b = 0; b < size; ++b) x |= std::uint32_t(p[(t * comps + c) * size + b]) << (8 * b);
                v[t] = x;
            }
            for (std::size_t j = 0; j < h; ++j)
                for (std::size_t i = 0; i < w; ++i) r[j * w + i] = (v[j * w + i] - predict(v, i, j)) & mask;
            for (std::size_t t = 0; t < texels; ++t)
                for (int b = 0; b < size; ++b) out[planes + b * texels + t] = std::uint8_t(r[t] >> (8 * b));
        }
        else
        {
            for (std::size_t t = 0; t < texels; ++t)
            {
                std::uint32_t x = 0;
                for (int b = 0; b < size; ++b) x |= std::uint32_t(p[planes + b * texels + t]) << (8 * b);
                r[t] = x;
            }
            for (std::size_t j = 0; j < h; ++j)
                for (std::size_t i = 0; i < w; ++i) v[j * w + i] = (r[j * w + i] + predict(v, i, j)) & mask;
            for (std::size_t t = 0; t < texels; ++t)
                for (int b = 0; b < size; ++b) out[(t * comps + c) * size + b] = std::uint8_t(v[t] >> (8 * b));
        }
    }
    std::copy(out.begin(), out.end(), p);
}

// A part's texel array: its size and components, from its view's header. False for tags that
// are not parts.
struct PartLayout
{
    std::size_t w = 0, h = 0;
    int comps = 1, size = 1;
    std::size_t bytes() const { return w * h * std::size_t(comps) * std::size_t(size); }
};
bool partLayout(const std::string& tag, const ReliefView& v, int depthSize, int normalSize, PartLayout& l)
{
    const std::size_t nw = std::size_t(v.normalWidth ? v.normalWidth : v.heights.width()),
                      nh = std::size_t(v.normalHeight ? v.normalHeight : v.heights.height());
    const std::size_t hw = std::size_t(v.heights.width()), hh = std::size_t(v.heights.height());
    const std::size_t cw = std::size_t(std::max(0, v.colorWidth)), ch = std::size_t(std::max(0, v.colorHeight));
    if (tag == "HGHT") l = {hw, hh, 1, depthSize};
    else if (tag == "NORM") l = {nw, nh, 3, normalSize};
    else if (tag == "RADI") l = {hw, hh, 1, 1};
    else if (tag == "COLR" || tag == "VCOL") l = {cw, ch, 4, 1};
    else if (tag == "SURF") l = {nw, nh, 1, depthSize};
    else if (tag == "MIDX") l = {cw, ch, 1, 1};
    else if (tag == "CARV") l = {hw, hh, 1, 1};
    else if (tag == "COVR") l = {hw, hh, 1, 2};
    else if (tag == "VNRM") l = {cw, ch, 8, 1};
    else return false;
    return true;
}

struct Writer
{
    std::vector<std::uint8_t> out;
    void bytes(const void* p, std::size_t n)
    {
        const auto* b = static_cast<const std::uint8_t*>(p);
        out.insert(out.end(), b, b + n);
    }
    void u8(std::uint8_t v) { out.push_back(v); }
    void u32(std::uint32_t v)
    {
        for (int k = 0; k < 4; ++k) out.push_back(std::uint8_t(v >> (8 * k)));
    }
    void f32(float v)
    {
        std::uint32_t u;
        std::memcpy(&u, &v, 4);
        u32(u);
    }
    void f64(double v)
    {
        std::uint64_t u;
        std::memcpy(&u, &v, 8);
        for (int k = 0; k < 8; ++k) out.push_back(std::uint8_t(u >> (8 * k)));
    }
    std::size_t begin(const char tag[4])
    {
        bytes(tag, 4);
        u32(0);
        return out.size();
    }
    void end(std::size_t start)
    {
        const std::uint32_t n = std::uint32_t(out.size() - start);
        for (int k = 0; k < 4; ++k) out[start - 4 + k] = std::uint8_t(n >> (8 * k));
    }
};

// How heights, surfaces and normals are stored, as ASET flags.
std::uint32_t storageFlags(const ReliefWriteOptions& o)
{
    if (o.quantize8) return kQuantized;
    return o.float32 ? 0u : kHeights16 | kNormals8;
}

// A depth in [0, 1]: heights rounded up (so that a conservative surface stays above what it
// holds), surfaces to nearest.
void writeDepth(Writer& w, float h, std::uint32_t storage, bool up)
{
    const float c = std::clamp(h, 0.0f, 1.0f);
    if (storage & kQuantized) w.u8(std::uint8_t(std::lround(c * 255.0f)));
    else if (storage & kHeights16)
    {
        const std::uint16_t v = detail::depthUnorm16(c, up);
        w.u8(std::uint8_t(v & 0xffu));
        w.u8(std::uint8_t(v >> 8));
    }
    else w.f32(h);
}

// Reads one chunk's payload; every failure names the field.
struct Reader
{
    const std::uint8_t* p;
    std::size_t n, at = 0;
    std::string field;
    std::string error;

    bool need(std::size_t k, const char* what)
    {
        if (!error.empty()) return false;
        if (n - at < k)
        {
            std::ostringstream s;
            s << field << ": " << what << " needs " << k << " bytes but only " << (n - at) << " remain in the chunk";
            error = s.str();
            return false;
        }
        return true;
    }
    std::uint32_t u32(const char* what)
    {
        if (!need(4, what)) return 0;
        std::uint32_t v = 0;
        for (int k = 0; k < 4; ++k) v |= std::uint32_t(p[at + k]) << (8 * k);
        at += 4;
        return v;
    }
    double f64(const char* what)
    {
        if (!need(8, what)) return 0.0;
        std::uint64_t u = 0;
        for (int k = 0; k < 8; ++k) u |= std::uint64_t(p[at + k]) << (8 * k);
        at += 8;
        double v;
        std::memcpy(&v, &u, 8);
        return v;
    }
    float f32(const char* what)
    {
        const std::uint32_t u = u32(what);
        float v;
        std::memcpy(&v, &u, 4);
        return v;
    }
    std::uint16_t u16(const char* what)
    {
        if (!need(2, what)) return 0;
        const std::uint16_t v = std::uint16_t(p[at] | p[at + 1] << 8);
        at += 2;
        return v;
    }
    std::uint8_t u8(const char* what)
    {
        if (!need(1, what)) return 0;
        return p[at++];
    }
    void fail(const std::string& what)
    {
        if (error.empty()) error = field + ": " + what;
    }
    void done()
    {
        if (error.empty() && at != n)
        {
            std::ostringstream s;
            s << field << ": " << (n - at) << " bytes left over at the end of the chunk";
            error = s.str();
        }
    }
};

std::string viewField(std::uint32_t index, const char* what)
{
    std::ostringstream s;
    s << "view " << index << " " << what;
    return s.str();
}

std::string num(double v)
{
    std::ostringstream s;
    s << v;
    return s.str();
}

}

bool ReliefMaterial::operator==(const ReliefMaterial& o) const
{
    for (int f = 0; f < 2; ++f)
        if (emission[f] != o.emission[f] || ambient[f] != o.ambient[f] || diffuse[f] != o.diffuse[f] || specular[f] != o.specular[f] ||
            shininess[f] != o.shininess[f])
            return false;
    return inherit == o.inherit && colorMode == o.colorMode && lighting == o.lighting && texture == o.texture && blend == o.blend &&
        hidden == o.hidden && vertexColor == o.vertexColor;
}

double ReliefView::solidTop(double u, double v, int coverMargin) const
{
    const double top = heights.sampleUV(u, v);
    if (cover.size() == heights.size() && !detail::coveredAt(cover.data(), heights.width(), heights.height(), u, v, coverMargin)) return 0.0;
    if (carve.size() != heights.size()) return top;
    const int w = heights.width(), h = heights.height();
    const int i = std::clamp(int(std::floor(u * w)), 0, w - 1), j = std::clamp(int(std::floor(v * h)), 0, h - 1);
    const std::size_t t = std::size_t(j) * w + i;
    return std::min(top, double(detail::carveDepth(carve[t], detail::depthUnorm16(heights.data()[t], true), detail::carveStep(projection(), w))));
}

ReliefProjection ReliefView::projection() const
{
    const glm::dmat4 toWorld = glm::inverse(worldToNormalized);
    if (kind == ReliefProjection::Kind::Orthographic)
    {
        const glm::dvec3 o(toWorld[3]);
        return ReliefProjection::orthographic(o, glm::dvec3(toWorld[0]), glm::dvec3(toWorld[1]), glm::dvec3(toWorld[2]));
    }
    // A frustum rebuilt from its matrix: base centre, edges, normal, apex and far distances.
    auto world = [&](double u, double v, double w) {
        const glm::dvec4 h = toWorld * glm::dvec4(u, v, w, 1.0);
        return glm::dvec3(h) / h.w;
    };
    const glm::dvec3 c = world(0.5, 0.5, 0.0), cf = world(0.5, 0.5, 1.0);
    const glm::dvec3 uEdge = world(1.0, 0.5, 0.0) - world(0.0, 0.5, 0.0), vEdge = world(0.5, 1.0, 0.0) - world(0.5, 0.0, 0.0);
    const glm::dvec3 n = glm::normalize(glm::cross(uEdge, vEdge));
    const double height = glm::dot(cf - c, n);
    // The far face is larger by (apex + height) / apex.
    const double ratio = glm::length(world(1.0, 0.5, 1.0) - world(0.0, 0.5, 1.0)) / glm::length(uEdge);
    const double apex = height / (ratio - 1.0);
    return ReliefProjection::reverseFrustum(c, uEdge, vEdge, n, apex, height);
}

namespace {

// A version 2 file's bytes, or (filtered) the inflated content of a version 7 file. Version 2
// has no carve and no cover: a hull written so draws without them (as wide as osgRelief 0.2 drew it),
// and without the views behind its glass.
std::vector<std::uint8_t> encodeBody(const ReliefAsset& asset, const ReliefWriteOptions& options, bool filtered)
{
    Writer w;
    w.bytes(kMagic, 8);
    w.u32(filtered ? kReliefAssetVersion : 2u);
    const std::uint32_t storage = storageFlags(options);
    const int depthSize = (storage & kQuantized) ? 1 : (storage & kHeights16) ? 2 : 4;
    const int normalSize = (storage & (kQuantized | kNormals8)) ? 1 : 4;
    {
        const std::size_t c = w.begin("ASET");
        w.u32(storage | (asset.combine == ReliefAsset::Combine::Intersection ? kIntersection : 0u) | (filtered ? kFiltered : 0u) |
              (filtered && asset.seeThrough ? kBehindGlass : 0u) | (filtered && asset.vertexNormalsChecked ? kNormalsChecked : 0u) |
              (filtered && asset.zeroNormalCode ? kZeroNormals : 0u) |
              (asset.combine == ReliefAsset::Combine::Partition ? kPartition : 0u));
        w.u32(std::uint32_t(asset.source.size()));
        w.bytes(asset.source.data(), asset.source.size());
        for (int k = 0; k < 3; ++k) w.f64(asset.boundsMin[k]);
        for (int k = 0; k < 3; ++k) w.f64(asset.boundsMax[k]);
        w.u32(std::uint32_t(asset.methods.size()));
        for (Method m : asset.methods) w.u8(std::uint8_t(m));
        if (asset.combine == ReliefAsset::Combine::Partition)
        {
            for (int k = 0; k < 3; ++k) w.f64(asset.partitionMin[k]);
            for (int k = 0; k < 3; ++k) w.f64(asset.partitionMax[k]);
        }
        w.end(c);
    }
    if (!asset.materials.empty())
    {
        const std::size_t c = w.begin("MATL");
        w.u32(std::uint32_t(asset.materials.size()));
        for (const ReliefMaterial& m : asset.materials)
        {
            w.u8(m.inherit ? 1 : 0);
            w.u8(std::uint8_t(m.colorMode));
            w.u8(std::uint8_t(m.lighting));
            w.u8(std::uint8_t(m.texture));
            w.u8(std::uint8_t((m.blend ? 1 : 0) | (filtered && m.hidden ? 2 : 0)));
            for (int f = 0; f < 2; ++f)
            {
                for (const glm::vec4* v : {&m.emission[f], &m.ambient[f], &m.diffuse[f], &m.specular[f]})
                    for (int k = 0; k < 4; ++k) w.f32((*v)[k]);
                w.f32(m.shininess[f]);
            }
            for (int k = 0; k < 4; ++k) w.f32(m.vertexColor[k]);
        }
        w.end(c);
    }
    const std::size_t written = filtered ? asset.views.size() : asset.ownViewCount();
    for (std::uint32_t i = 0; i < written; ++i)
    {
        const ReliefView& v = asset.views[i];
        const std::uint32_t parts = (v.normals.empty() ? 0u : kHasNormals) | (v.radius.empty() ? 0u : kHasRadius) |
            (v.colorRGBA.empty() ? 0u : kHasColor) | (v.surface.empty() ? 0u : kHasSurface) |
            (v.colorRGBA.empty() || v.vertexColorIndex.empty() ? 0u : kHasVertexColor) |
            (v.colorRGBA.empty() || v.materialIndex.empty() ? 0u : kHasMaterialIndex) | (filtered && !v.carve.empty() ? kHasCarve : 0u) |
            (filtered && !v.cover.empty() ? kHasCover : 0u) | (filtered && !v.colorRGBA.empty() && !v.vertexNormals.empty() ? kHasVertexNormals : 0u);
        std::size_t c = w.begin("VIEW");
        w.u32(i);
        w.u32(v.kind == ReliefProjection::Kind::Orthographic ? 0u : 1u);
        for (int col = 0; col < 4; ++col)
            for (int row = 0; row < 4; ++row) w.f64(v.worldToNormalized[col][row]);
        w.u32(std::uint32_t(v.heights.width()));
        w.u32(std::uint32_t(v.heights.height()));
        w.f64(v.texelSize);
        w.f64(v.maxDiscrepancy);
        w.f64(v.radiusEpsilon);
        w.f64(v.inset);
        w.u32(parts);
        w.u32(std::uint32_t(v.colorRGBA.empty() ? 0 : v.colorWidth));
        w.u32(std::uint32_t(v.colorRGBA.empty() ? 0 : v.colorHeight));
        w.u32(std::uint32_t(v.normalWidth));
        w.u32(std::uint32_t(v.normalHeight));
        w.end(c);

        // Ends a part's chunk, its texel array filtered first where the file is.
        auto endPart = [&](const char* tag, std::size_t chunk) {
            PartLayout l;
            if (filtered && partLayout(tag, v, depthSize, normalSize, l) && w.out.size() - chunk - 4 == l.bytes())
                filterTexels(w.out.data() + chunk + 4, l.w, l.h, l.comps, l.size, true);
            w.end(chunk);
        };
        c = w.begin("HGHT");
        w.u32(i);
        for (float h : v.heights.data()) writeDepth(w, h, storage, true);
        endPart("HGHT", c);
        if (parts & kHasNormals)
        {
            c = w.begin("NORM");
            w.u32(i);
            for (const glm::vec3& n : v.normals)
                for (int k = 0; k < 3; ++k)
                {
                    if (storage & (kQuantized | kNormals8))
                        w.u8(std::uint8_t(detail::normalSnorm8(n[k])));
                    else w.f32(n[k]);
                }
            endPart("NORM", c);
        }
        if (parts & kHasRadius)
        {
            c = w.begin("RADI");
            w.u32(i);
            w.bytes(v.radius.data(), v.radius.size());
            endPart("RADI", c);
        }
        if (parts & kHasColor)
        {
            c = w.begin("COLR");
            w.u32(i);
            w.bytes(v.colorRGBA.data(), v.colorRGBA.size());
            endPart("COLR", c);
        }
        if (parts & kHasSurface)
        {
            c = w.begin("SURF");
            w.u32(i);
            for (float h : v.surface) writeDepth(w, h, storage, false);
            endPart("SURF", c);
        }
        if (parts & kHasVertexColor)
        {
            c = w.begin("VCOL");
            w.u32(i);
            w.bytes(v.vertexColorIndex.data(), v.vertexColorIndex.size());
            endPart("VCOL", c);
        }
        if (parts & kHasMaterialIndex)
        {
            c = w.begin("MIDX");
            w.u32(i);
            w.bytes(v.materialIndex.data(), v.materialIndex.size());
            endPart("MIDX", c);
        }
        if (parts & kHasCarve)
        {
            c = w.begin("CARV");
            w.u32(i);
            w.bytes(v.carve.data(), v.carve.size());
            endPart("CARV", c);
        }
        if (parts & kHasCover)
        {
            c = w.begin("COVR");
            w.u32(i);
            for (std::uint16_t bits : v.cover)
            {
                w.u8(std::uint8_t(bits & 0xffu));
                w.u8(std::uint8_t(bits >> 8));
            }
            endPart("COVR", c);
        }
        if (parts & kHasVertexNormals)
        {
            c = w.begin("VNRM");
            w.u32(i);
            w.bytes(v.vertexNormals.data(), v.vertexNormals.size());
            endPart("VNRM", c);
        }
    }
    if (filtered && !asset.lights.empty())
    {
        const std::size_t c = w.begin("LITE");
        w.u32(std::uint32_t(asset.lights.size()));
        for (const ReliefLight& l : asset.lights)
        {
            w.u8(std::uint8_t(l.number));
            for (const glm::vec4* v : {&l.ambient, &l.diffuse, &l.specular})
                for (int k = 0; k < 4; ++k) w.f32((*v)[k]);
            for (int k = 0; k < 4; ++k) w.f64(l.position[k]);
            for (int k = 0; k < 3; ++k) w.f32(l.direction[k]);
            for (float x : {l.constantAttenuation, l.linearAttenuation, l.quadraticAttenuation, l.spotExponent, l.spotCutoff}) w.f32(x);
        }
        w.end(c);
    }
    const std::uint32_t crc = crc32(w.out.data(), w.out.size());
    const std::size_t c = w.begin("END ");
    w.u32(crc);
    w.end(c);
    return std::move(w.out);
}

}

std::vector<std::uint8_t> encodeReliefAsset(const ReliefAsset& asset, const ReliefWriteOptions& options)
{
    if (!options.compress) return encodeBody(asset, options, false);
    const std::vector<std::uint8_t> body = encodeBody(asset, options, true);
    uLongf packed = compressBound(uLong(body.size()));
    std::vector<std::uint8_t> z(packed);
    if (body.size() > 0xffffffffu || compress2(z.data(), &packed, body.data(), uLong(body.size()), 6) != Z_OK)
    {
        OSG_WARN << "osgRelief: deflate failed on " << body.size() << " bytes; the asset is written uncompressed (version 2)" << std::endl;
        return encodeBody(asset, options, false);
    }
    Writer w;
    w.bytes(kMagic, 8);
    w.u32(kReliefAssetVersion);
    const std::size_t c = w.begin("DEFL");
    w.u32(std::uint32_t(body.size()));
    w.bytes(z.data(), packed);
    w.end(c);
    return std::move(w.out);
}

namespace {

// The reader of one .relief file's bytes: the file header, then chunk by chunk (each kind its
// own step), then the checks that need the whole file. Every failure names the file, the chunk
// (and view) and the field. headerOnly: stop at the asset header, skipping (but bounding) the
// chunks before it, and check neither the views nor the checksum.
struct AssetParser
{
    const std::uint8_t* data;
    std::size_t size;
    const std::string& name;
    bool headerOnly;
    std::string& error;

    std::uint32_t version = 0;
    ReliefAsset asset;
    bool quantized = false, heights16 = false, normals8 = false, haveAsset = false, haveEnd = false, haveMaterials = false;
    bool filtered = false; ///< version 3: the parts' texel arrays are filtered (kFiltered)
    bool inner = false;    ///< parsing the inflated content of a version 3 or 4 file
    std::uint32_t outer = 0; ///< then: the version of the file around it
    struct Parts
    {
        bool view = false, heights = false, normals = false, radius = false, color = false, surface = false, vertexColor = false,
             materialIndex = false, carve = false, cover = false, vertexNormals = false;
        std::uint32_t flags = 0;
    };
    std::vector<Parts> seen;

    AssetParser(const std::uint8_t* d, std::size_t n, const std::string& fileName, bool onlyHeader, std::string& err)
        : data(d), size(n), name(fileName), headerOnly(onlyHeader), error(err)
    {}

    bool fail(const std::string& what)
    {
        error = name + ": " + what;
        return false;
    }

    bool run(ReliefAsset& result)
    {
        if (!fileHeader()) return false;
        if (version >= kVersionDeflated && !inner) return deflated(result);
        if (inner && version != outer)
            return fail("deflated content (DEFL): its header says version " + std::to_string(version) + ", expected " +
                        std::to_string(outer));
        std::size_t at = 12;
        while (at < size)
        {
            if (size - at < 8)
                return fail("chunk at offset " + std::to_string(at) + ": truncated chunk header (" + std::to_string(size - at) + " bytes)");
            char tagc[5] = {char(data[at]), char(data[at + 1]), char(data[at + 2]), char(data[at + 3]), 0};
            std::string tag = tagc;
            for (char& ch : tag)
                if (ch < 32 || ch > 126) ch = '?';
            const std::uint32_t len = std::uint32_t(data[at + 4]) | std::uint32_t(data[at + 5]) << 8 | std::uint32_t(data[at + 6]) << 16 |
                std::uint32_t(data[at + 7]) << 24;
            if (len > size - at - 8)
                return fail("chunk '" + tag + "' at offset " + std::to_string(at) + ": length " + std::to_string(len) +
                            " runs past the end of the file (" + std::to_string(size) + " bytes): the file is truncated");
            if (headerOnly && tag != "ASET")
            {
                at += 8 + len;
                continue;
            }
            Reader r{data + at + 8, len, 0, std::string(), std::string()};
            std::vector<std::uint8_t> unfiltered;
            PartLayout layout;
            if (filtered && len >= 4)
            {
                // A part whose array has the size its view's header gives is unfiltered here;
                // any other is left for viewPart to refuse with the sizes.
                const std::uint32_t index = std::uint32_t(data[at + 8]) | std::uint32_t(data[at + 9]) << 8 |
                    std::uint32_t(data[at + 10]) << 16 | std::uint32_t(data[at + 11]) << 24;
                const int depthSize = quantized ? 1 : heights16 ? 2 : 4;
                if (index < asset.views.size() && partLayout(tag, asset.views[index], depthSize, normals8 ? 1 : 4, layout) &&
                    len - 4 == layout.bytes())
                {
                    unfiltered.assign(data + at + 8, data + at + 8 + len);
                    filterTexels(unfiltered.data() + 4, layout.w, layout.h, layout.comps, layout.size, false);
                    r.p = unfiltered.data();
                }
            }
            if (tag == "END ")
            {
                if (!endChunk(r, at, len)) return false;
                break;
            }
            if (tag == "ASET")
            {
                if (!assetHeader(r)) return false;
                if (headerOnly)
                {
                    result = std::move(asset);
                    error.clear();
                    return true;
                }
            }
            else if (tag == "MATL" && version >= 2)
            {
                if (!materials(r)) return false;
            }
            else if (tag == "LITE" && version >= kVersionLights)
            {
                if (!lights(r)) return false;
            }
            else if (tag == "VIEW" || tag == "HGHT" || tag == "NORM" || tag == "RADI" || tag == "COLR" ||
                     (version >= 2 && (tag == "SURF" || tag == "VCOL" || tag == "MIDX")) || (version >= kVersionCarve && tag == "CARV") ||
                     (version >= kVersionCover && tag == "COVR") || (version >= kVersionVertexNormals && tag == "VNRM"))
            {
                r.field = "chunk '" + tag + "'";
                const std::uint32_t index = r.u32("view index");
                if (!r.error.empty()) return fail(r.error);
                if (!(tag == "VIEW" ? viewHeader(r, index) : viewPart(r, tag, index))) return false;
            }
            else return fail("chunk '" + tag + "' at offset " + std::to_string(at) + ": unknown in version " + std::to_string(version));
            at += 8 + len;
        }
        if (!complete()) return false;
        result = std::move(asset);
        error.clear();
        return true;
    }

    // The magic and the version.
    bool fileHeader()
    {
        if (size < 12) return fail("header: the file is " + std::to_string(size) + " bytes, too short for a .relief header (12 bytes)");
        if (std::memcmp(data, kMagic, 8) != 0) return fail("header: not a .relief file (its first 8 bytes are not \"OSGRLF\\r\\n\")");
        version = std::uint32_t(data[8]) | std::uint32_t(data[9]) << 8 | std::uint32_t(data[10]) << 16 | std::uint32_t(data[11]) << 24;
        if (version < 1 || version > kReliefAssetVersion)
            return fail("header: version " + std::to_string(version) + " is not supported (this library reads versions 1 to " +
                        std::to_string(kReliefAssetVersion) + ")");

        return true;
    }

    // Version 3: one DEFL chunk, inflated (in steps, never past the size it declares nor past
    // what deflate can give from its bytes), then parsed as the file it holds. With headerOnly
    // as much as inflates is parsed: a damaged stream still gives its header.
    bool deflated(ReliefAsset& result)
    {
        const std::size_t at = 12;
        if (size - at < 12 || std::memcmp(data + at, "DEFL", 4) != 0)
            return fail("chunk at offset 12: a version " + std::to_string(version) + " file holds one deflated chunk (DEFL), not this");
        const std::uint32_t len = std::uint32_t(data[at + 4]) | std::uint32_t(data[at + 5]) << 8 | std::uint32_t(data[at + 6]) << 16 |
            std::uint32_t(data[at + 7]) << 24;
        const std::size_t avail = std::min<std::size_t>(len, size - at - 8);
        if (!headerOnly && len > avail)
            return fail("chunk 'DEFL' at offset 12: length " + std::to_string(len) + " runs past the end of the file (" +
                        std::to_string(size) + " bytes): the file is truncated");
        if (!headerOnly && at + 8 + len != size)
            return fail("chunk 'DEFL': " + std::to_string(size - at - 8 - len) + " bytes after it (a version " + std::to_string(version) + " file ends with it)");
        if (avail < 4) return fail("chunk 'DEFL': " + std::to_string(avail) + " bytes, too short for its inflated size");
        const std::uint8_t* p = data + at + 8;
        std::uint64_t declared = std::uint64_t(p[0]) | std::uint64_t(p[1]) << 8 | std::uint64_t(p[2]) << 16 | std::uint64_t(p[3]) << 24;
        const std::uint64_t streamBytes = avail - 4;
        // Deflate gives at most 1032 bytes per byte of stream (its longest match per bit pair).
        const std::uint64_t most = 1032 * streamBytes + 64;
        if (headerOnly) declared = std::min(declared, most);
        else if (declared < 12 || declared > most)
            return fail("chunk 'DEFL': inflated size " + std::to_string(declared) + " from " + std::to_string(streamBytes) +
                        " deflated bytes is impossible");
        std::vector<std::uint8_t> out(std::size_t(std::min<std::uint64_t>(declared, std::uint64_t(1) << 20)));
        z_stream z{};
        if (inflateInit(&z) != Z_OK) return fail("chunk 'DEFL': zlib's inflateInit failed");
        z.next_in = const_cast<Bytef*>(p + 4);
        z.avail_in = uInt(streamBytes);
        std::size_t got = 0;
        int rc = Z_OK;
        while (true)
        {
            z.next_out = out.data() + got;
            z.avail_out = uInt(out.size() - got);
            rc = inflate(&z, Z_NO_FLUSH);
            got = out.size() - z.avail_out;
            if (rc == Z_STREAM_END || (rc != Z_OK && rc != Z_BUF_ERROR)) break;
            if (got < out.size())
            {
                if (z.avail_in == 0) break; // the stream ended early
                continue;
            }
            if (out.size() >= declared)
            {
                // Full but the stream goes on: more than it declares.
                rc = Z_DATA_ERROR;
                break;
            }
            out.resize(std::size_t(std::min<std::uint64_t>(declared, std::uint64_t(out.size()) * 2)));
        }
        const char* zmsg = z.msg;
        const std::size_t leftIn = z.avail_in;
        inflateEnd(&z);
        out.resize(got);
        if (!headerOnly)
        {
            if (rc != Z_STREAM_END)
                return fail("chunk 'DEFL': the deflated stream is damaged after " + std::to_string(got) + " inflated bytes (" +
                            (zmsg ? zmsg : got < declared ? "it ends early" : "it runs past its declared size") + "): the file is corrupt");
            if (got != declared || leftIn != 0)
                return fail("chunk 'DEFL': inflates to " + std::to_string(got) + " bytes with " + std::to_string(leftIn) +
                            " stream bytes left over, but declares " + std::to_string(declared) + ": the file is corrupt");
        }
        AssetParser content(out.data(), out.size(), name, headerOnly, error);
        content.inner = true;
        content.outer = version;
        return content.run(result);
    }

    // END: the checksum of everything before it, and nothing after it.
    bool endChunk(Reader& r, std::size_t at, std::uint32_t len)
    {
        r.field = "checksum (END)";
        const std::uint32_t stored = r.u32("CRC-32");
        r.done();
        if (!r.error.empty()) return fail(r.error);
        const std::uint32_t actual = crc32(data, at);
        if (stored != actual)
        {
            std::ostringstream s;
            s << "checksum (END): stored 0x" << std::hex << stored << " but the content gives 0x" << actual << ": the file is corrupt";
            return fail(s.str());
        }
        if (at + 8 + len != size) return fail("checksum (END): " + std::to_string(size - at - 8 - len) + " bytes after the end chunk");
        haveEnd = true;
        return true;
    }

    // ASET: flags, source path, bounds, methods.
    bool assetHeader(Reader& r)
    {
        r.field = "asset header (ASET)";
        if (haveAsset) return fail("asset header (ASET): appears twice");
        haveAsset = true;
        const std::uint32_t flags = r.u32("flags");
        // Each version knows its predecessor's flags and those it adds.
        const std::uint32_t known = kQuantized | (version >= 2 ? kIntersection | kHeights16 | kNormals8 : 0u) |
            (version >= kVersionDeflated ? kFiltered : 0u) | (version >= kVersionBehindGlass ? kBehindGlass : 0u) |
            (version >= kVersionVertexNormals ? kNormalsChecked : 0u) | (version >= kVersionZeroNormals ? kZeroNormals : 0u) |
            (version >= kVersionPartition ? kPartition : 0u);
        if (flags & ~known)
            r.fail("unknown flags 0x" + std::to_string(flags));
        else if ((flags & kQuantized) && (flags & (kHeights16 | kNormals8)))
            r.fail("flags 0x" + std::to_string(flags) + " ask for 8-bit and 16-bit heights at once");
        else if ((flags & kPartition) && (flags & (kIntersection | kBehindGlass)))
            r.fail("flags 0x" + std::to_string(flags) +
                   " ask for a partition (bit 8) with a depth hull or its see-through views (bits 1, 5)");
        else if ((flags & kBehindGlass) && !(flags & kIntersection))
            r.fail("flags 0x" + std::to_string(flags) + " ask for see-through views (bit 5) in a layout that is not a depth hull (bit 1)");
        quantized = flags & kQuantized;
        heights16 = flags & kHeights16;
        normals8 = quantized || (flags & kNormals8);
        filtered = flags & kFiltered;
        asset.combine = flags & kIntersection ? ReliefAsset::Combine::Intersection
            : flags & kPartition              ? ReliefAsset::Combine::Partition
                                              : ReliefAsset::Combine::Union;
        asset.seeThrough = flags & kBehindGlass;
        asset.vertexNormalsChecked = flags & kNormalsChecked;
        asset.zeroNormalCode = flags & kZeroNormals;
        const std::uint32_t n = r.u32("source length");
        if (n > kMaxSource) r.fail("source path is " + std::to_string(n) + " bytes, more than " + std::to_string(kMaxSource));
        if (r.need(n, "source path"))
        {
            asset.source.assign(reinterpret_cast<const char*>(r.p + r.at), n);
            r.at += n;
            if (asset.source.find('\0') != std::string::npos) r.fail("source path contains a NUL byte");
        }
        for (int k = 0; k < 3; ++k) asset.boundsMin[k] = r.f64("bounds min");
        for (int k = 0; k < 3; ++k) asset.boundsMax[k] = r.f64("bounds max");
        for (int k = 0; k < 3 && r.error.empty(); ++k)
            if (!std::isfinite(asset.boundsMin[k]) || !std::isfinite(asset.boundsMax[k]) || asset.boundsMin[k] > asset.boundsMax[k])
                r.fail("bounds axis " + std::to_string(k) + " is [" + num(asset.boundsMin[k]) + ", " + num(asset.boundsMax[k]) +
                       "], expected finite min <= max");
        const std::uint32_t m = r.u32("method count");
        if (m > 5) r.fail("method count " + std::to_string(m) + " is more than the 5 methods there are");
        for (std::uint32_t k = 0; k < m && r.error.empty(); ++k)
        {
            const std::uint8_t v = r.u8("method");
            if (v > std::uint8_t(Method::MaxMip)) r.fail("method " + std::to_string(k) + " has unknown code " + std::to_string(v));
            else asset.methods.push_back(Method(v));
        }
        if (asset.combine == ReliefAsset::Combine::Partition)
        {
            for (int k = 0; k < 3; ++k) asset.partitionMin[k] = r.f64("partition box min");
            for (int k = 0; k < 3; ++k) asset.partitionMax[k] = r.f64("partition box max");
        }
        r.done();
        return r.error.empty() || fail(r.error);
    }

    // LITE (version 6): the mesh's own light sources.
    bool lights(Reader& r)
    {
        r.field = "lights (LITE)";
        if (!asset.lights.empty()) return fail("lights (LITE): appears twice");
        const std::uint32_t n = r.u32("count");
        if (r.error.empty() && (n < 1 || n > kMaxLights))
            r.fail("count " + std::to_string(n) + " is out of range [1, " + std::to_string(kMaxLights) + "]");
        for (std::uint32_t k = 0; k < n && r.error.empty(); ++k)
        {
            ReliefLight l;
            l.number = r.u8("number");
            for (glm::vec4* v : {&l.ambient, &l.diffuse, &l.specular})
                for (int c = 0; c < 4; ++c) (*v)[c] = r.f32("colour");
            for (int c = 0; c < 4; ++c) l.position[c] = r.f64("position");
            for (int c = 0; c < 3; ++c) l.direction[c] = r.f32("direction");
            for (float* x : {&l.constantAttenuation, &l.linearAttenuation, &l.quadraticAttenuation, &l.spotExponent, &l.spotCutoff})
                *x = r.f32("attenuation and spot");
            if (!r.error.empty()) break;
            const std::string bad = reliefLightProblem(l);
            if (!bad.empty()) r.fail("light " + std::to_string(k) + ": " + bad);
            for (const ReliefLight& o : asset.lights)
                if (r.error.empty() && o.number == l.number) r.fail("light " + std::to_string(k) + ": number " + std::to_string(l.number) + " appears twice");
            asset.lights.push_back(l);
        }
        r.done();
        return r.error.empty() || fail(r.error);
    }

    // MATL (version 2): the materials the views' texels name.
    bool materials(Reader& r)
    {
        r.field = "materials (MATL)";
        if (haveMaterials) return fail("materials (MATL): appears twice");
        haveMaterials = true;
        const std::uint32_t n = r.u32("count");
        if (n < 1 || n > kMaxMaterials)
            r.fail("count " + std::to_string(n) + " is out of range [1, " + std::to_string(kMaxMaterials) + "]");
        for (std::uint32_t k = 0; k < n && r.error.empty(); ++k)
        {
            ReliefMaterial m;
            const std::uint8_t inherit = r.u8("inherit"), mode = r.u8("colour mode"), lighting = r.u8("lighting"),
                               texture = r.u8("texture");
            const std::uint8_t flags = r.u8("flags");
            const std::string which = "material " + std::to_string(k) + " ";
            if (inherit > 1) r.fail(which + "inherit is " + std::to_string(inherit) + ", expected 0 or 1");
            else if (mode > std::uint8_t(ReliefMaterial::ColorMode::AmbientAndDiffuse))
                r.fail(which + "colour mode " + std::to_string(mode) + " is unknown (0 to 5)");
            else if (lighting > std::uint8_t(ReliefMaterial::Lighting::Off))
                r.fail(which + "lighting " + std::to_string(lighting) + " is unknown (0 to 2)");
            else if (texture > std::uint8_t(ReliefMaterial::Texture::Add))
                r.fail(which + "texture " + std::to_string(texture) + " is unknown (0 to 5)");
            else if (flags > (version >= kVersionLights ? 3 : 1))
                r.fail(which + "flags " + std::to_string(flags) + " are unknown in version " + std::to_string(version) +
                       (version >= kVersionLights ? " (bits 0 and 1 only)" : " (bit 0 only)"));
            m.blend = flags & 1;
            m.hidden = (flags & 2) != 0;
            m.inherit = inherit == 1;
            m.colorMode = ReliefMaterial::ColorMode(mode);
            m.lighting = ReliefMaterial::Lighting(lighting);
            m.texture = ReliefMaterial::Texture(texture);
            for (int f = 0; f < 2 && r.error.empty(); ++f)
            {
                const char* names[4] = {"emission", "ambient", "diffuse", "specular"};
                glm::vec4* terms[4] = {&m.emission[f], &m.ambient[f], &m.diffuse[f], &m.specular[f]};
                for (int t = 0; t < 4; ++t)
                    for (int c = 0; c < 4; ++c)
                    {
                        const float x = r.f32(names[t]);
                        if (r.error.empty() && !(x >= -16.0f && x <= 16.0f))
                            r.fail(which + (f ? "back " : "front ") + names[t] + " component " + std::to_string(c) + " is " + num(x) +
                                   ", expected a finite value in [-16, 16]");
                        (*terms[t])[c] = x;
                    }
                m.shininess[f] = r.f32("shininess");
                if (r.error.empty() && !(m.shininess[f] >= 0.0f && m.shininess[f] <= 128.0f))
                    r.fail(which + "shininess " + num(m.shininess[f]) + " is out of range [0, 128]");
            }
            for (int c = 0; c < 4 && r.error.empty(); ++c)
            {
                m.vertexColor[c] = r.f32("vertex colour");
                if (r.error.empty() && !(m.vertexColor[c] >= -16.0f && m.vertexColor[c] <= 16.0f))
                    r.fail(which + "vertex colour component " + std::to_string(c) + " is " + num(m.vertexColor[c]) +
                           ", expected a finite value in [-16, 16]");
            }
            asset.materials.push_back(m);
        }
        r.done();
        if (!r.error.empty()) return fail(r.error);
        return true;
    }

    // VIEW: a view's projection, sizes and the parts that follow it.
    bool viewHeader(Reader& r, std::uint32_t index)
    {
        r.field = viewField(index, "header (VIEW)");
        if (index != asset.views.size())
            return fail(r.field + ": views must come in order, expected index " + std::to_string(asset.views.size()));
        ReliefView v;
        const std::uint32_t kind = r.u32("kind");
        if (kind > 1) r.fail("kind " + std::to_string(kind) + " is neither 0 (orthographic) nor 1 (perspective)");
        v.kind = kind == 0 ? ReliefProjection::Kind::Orthographic : ReliefProjection::Kind::Perspective;
        for (int col = 0; col < 4; ++col)
            for (int row = 0; row < 4; ++row) v.worldToNormalized[col][row] = r.f64("matrix");
        const std::uint32_t w = r.u32("width"), h = r.u32("height");
        v.texelSize = r.f64("texel size");
        v.maxDiscrepancy = r.f64("max discrepancy");
        v.radiusEpsilon = r.f64("radius epsilon");
        v.inset = r.f64("inset");
        const std::uint32_t parts = r.u32("parts");
        const std::uint32_t cw = r.u32("colour width"), ch = r.u32("colour height");
        const std::uint32_t nw = version >= 2 ? r.u32("normal width") : 0u, nh = version >= 2 ? r.u32("normal height") : 0u;
        r.done();
        if (r.error.empty())
        {
            bool finiteMatrix = true;
            for (int col = 0; col < 4; ++col)
                for (int row = 0; row < 4; ++row) finiteMatrix = finiteMatrix && std::isfinite(v.worldToNormalized[col][row]);
            const double det = finiteMatrix ? glm::determinant(v.worldToNormalized) : 0.0;
            if (!finiteMatrix || !(std::fabs(det) > 1e-300) || !std::isfinite(det))
                r.fail("world-to-normalized matrix is not finite and invertible");
            else if (w < 1 || h < 1 || w > kMaxSize || h > kMaxSize)
                r.fail("size " + std::to_string(w) + "x" + std::to_string(h) + " is out of range [1, " + std::to_string(kMaxSize) + "]");
            else if (parts &
                     ~(version == 1 ? kHasNormals | kHasRadius | kHasColor
                                    : kHasNormals | kHasRadius | kHasColor | kHasSurface | kHasVertexColor | kHasMaterialIndex |
                                          (version >= kVersionCarve ? kHasCarve : 0u) | (version >= kVersionCover ? kHasCover : 0u) |
                                          (version >= kVersionVertexNormals ? kHasVertexNormals : 0u)))
                r.fail("unknown parts 0x" + std::to_string(parts));
            else if ((parts & (kHasVertexColor | kHasMaterialIndex | kHasVertexNormals)) && !(parts & kHasColor))
                r.fail("vertex colour, material index or vertex normals without the colour part");
            else if ((parts & kHasVertexColor) && (parts & kHasMaterialIndex))
                r.fail("both vertex colour and material index (at most one)");
            else if ((parts & kHasColor) && (cw < 1 || ch < 1 || cw > kMaxSize || ch > kMaxSize))
                r.fail("colour size " + std::to_string(cw) + "x" + std::to_string(ch) + " is out of range [1, " + std::to_string(kMaxSize) +
                       "]");
            else if (!(parts & kHasColor) && (cw || ch)) r.fail("colour size given but no colour part");
            else if ((nw == 0) != (nh == 0) || nw > kMaxSize || nh > kMaxSize)
                r.fail("normal size " + std::to_string(nw) + "x" + std::to_string(nh) + " is neither 0x0 (the height size) nor in [1, " +
                       std::to_string(kMaxSize) + "]");
            else if (!std::isfinite(v.texelSize) || v.texelSize < 0.0)
                r.fail("texel size " + num(v.texelSize) + " is not a finite value >= 0");
            else if (!std::isfinite(v.maxDiscrepancy) || v.maxDiscrepancy < 0.0)
                r.fail("max discrepancy " + num(v.maxDiscrepancy) + " is not a finite value >= 0");
            else if (!(v.radiusEpsilon >= 0.0 && v.radiusEpsilon <= 1.0))
                r.fail("radius epsilon " + num(v.radiusEpsilon) + " is out of range [0, 1]");
            else if (!(v.inset >= 0.0 && v.inset < 0.5)) r.fail("inset " + num(v.inset) + " is out of range [0, 0.5)");
        }
        if (!r.error.empty()) return fail(r.error);
        v.heights = Heightfield(int(w), int(h));
        v.colorWidth = int(cw);
        v.colorHeight = int(ch);
        v.normalWidth = int(nw);
        v.normalHeight = int(nh);
        asset.views.push_back(std::move(v));
        Parts ps;
        ps.view = true;
        ps.flags = parts;
        seen.push_back(ps);
        return true;
    }

    // Claims one part of a view: names the field for the messages, and fails where the view's
    // header does not list the part (`listed` 0: always there) or it came before.
    bool claim(Reader& r, std::uint32_t index, Parts& ps, bool Parts::*part, std::uint32_t listed, const char* field, const char* what)
    {
        r.field = viewField(index, field);
        if (listed && !(ps.flags & listed)) return fail(r.field + ": present but the view header lists no " + what);
        if (ps.*part) return fail(r.field + ": appears twice");
        ps.*part = true;
        return true;
    }

    // HGHT, NORM, RADI, SURF, MIDX, VCOL, COLR: one part of a view declared before it.
    bool viewPart(Reader& r, const std::string& tag, std::uint32_t index)
    {
        if (index >= asset.views.size())
            return fail("chunk '" + tag + "': view index " + std::to_string(index) + " has no VIEW chunk before it");
        ReliefView& v = asset.views[index];
        Parts& ps = seen[index];
        const std::size_t texels = v.heights.size();
        const int nw = v.normalWidth ? v.normalWidth : v.heights.width(), nh = v.normalHeight ? v.normalHeight : v.heights.height();
        const std::size_t normalTexels = std::size_t(nw) * nh;
        const std::size_t depthSize = quantized ? 1 : heights16 ? 2 : 4;
        const char* depthName = quantized ? "unorm8" : heights16 ? "unorm16" : "float32";
        auto readDepth = [&](const char* what) {
            return quantized ? r.u8(what) / 255.0f : heights16 ? float(r.u16(what) / 65535.0) : r.f32(what);
        };
        auto expectSized = [&](std::size_t bytes, int ww, int hh, const char* what) {
            if (r.n - r.at != bytes)
            {
                std::ostringstream s;
                s << (r.n - r.at) << " bytes, expected " << bytes << " for " << ww << "x" << hh << " " << what;
                r.fail(s.str());
                return false;
            }
            return true;
        };
        auto expect = [&](std::size_t bytes, const char* what) { return expectSized(bytes, v.heights.width(), v.heights.height(), what); };
        if (tag == "HGHT")
        {
            if (!claim(r, index, ps, &Parts::heights, 0, "heights (HGHT)", "")) return false;
            if (expect(texels * depthSize, depthName))
                for (int j = 0; j < v.heights.height() && r.error.empty(); ++j)
                    for (int i = 0; i < v.heights.width() && r.error.empty(); ++i)
                    {
                        const float h = readDepth("height");
                        if (!std::isfinite(h) || h < 0.0f || h > 1.0f)
                            r.fail("texel (" + std::to_string(i) + ", " + std::to_string(j) + ") is " + num(h) +
                                   ", expected a finite value in [0, 1]");
                        v.heights.at(i, j) = h;
                    }
        }
        else if (tag == "NORM")
        {
            if (!claim(r, index, ps, &Parts::normals, kHasNormals, "normals (NORM)", "normals")) return false;
            if (expectSized(normalTexels * 3 * (normals8 ? 1 : 4), nw, nh, normals8 ? "snorm8 x3" : "float32 x3"))
            {
                v.normals.resize(normalTexels);
                for (std::size_t t = 0; t < normalTexels && r.error.empty(); ++t)
                {
                    for (int k = 0; k < 3; ++k)
                        v.normals[t][k] = normals8 ? std::max(-1.0f, float(std::int8_t(r.u8("normal"))) / 127.0f) : r.f32("normal");
                    const float len2 = v.normals[t].x * v.normals[t].x + v.normals[t].y * v.normals[t].y + v.normals[t].z * v.normals[t].z;
                    if (!std::isfinite(len2) || len2 > 16.0f)
                        r.fail("texel " + std::to_string(t) + " has a normal of squared length " + num(len2) + ", expected at most 16");
                }
            }
        }
        else if (tag == "RADI")
        {
            if (!claim(r, index, ps, &Parts::radius, kHasRadius, "safety radius (RADI)", "safety radius")) return false;
            if (expect(texels, "u8"))
            {
                v.radius.assign(r.p + r.at, r.p + r.n);
                r.at = r.n;
            }
        }
        else if (tag == "SURF")
        {
            if (!claim(r, index, ps, &Parts::surface, kHasSurface, "surface (SURF)", "surface")) return false;
            if (expectSized(normalTexels * depthSize, nw, nh, depthName))
            {
                v.surface.resize(normalTexels);
                for (std::size_t t = 0; t < normalTexels && r.error.empty(); ++t)
                {
                    const float h = readDepth("surface");
                    if (!std::isfinite(h) || h < 0.0f || h > 1.0f)
                        r.fail("texel " + std::to_string(t) + " is " + num(h) + ", expected a finite value in [0, 1]");
                    v.surface[t] = h;
                }
            }
        }
        else if (tag == "CARV")
        {
            if (!claim(r, index, ps, &Parts::carve, kHasCarve, "carve (CARV)", "carve")) return false;
            if (expect(texels, "u8"))
            {
                v.carve.assign(r.p + r.at, r.p + r.n);
                r.at = r.n;
            }
        }
        else if (tag == "COVR")
        {
            if (!claim(r, index, ps, &Parts::cover, kHasCover, "cover (COVR)", "cover")) return false;
            if (expect(texels * 2, "u16"))
            {
                v.cover.resize(texels);
                for (std::size_t t = 0; t < texels && r.error.empty(); ++t) v.cover[t] = r.u16("cover");
            }
        }
        else if (tag == "VNRM")
        {
            if (!claim(r, index, ps, &Parts::vertexNormals, kHasVertexNormals, "vertex normals (VNRM)", "vertex normals")) return false;
            if (expectSized(std::size_t(v.colorWidth) * v.colorHeight * 8, v.colorWidth, v.colorHeight, "u8 x8"))
            {
                v.vertexNormals.assign(r.p + r.at, r.p + r.n);
                r.at = r.n;
            }
        }
        else if (tag == "MIDX")
        {
            if (!claim(r, index, ps, &Parts::materialIndex, kHasMaterialIndex, "material index (MIDX)", "material index")) return false;
            if (expectSized(std::size_t(v.colorWidth) * v.colorHeight, v.colorWidth, v.colorHeight, "u8"))
            {
                v.materialIndex.assign(r.p + r.at, r.p + r.n);
                r.at = r.n;
            }
        }
        else if (tag == "VCOL")
        {
            if (!claim(r, index, ps, &Parts::vertexColor, kHasVertexColor, "vertex colour (VCOL)", "vertex colour")) return false;
            if (expectSized(std::size_t(v.colorWidth) * v.colorHeight * 4, v.colorWidth, v.colorHeight, "RGBA8"))
            {
                v.vertexColorIndex.assign(r.p + r.at, r.p + r.n);
                r.at = r.n;
            }
        }
        else
        {
            if (!claim(r, index, ps, &Parts::color, kHasColor, "colour (COLR)", "colour")) return false;
            if (expectSized(std::size_t(v.colorWidth) * v.colorHeight * 4, v.colorWidth, v.colorHeight, "RGBA8"))
            {
                v.colorRGBA.assign(r.p + r.at, r.p + r.n);
                r.at = r.n;
            }
        }
        r.done();
        if (!r.error.empty()) return fail(r.error);
        return true;
    }

    // After the last chunk: what the header promised is all there, and the views fit together.
    bool complete()
    {
        if (!haveEnd) return fail("end (END): missing: the file is truncated");
        if (!haveAsset) return fail("asset header (ASET): missing");
        if (asset.seeThrough && (asset.views.size() < 2 || asset.views.size() % 2 != 0))
            return fail("asset header (ASET): flag bit 5 says the second half of the views is the see-through views, but there are " +
                        std::to_string(asset.views.size()) + " views (an even number, at least 2, expected)");
        bool robust = std::find(asset.methods.begin(), asset.methods.end(), Method::Robust) != asset.methods.end();
        for (std::size_t i = 0; i < seen.size(); ++i)
        {
            const Parts& ps = seen[i];
            const std::uint32_t index = std::uint32_t(i);
            if (!ps.heights) return fail(viewField(index, "heights (HGHT)") + ": missing");
            if ((ps.flags & kHasNormals) && !ps.normals) return fail(viewField(index, "normals (NORM)") + ": missing");
            if ((ps.flags & kHasRadius) && !ps.radius) return fail(viewField(index, "safety radius (RADI)") + ": missing");
            if ((ps.flags & kHasColor) && !ps.color) return fail(viewField(index, "colour (COLR)") + ": missing");
            if (robust && !ps.radius)
                return fail(viewField(index, "safety radius (RADI)") + ": missing, but the asset lists the robust method");
            if ((ps.flags & kHasSurface) && !ps.surface) return fail(viewField(index, "surface (SURF)") + ": missing");
            if ((ps.flags & kHasVertexColor) && !ps.vertexColor) return fail(viewField(index, "vertex colour (VCOL)") + ": missing");
            if ((ps.flags & kHasMaterialIndex) && !ps.materialIndex) return fail(viewField(index, "material index (MIDX)") + ": missing");
            if ((ps.flags & kHasCarve) && !ps.carve) return fail(viewField(index, "carve (CARV)") + ": missing");
            if ((ps.flags & kHasCover) && !ps.cover) return fail(viewField(index, "cover (COVR)") + ": missing");
            if ((ps.flags & kHasVertexNormals) && !ps.vertexNormals) return fail(viewField(index, "vertex normals (VNRM)") + ": missing");
            if ((ps.flags & kHasCover) && !(ps.flags & kHasCarve))
                return fail(viewField(index, "cover (COVR)") + ": present without a carve (CARV), which it goes with");
            for (std::uint8_t m : asset.views[i].materialIndex)
                if (m >= std::max<std::size_t>(1, asset.materials.size()))
                    return fail(viewField(index, "material index (MIDX)") + ": names material " + std::to_string(m) +
                                ", but the asset has " + std::to_string(asset.materials.size()) + " materials");
            if (ps.vertexColor)
            {
                const std::vector<std::uint8_t>& vc = asset.views[i].vertexColorIndex;
                for (std::size_t t = 3; t < vc.size(); t += 4)
                    if (vc[t] >= std::max<std::size_t>(1, asset.materials.size()))
                        return fail(viewField(index, "vertex colour (VCOL)") + ": texel " + std::to_string(t / 4) + " names material " +
                                    std::to_string(vc[t]) + ", but the asset has " + std::to_string(asset.materials.size()) + " materials");
            }
        }
        if (asset.combine == ReliefAsset::Combine::Intersection)
            for (std::size_t i = 0; i < asset.views.size(); ++i)
                if (asset.views[i].kind != ReliefProjection::Kind::Orthographic)
                    return fail(viewField(std::uint32_t(i), "header (VIEW)") + ": a depth hull's views must be orthographic");
        if (const std::string bad = partitionProblem(asset); !bad.empty()) return fail(bad);
        return true;
    }
};

bool parse(const std::uint8_t* data, std::size_t size, const std::string& name, bool headerOnly, ReliefAsset& result, std::string& error)
{
    AssetParser parser(data, size, name, headerOnly, error);
    return parser.run(result);
}

bool readFile(const std::string& path, std::vector<std::uint8_t>& bytes, std::string& error)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
    {
        error = path + ": cannot open: " + std::strerror(errno);
        return false;
    }
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad())
    {
        error = path + ": read failed: " + std::strerror(errno);
        return false;
    }
    return true;
}

}

bool parseReliefAsset(const std::uint8_t* data, std::size_t size, const std::string& name, ReliefAsset& asset, std::string& error)
{
    return parse(data, size, name, false, asset, error);
}

bool parseReliefAssetHeader(const std::uint8_t* data, std::size_t size, const std::string& name, ReliefAsset& asset, std::string& error)
{
    return parse(data, size, name, true, asset, error);
}

bool readReliefAsset(const std::string& path, ReliefAsset& asset, std::string& error)
{
    std::vector<std::uint8_t> bytes;
    return readFile(path, bytes, error) && parseReliefAsset(bytes.data(), bytes.size(), path, asset, error);
}

bool readReliefAssetHeader(const std::string& path, ReliefAsset& asset, std::string& error)
{
    std::vector<std::uint8_t> bytes;
    return readFile(path, bytes, error) && parseReliefAssetHeader(bytes.data(), bytes.size(), path, asset, error);
}

bool checkReliefAssetTarget(const std::string& path, std::string& error)
{
    namespace fs = std::filesystem;
    const fs::path p(path);
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != ".relief")
    {
        error = path +
            ": not a .relief name (a relief asset is written in its own format; convert it afterwards, "
            "e.g. osgconv x.relief x.osgt); nothing written";
        return false;
    }
    std::error_code ec;
    const fs::path dir = fs::absolute(p, ec).parent_path();
    if (!fs::is_directory(dir, ec))
    {
        error = path + ": its directory " + dir.string() + " does not exist; nothing written";
        return false;
    }
    if (::access(dir.c_str(), W_OK) != 0)
    {
        error = path + ": its directory " + dir.string() + " is not writable (" + std::strerror(errno) + "); nothing written";
        return false;
    }
    if (fs::exists(p, ec))
    {
        if (fs::is_directory(p, ec))
        {
            error = path + ": is a directory; nothing written";
            return false;
        }
        // Marked read-only (no write bit for anyone), or not writable by this user: root may
        // write anything, but a file someone marked read-only is not replaced without a word.
        const fs::perms perms = fs::status(p, ec).permissions();
        const fs::perms anyWrite = fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write;
        if ((perms & anyWrite) == fs::perms::none || ::access(path.c_str(), W_OK) != 0)
        {
            error = path + ": exists and is read-only; make it writable or remove it to replace it; nothing written";
            return false;
        }
    }
    return true;
}

std::string reliefLightProblem(const ReliefLight& l)
{
    if (l.number < 0 || l.number > 7) return "number " + std::to_string(l.number) + " is out of range [0, 7]";
    const char* names[3] = {"ambient", "diffuse", "specular"};
    const glm::vec4* terms[3] = {&l.ambient, &l.diffuse, &l.specular};
    for (int t = 0; t < 3; ++t)
        for (int c = 0; c < 4; ++c)
            if (!((*terms[t])[c] >= -16.0f && (*terms[t])[c] <= 16.0f))
                return std::string(names[t]) + " component " + std::to_string(c) + " is " + num((*terms[t])[c]) +
                       ", expected a finite value in [-16, 16]";
    for (int c = 0; c < 4; ++c)
        if (!std::isfinite(l.position[c])) return "position component " + std::to_string(c) + " is " + num(l.position[c]) + ", not finite";
    for (int c = 0; c < 3; ++c)
        if (!std::isfinite(l.direction[c])) return "direction component " + std::to_string(c) + " is " + num(l.direction[c]) + ", not finite";
    const char* att[3] = {"constant", "linear", "quadratic"};
    const float a[3] = {l.constantAttenuation, l.linearAttenuation, l.quadraticAttenuation};
    for (int k = 0; k < 3; ++k)
        if (!(a[k] >= 0.0f && a[k] <= 1e30f)) return std::string(att[k]) + " attenuation " + num(a[k]) + " is not a finite value >= 0";
    if (!(l.spotExponent >= 0.0f && l.spotExponent <= 128.0f)) return "spot exponent " + num(l.spotExponent) + " is out of range [0, 128]";
    if (!((l.spotCutoff >= 0.0f && l.spotCutoff <= 90.0f) || l.spotCutoff == 180.0f))
        return "spot cutoff " + num(l.spotCutoff) + " is neither in [0, 90] nor 180";
    return std::string();
}

int partitionFace(const ReliefView& view, std::string& error)
{
    if (view.kind != ReliefProjection::Kind::Orthographic)
    {
        error = "a partition's views must be orthographic";
        return -1;
    }
    // The direction the view looks from: w grows toward the face it is baked from.
    const glm::dvec3 out = glm::dvec3(glm::inverse(view.worldToNormalized) * glm::dvec4(0.0, 0.0, 1.0, 0.0));
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (std::fabs(out[a]) > std::fabs(out[axis])) axis = a;
    const double len = glm::length(out);
    if (!(len > 0.0) || !std::isfinite(len) || std::fabs(out[axis]) < (1.0 - 1e-9) * len)
    {
        error =
            "a partition's view must look along an axis (its depth axis is (" + num(out.x) + ", " + num(out.y) + ", " + num(out.z) + "))";
        return -1;
    }
    return 2 * axis + (out[axis] > 0.0 ? 0 : 1);
}

std::string partitionProblem(const ReliefAsset& asset)
{
    if (asset.combine != ReliefAsset::Combine::Partition) return std::string();
    if (asset.views.size() > 6)
        return "a partition of " + std::to_string(asset.views.size()) + " views, more than 6 (one per face of the box)";
    const glm::dvec3 e = asset.partitionMax - asset.partitionMin;
    const double big = std::max({std::fabs(e.x), std::fabs(e.y), std::fabs(e.z)});
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(asset.partitionMin[a]) || !std::isfinite(asset.partitionMax[a]) || !(e[a] > 1e-6 * big))
            return "the partition's box (" + num(asset.partitionMin.x) + ", " + num(asset.partitionMin.y) + ", " +
                num(asset.partitionMin.z) + ") to (" + num(asset.partitionMax.x) + ", " + num(asset.partitionMax.y) + ", " +
                num(asset.partitionMax.z) + ") is not a finite box of positive size";
    int seen = 0;
    for (std::size_t i = 0; i < asset.views.size(); ++i)
    {
        std::string why;
        const int f = partitionFace(asset.views[i], why);
        if (f < 0) return "view " + std::to_string(i) + ": " + why;
        if (seen & (1 << f)) return "view " + std::to_string(i) + ": a second view of face " + "+-"[f % 2] + std::string(1, "xyz"[f / 2]);
        seen |= 1 << f;
    }
    return std::string();
}

std::string seeThroughViewsProblem(const ReliefAsset& asset)
{
    if (asset.seeThrough && asset.combine != ReliefAsset::Combine::Intersection) return "see-through views in a layout that is not a depth hull";
    if (asset.seeThrough && (asset.views.size() < 2 || asset.views.size() % 2 != 0))
        return "see-through views: " + std::to_string(asset.views.size()) + " views, not an even number of at least 2 (the hull, then the same see-through)";
    return std::string();
}

std::string validateReliefAsset(const ReliefAsset& asset)
{
    if (const std::string bad = partitionProblem(asset); !bad.empty()) return bad;
    if (asset.materials.size() > kMaxMaterials)
        return std::to_string(asset.materials.size()) + " materials, more than " + std::to_string(kMaxMaterials);
    if (asset.lights.size() > kMaxLights) return std::to_string(asset.lights.size()) + " lights, more than " + std::to_string(kMaxLights);
    if (const std::string bad = seeThroughViewsProblem(asset); !bad.empty()) return bad;
    for (std::size_t k = 0; k < asset.lights.size(); ++k)
    {
        const std::string bad = reliefLightProblem(asset.lights[k]);
        if (!bad.empty()) return "light " + std::to_string(k) + ": " + bad;
        for (std::size_t j = 0; j < k; ++j)
            if (asset.lights[j].number == asset.lights[k].number)
                return "light " + std::to_string(k) + ": number " + std::to_string(asset.lights[k].number) + " appears twice";
    }
    for (std::size_t i = 0; i < asset.views.size(); ++i)
    {
        const ReliefView& v = asset.views[i];
        const std::string bad = v.heights.validate();
        auto refuse = [&](const std::string& what) { return "view " + std::to_string(i) + " " + what; };
        if (!bad.empty()) return refuse("heights: " + bad);
        const std::size_t normalTexels =
            v.normalWidth ? std::size_t(v.normalWidth) * std::size_t(std::max(0, v.normalHeight)) : v.heights.size();
        if ((v.normalWidth == 0) != (v.normalHeight == 0) || v.normalWidth < 0 || v.normalHeight < 0)
            return refuse("normal size " + std::to_string(v.normalWidth) + "x" + std::to_string(v.normalHeight) +
                          " is neither 0x0 nor positive");
        if (!v.normals.empty() && v.normals.size() != normalTexels)
            return refuse("normals: count " + std::to_string(v.normals.size()) + " differs from the normal texel count " +
                          std::to_string(normalTexels));
        if (!v.radius.empty() && v.radius.size() != v.heights.size())
            return refuse("safety radius: count " + std::to_string(v.radius.size()) + " differs from the texel count " +
                          std::to_string(v.heights.size()));
        if (!v.carve.empty() && v.carve.size() != v.heights.size())
            return refuse("carve: count " + std::to_string(v.carve.size()) + " differs from the texel count " +
                          std::to_string(v.heights.size()));
        if (!v.cover.empty() && v.cover.size() != v.heights.size())
            return refuse("cover: count " + std::to_string(v.cover.size()) + " differs from the texel count " +
                          std::to_string(v.heights.size()));
        if (!v.cover.empty() && v.carve.empty()) return refuse("cover: present without a carve (the imposter draws it only with one)");
        if (!v.surface.empty() && v.surface.size() != normalTexels)
            return refuse("surface: count " + std::to_string(v.surface.size()) + " differs from the normal texel count " +
                          std::to_string(normalTexels));
        for (std::size_t t = 3; t < v.vertexColorIndex.size(); t += 4)
            if (v.vertexColorIndex[t] >= std::max<std::size_t>(1, asset.materials.size()))
                return refuse("vertex colour: texel " + std::to_string(t / 4) + " names material " + std::to_string(v.vertexColorIndex[t]) +
                              " of " + std::to_string(asset.materials.size()));
        for (std::uint8_t m : v.materialIndex)
            if (m >= std::max<std::size_t>(1, asset.materials.size()))
                return refuse("material index: names material " + std::to_string(m) + " of " + std::to_string(asset.materials.size()));
        if (!v.materialIndex.empty() && v.materialIndex.size() * 4 != v.colorRGBA.size())
            return refuse("material index: " + std::to_string(v.materialIndex.size()) + " bytes, not one per colour texel");
        if (!v.materialIndex.empty() && !v.vertexColorIndex.empty()) return refuse("both vertex colour and material index (at most one)");
        if (!v.vertexNormals.empty() && v.vertexNormals.size() != v.colorRGBA.size() * 2)
            return refuse("vertex normals: " + std::to_string(v.vertexNormals.size()) + " bytes, not 8 per colour texel (" +
                          std::to_string(v.colorRGBA.size() / 4) + " texels)");
        if (!v.vertexColorIndex.empty() && v.vertexColorIndex.size() != v.colorRGBA.size())
            return refuse("vertex colour: " + std::to_string(v.vertexColorIndex.size()) + " bytes, not the colour's " +
                          std::to_string(v.colorRGBA.size()));
        if (!v.colorRGBA.empty() && v.colorRGBA.size() != std::size_t(v.colorWidth) * v.colorHeight * 4)
            return refuse("colour: " + std::to_string(v.colorRGBA.size()) + " bytes for " + std::to_string(v.colorWidth) + "x" +
                          std::to_string(v.colorHeight) + " RGBA");
    }
    return std::string();
}

bool writeReliefAsset(const ReliefAsset& asset, const std::string& path, const ReliefWriteOptions& options, std::string& error)
{
    if (!checkReliefAssetTarget(path, error)) return false;
    std::string bad = validateReliefAsset(asset);
    if (bad.empty() && !options.compress && asset.combine == ReliefAsset::Combine::Partition)
        bad = "a partition (the faces layout) needs version " + std::to_string(kVersionPartition) +
            "; ReliefWriteOptions::compress off writes version 2, which cannot hold it";
    if (!bad.empty())
    {
        error = path + ": " + bad + "; nothing written";
        OSG_WARN << "osgRelief: " << error << std::endl;
        return false;
    }
    const std::vector<std::uint8_t> bytes = encodeReliefAsset(asset, options);
    const std::string tmp = path + ".tmp." + std::to_string(::getpid());
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f)
    {
        error = tmp + ": cannot create: " + std::strerror(errno) + "; nothing written";
        return false;
    }
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    const int writeErrno = errno;
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed)
    {
        error = tmp + ": write failed: " + std::strerror(ok ? errno : writeErrno) + "; " + path + " left as it was";
        std::remove(tmp.c_str());
        return false;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
    {
        error = path + ": cannot replace it with " + tmp + ": " + std::strerror(errno);
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

}
