// The .relief asset: bit-exact round trip, atomic writes, and a clear error for every malformed file.
#include <osgRelief/ReliefAsset>
#include "Quantize.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <csignal>
#include <sys/resource.h>

using namespace osgRelief;
namespace fs = std::filesystem;

namespace {

ReliefAsset sampleAsset()
{
    ReliefAsset a;
    a.source = "meshes/car.glb";
    a.boundsMin = {-1.0, -2.0, 0.0};
    a.boundsMax = {1.0, 2.0, 1.5};
    a.methods = {Method::Robust, Method::MaxMip};
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int k = 0; k < 2; ++k)
    {
        ReliefView v;
        const ReliefProjection p = k == 0 ? ReliefProjection::box(a.boundsMin, a.boundsMax)
                                          : ReliefProjection::reverseFrustum({0, 0, 0}, {2, 0, 0}, {0, 4, 0}, {0, 0, 1}, 3.0, 1.5);
        v.kind = p.kind();
        v.worldToNormalized = p.worldToNormalized();
        v.heights = Heightfield(k == 0 ? 16 : 7, k == 0 ? 8 : 5);
        for (float& h : v.heights.data()) h = u(rng);
        for (std::size_t t = 0; t < v.heights.size(); ++t)
        {
            glm::vec3 n(u(rng) - 0.5f, u(rng) - 0.5f, u(rng));
            v.normals.push_back(n / std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z));
            v.radius.push_back(std::uint8_t(u(rng) * 255));
        }
        v.radiusEpsilon = 0.02;
        v.colorWidth = 2 * v.heights.width();
        v.colorHeight = 2 * v.heights.height();
        for (int b = 0; b < v.colorWidth * v.colorHeight * 4; ++b) v.colorRGBA.push_back(std::uint8_t(rng()));
        v.texelSize = 0.125;
        v.maxDiscrepancy = 0.01;
        a.views.push_back(std::move(v));
    }
    return a;
}

struct TempDir
{
    fs::path path;
    TempDir() : path(fs::temp_directory_path() / ("osgrelief_asset_" + std::to_string(::getpid())))
    {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() { fs::remove_all(path); }
};

// The chunks of an encoded file, to build broken ones: (offset, tag, length).
struct Chunk
{
    std::size_t at;
    std::string tag;
    std::uint32_t len;
};
std::vector<Chunk> chunks(const std::vector<std::uint8_t>& b)
{
    std::vector<Chunk> out;
    for (std::size_t at = 12; at + 8 <= b.size();)
    {
        std::uint32_t len;
        std::memcpy(&len, &b[at + 4], 4);
        out.push_back({at, std::string(reinterpret_cast<const char*>(&b[at]), 4), len});
        at += 8 + len;
    }
    return out;
}

// Recomputes the END chunk's checksum so the parser reaches the deeper checks.
void reseal(std::vector<std::uint8_t>& b)
{
    const std::vector<Chunk> cs = chunks(b);
    ASSERT_FALSE(cs.empty());
    const Chunk& end = cs.back();
    ASSERT_EQ(end.tag, "END ");
    // CRC-32 (IEEE), the same as the file's.
    std::uint32_t c = 0xffffffffu;
    for (std::size_t i = 0; i < end.at; ++i)
    {
        c ^= b[i];
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    c ^= 0xffffffffu;
    std::memcpy(&b[end.at + 8], &c, 4);
}

std::vector<std::uint8_t> without(std::vector<std::uint8_t> b, const std::string& tag, int nth = 0)
{
    for (const Chunk& c : chunks(b))
        if (c.tag == tag && nth-- == 0)
        {
            b.erase(b.begin() + c.at, b.begin() + c.at + 8 + c.len);
            break;
        }
    if (tag != "END ") reseal(b);
    return b;
}

// Version 2 (not deflated), 32-bit: the tests that cut chunks out of a file use it.
ReliefWriteOptions exact()
{
    ReliefWriteOptions o;
    o.float32 = true;
    o.compress = false;
    return o;
}

// The default storage, version 2 (not deflated).
ReliefWriteOptions plain()
{
    ReliefWriteOptions o;
    o.compress = false;
    return o;
}

// A depth hull asset of version 2's parts: materials, surfaces, normals at the colour
// resolution, vertex colours on one view and material indices on the other.
ReliefAsset hullAsset()
{
    ReliefAsset a;
    a.source = "chair.obj";
    a.boundsMin = {0.0, 0.0, 0.0};
    a.boundsMax = {1.0, 1.0, 2.0};
    a.methods = {Method::MaxMip};
    a.combine = ReliefAsset::Combine::Intersection;
    ReliefMaterial m0, m1;
    m1.inherit = false;
    m1.colorMode = ReliefMaterial::ColorMode::Diffuse;
    m1.lighting = ReliefMaterial::Lighting::On;
    m1.texture = ReliefMaterial::Texture::Modulate;
    m1.blend = true;
    m1.emission[0] = {0.5f, 0.25f, 0.0f, 1.0f};
    m1.specular[1] = {1.0f, 1.0f, 1.0f, 1.0f};
    m1.shininess[0] = 64.0f;
    m1.vertexColor = {0.2f, 0.4f, 0.6f, 0.8f};
    a.materials = {m0, m1};
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int k = 0; k < 2; ++k)
    {
        ReliefView v;
        v.worldToNormalized = ReliefProjection::box(a.boundsMin, a.boundsMax).worldToNormalized();
        v.heights = Heightfield(12, 10);
        for (float& h : v.heights.data()) h = u(rng);
        v.colorWidth = v.normalWidth = 6;
        v.colorHeight = v.normalHeight = 4;
        for (int t = 0; t < 24; ++t)
        {
            v.normals.push_back(glm::vec3(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f)); // not unit: as the mesh has them
            v.surface.push_back(u(rng));
            for (int c = 0; c < 4; ++c) v.colorRGBA.push_back(std::uint8_t(rng()));
            if (k == 0)
            {
                for (int c = 0; c < 3; ++c) v.vertexColorIndex.push_back(std::uint8_t(rng()));
                v.vertexColorIndex.push_back(std::uint8_t(t % 2));
            }
            else v.materialIndex.push_back(std::uint8_t(t % 2));
        }
        v.texelSize = 0.1;
        a.views.push_back(std::move(v));
    }
    return a;
}

// Version 1 bytes of an asset that has no version 2 parts: the version field, and VIEW chunks
// without the normal size.
std::vector<std::uint8_t> asVersion1(std::vector<std::uint8_t> b)
{
    b[8] = 1;
    for (bool changed = true; changed;)
    {
        changed = false;
        for (const Chunk& c : chunks(b))
            if (c.tag == "VIEW" && c.len == 4 + 4 + 128 + 8 + 32 + 12 + 8)
            {
                const std::uint32_t len = c.len - 8;
                std::memcpy(&b[c.at + 4], &len, 4);
                b.erase(b.begin() + std::ptrdiff_t(c.at + 8 + len), b.begin() + std::ptrdiff_t(c.at + 8 + c.len));
                changed = true;
                break;
            }
    }
    reseal(b);
    return b;
}

std::string parseError(const std::vector<std::uint8_t>& b)
{
    ReliefAsset a;
    std::string error;
    EXPECT_FALSE(parseReliefAsset(b.data(), b.size(), "x.relief", a, error));
    return error;
}

void expectSameLights(const ReliefAsset& a, const ReliefAsset& b)
{
    ASSERT_EQ(a.lights.size(), b.lights.size());
    for (std::size_t k = 0; k < a.lights.size(); ++k)
    {
        const ReliefLight &x = a.lights[k], &y = b.lights[k];
        EXPECT_TRUE(x.number == y.number && x.ambient == y.ambient && x.diffuse == y.diffuse && x.specular == y.specular &&
                    x.position == y.position && x.direction == y.direction && x.constantAttenuation == y.constantAttenuation &&
                    x.linearAttenuation == y.linearAttenuation && x.quadraticAttenuation == y.quadraticAttenuation &&
                    x.spotExponent == y.spotExponent && x.spotCutoff == y.spotCutoff)
            << "light " << k;
    }
}

void expectSame(const ReliefAsset& a, const ReliefAsset& b)
{
    EXPECT_EQ(a.source, b.source);
    EXPECT_EQ(a.boundsMin, b.boundsMin);
    EXPECT_EQ(a.boundsMax, b.boundsMax);
    EXPECT_EQ(a.methods, b.methods);
    ASSERT_EQ(a.views.size(), b.views.size());
    for (std::size_t i = 0; i < a.views.size(); ++i)
    {
        const ReliefView &x = a.views[i], &y = b.views[i];
        EXPECT_EQ(x.kind, y.kind);
        EXPECT_EQ(x.worldToNormalized, y.worldToNormalized);
        EXPECT_EQ(x.heights.width(), y.heights.width());
        EXPECT_EQ(x.heights.data(), y.heights.data());
        EXPECT_EQ(x.normals, y.normals);
        EXPECT_EQ(x.radius, y.radius);
        EXPECT_EQ(x.carve, y.carve);
        EXPECT_EQ(x.radiusEpsilon, y.radiusEpsilon);
        EXPECT_EQ(x.colorWidth, y.colorWidth);
        EXPECT_EQ(x.colorRGBA, y.colorRGBA);
        EXPECT_EQ(x.texelSize, y.texelSize);
        EXPECT_EQ(x.maxDiscrepancy, y.maxDiscrepancy);
    }
    expectSameLights(a, b);
}

}

TEST(ReliefAsset, RoundTripIsBitExact)
{
    TempDir dir;
    const ReliefAsset a = sampleAsset();
    const std::string path = (dir.path / "car.relief").string();
    std::string error;
    ASSERT_TRUE(writeReliefAsset(a, path, exact(), error)) << error;
    ReliefAsset b;
    ASSERT_TRUE(readReliefAsset(path, b, error)) << error;
    expectSame(a, b);
    EXPECT_EQ(encodeReliefAsset(a, exact()), encodeReliefAsset(b, exact()));
    // Nothing but the asset in the folder: the temporary file was renamed.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 1);
}

TEST(ReliefAsset, CompactByDefault16BitHeightsRoundedUpAnd8BitNormals)
{
    const ReliefAsset a = sampleAsset();
    const std::vector<std::uint8_t> compact = encodeReliefAsset(a), full = encodeReliefAsset(a, exact());
    EXPECT_LT(compact.size(), full.size());
    ReliefAsset b;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(compact.data(), compact.size(), "c.relief", b, error)) << error;
    for (std::size_t i = 0; i < a.views.size(); ++i)
    {
        for (std::size_t t = 0; t < a.views[i].heights.size(); ++t)
        {
            // Never below (a conservative surface stays above what it holds), within a step above.
            const float h = a.views[i].heights.data()[t], q = b.views[i].heights.data()[t];
            EXPECT_GE(q + 1e-7f, h);
            EXPECT_LE(q, h + 1.0f / 65535.0f + 1e-7f);
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.views[i].normals[t][k], b.views[i].normals[t][k], 0.5 / 127 + 1e-6);
        }
        EXPECT_EQ(a.views[i].colorRGBA, b.views[i].colorRGBA);
    }
    // What was read encodes to the same bytes (what the fuzzer checks of any accepted input).
    EXPECT_EQ(encodeReliefAsset(b), compact);
}

TEST(ReliefAsset, Version2PartsRoundTrip)
{
    const ReliefAsset a = hullAsset();
    const std::vector<std::uint8_t> bytes = encodeReliefAsset(a, exact());
    ReliefAsset b;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(bytes.data(), bytes.size(), "h.relief", b, error)) << error;
    EXPECT_EQ(b.combine, ReliefAsset::Combine::Intersection);
    ASSERT_EQ(b.materials.size(), 2u);
    EXPECT_TRUE(b.materials[0] == a.materials[0]);
    EXPECT_TRUE(b.materials[1] == a.materials[1]);
    ASSERT_EQ(b.views.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i)
    {
        const ReliefView &x = a.views[i], &y = b.views[i];
        EXPECT_EQ(y.normalWidth, 6);
        EXPECT_EQ(y.normalHeight, 4);
        EXPECT_EQ(x.normals, y.normals);
        EXPECT_EQ(x.surface, y.surface);
        EXPECT_EQ(x.vertexColorIndex, y.vertexColorIndex);
        EXPECT_EQ(x.materialIndex, y.materialIndex);
        EXPECT_EQ(x.heights.data(), y.heights.data());
    }
    EXPECT_EQ(encodeReliefAsset(b, exact()), bytes);
    // A material index past the table is refused, reading and writing.
    ReliefAsset bad = a;
    bad.views[1].materialIndex[3] = 2;
    TempDir dir;
    EXPECT_FALSE(writeReliefAsset(bad, (dir.path / "bad.relief").string(), error));
    EXPECT_NE(error.find("names material 2"), std::string::npos) << error;
    const std::vector<std::uint8_t> badBytes = encodeReliefAsset(bad, exact());
    EXPECT_NE(parseError(badBytes).find("view 1 material index (MIDX): names material 2, but the asset has 2 materials"),
              std::string::npos);
    // A depth hull of perspective views is refused.
    bad = a;
    bad.views[0].kind = ReliefProjection::Kind::Perspective;
    EXPECT_NE(parseError(encodeReliefAsset(bad, exact())).find("a depth hull's views must be orthographic"), std::string::npos);
}

TEST(ReliefAsset, Version1FilesStillRead)
{
    const ReliefAsset a = sampleAsset();
    const std::vector<std::uint8_t> v1 = asVersion1(encodeReliefAsset(a, exact()));
    ASSERT_EQ(v1[8], 1);
    ReliefAsset b;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(v1.data(), v1.size(), "old.relief", b, error)) << error;
    expectSame(a, b);
    EXPECT_TRUE(b.materials.empty());
    EXPECT_EQ(b.views[0].normalWidth, 0);
    // Version 2 chunks are unknown in a version 1 file.
    ReliefAsset m = a;
    m.materials.resize(1);
    const std::vector<std::uint8_t> v2 = encodeReliefAsset(m, exact());
    std::vector<std::uint8_t> mixed = asVersion1(v2);
    EXPECT_NE(parseError(mixed).find("chunk 'MATL' at offset"), std::string::npos) << parseError(mixed);
    EXPECT_NE(parseError(mixed).find("unknown in version 1"), std::string::npos);
}

TEST(ReliefAsset, FrustumViewRebuildsItsProjection)
{
    const ReliefAsset a = sampleAsset();
    const ReliefProjection p = a.views[1].projection();
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) EXPECT_NEAR(p.worldToNormalized()[c][r], a.views[1].worldToNormalized[c][r], 1e-9);
    const ReliefProjection o = a.views[0].projection();
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) EXPECT_NEAR(o.worldToNormalized()[c][r], a.views[0].worldToNormalized[c][r], 1e-12);
}

TEST(ReliefAsset, EightBitQuantization)
{
    const ReliefAsset a = sampleAsset();
    ReliefWriteOptions q;
    q.quantize8 = true;
    const std::vector<std::uint8_t> small = encodeReliefAsset(a, q), full = encodeReliefAsset(a);
    EXPECT_LT(small.size(), full.size());
    ReliefAsset b;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(small.data(), small.size(), "q.relief", b, error)) << error;
    for (std::size_t i = 0; i < a.views.size(); ++i)
    {
        for (std::size_t t = 0; t < a.views[i].heights.size(); ++t)
        {
            EXPECT_NEAR(a.views[i].heights.data()[t], b.views[i].heights.data()[t], 0.5 / 255 + 1e-7);
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.views[i].normals[t][k], b.views[i].normals[t][k], 0.5 / 127 + 1e-6);
        }
        EXPECT_EQ(a.views[i].radius, b.views[i].radius);
    }
    // The paper's figure: 128^2 at 8 bits, height + normal + radius, 80 KB.
    ReliefAsset big;
    ReliefView v;
    v.heights = Heightfield(128, 128);
    v.normals.assign(128 * 128, glm::vec3(0, 0, 1));
    v.radius.assign(128 * 128, 1);
    big.views.push_back(v);
    const std::size_t bytes = encodeReliefAsset(big, q).size();
    EXPECT_LT(bytes, 5u * 128 * 128 + 512);
}

TEST(ReliefAsset, EveryTruncationIsAnErrorNamingTheFile)
{
    for (const std::vector<std::uint8_t>& b : {encodeReliefAsset(sampleAsset()), encodeReliefAsset(sampleAsset(), plain())})
        for (std::size_t n = 0; n < b.size(); ++n)
        {
            ReliefAsset a;
            std::string error;
            ASSERT_FALSE(parseReliefAsset(b.data(), n, "cut.relief", a, error)) << n;
            ASSERT_EQ(error.rfind("cut.relief: ", 0), 0u) << error;
            ASSERT_TRUE(a.views.empty());
        }
}

// An asset as a bake makes them: views mostly empty around an object of planar faces and
// smooth parts, colour in flat regions.
ReliefAsset bakedLikeAsset(int n)
{
    ReliefAsset a = hullAsset();
    for (ReliefView& v : a.views)
    {
        v.heights = Heightfield(n, n);
        v.colorWidth = v.normalWidth = n / 2;
        v.colorHeight = v.normalHeight = n / 2;
        v.normals.assign(std::size_t(n / 2) * (n / 2), glm::vec3(0.0f));
        v.surface.assign(v.normals.size(), 0.0f);
        v.colorRGBA.assign(v.normals.size() * 4, 0);
        v.vertexColorIndex.clear();
        v.materialIndex.assign(v.normals.size(), 0);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
            {
                const double x = (i + 0.5) / n - 0.5, y = (j + 0.5) / n - 0.5;
                if (std::fabs(x) < 0.3 && std::fabs(y) < 0.35) v.heights.at(i, j) = float(0.6 + 0.3 * x - 0.2 * y); // a sloped face
                else if (x * x + y * y < 0.2) v.heights.at(i, j) = float(std::sqrt(0.2 - x * x - y * y)); // a dome around it
            }
        for (int j = 0; j < n / 2; ++j)
            for (int i = 0; i < n / 2; ++i)
            {
                const std::size_t t = std::size_t(j) * (n / 2) + i;
                const float h = v.heights.at(2 * i, 2 * j);
                if (h <= 0.0f) continue;
                v.normals[t] = glm::normalize(glm::vec3(0.3f, -0.2f, 1.0f));
                v.surface[t] = h;
                const std::uint8_t c[4] = {200, std::uint8_t(120 + (i / 8) % 2 * 40), 60, 255};
                std::copy(c, c + 4, v.colorRGBA.begin() + std::ptrdiff_t(4 * t));
                v.materialIndex[t] = std::uint8_t(i > n / 4 ? 1 : 0);
            }
    }
    return a;
}

namespace {

// The hull asset with a carve per view, as the baker makes one: at most the height, 8-bit.
ReliefAsset carvedAsset()
{
    ReliefAsset a = hullAsset();
    std::mt19937 rng(21);
    for (ReliefView& v : a.views)
    {
        v.carve.resize(v.heights.size());
        for (std::size_t t = 0; t < v.carve.size(); ++t)
            v.carve[t] = std::uint8_t(std::min<unsigned>(unsigned(std::ceil(v.heights.data()[t] * 255.0f)), unsigned(rng() % 256)));
    }
    return a;
}

// A carved asset with a cover too (random bits).
ReliefAsset coveredAsset()
{
    ReliefAsset a = carvedAsset();
    std::mt19937 rng(55);
    for (ReliefView& v : a.views)
    {
        v.cover.resize(v.heights.size());
        for (std::uint16_t& bits : v.cover) bits = std::uint16_t(rng() & 0xffffu);
    }
    return a;
}

// A covered asset that carries two of its mesh's lights: a directional one and a spot.
ReliefAsset litAsset()
{
    ReliefAsset a = coveredAsset();
    ReliefLight sun;
    sun.number = 0;
    sun.diffuse = {0.9f, 0.8f, 0.7f, 1.0f};
    sun.position = {0.3, -0.4, 0.866, 0.0};
    ReliefLight spot;
    spot.number = 3;
    spot.ambient = {0.1f, 0.0f, 0.2f, 1.0f};
    spot.position = {2.5, -1.25, 40.0, 1.0};
    spot.direction = {0.0f, 0.6f, -0.8f};
    spot.quadraticAttenuation = 0.015625f;
    spot.spotExponent = 12.0f;
    spot.spotCutoff = 35.0f;
    a.lights = {sun, spot};
    return a;
}

// `bytes` (a deflated file) rewritten as an older osgRelief wrote it: `version` outside and in,
// the inner checksum recomputed. Only for assets without the parts that version cannot hold
// (version 3: no carve; 4: no cover).
std::vector<std::uint8_t> asVersion(const std::vector<std::uint8_t>& bytes, std::uint8_t version)
{
    std::uint32_t raw = 0;
    std::memcpy(&raw, &bytes[20], 4);
    std::vector<std::uint8_t> inner(raw);
    uLongf n = raw;
    EXPECT_EQ(uncompress(inner.data(), &n, bytes.data() + 24, uLong(bytes.size() - 24)), Z_OK);
    inner[8] = version;
    const std::uint32_t crc = std::uint32_t(crc32(0L, inner.data(), uInt(inner.size() - 12)));
    std::memcpy(&inner[inner.size() - 4], &crc, 4);
    uLongf zn = compressBound(uLong(inner.size()));
    std::vector<std::uint8_t> z(zn);
    EXPECT_EQ(compress2(z.data(), &zn, inner.data(), uLong(inner.size()), 6), Z_OK);
    std::vector<std::uint8_t> out(bytes.begin(), bytes.begin() + 12);
    out[8] = version;
    const std::uint32_t len = std::uint32_t(4 + zn);
    out.insert(out.end(), {'D', 'E', 'F', 'L', 0, 0, 0, 0, 0, 0, 0, 0});
    std::memcpy(&out[16], &len, 4);
    std::memcpy(&out[20], &raw, 4);
    out.insert(out.end(), z.begin(), z.begin() + std::ptrdiff_t(zn));
    return out;
}
std::vector<std::uint8_t> asVersion3(const std::vector<std::uint8_t>& bytes) { return asVersion(bytes, 3); }

// A covered hull whose views name per colour texel a triangle's three vertex normals and its
// barycentric weights (random; a few texels none).
ReliefAsset vertexNormalAsset()
{
    ReliefAsset a = coveredAsset();
    std::mt19937 rng(89);
    for (ReliefView& v : a.views)
    {
        v.vertexNormals.resize(v.colorRGBA.size() * 2);
        for (std::size_t t = 0; t < v.vertexNormals.size() / 8; ++t)
        {
            std::uint8_t* o = &v.vertexNormals[8 * t];
            for (int k = 0; k < 6; ++k) o[k] = std::uint8_t(rng() & 0xffu);
            o[6] = std::uint8_t(rng() % 256);
            o[7] = std::uint8_t(rng() % (256 - o[6]));
            if (t % 7 == 3) o[6] = o[7] = 255;
        }
    }
    return a;
}

}

TEST(ReliefAsset, DeflatedFilesAreLossless)
{
    // Deflated (the default) and plain hold the same asset: what each reads back encodes to the
    // other's bytes. Random texels (no redundancy to find) round trip as exactly as smooth ones.
    for (const ReliefAsset& a : {bakedLikeAsset(128), hullAsset(), sampleAsset()})
    {
        const std::vector<std::uint8_t> z = encodeReliefAsset(a), v2 = encodeReliefAsset(a, plain());
        EXPECT_EQ(z[8], kReliefAssetVersion);
        EXPECT_EQ(v2[8], 2);
        ReliefAsset fromZ, fromV2;
        std::string error;
        ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "z.relief", fromZ, error)) << error;
        ASSERT_TRUE(parseReliefAsset(v2.data(), v2.size(), "v2.relief", fromV2, error)) << error;
        EXPECT_EQ(encodeReliefAsset(fromZ, plain()), v2);
        EXPECT_EQ(encodeReliefAsset(fromV2), z);
        expectSame(fromZ, fromV2);
        ReliefWriteOptions f = exact();
        f.compress = true; // 32-bit arrays are filtered too
        const std::vector<std::uint8_t> z32 = encodeReliefAsset(a, f);
        ReliefAsset from32;
        ASSERT_TRUE(parseReliefAsset(z32.data(), z32.size(), "z32.relief", from32, error)) << error;
        EXPECT_EQ(encodeReliefAsset(from32, exact()), encodeReliefAsset(a, exact()));
    }
    // What a bake makes deflates to a fraction of its plain size.
    const ReliefAsset baked = bakedLikeAsset(256);
    const std::size_t z = encodeReliefAsset(baked).size(), v2 = encodeReliefAsset(baked, plain()).size();
    EXPECT_LT(z * 8, v2) << z << " deflated against " << v2 << " plain";
}

TEST(ReliefAsset, DamagedDeflatedFilesAreRefusedWithTheReason)
{
    const ReliefAsset good = bakedLikeAsset(64);
    const std::vector<std::uint8_t> b = encodeReliefAsset(good);
    ASSERT_EQ(std::string(reinterpret_cast<const char*>(&b[12]), 4), "DEFL");
    auto withDeclared = [&](std::uint32_t n) {
        std::vector<std::uint8_t> x = b;
        std::memcpy(&x[20], &n, 4);
        return x;
    };
    std::uint32_t declared;
    std::memcpy(&declared, &b[20], 4);
    // A declared size deflate cannot give is refused before anything is allocated for it.
    EXPECT_NE(parseError(withDeclared(0xffffffffu)).find("inflated size 4294967295 from"), std::string::npos);
    EXPECT_NE(parseError(withDeclared(declared - 1)).find("runs past its declared size"), std::string::npos) << parseError(withDeclared(declared - 1));
    EXPECT_NE(parseError(withDeclared(declared + 1)).find("but declares " + std::to_string(declared + 1)), std::string::npos);
    {
        std::vector<std::uint8_t> x = b;
        x[x.size() / 2] ^= 0x40;
        const std::string e = parseError(x);
        EXPECT_TRUE(e.find("deflated stream is damaged") != std::string::npos || e.find("checksum") != std::string::npos) << e;
    }
    {
        std::vector<std::uint8_t> x = b;
        x.push_back(0);
        EXPECT_NE(parseError(x).find("1 bytes after it"), std::string::npos);
    }
    {
        std::vector<std::uint8_t> x = b;
        std::memcpy(&x[12], "HGHT", 4);
        EXPECT_NE(parseError(x).find("holds one deflated chunk (DEFL)"), std::string::npos);
    }
    {
        // A plain version 2 body inside a version 5 file's DEFL is refused.
        const std::vector<std::uint8_t> v2 = encodeReliefAsset(good, plain());
        std::vector<std::uint8_t> x(b.begin(), b.begin() + 12);
        uLongf n = compressBound(uLong(v2.size()));
        std::vector<std::uint8_t> z(n);
        ASSERT_EQ(compress2(z.data(), &n, v2.data(), uLong(v2.size()), 6), Z_OK);
        const std::uint32_t len = std::uint32_t(4 + n), raw = std::uint32_t(v2.size());
        x.insert(x.end(), {'D', 'E', 'F', 'L'});
        x.resize(x.size() + 8);
        std::memcpy(&x[16], &len, 4);
        std::memcpy(&x[20], &raw, 4);
        x.insert(x.end(), z.begin(), z.begin() + std::ptrdiff_t(n));
        EXPECT_NE(parseError(x).find("its header says version 2, expected " + std::to_string(kReliefAssetVersion)), std::string::npos) << parseError(x);
    }
    // The header of a deflated file still reads where the rest is damaged or cut.
    std::vector<std::vector<std::uint8_t>> damaged;
    for (std::size_t n = b.size() / 4; n < b.size(); n += b.size() / 7) damaged.emplace_back(b.begin(), b.begin() + std::ptrdiff_t(n));
    std::vector<std::uint8_t> flipped = b;
    flipped[b.size() - 9] ^= 0x40;
    damaged.push_back(flipped);
    for (const std::vector<std::uint8_t>& x : damaged)
    {
        ReliefAsset a;
        std::string error;
        ASSERT_FALSE(parseReliefAsset(x.data(), x.size(), "d.relief", a, error));
        ASSERT_TRUE(parseReliefAssetHeader(x.data(), x.size(), "d.relief", a, error)) << error;
        EXPECT_EQ(a.source, good.source);
        EXPECT_EQ(a.boundsMax, good.boundsMax);
    }
}

TEST(ReliefAsset, MalformedFilesGetFieldLevelErrors)
{
    const ReliefAsset good = sampleAsset();
    const std::vector<std::uint8_t> b = encodeReliefAsset(good, exact());
    {
        std::vector<std::uint8_t> x = b;
        x[0] = 'X';
        EXPECT_NE(parseError(x).find("not a .relief file"), std::string::npos);
    }
    {
        std::vector<std::uint8_t> x = b;
        x[8] = std::uint8_t(kReliefAssetVersion + 1);
        EXPECT_NE(parseError(x).find("version " + std::to_string(kReliefAssetVersion + 1) + " is not supported"), std::string::npos);
    }
    {
        std::vector<std::uint8_t> x = b;
        x[x.size() / 2] ^= 0x40;
        EXPECT_NE(parseError(x).find("checksum"), std::string::npos);
    }
    EXPECT_NE(parseError(without(b, "HGHT", 1)).find("view 1 heights (HGHT): missing"), std::string::npos);
    EXPECT_NE(parseError(without(b, "RADI", 0)).find("view 0 safety radius (RADI): missing"), std::string::npos);
    EXPECT_NE(parseError(without(b, "ASET")).find("asset header (ASET): missing"), std::string::npos);
    EXPECT_NE(parseError(without(b, "END ")).find("END"), std::string::npos);
    {
        // A wrong size: one texel fewer in view 0's heights.
        std::vector<std::uint8_t> x = b;
        for (const Chunk& c : chunks(x))
            if (c.tag == "HGHT")
            {
                const std::uint32_t len = c.len - 4;
                std::memcpy(&x[c.at + 4], &len, 4);
                x.erase(x.begin() + c.at + 8 + c.len - 4, x.begin() + c.at + 8 + c.len);
                break;
            }
        reseal(x);
        const std::string e = parseError(x);
        EXPECT_NE(e.find("view 0 heights (HGHT): 508 bytes, expected 512 for 16x8 float32"), std::string::npos) << e;
    }
    {
        // NaN and out-of-range heights, written past the writer's own check.
        ReliefAsset bad = good;
        bad.views[1].heights.at(3, 2) = NAN;
        const std::string e = parseError(encodeReliefAsset(bad, exact()));
        EXPECT_NE(e.find("view 1 heights (HGHT): texel (3, 2) is nan"), std::string::npos) << e;
        bad.views[1].heights.at(3, 2) = 2.5f;
        EXPECT_NE(parseError(encodeReliefAsset(bad, exact())).find("is 2.5"), std::string::npos);
    }
    {
        ReliefAsset bad = good;
        bad.views[0].radius.clear();
        EXPECT_NE(parseError(encodeReliefAsset(bad)).find("lists the robust method"), std::string::npos);
    }
    {
        ReliefAsset bad = good;
        bad.views[0].worldToNormalized = glm::dmat4(0.0);
        EXPECT_NE(parseError(encodeReliefAsset(bad)).find("not finite and invertible"), std::string::npos);
    }
    {
        std::vector<std::uint8_t> x = b;
        const Chunk c = chunks(x)[1];
        std::memcpy(&x[c.at], "ZZZZ", 4);
        reseal(x);
        EXPECT_NE(parseError(x).find("chunk 'ZZZZ'"), std::string::npos);
    }
}

TEST(ReliefAsset, TheHeaderOfADamagedFileStillNamesItsMesh)
{
    const ReliefAsset good = sampleAsset();
    const std::vector<std::uint8_t> b = encodeReliefAsset(good, plain());
    const std::size_t headerEnd = chunks(b)[0].at + 8 + chunks(b)[0].len;
    std::vector<std::uint8_t> flipped = b;
    flipped[b.size() / 2] ^= 0x40;
    std::vector<std::vector<std::uint8_t>> damaged = {flipped, without(b, "HGHT", 1)};
    for (std::size_t n = headerEnd; n < b.size(); n += 97) damaged.emplace_back(b.begin(), b.begin() + std::ptrdiff_t(n));
    for (const std::vector<std::uint8_t>& x : damaged)
    {
        ReliefAsset a;
        std::string error;
        ASSERT_FALSE(parseReliefAsset(x.data(), x.size(), "d.relief", a, error));
        ASSERT_TRUE(parseReliefAssetHeader(x.data(), x.size(), "d.relief", a, error)) << error;
        EXPECT_EQ(a.source, good.source);
        EXPECT_EQ(a.boundsMin, good.boundsMin);
        EXPECT_EQ(a.boundsMax, good.boundsMax);
        EXPECT_EQ(a.methods, good.methods);
        EXPECT_TRUE(a.views.empty());
    }
    // A damaged header is refused as the full parser refuses it.
    for (std::size_t n = 0; n < headerEnd; ++n)
    {
        ReliefAsset a;
        std::string error;
        ASSERT_FALSE(parseReliefAssetHeader(b.data(), n, "h.relief", a, error)) << n;
        ASSERT_EQ(error.rfind("h.relief: ", 0), 0u) << error;
    }
    std::vector<std::uint8_t> x = b;
    x[chunks(b)[0].at + 8] = 0x80; // unknown ASET flag
    std::string error;
    ReliefAsset a;
    EXPECT_FALSE(parseReliefAssetHeader(x.data(), x.size(), "h.relief", a, error));
    EXPECT_NE(error.find("asset header (ASET): unknown flags"), std::string::npos) << error;
}

TEST(ReliefAsset, RandomCorruptionNeverCrashes)
{
    // A small in-test fuzz: flip bytes and reseal the checksum so the parser's field checks run.
    const std::vector<std::uint8_t> b = encodeReliefAsset(sampleAsset(), plain());
    std::mt19937 rng(17);
    int rejected = 0;
    for (int n = 0; n < 3000; ++n)
    {
        std::vector<std::uint8_t> x = b;
        const int flips = 1 + int(rng() % 4);
        for (int k = 0; k < flips; ++k) x[12 + rng() % (x.size() - 24)] = std::uint8_t(rng());
        if (chunks(x).empty() || chunks(x).back().tag != "END ") continue;
        reseal(x);
        ReliefAsset a;
        std::string error;
        if (!parseReliefAsset(x.data(), x.size(), "f.relief", a, error)) ++rejected;
    }
    EXPECT_GT(rejected, 100);
}

TEST(ReliefAsset, FailedWritesLeaveTheOldFile)
{
    TempDir dir;
    const std::string path = (dir.path / "a.relief").string();
    std::string error;
    ASSERT_TRUE(writeReliefAsset(sampleAsset(), path, error)) << error;
    const auto before = fs::file_size(path);
    ReliefAsset bad = sampleAsset();
    bad.views[0].heights.at(1, 1) = NAN;
    EXPECT_FALSE(writeReliefAsset(bad, path, error));
    EXPECT_NE(error.find("view 0 heights"), std::string::npos) << error;
    EXPECT_EQ(fs::file_size(path), before);
    EXPECT_FALSE(writeReliefAsset(sampleAsset(), (dir.path / "no" / "such" / "dir.relief").string(), error));
    EXPECT_NE(error.find("no/such/dir.relief"), std::string::npos) << error;
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 1);
    ReliefAsset a;
    EXPECT_FALSE(readReliefAsset((dir.path / "missing.relief").string(), a, error));
    EXPECT_NE(error.find("missing.relief: cannot open"), std::string::npos) << error;
}

TEST(ReliefAsset, TheTargetIsCheckedBeforeAnyWork)
{
    TempDir dir;
    std::string error;
    const std::string good = (dir.path / "a.relief").string();
    EXPECT_TRUE(checkReliefAssetTarget(good, error)) << error;
    // Another format's name would get .relief bytes.
    const std::string osgt = (dir.path / "a.osgt").string();
    EXPECT_FALSE(checkReliefAssetTarget(osgt, error));
    EXPECT_NE(error.find("a.osgt: not a .relief name"), std::string::npos) << error;
    EXPECT_FALSE(writeReliefAsset(sampleAsset(), osgt, error));
    EXPECT_FALSE(fs::exists(osgt));
    // A directory that is not there.
    EXPECT_FALSE(checkReliefAssetTarget((dir.path / "none" / "a.relief").string(), error));
    EXPECT_NE(error.find("does not exist"), std::string::npos) << error;
    // A read-only file is not replaced (even by root, who could).
    ASSERT_TRUE(writeReliefAsset(sampleAsset(), good, error)) << error;
    const auto before = fs::file_size(good);
    fs::permissions(good, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
    ReliefAsset other = sampleAsset();
    other.source += "/a/longer/name";
    EXPECT_FALSE(writeReliefAsset(other, good, error));
    EXPECT_NE(error.find("a.relief: exists and is read-only"), std::string::npos) << error;
    EXPECT_EQ(fs::file_size(good), before);
    fs::permissions(good, fs::perms::owner_write, fs::perm_options::add);
    EXPECT_TRUE(writeReliefAsset(other, good, error)) << error;
    EXPECT_NE(fs::file_size(good), before);
}

TEST(ReliefAsset, ADiskFullWhileWritingLeavesTheOldFileAndNoTemporary)
{
    // The file-size limit makes write() fail with EFBIG part-way, as a full disk fails it with
    // ENOSPC: the writer must notice, say so, and leave nothing half-written.
    TempDir dir;
    const std::string path = (dir.path / "a.relief").string();
    std::string error;
    ASSERT_TRUE(writeReliefAsset(sampleAsset(), path, error)) << error;
    const auto before = fs::file_size(path);
    ReliefAsset big = sampleAsset();
    big.views[0].heights = Heightfield(512, 512);
    rlimit old{};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
    void (*oldHandler)(int) = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old;
    small.rlim_cur = 64 * 1024;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
    const bool written = writeReliefAsset(big, path, error);
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, oldHandler);
    EXPECT_FALSE(written);
    EXPECT_NE(error.find("a.relief"), std::string::npos) << error;
    EXPECT_EQ(fs::file_size(path), before) << "the old file is untouched";
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 1) << "no temporary left";
    ReliefAsset back;
    EXPECT_TRUE(readReliefAsset(path, back, error)) << error;
}

// Seeds for fuzz/fuzz_relief (./run.sh sanitize runs it on them): valid assets and the broken
// variants the tests above describe, in <build>/fuzz-corpus/relief.
TEST(ReliefAsset, TheVertexNormalsRoundTripInVersion8AndVersion7FilesStillRead)
{
    // Versions 8 and up keep every view's vertex normals, byte for byte.
    const ReliefAsset a = vertexNormalAsset();
    ASSERT_EQ(validateReliefAsset(a), "");
    const std::vector<std::uint8_t> z = encodeReliefAsset(a);
    ASSERT_EQ(z[8], kReliefAssetVersion);
    ReliefAsset back;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "lit.relief", back, error)) << error;
    for (std::size_t k = 0; k < a.views.size(); ++k) EXPECT_EQ(back.views[k].vertexNormals, a.views[k].vertexNormals);
    ASSERT_FALSE(back.views[0].vertexNormals.empty());
    EXPECT_EQ(encodeReliefAsset(back), z);
    // A version 7 file (none) reads as before and writes back unchanged but for the version.
    const std::vector<std::uint8_t> v7 = asVersion(encodeReliefAsset(coveredAsset()), 7);
    ReliefAsset fromV7;
    ASSERT_TRUE(parseReliefAsset(v7.data(), v7.size(), "v7.relief", fromV7, error)) << error;
    EXPECT_TRUE(fromV7.views[0].vertexNormals.empty());
    EXPECT_EQ(encodeReliefAsset(fromV7), encodeReliefAsset(coveredAsset()));
    // Vertex normals in a version 7 file are refused, naming the file and the parts.
    const std::vector<std::uint8_t> bad7 = asVersion(z, 7);
    ReliefAsset bad;
    EXPECT_FALSE(parseReliefAsset(bad7.data(), bad7.size(), "bad7.relief", bad, error));
    EXPECT_NE(error.find("bad7.relief"), std::string::npos) << error;
    EXPECT_NE(error.find("unknown parts"), std::string::npos) << error;
    // Version 2 holds none.
    const std::vector<std::uint8_t> v2 = encodeReliefAsset(a, plain());
    ASSERT_TRUE(parseReliefAsset(v2.data(), v2.size(), "v2.relief", back, error)) << error;
    EXPECT_TRUE(back.views[0].vertexNormals.empty());
    // The baker's word that it checked the vertex normals (ASET flag bit 6) round-trips, and
    // version 7 does not know it.
    ReliefAsset checked = coveredAsset();
    checked.vertexNormalsChecked = true;
    const std::vector<std::uint8_t> c8 = encodeReliefAsset(checked);
    ASSERT_TRUE(parseReliefAsset(c8.data(), c8.size(), "checked.relief", back, error)) << error;
    EXPECT_TRUE(back.vertexNormalsChecked);
    ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "lit.relief", back, error)) << error;
    EXPECT_FALSE(back.vertexNormalsChecked);
    const std::vector<std::uint8_t> c7 = asVersion(c8, 7);
    EXPECT_FALSE(parseReliefAsset(c7.data(), c7.size(), "c7.relief", back, error));
    EXPECT_NE(error.find("c7.relief: asset header (ASET): unknown flags"), std::string::npos) << error;
    // And that the code (0, 255) is a zero normal (bit 7, version 9): round-trips, unknown to
    // version 8, whose files read as without it.
    ReliefAsset zeroCoded = coveredAsset();
    zeroCoded.zeroNormalCode = true;
    const std::vector<std::uint8_t> z9 = encodeReliefAsset(zeroCoded);
    ASSERT_TRUE(parseReliefAsset(z9.data(), z9.size(), "zero.relief", back, error)) << error;
    EXPECT_TRUE(back.zeroNormalCode);
    const std::vector<std::uint8_t> z8 = asVersion(z9, 8);
    EXPECT_FALSE(parseReliefAsset(z8.data(), z8.size(), "z8.relief", back, error));
    EXPECT_NE(error.find("z8.relief: asset header (ASET): unknown flags"), std::string::npos) << error;
    const std::vector<std::uint8_t> v8 = asVersion(c8, 8);
    ASSERT_TRUE(parseReliefAsset(v8.data(), v8.size(), "v8.relief", back, error)) << error;
    EXPECT_TRUE(back.vertexNormalsChecked);
    EXPECT_FALSE(back.zeroNormalCode);
    // The wrong size is refused before writing (nothing written), and when read.
    TempDir dir;
    ReliefAsset wrong = a;
    wrong.views[1].vertexNormals.pop_back();
    EXPECT_NE(validateReliefAsset(wrong).find("view 1 vertex normals: 191 bytes, not 8 per colour texel (24 texels)"), std::string::npos)
        << validateReliefAsset(wrong);
    EXPECT_FALSE(writeReliefAsset(wrong, (dir.path / "wrong.relief").string(), error));
    EXPECT_FALSE(std::filesystem::exists(dir.path / "wrong.relief"));
    const std::vector<std::uint8_t> wrongBytes = encodeReliefAsset(wrong);
    EXPECT_FALSE(parseReliefAsset(wrongBytes.data(), wrongBytes.size(), "wrong.relief", bad, error));
    EXPECT_NE(error.find("wrong.relief: view 1 vertex normals (VNRM)"), std::string::npos) << error;
    // Without colour, they have no texels to go with.
    ReliefAsset colourless = a;
    for (ReliefView& v : colourless.views) v.colorRGBA.clear(), v.materialIndex.clear(), v.vertexColorIndex.clear();
    EXPECT_FALSE(validateReliefAsset(colourless).empty());
}

TEST(ReliefAsset, OctahedralNormalsDecodeWithinADegree)
{
    // Every direction (a Fibonacci sphere, the poles and the axes) back within a degree; a
    // decoded direction encodes back to itself.
    std::vector<glm::vec3> dirs = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0.577f, -0.577f, -0.577f}};
    for (int i = 0; i < 2000; ++i)
    {
        const double z = 1.0 - 2.0 * (i + 0.5) / 2000.0, r = std::sqrt(1.0 - z * z), phi = 2.39996322972865332 * i;
        dirs.push_back(glm::vec3(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z)));
    }
    double worst = 0.0;
    for (const glm::vec3& d : dirs)
    {
        std::uint8_t e[2];
        detail::octahedral8(d, e);
        const glm::vec3 back = detail::octahedralDecode(e[0], e[1]);
        worst = std::max(worst, std::acos(std::clamp(double(glm::dot(back, glm::normalize(d))), -1.0, 1.0)) * 180.0 / M_PI);
        // (Codes on the fold's edge that stand for one direction may encode back to the other.)
        std::uint8_t again[2];
        detail::octahedral8(back, again);
        EXPECT_LT(glm::length(detail::octahedralDecode(again[0], again[1]) - back), 1e-5f) << int(e[0]) << " " << int(e[1]);
    }
    std::cout << "octahedral 8-bit: worst " << worst << " degrees over " << dirs.size() << " directions\n";
    EXPECT_LT(worst, 1.0);
    // A zero vector: +z, not NaN.
    std::uint8_t e[2];
    detail::octahedral8(glm::vec3(0.0f), e);
    EXPECT_GT(detail::octahedralDecode(e[0], e[1]).z, 0.99f);
    // ... and, as a vertex normal, the code kept for it, which no direction gets (those next to
    // -z that would, toward -x and +y, get (255, 255), -z itself).
    detail::octahedralOrZero8(glm::vec3(0.0f), e);
    EXPECT_EQ(e[0], detail::kZeroNormalCode[0]);
    EXPECT_EQ(e[1], detail::kZeroNormalCode[1]);
    dirs.push_back(glm::vec3(-0.001f, 0.0005f, -1.0f));
    dirs.push_back(glm::vec3(-1e-6f, 0.0f, -1.0f));
    for (const glm::vec3& d : dirs)
    {
        detail::octahedralOrZero8(d, e);
        EXPECT_FALSE(e[0] == detail::kZeroNormalCode[0] && e[1] == detail::kZeroNormalCode[1]) << d.x << " " << d.y << " " << d.z;
        EXPECT_GT(glm::dot(detail::octahedralDecode(e[0], e[1]), glm::normalize(d)), 0.999f) << d.x << " " << d.y << " " << d.z;
    }
}

// The faces layout's partition (version 10): two of the hull asset's views, looking from +z and
// from -z, each holding the pyramid from the box's centre to its face.
ReliefAsset partitionAsset()
{
    ReliefAsset a = hullAsset();
    a.combine = ReliefAsset::Combine::Partition;
    a.partitionMin = {0.0, 0.0, 0.0};
    a.partitionMax = {1.0, 1.0, 2.0};
    a.views[0].worldToNormalized = glm::scale(glm::dmat4(1.0), glm::dvec3(1.0, 1.0, 0.5));
    // w = 1 - z / 2: w grows toward -z, the face it looks from.
    a.views[1].worldToNormalized =
        glm::translate(glm::dmat4(1.0), glm::dvec3(0.0, 0.0, 1.0)) * glm::scale(glm::dmat4(1.0), glm::dvec3(1.0, 1.0, -0.5));
    return a;
}

TEST(ReliefAsset, APartitionRoundTripsInVersion10AndIsChecked)
{
    const ReliefAsset a = partitionAsset();
    ASSERT_EQ(validateReliefAsset(a), "");
    std::string why;
    EXPECT_EQ(partitionFace(a.views[0], why), 4) << why; // +z
    EXPECT_EQ(partitionFace(a.views[1], why), 5) << why; // -z
    const std::vector<std::uint8_t> z = encodeReliefAsset(a);
    ASSERT_EQ(z[8], kReliefAssetVersion);
    ReliefAsset back;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "faces.relief", back, error)) << error;
    EXPECT_EQ(back.combine, ReliefAsset::Combine::Partition);
    EXPECT_EQ(back.partitionMin, a.partitionMin);
    EXPECT_EQ(back.partitionMax, a.partitionMax);
    EXPECT_EQ(encodeReliefAsset(back), z);
    // Version 9 knows no partition: refused, naming the file and the flags.
    const std::vector<std::uint8_t> v9 = asVersion(z, 9);
    EXPECT_FALSE(parseReliefAsset(v9.data(), v9.size(), "v9.relief", back, error));
    EXPECT_NE(error.find("v9.relief"), std::string::npos) << error;
    EXPECT_NE(error.find("unknown flags"), std::string::npos) << error;
    // Version 2 (uncompressed) cannot hold it: refused before writing, nothing written.
    TempDir dir;
    EXPECT_FALSE(writeReliefAsset(a, (dir.path / "v2.relief").string(), plain(), error));
    EXPECT_NE(error.find("needs version 10"), std::string::npos) << error;
    EXPECT_FALSE(std::filesystem::exists(dir.path / "v2.relief"));
    // Inconsistent partitions, refused by name: two views of one face, a view off the axes, a
    // box of no size; and when read, a file that holds one.
    ReliefAsset bad = a;
    bad.views[1].worldToNormalized = bad.views[0].worldToNormalized;
    EXPECT_NE(validateReliefAsset(bad).find("view 1: a second view of face +z"), std::string::npos) << validateReliefAsset(bad);
    const std::vector<std::uint8_t> twice = encodeReliefAsset(bad);
    EXPECT_FALSE(parseReliefAsset(twice.data(), twice.size(), "twice.relief", back, error));
    EXPECT_NE(error.find("twice.relief"), std::string::npos) << error;
    EXPECT_NE(error.find("a second view of face +z"), std::string::npos) << error;
    bad = a;
    bad.views[0].worldToNormalized = glm::rotate(glm::dmat4(1.0), 0.5, glm::dvec3(1.0, 0.0, 0.0));
    EXPECT_NE(validateReliefAsset(bad).find("view 0: a partition's view must look along an axis"), std::string::npos)
        << validateReliefAsset(bad);
    bad = a;
    bad.partitionMax.y = bad.partitionMin.y;
    EXPECT_NE(validateReliefAsset(bad).find("is not a finite box of positive size"), std::string::npos) << validateReliefAsset(bad);
}

TEST(ReliefAsset, WritesTheFuzzSeedCorpus)
{
    const fs::path dir = fs::path(OSGRELIEF_CORPUS_DIR) / "relief";
    fs::create_directories(dir);
    auto put = [&](const std::string& name, const std::vector<std::uint8_t>& bytes) {
        std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    };
    const std::vector<std::uint8_t> valid = encodeReliefAsset(sampleAsset());
    put("valid.relief", valid);
    ReliefWriteOptions q;
    q.quantize8 = true;
    put("valid8.relief", encodeReliefAsset(sampleAsset(), q));
    ReliefAsset two = sampleAsset();
    two.views.push_back(two.views[0]);
    two.source = "../model.glb";
    put("twoviews.relief", encodeReliefAsset(two));
    put("hull.relief", encodeReliefAsset(hullAsset()));
    put("hull32.relief", encodeReliefAsset(hullAsset(), exact()));
    put("hull-plain.relief", encodeReliefAsset(hullAsset(), plain()));
    put("hull-carved.relief", encodeReliefAsset(carvedAsset()));
    put("hull-covered.relief", encodeReliefAsset(coveredAsset()));
    put("lights.relief", encodeReliefAsset(litAsset()));
    put("vertex-normals.relief", encodeReliefAsset(vertexNormalAsset()));
    ReliefAsset glass = hullAsset();
    for (std::size_t k = 0, n = glass.views.size(); k < n; ++k) glass.views.push_back(glass.views[k]);
    glass.seeThrough = true;
    put("see-through.relief", encodeReliefAsset(glass));
    put("partition.relief", encodeReliefAsset(partitionAsset()));
    put("baked.relief", encodeReliefAsset(bakedLikeAsset(32)));
    put("version1.relief", asVersion1(encodeReliefAsset(sampleAsset(), exact())));
    put("truncated.relief", std::vector<std::uint8_t>(valid.begin(), valid.begin() + std::ptrdiff_t(valid.size() / 2)));
    std::vector<std::uint8_t> flipped = valid;
    flipped[flipped.size() / 3] ^= 0x5a;
    put("flipped.relief", flipped);
    put("empty.relief", {});
    // Every seed parses or is refused with a reason.
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir))
    {
        ReliefAsset a;
        std::string error;
        if (!readReliefAsset(e.path().string(), a, error))
        {
            EXPECT_FALSE(error.empty()) << e.path();
        }
        ++files;
    }
    EXPECT_GE(files, 6);
}

TEST(ReliefAsset, TheCarveRoundTripsInVersion4AndVersion3FilesStillRead)
{
    // Version 4 keeps every view's carve, bit for bit.
    const ReliefAsset a = carvedAsset();
    const std::vector<std::uint8_t> z = encodeReliefAsset(a);
    ReliefAsset back;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "carved.relief", back, error)) << error;
    for (std::size_t k = 0; k < a.views.size(); ++k) EXPECT_EQ(back.views[k].carve, a.views[k].carve);
    ASSERT_FALSE(back.views[0].carve.empty());
    EXPECT_EQ(encodeReliefAsset(back), z);
    // Version 2 cannot hold it: written without, read back without (the rest the same).
    const std::vector<std::uint8_t> v2 = encodeReliefAsset(a, plain());
    ReliefAsset fromV2;
    ASSERT_TRUE(parseReliefAsset(v2.data(), v2.size(), "v2.relief", fromV2, error)) << error;
    EXPECT_TRUE(fromV2.views[0].carve.empty());
    EXPECT_EQ(encodeReliefAsset(fromV2, plain()), encodeReliefAsset(hullAsset(), plain()));
    // A version 3 file (no carve) reads as before.
    const std::vector<std::uint8_t> v3 = asVersion3(encodeReliefAsset(hullAsset()));
    ASSERT_EQ(v3[8], 3);
    ReliefAsset fromV3;
    ASSERT_TRUE(parseReliefAsset(v3.data(), v3.size(), "v3.relief", fromV3, error)) << error;
    const std::vector<std::uint8_t> v4 = encodeReliefAsset(hullAsset());
    ReliefAsset fromV4;
    ASSERT_TRUE(parseReliefAsset(v4.data(), v4.size(), "v4.relief", fromV4, error)) << error;
    expectSame(fromV4, fromV3);
    EXPECT_EQ(encodeReliefAsset(fromV3), v4);
    // A carve in a version 3 file is refused, naming the chunk; so is one of the wrong size.
    ReliefAsset withCarve3;
    const std::vector<std::uint8_t> bad3 = asVersion3(z);
    EXPECT_FALSE(parseReliefAsset(bad3.data(), bad3.size(), "bad3.relief", withCarve3, error));
    EXPECT_NE(error.find("bad3.relief"), std::string::npos) << error;
    EXPECT_NE(error.find("unknown parts"), std::string::npos) << error;
    ReliefAsset wrong = a;
    wrong.views[1].carve.pop_back();
    TempDir dir;
    EXPECT_FALSE(writeReliefAsset(wrong, (dir.path / "wrong.relief").string(), error));
    EXPECT_NE(error.find("carve: count 119 differs from the texel count 120"), std::string::npos) << error;
}

TEST(ReliefAsset, TheMeshsLightsRoundTripInVersion6AndAreChecked)
{
    const ReliefAsset a = litAsset();
    const std::vector<std::uint8_t> z = encodeReliefAsset(a);
    ASSERT_EQ(z[8], kReliefAssetVersion);
    ReliefAsset back;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "lit.relief", back, error)) << error;
    ASSERT_EQ(back.lights.size(), 2u);
    expectSameLights(a, back);
    EXPECT_EQ(encodeReliefAsset(back), z);
    // A culled side's material (hidden, MATL flag bit 1) round-trips too; version 5 has no such flag.
    ReliefAsset culled = coveredAsset();
    culled.materials[1].hidden = true;
    const std::vector<std::uint8_t> c6 = encodeReliefAsset(culled);
    ASSERT_TRUE(parseReliefAsset(c6.data(), c6.size(), "culled.relief", back, error)) << error;
    ASSERT_EQ(back.materials.size(), 2u);
    EXPECT_FALSE(back.materials[0].hidden);
    EXPECT_TRUE(back.materials[1].hidden);
    EXPECT_TRUE(back.materials[1] == culled.materials[1]);
    const std::vector<std::uint8_t> c5 = asVersion(c6, 5);
    EXPECT_FALSE(parseReliefAsset(c5.data(), c5.size(), "c5.relief", back, error));
    EXPECT_NE(error.find("material 1 flags 3 are unknown in version 5 (bit 0 only)"), std::string::npos) << error;
    // A version 5 file holds no lights: LITE there is refused, naming the file and the chunk.
    const std::vector<std::uint8_t> v5 = asVersion(z, 5);
    EXPECT_FALSE(parseReliefAsset(v5.data(), v5.size(), "v5.relief", back, error));
    EXPECT_NE(error.find("v5.relief"), std::string::npos) << error;
    EXPECT_NE(error.find("'LITE'"), std::string::npos) << error;
    // Version 2 (uncompressed) drops them; an asset without lights still reads as it did.
    const std::vector<std::uint8_t> v2 = encodeReliefAsset(a, plain());
    ASSERT_TRUE(parseReliefAsset(v2.data(), v2.size(), "v2.relief", back, error)) << error;
    EXPECT_TRUE(back.lights.empty());
    // Bad lights are refused before writing, naming the light and the field.
    TempDir dir;
    ReliefAsset bad = a;
    bad.lights[1].number = 9;
    EXPECT_FALSE(writeReliefAsset(bad, (dir.path / "bad.relief").string(), error));
    EXPECT_NE(error.find("light 1: number 9 is out of range [0, 7]"), std::string::npos) << error;
    EXPECT_FALSE(std::filesystem::exists(dir.path / "bad.relief"));
    bad = a;
    bad.lights[1].number = bad.lights[0].number;
    EXPECT_NE(validateReliefAsset(bad).find("appears twice"), std::string::npos) << validateReliefAsset(bad);
    bad = a;
    bad.lights[0].spotCutoff = 95.0f;
    EXPECT_NE(validateReliefAsset(bad).find("spot cutoff 95"), std::string::npos) << validateReliefAsset(bad);
    // ... and when read: a NaN position in the file names the chunk.
    bad = a;
    bad.lights[0].position.y = std::nan("");
    const std::vector<std::uint8_t> nanBytes = encodeReliefAsset(bad);
    EXPECT_FALSE(parseReliefAsset(nanBytes.data(), nanBytes.size(), "nan.relief", back, error));
    EXPECT_NE(error.find("lights (LITE): light 0: position component 1"), std::string::npos) << error;
}

TEST(ReliefAsset, TheSeeThroughViewsRoundTripInVersion7AndAreChecked)
{
    // A hull and the same views see-through (ASET flag bit 5): the second half of the views.
    ReliefAsset a = coveredAsset();
    const std::size_t n = a.views.size();
    for (std::size_t k = 0; k < n; ++k)
    {
        ReliefView behind = a.views[k];
        for (float& h : behind.heights.data()) h *= 0.5f;
        a.views.push_back(behind);
    }
    a.seeThrough = true;
    ASSERT_EQ(validateReliefAsset(a), "");
    const std::vector<std::uint8_t> z = encodeReliefAsset(a);
    ASSERT_EQ(z[8], kReliefAssetVersion);
    ReliefAsset back;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "glass.relief", back, error)) << error;
    EXPECT_TRUE(back.seeThrough);
    ASSERT_EQ(back.views.size(), 2 * n);
    EXPECT_EQ(encodeReliefAsset(back), z);
    // An asset without glass reads back without the flag.
    const ReliefAsset plainHull = coveredAsset();
    const std::vector<std::uint8_t> p7 = encodeReliefAsset(plainHull);
    ASSERT_TRUE(parseReliefAsset(p7.data(), p7.size(), "hull.relief", back, error)) << error;
    EXPECT_FALSE(back.seeThrough);
    // Version 6 knows no such flag: refused, naming the file, the chunk and the flags.
    const std::vector<std::uint8_t> v6 = asVersion(z, 6);
    EXPECT_FALSE(parseReliefAsset(v6.data(), v6.size(), "v6.relief", back, error));
    EXPECT_NE(error.find("v6.relief"), std::string::npos) << error;
    EXPECT_NE(error.find("unknown flags"), std::string::npos) << error;
    // Version 2 (uncompressed) writes the hull alone, which draws as the hull did before.
    const std::vector<std::uint8_t> v2 = encodeReliefAsset(a, plain());
    ASSERT_TRUE(parseReliefAsset(v2.data(), v2.size(), "v2.relief", back, error)) << error;
    EXPECT_FALSE(back.seeThrough);
    EXPECT_EQ(back.views.size(), n);
    // Inconsistent: an odd number of views, or a layout that is not a hull; refused before
    // writing (nothing written).
    ReliefAsset bad = a;
    bad.views.pop_back();
    EXPECT_NE(validateReliefAsset(bad).find("not an even number"), std::string::npos) << validateReliefAsset(bad);
    TempDir dir;
    EXPECT_FALSE(writeReliefAsset(bad, (dir.path / "odd.relief").string(), error));
    EXPECT_FALSE(std::filesystem::exists(dir.path / "odd.relief"));
    bad = a;
    bad.combine = ReliefAsset::Combine::Union;
    EXPECT_NE(validateReliefAsset(bad).find("not a depth hull"), std::string::npos) << validateReliefAsset(bad);
    // ... and when read: a file whose flag promises see-through views over an odd count.
    const std::vector<std::uint8_t> odd = encodeReliefAsset([&] {
        ReliefAsset x = a;
        x.views.pop_back();
        return x;
    }());
    EXPECT_FALSE(parseReliefAsset(odd.data(), odd.size(), "odd.relief", back, error));
    EXPECT_NE(error.find("odd.relief: asset header (ASET): flag bit 5"), std::string::npos) << error;
}

TEST(ReliefAsset, TheCoverRoundTripsInVersion5AndVersion4FilesStillRead)
{
    // Version 5 keeps every view's cover, bit for bit.
    const ReliefAsset a = coveredAsset();
    const std::vector<std::uint8_t> z = encodeReliefAsset(a);
    ASSERT_EQ(z[8], kReliefAssetVersion);
    ReliefAsset back;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(z.data(), z.size(), "covered.relief", back, error)) << error;
    for (std::size_t k = 0; k < a.views.size(); ++k) EXPECT_EQ(back.views[k].cover, a.views[k].cover);
    ASSERT_FALSE(back.views[0].cover.empty());
    EXPECT_EQ(encodeReliefAsset(back), z);
    // Version 2 holds neither carve nor cover.
    const std::vector<std::uint8_t> v2 = encodeReliefAsset(a, plain());
    ReliefAsset fromV2;
    ASSERT_TRUE(parseReliefAsset(v2.data(), v2.size(), "v2.relief", fromV2, error)) << error;
    EXPECT_TRUE(fromV2.views[0].cover.empty());
    EXPECT_TRUE(fromV2.views[0].carve.empty());
    // A version 4 file (a carve, no cover) reads as before and writes back as version 5 unchanged.
    const std::vector<std::uint8_t> v4 = asVersion(encodeReliefAsset(carvedAsset()), 4);
    ReliefAsset fromV4;
    ASSERT_TRUE(parseReliefAsset(v4.data(), v4.size(), "v4.relief", fromV4, error)) << error;
    EXPECT_TRUE(fromV4.views[0].cover.empty());
    for (std::size_t k = 0; k < a.views.size(); ++k) EXPECT_EQ(fromV4.views[k].carve, a.views[k].carve);
    EXPECT_EQ(encodeReliefAsset(fromV4), encodeReliefAsset(carvedAsset()));
    // A cover in a version 4 file is refused, naming the file and the parts.
    ReliefAsset bad;
    const std::vector<std::uint8_t> bad4 = asVersion(z, 4);
    EXPECT_FALSE(parseReliefAsset(bad4.data(), bad4.size(), "bad4.relief", bad, error));
    EXPECT_NE(error.find("bad4.relief"), std::string::npos) << error;
    EXPECT_NE(error.find("unknown parts"), std::string::npos) << error;
    // The wrong size, or a cover without the carve it goes with, is refused before writing.
    TempDir dir;
    ReliefAsset wrong = a;
    wrong.views[1].cover.pop_back();
    EXPECT_FALSE(writeReliefAsset(wrong, (dir.path / "wrong.relief").string(), error));
    EXPECT_NE(error.find("cover: count 119 differs from the texel count 120"), std::string::npos) << error;
    ReliefAsset alone = a;
    for (ReliefView& v : alone.views) v.carve.clear();
    EXPECT_FALSE(writeReliefAsset(alone, (dir.path / "alone.relief").string(), error));
    EXPECT_NE(error.find("cover: present without a carve"), std::string::npos) << error;
    EXPECT_FALSE(std::filesystem::exists(dir.path / "alone.relief"));
    // The same check the .osgb serializer makes; the encoder itself drops nothing: what it was
    // given fails to read back, naming the cover.
    EXPECT_NE(validateReliefAsset(wrong).find("view 1 cover: count 119"), std::string::npos) << validateReliefAsset(wrong);
    EXPECT_TRUE(validateReliefAsset(a).empty()) << validateReliefAsset(a);
    const std::vector<std::uint8_t> wrongBytes = encodeReliefAsset(wrong), aloneBytes = encodeReliefAsset(alone);
    EXPECT_FALSE(parseReliefAsset(wrongBytes.data(), wrongBytes.size(), "wrong.relief", bad, error));
    EXPECT_NE(error.find("wrong.relief"), std::string::npos) << error;
    EXPECT_FALSE(parseReliefAsset(aloneBytes.data(), aloneBytes.size(), "alone.relief", bad, error));
    EXPECT_NE(error.find("cover"), std::string::npos) << error;
}
