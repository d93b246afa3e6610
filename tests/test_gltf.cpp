// osgdb_gltf, found through OSG_LIBRARY_PATH from the build tree, on glTF files made here.
#include <osg/AlphaFunc>
#include <osg/BlendFunc>
#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osg/Texture2D>
#include <osgDB/ReadFile>
#include <osgDB/Registry>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

namespace fs = std::filesystem;

namespace {

std::string base64(const std::vector<std::uint8_t>& d)
{
    static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < d.size(); i += 3)
    {
        const std::uint32_t v =
            std::uint32_t(d[i]) << 16 | (i + 1 < d.size() ? std::uint32_t(d[i + 1]) << 8 : 0) | (i + 2 < d.size() ? d[i + 2] : 0);
        out += t[v >> 18 & 63];
        out += t[v >> 12 & 63];
        out += i + 1 < d.size() ? t[v >> 6 & 63] : '=';
        out += i + 2 < d.size() ? t[v & 63] : '=';
    }
    return out;
}

// `b` as one glTF buffer embedded as a data URI: {"byteLength": ..., "uri": "data:..."}.
std::string embeddedBuffer(const std::vector<std::uint8_t>& b)
{
    return "{\"byteLength\":" + std::to_string(b.size()) + ",\"uri\":\"data:application/octet-stream;base64," + base64(b) + "\"}";
}

// A unit quad (4 vertices, 2 triangles) in a node with a translation, under a parent with a matrix.
struct Quad
{
    int indexType = 5123; // UNSIGNED_SHORT
    int mode = 4;
    std::vector<std::uint32_t> index{0, 1, 2, 0, 2, 3};
    float positions[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    std::string positionType = "VEC3";
    bool scene = true;

    std::vector<std::uint8_t> buffer() const
    {
        std::vector<std::uint8_t> b(48);
        std::memcpy(b.data(), positions, 48);
        const int size = indexType == 5121 ? 1 : indexType == 5123 ? 2 : 4;
        for (std::uint32_t i : index)
            for (int k = 0; k < size; ++k) b.push_back(std::uint8_t(i >> (8 * k)));
        while (b.size() % 4) b.push_back(0);
        return b;
    }
    std::string json(const std::string& bufferEntry) const
    {
        const int size = indexType == 5121 ? 1 : indexType == 5123 ? 2 : 4;
        std::ostringstream j;
        j << "{\"asset\":{\"version\":\"2.0\"},";
        if (scene) j << "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],";
        else j << "\"scenes\":[],";
        j << "\"nodes\":[{\"matrix\":[1,0,0,0, 0,1,0,0, 0,0,1,0, 10,0,0,1],\"children\":[1]},"
             "{\"translation\":[1,2,3],\"mesh\":0}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":"
          << mode
          << ",\"material\":0}]}],"
             "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.25,1.0,1.0]}}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":"
          << (positionType == "VEC3" ? 4 : 6) << ",\"type\":\"" << positionType
          << "\",\"min\":[0,0,0],\"max\":[1,1,0]},"
             "{\"bufferView\":1,\"componentType\":"
          << indexType << ",\"count\":" << index.size()
          << ",\"type\":\"SCALAR\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},"
             "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":"
          << index.size() * size
          << "}],"
             "\"buffers\":["
          << bufferEntry << "]}";
        return j.str();
    }
    std::string embedded() const
    {
        const std::vector<std::uint8_t> b = buffer();
        return json(embeddedBuffer(b));
    }
    std::vector<std::uint8_t> glb() const
    {
        const std::vector<std::uint8_t> bin = buffer();
        std::string js = json("{\"byteLength\":" + std::to_string(bin.size()) + "}");
        while (js.size() % 4) js += ' ';
        std::vector<std::uint8_t> out;
        auto u32 = [&](std::uint32_t v) {
            for (int k = 0; k < 4; ++k) out.push_back(std::uint8_t(v >> (8 * k)));
        };
        u32(0x46546C67);
        u32(2);
        u32(std::uint32_t(12 + 8 + js.size() + 8 + bin.size()));
        u32(std::uint32_t(js.size()));
        u32(0x4E4F534A);
        out.insert(out.end(), js.begin(), js.end());
        u32(std::uint32_t(bin.size()));
        u32(0x004E4942);
        out.insert(out.end(), bin.begin(), bin.end());
        return out;
    }
};

struct Files
{
    fs::path dir = fs::temp_directory_path() / ("osgrelief_gltf_" + std::to_string(::getpid()));
    Files() { fs::create_directories(dir); }
    ~Files() { fs::remove_all(dir); }
    std::string write(const std::string& name, const std::string& text)
    {
        std::ofstream(dir / name, std::ios::binary) << text;
        return (dir / name).string();
    }
    std::string write(const std::string& name, const std::vector<std::uint8_t>& bytes)
    {
        std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        return (dir / name).string();
    }
};

// A 2x2 24-bit BMP (stb decodes it): red green / blue white.
std::vector<std::uint8_t> bmp2x2()
{
    std::vector<std::uint8_t> bmp = {'B', 'M'};
    auto u32 = [&](std::uint32_t v) {
        for (int k = 0; k < 4; ++k) bmp.push_back(std::uint8_t(v >> (8 * k)));
    };
    auto u16 = [&](std::uint16_t v) {
        bmp.push_back(std::uint8_t(v));
        bmp.push_back(std::uint8_t(v >> 8));
    };
    u32(54 + 16);
    u32(0);
    u32(54);
    u32(40);
    u32(2);
    u32(2);
    u16(1);
    u16(24);
    u32(0);
    u32(16);
    u32(2835);
    u32(2835);
    u32(0);
    u32(0);
    // Rows bottom-up, BGR, each padded to 4 bytes: bottom row blue, white; top row red, green.
    for (std::uint8_t b : {255, 0, 0, 255, 255, 255, 0, 0, 0, 0, 255, 0, 255, 0, 0, 0}) bmp.push_back(b);
    return bmp;
}

osgDB::ReaderWriter::ReadResult read(const std::string& path) { return osgDB::Registry::instance()->readNode(path, nullptr); }

const osg::Geometry* firstGeometry(osg::Node* n, osg::Matrixd& world)
{
    if (osg::MatrixTransform* m = dynamic_cast<osg::MatrixTransform*>(n)) world = m->getMatrix() * world;
    if (osg::Geode* g = n->asGeode()) return g->getNumDrawables() ? g->getDrawable(0)->asGeometry() : nullptr;
    if (osg::Group* g = n->asGroup())
        for (unsigned i = 0; i < g->getNumChildren(); ++i)
            if (const osg::Geometry* r = firstGeometry(g->getChild(i), world)) return r;
    return nullptr;
}

}

TEST(Gltf, PluginComesFromTheBuildTree)
{
    const char* path = std::getenv("OSG_LIBRARY_PATH");
    ASSERT_TRUE(path && *path) << "ctest sets OSG_LIBRARY_PATH to the build tree's lib folder";
    osgDB::ReaderWriter* rw = osgDB::Registry::instance()->getReaderWriterForExtension("glb");
    ASSERT_NE(rw, nullptr);
    EXPECT_NE(std::string(rw->className()).find("osgRelief"), std::string::npos);
}

TEST(Gltf, EmbeddedExternalAndBinaryLoadTheSameQuad)
{
    Files f;
    Quad q;
    const std::vector<std::uint8_t> bin = q.buffer();
    f.write("quad.bin", bin);
    const std::string paths[] = {
        f.write("embedded.gltf", q.embedded()),
        f.write("external.gltf", q.json("{\"byteLength\":" + std::to_string(bin.size()) + ",\"uri\":\"quad.bin\"}")),
        f.write("quad.glb", q.glb())};
    for (const std::string& p : paths)
    {
        osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(p);
        ASSERT_TRUE(node.valid()) << p;
        osg::Matrixd world;
        const osg::Geometry* g = firstGeometry(node.get(), world);
        ASSERT_NE(g, nullptr) << p;
        const osg::Vec3Array* v = dynamic_cast<const osg::Vec3Array*>(g->getVertexArray());
        ASSERT_TRUE(v && v->size() == 4u) << p;
        // The parent's matrix (x + 10) and the child's TRS translation (1, 2, 3).
        const osg::Vec3d corner = osg::Vec3d((*v)[2]) * world;
        EXPECT_NEAR(corner.x(), 12.0, 1e-9) << p;
        EXPECT_NEAR(corner.y(), 3.0, 1e-9) << p;
        EXPECT_NEAR(corner.z(), 3.0, 1e-9) << p;
        ASSERT_EQ(g->getNumPrimitiveSets(), 1u);
        EXPECT_EQ(g->getPrimitiveSet(0)->getNumIndices(), 6u);
        // Normals generated where absent; the base colour factor as the diffuse colour.
        ASSERT_NE(g->getNormalArray(), nullptr) << p;
        EXPECT_NEAR((*static_cast<const osg::Vec3Array*>(g->getNormalArray()))[0].z(), 1.0, 1e-6);
        const osg::Material* m = dynamic_cast<const osg::Material*>(g->getStateSet()->getAttribute(osg::StateAttribute::MATERIAL));
        ASSERT_NE(m, nullptr);
        EXPECT_NEAR(m->getDiffuse(osg::Material::FRONT).y(), 0.25, 1e-6);
    }
}

TEST(Gltf, AllIndexTypesAndStripAndFanModes)
{
    Files f;
    for (int type : {5121, 5123, 5125})
    {
        Quad q;
        q.indexType = type;
        ASSERT_TRUE(read(f.write("t" + std::to_string(type) + ".gltf", q.embedded())).validNode()) << type;
    }
    for (int mode : {5, 6})
    {
        Quad q;
        q.mode = mode;
        q.index = {0, 1, 3, 2};
        if (mode == 6) q.index = {0, 1, 2, 3};
        osg::ref_ptr<osg::Node> n = read(f.write("m" + std::to_string(mode) + ".gltf", q.embedded())).getNode();
        ASSERT_TRUE(n.valid()) << mode;
        osg::Matrixd w;
        const osg::Geometry* g = firstGeometry(n.get(), w);
        ASSERT_NE(g, nullptr);
        EXPECT_EQ(g->getPrimitiveSet(0)->getMode(), GLenum(mode == 5 ? GL_TRIANGLE_STRIP : GL_TRIANGLE_FAN));
    }
}

TEST(Gltf, MalformedFilesGetClearErrors)
{
    Files f;
    auto error = [&](const std::string& name, const std::string& text) {
        osgDB::ReaderWriter::ReadResult r = read(f.write(name, text));
        EXPECT_FALSE(r.validNode()) << name;
        return r.message();
    };
    {
        Quad q;
        q.index = {0, 1, 9, 0, 2, 3};
        const std::string e = error("range.gltf", q.embedded());
        EXPECT_NE(e.find("index 9 at position 2 is out of range (4 vertices)"), std::string::npos) << e;
        EXPECT_NE(e.find("range.gltf"), std::string::npos) << e;
    }
    {
        Quad q;
        const std::string e = error("nobuffer.gltf", q.json("{\"byteLength\":64,\"uri\":\"missing.bin\"}"));
        EXPECT_NE(e.find("missing.bin"), std::string::npos) << e;
    }
    {
        // A buffer or an image whose uri names a directory, a device or a fifo: ext4 gives a
        // directory's size as 2^63 - 1, and tinygltf's own reader asked for that much memory.
        for (const std::string uri : {".", "sub", "../../dev/null"})
        {
            Quad q;
            fs::create_directories(f.dir / "sub");
            const std::string e = error("dirbuffer.gltf", q.json("{\"byteLength\":64,\"uri\":\"" + uri + "\"}"));
            EXPECT_NE(e.find("not found : " + uri), std::string::npos) << e;
        }
    }
    {
        Quad q;
        q.positionType = "VEC2";
        const std::string e = error("type.gltf", q.embedded());
        EXPECT_NE(e.find("POSITION: accessor 0 has 2 components per element, expected 3"), std::string::npos) << e;
    }
    {
        Quad q;
        q.positions[4] = INFINITY;
        const std::string e = error("inf.gltf", q.embedded());
        EXPECT_NE(e.find("vertex 1 is (1, inf, 0), not finite"), std::string::npos) << e;
    }
    {
        Quad q;
        q.scene = false;
        const std::string e = error("noscene.gltf", q.embedded());
        EXPECT_NE(e.find("no scene"), std::string::npos) << e;
    }
    {
        const std::string e = error("garbage.gltf", "{ this is not json");
        EXPECT_FALSE(e.empty());
        std::vector<std::uint8_t> g(64, 0x41);
        EXPECT_FALSE(read(f.write("garbage.glb", g)).validNode());
    }
    {
        // A buffer view past the end of its buffer.
        Quad q;
        std::string j = q.embedded();
        const std::string from = "\"byteOffset\":48,\"byteLength\":12";
        j.replace(j.find(from), from.size(), "\"byteOffset\":48,\"byteLength\":4000");
        const std::string e = error("short.gltf", j);
        EXPECT_NE(e.find("indices: accessor 1"), std::string::npos) << e;
    }
}

TEST(Gltf, BaseColorTextureAndTexcoords)
{
    const std::vector<std::uint8_t> bmp = bmp2x2();
    std::vector<std::uint8_t> buf(48 + 32 + 12);
    const float pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    const std::uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::memcpy(buf.data(), pos, 48);
    std::memcpy(buf.data() + 48, uv, 32);
    std::memcpy(buf.data() + 80, idx, 12);
    std::ostringstream j;
    j << "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
         "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2,\"material\":0}]}],"
         "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
         "\"textures\":[{\"source\":0}],\"images\":[{\"uri\":\"data:image/bmp;base64,"
      << base64(bmp)
      << "\"}],"
         "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]},"
         "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
         "{\"bufferView\":2,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}],"
         "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":32},"
         "{\"buffer\":0,\"byteOffset\":80,\"byteLength\":12}],"
         "\"buffers\":["
      << embeddedBuffer(buf) << "]}";
    Files f;
    osg::ref_ptr<osg::Node> n = osgDB::readRefNodeFile(f.write("textured.gltf", j.str()));
    ASSERT_TRUE(n.valid());
    osg::Matrixd w;
    const osg::Geometry* g = firstGeometry(n.get(), w);
    ASSERT_NE(g, nullptr);
    const osg::Vec2Array* tc = dynamic_cast<const osg::Vec2Array*>(g->getTexCoordArray(0));
    ASSERT_TRUE(tc && tc->size() == 4u);
    EXPECT_EQ((*tc)[2], osg::Vec2(1, 1));
    const osg::Texture2D* tex = dynamic_cast<const osg::Texture2D*>(g->getStateSet()->getTextureAttribute(0, osg::StateAttribute::TEXTURE));
    ASSERT_NE(tex, nullptr);
    const osg::Image* im = tex->getImage();
    ASSERT_TRUE(im && im->s() == 2 && im->t() == 2);
    // Row 0 is the image's top (glTF's v = 0): red, then green.
    const unsigned char* p = im->data(0, 0);
    const int comps = im->getPixelFormat() == GL_RGBA ? 4 : 3;
    EXPECT_EQ(int(p[0]), 255);
    EXPECT_EQ(int(p[1]), 0);
    EXPECT_EQ(int(p[comps + 1]), 255) << "second texel of the top row is green";
}

// Seven primitives of one quad, one material each, as fixed function must draw them: an alpha
// test at MASK's cutoff with a clamped, mirrored, nearest sampler and a texture transform that
// names another coordinate set; BLEND blended in the transparent bin; an emissive factor; an
// unlit colour; a base colour factor times COLOR_0; an emissive texture's mean colour; a
// specular-glossiness diffuse with an emissive strength. And
// what is not glTF refused by name.
namespace {

std::string materialsGltf(const std::string& alphaMode0, int wrapS, std::string image = "")
{
    // The image: a 2x2 BMP embedded, unless another image object is given.
    if (image.empty()) image = "{\"uri\":\"data:image/bmp;base64," + base64(bmp2x2()) + "\"}";
    std::vector<std::uint8_t> buf(48 + 32 + 32 + 64 + 12);
    const float pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, uv0[8] = {0.9f, 0.9f, 0.9f, 0.9f, 0.9f, 0.9f, 0.9f, 0.9f},
                uv1[8] = {0, 0, 1, 0, 1, 1, 0, 1}, col[16] = {1, 1, 1, 1, 0.5f, 0.5f, 0.5f, 1, 1, 0, 0, 1, 0, 1, 0, 0.5f};
    const std::uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::memcpy(buf.data(), pos, 48);
    std::memcpy(buf.data() + 48, uv0, 32);
    std::memcpy(buf.data() + 80, uv1, 32);
    std::memcpy(buf.data() + 112, col, 64);
    std::memcpy(buf.data() + 176, idx, 12);
    std::ostringstream j;
    j << "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
         "\"extensionsUsed\":[\"KHR_texture_transform\",\"KHR_materials_unlit\"],\"meshes\":[{\"primitives\":[";
    for (int m = 0; m < 7; ++m)
        j << (m ? "," : "") << "{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1,\"TEXCOORD_1\":2" << (m == 4 ? ",\"COLOR_0\":3" : "")
          << "},\"indices\":4,\"material\":" << m << "}";
    j << "]}],\"materials\":["
         "{\"alphaMode\":\""
      << alphaMode0
      << "\",\"alphaCutoff\":0.3,\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0,"
         "\"extensions\":{\"KHR_texture_transform\":{\"offset\":[0.5,0],\"scale\":[0.5,0.5],\"rotation\":1.5707963267948966,\"texCoord\":1}}}}},"
         "{\"alphaMode\":\"BLEND\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,1,1,0.5]}},"
         "{\"emissiveFactor\":[0.5,0.25,0]},"
         "{\"extensions\":{\"KHR_materials_unlit\":{}},\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.2,0.4,0.6,1]}},"
         "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,1,1,0.5]}},"
         "{\"emissiveFactor\":[1,1,0.5],\"emissiveTexture\":{\"index\":0}},"
         "{\"emissiveFactor\":[0.25,0,0],\"extensions\":{\"KHR_materials_emissive_strength\":{\"emissiveStrength\":4},"
         "\"KHR_materials_pbrSpecularGlossiness\":{\"diffuseFactor\":[0.25,0.5,0.75,1],\"diffuseTexture\":{\"index\":0}}}}],"
         "\"samplers\":[{\"wrapS\":"
      << wrapS
      << ",\"wrapT\":33648,\"minFilter\":9728,\"magFilter\":9728}],"
         "\"textures\":[{\"source\":0,\"sampler\":0}],\"images\":["
      << image
      << "],"
         "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]},"
         "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
         "{\"bufferView\":2,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
         "{\"bufferView\":3,\"componentType\":5126,\"count\":4,\"type\":\"VEC4\"},"
         "{\"bufferView\":4,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}],"
         "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":32},"
         "{\"buffer\":0,\"byteOffset\":80,\"byteLength\":32},{\"buffer\":0,\"byteOffset\":112,\"byteLength\":64},"
         "{\"buffer\":0,\"byteOffset\":176,\"byteLength\":12},{\"buffer\":0,\"byteOffset\":176,\"byteLength\":21}],"
         "\"buffers\":["
      << embeddedBuffer(buf) << "]}";
    return j.str();
}

}

TEST(Gltf, MaterialsAreDrawnAsFixedFunctionCan)
{
    Files f;
    osg::ref_ptr<osg::Node> n = osgDB::readRefNodeFile(f.write("materials.gltf", materialsGltf("MASK", 33071)));
    ASSERT_TRUE(n.valid());
    osg::Matrixd w;
    ASSERT_NE(firstGeometry(n.get(), w), nullptr);
    const osg::Geode* geode = firstGeometry(n.get(), w)->getParent(0)->asGeode();
    ASSERT_TRUE(geode && geode->getNumDrawables() == 7u);
    auto geometry = [&](unsigned k) { return geode->getDrawable(k)->asGeometry(); };
    auto material = [&](unsigned k) {
        return dynamic_cast<const osg::Material*>(geometry(k)->getStateSet()->getAttribute(osg::StateAttribute::MATERIAL));
    };
    const osg::Vec4 black(0, 0, 0, 1);

    // MASK: alpha test at the cutoff; the sampler's modes; the transform on TEXCOORD_1.
    const osg::StateSet* mask = geometry(0)->getStateSet();
    const auto* af = dynamic_cast<const osg::AlphaFunc*>(mask->getAttribute(osg::StateAttribute::ALPHAFUNC));
    ASSERT_NE(af, nullptr);
    EXPECT_EQ(af->getFunction(), osg::AlphaFunc::GEQUAL);
    EXPECT_FLOAT_EQ(af->getReferenceValue(), 0.3f);
    EXPECT_EQ(mask->getMode(GL_ALPHA_TEST) & osg::StateAttribute::ON, osg::StateAttribute::ON);
    EXPECT_EQ(mask->getMode(GL_BLEND), osg::StateAttribute::INHERIT);
    const auto* tex = dynamic_cast<const osg::Texture2D*>(mask->getTextureAttribute(0, osg::StateAttribute::TEXTURE));
    ASSERT_NE(tex, nullptr);
    EXPECT_EQ(tex->getWrap(osg::Texture::WRAP_S), osg::Texture::CLAMP_TO_EDGE);
    EXPECT_EQ(tex->getWrap(osg::Texture::WRAP_T), osg::Texture::MIRROR);
    EXPECT_EQ(tex->getFilter(osg::Texture::MIN_FILTER), osg::Texture::NEAREST);
    EXPECT_EQ(tex->getFilter(osg::Texture::MAG_FILTER), osg::Texture::NEAREST);
    const auto* uv = dynamic_cast<const osg::Vec2Array*>(geometry(0)->getTexCoordArray(0));
    ASSERT_TRUE(uv && uv->size() == 4u);
    // (u, v) of TEXCOORD_1 scaled by a half, turned a quarter counter-clockwise, moved by (0.5, 0):
    // (0.5 v + 0.5, -0.5 u).
    const osg::Vec2 expected[4] = {{0.5f, 0.0f}, {0.5f, -0.5f}, {1.0f, -0.5f}, {1.0f, 0.0f}};
    for (int i = 0; i < 4; ++i)
    {
        EXPECT_NEAR((*uv)[i].x(), expected[i].x(), 1e-6) << "vertex " << i;
        EXPECT_NEAR((*uv)[i].y(), expected[i].y(), 1e-6) << "vertex " << i;
    }
    // The other primitives have no transform: TEXCOORD_0 as it is.
    const auto* plain = dynamic_cast<const osg::Vec2Array*>(geometry(1)->getTexCoordArray(0));
    ASSERT_TRUE(plain && plain->size() == 4u);
    EXPECT_FLOAT_EQ((*plain)[2].x(), 0.9f);

    // BLEND: blended, in the transparent bin, no alpha test.
    const osg::StateSet* blend = geometry(1)->getStateSet();
    const auto* bf = dynamic_cast<const osg::BlendFunc*>(blend->getAttribute(osg::StateAttribute::BLENDFUNC));
    ASSERT_NE(bf, nullptr);
    EXPECT_EQ(bf->getSource(), GLenum(GL_SRC_ALPHA));
    EXPECT_EQ(bf->getDestination(), GLenum(GL_ONE_MINUS_SRC_ALPHA));
    EXPECT_EQ(blend->getMode(GL_BLEND) & osg::StateAttribute::ON, osg::StateAttribute::ON);
    EXPECT_EQ(blend->getRenderingHint(), int(osg::StateSet::TRANSPARENT_BIN));
    EXPECT_EQ(blend->getAttribute(osg::StateAttribute::ALPHAFUNC), nullptr);
    ASSERT_NE(material(1), nullptr);
    EXPECT_FLOAT_EQ(material(1)->getDiffuse(osg::Material::FRONT).a(), 0.5f);
    EXPECT_EQ(material(1)->getEmission(osg::Material::FRONT), black);

    // Emission.
    ASSERT_NE(material(2), nullptr);
    EXPECT_EQ(material(2)->getEmission(osg::Material::FRONT), osg::Vec4(0.5f, 0.25f, 0.0f, 1.0f));
    EXPECT_EQ(material(2)->getEmission(osg::Material::BACK), osg::Vec4(0.5f, 0.25f, 0.0f, 1.0f));

    // Unlit: lighting off, the base colour as the one colour, no material.
    const osg::StateSet* unlit = geometry(3)->getStateSet();
    EXPECT_EQ(unlit->getMode(GL_LIGHTING), osg::StateAttribute::OFF);
    EXPECT_EQ(material(3), nullptr);
    const auto* one = dynamic_cast<const osg::Vec4Array*>(geometry(3)->getColorArray());
    ASSERT_TRUE(one && one->size() == 1u);
    EXPECT_EQ(geometry(3)->getColorArray()->getBinding(), osg::Array::BIND_OVERALL);
    EXPECT_EQ((*one)[0], osg::Vec4(0.2f, 0.4f, 0.6f, 1.0f));

    // Factor x COLOR_0, the material taking its diffuse from the vertex colours.
    ASSERT_NE(material(4), nullptr);
    EXPECT_EQ(material(4)->getColorMode(), osg::Material::DIFFUSE);
    const auto* colors = dynamic_cast<const osg::Vec4Array*>(geometry(4)->getColorArray());
    ASSERT_TRUE(colors && colors->size() == 4u);
    EXPECT_EQ((*colors)[1], osg::Vec4(0.25f, 0.5f, 0.5f, 0.5f));
    EXPECT_EQ((*colors)[3], osg::Vec4(0.0f, 1.0f, 0.0f, 0.25f));
    EXPECT_EQ(material(0)->getColorMode(), osg::Material::OFF) << "no vertex colours: the material's own diffuse";

    // An emissive texture: the factor times its mean colour (red, green, blue, white: a half).
    ASSERT_NE(material(5), nullptr);
    const osg::Vec4 e = material(5)->getEmission(osg::Material::FRONT);
    EXPECT_NEAR(e.r(), 0.5, 1e-6);
    EXPECT_NEAR(e.g(), 0.5, 1e-6);
    EXPECT_NEAR(e.b(), 0.25, 1e-6);

    // An older exporter's specular-glossiness material: its diffuse as the base colour; an
    // emissive strength multiplying the emissive factor.
    ASSERT_NE(material(6), nullptr);
    EXPECT_EQ(material(6)->getDiffuse(osg::Material::FRONT), osg::Vec4(0.25f, 0.5f, 0.75f, 1.0f));
    EXPECT_EQ(material(6)->getEmission(osg::Material::FRONT), osg::Vec4(1.0f, 0.0f, 0.0f, 1.0f));
    EXPECT_NE(geometry(6)->getStateSet()->getTextureAttribute(0, osg::StateAttribute::TEXTURE), nullptr);

    // Not glTF: refused, naming the field and the value.
    for (const auto& [name, text, field] :
         {std::tuple<std::string, std::string, std::string>{"badmode.gltf", materialsGltf("SOMETIMES", 33071), "alphaMode: \"SOMETIMES\""},
          std::tuple<std::string, std::string, std::string>{"badwrap.gltf", materialsGltf("MASK", 1234), "wrapS: 1234"}})
    {
        osgDB::ReaderWriter::ReadResult r = read(f.write(name, text));
        EXPECT_FALSE(r.validNode()) << name;
        EXPECT_NE(r.message().find(field), std::string::npos) << name << ": " << r.message();
    }
}

namespace {

// Three primitives of a quad: positions as unsigned shorts, normals as normalized bytes (a
// stride of 4) and coordinates as normalized unsigned bytes (KHR_mesh_quantization); float
// positions with a sparse substitution and normalized byte colours without a material; a sparse
// accessor with no buffer view of its own.
std::string quantizedGltf(int sparseIndex, int positionType)
{
    std::vector<std::uint8_t> b(140, 0);
    const std::uint16_t qpos[12] = {0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0}, idx[6] = {0, 1, 2, 0, 2, 3};
    std::memcpy(b.data(), qpos, 24);
    for (int v = 0; v < 4; ++v) b[std::size_t(24 + 4 * v + 2)] = 127;
    const std::uint8_t uv[8] = {0, 0, 255, 0, 255, 255, 0, 255};
    std::memcpy(b.data() + 40, uv, 8);
    std::memcpy(b.data() + 48, idx, 12);
    const float pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, moved[3] = {5, 5, 0};
    std::memcpy(b.data() + 60, pos, 48);
    const std::uint16_t si = std::uint16_t(sparseIndex);
    std::memcpy(b.data() + 108, &si, 2);
    std::memcpy(b.data() + 112, moved, 12);
    const std::uint8_t rgba[16] = {255, 0, 0, 255, 0, 255, 0, 255, 0, 255, 0, 255, 0, 255, 0, 255};
    std::memcpy(b.data() + 124, rgba, 16);
    const std::string sparse =
        "\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":5,\"componentType\":5123},\"values\":{\"bufferView\":6}}";
    std::ostringstream j;
    j << "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_mesh_quantization\"],\"extensionsRequired\":[\"KHR_mesh_quantization\"],"
         "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":["
         "{\"attributes\":{\"POSITION\":0,\"NORMAL\":1,\"TEXCOORD_0\":2},\"indices\":3},"
         "{\"attributes\":{\"POSITION\":4,\"COLOR_0\":6},\"indices\":3},{\"attributes\":{\"POSITION\":5},\"indices\":3}]}],"
         "\"accessors\":[{\"bufferView\":0,\"componentType\":"
      << positionType
      << ",\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[2,2,0]},"
         "{\"bufferView\":1,\"componentType\":5120,\"normalized\":true,\"count\":4,\"type\":\"VEC3\"},"
         "{\"bufferView\":2,\"componentType\":5121,\"normalized\":true,\"count\":4,\"type\":\"VEC2\"},"
         "{\"bufferView\":3,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"},"
         "{\"bufferView\":4,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[5,5,0],"
      << sparse
      << "},"
         "{\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[5,5,0],"
      << sparse
      << "},{\"bufferView\":7,\"componentType\":5121,\"normalized\":true,\"count\":4,\"type\":\"VEC4\"}],"
         "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":24},{\"buffer\":0,\"byteOffset\":24,\"byteLength\":16,\"byteStride\":4},"
         "{\"buffer\":0,\"byteOffset\":40,\"byteLength\":8},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":12},"
         "{\"buffer\":0,\"byteOffset\":60,\"byteLength\":48},"
         "{\"buffer\":0,\"byteOffset\":108,\"byteLength\":2},{\"buffer\":0,\"byteOffset\":112,\"byteLength\":12},"
         "{\"buffer\":0,\"byteOffset\":124,\"byteLength\":16}],"
         "\"buffers\":["
      << embeddedBuffer(b) << "]}";
    return j.str();
}

}

TEST(Gltf, QuantizedAttributesAndSparseAccessors)
{
    Files f;
    osg::ref_ptr<osg::Node> n = osgDB::readRefNodeFile(f.write("quantized.gltf", quantizedGltf(2, 5123)));
    ASSERT_TRUE(n.valid());
    osg::Matrixd w;
    const osg::Geode* geode = firstGeometry(n.get(), w)->getParent(0)->asGeode();
    ASSERT_TRUE(geode && geode->getNumDrawables() == 3u);
    auto vertex = [&](unsigned prim, unsigned i) {
        return (*dynamic_cast<const osg::Vec3Array*>(geode->getDrawable(prim)->asGeometry()->getVertexArray()))[i];
    };
    // Quantized: integers as they are, normalized ones mapped.
    EXPECT_EQ(vertex(0, 1), osg::Vec3(2, 0, 0));
    EXPECT_EQ(vertex(0, 2), osg::Vec3(2, 2, 0));
    const auto* normals = dynamic_cast<const osg::Vec3Array*>(geode->getDrawable(0)->asGeometry()->getNormalArray());
    ASSERT_TRUE(normals && normals->size() == 4u);
    EXPECT_EQ((*normals)[3], osg::Vec3(0, 0, 1));
    const auto* uv = dynamic_cast<const osg::Vec2Array*>(geode->getDrawable(0)->asGeometry()->getTexCoordArray(0));
    ASSERT_TRUE(uv && uv->size() == 4u);
    EXPECT_EQ((*uv)[2], osg::Vec2(1, 1));
    // Sparse: vertex 2 substituted, over the accessor's own values or over zeros.
    EXPECT_EQ(vertex(1, 1), osg::Vec3(1, 0, 0));
    EXPECT_EQ(vertex(1, 2), osg::Vec3(5, 5, 0));
    // COLOR_0 without a material: glTF's default material, white, so the colours are the diffuse.
    const osg::Geometry* colored = geode->getDrawable(1)->asGeometry();
    const auto* colors = dynamic_cast<const osg::Vec4Array*>(colored->getColorArray());
    ASSERT_TRUE(colors && colors->size() == 4u);
    EXPECT_EQ((*colors)[1], osg::Vec4(0, 1, 0, 1));
    const auto* m = colored->getStateSet()
        ? dynamic_cast<const osg::Material*>(colored->getStateSet()->getAttribute(osg::StateAttribute::MATERIAL))
        : nullptr;
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->getColorMode(), osg::Material::DIFFUSE);
    EXPECT_EQ(geode->getDrawable(0)->getStateSet(), nullptr) << "no material and no colours: GL's state, as before";
    EXPECT_EQ(vertex(2, 1), osg::Vec3(0, 0, 0));
    EXPECT_EQ(vertex(2, 2), osg::Vec3(5, 5, 0));

    for (const auto& [name, text, field] :
         {std::tuple<std::string, std::string, std::string>{"sparse-out-of-range.gltf", quantizedGltf(9, 5123),
                                                            "sparse indices: index 9 at position 0 is out of range (4 elements)"},
          std::tuple<std::string, std::string, std::string>{"int-positions.gltf", quantizedGltf(2, 5124),
                                                            "POSITION: accessor 0 has component type INT"}})
    {
        osgDB::ReaderWriter::ReadResult r = read(f.write(name, text));
        EXPECT_FALSE(r.validNode()) << name;
        EXPECT_NE(r.message().find(field), std::string::npos) << name << ": " << r.message();
    }
}

TEST(Gltf, CompressedGeometryIsNamedInTheError)
{
    // A Draco-compressed primitive as an exporter writes it: the accessors have no buffer view,
    // the geometry is in the extension's own buffer view, which this reader does not decode.
    Quad q;
    std::string j = q.embedded();
    const std::string view = "\"bufferView\":0,\"componentType\":5126";
    ASSERT_NE(j.find(view), std::string::npos);
    j.replace(j.find(view), view.size(), "\"componentType\":5126");
    const std::string prim = "\"indices\":1,";
    ASSERT_NE(j.find(prim), std::string::npos);
    j.replace(j.find(prim), prim.size(),
              prim + "\"extensions\":{\"KHR_draco_mesh_compression\":{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}},");
    j.insert(1, "\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],\"extensionsRequired\":[\"KHR_draco_mesh_compression\"],");
    Files f;
    osgDB::ReaderWriter::ReadResult r = read(f.write("draco.gltf", j));
    EXPECT_FALSE(r.validNode());
    EXPECT_NE(r.message().find("the file uses KHR_draco_mesh_compression, compressed geometry this reader does not decode"),
              std::string::npos)
        << r.message();
}

TEST(Gltf, AnImageThatCannotBeDecodedLeavesItsMaterialUntextured)
{
    // A BMP whose header claims 49153 x 4098 texels (the decoder asked for 800 MB: found by
    // fuzz_gltf), an image in a buffer view that runs past its buffer (this tinygltf hands the
    // decoder the view unchecked: a read past the buffer), a format that is no image: each is
    // refused before it is decoded, and the model reads without it.
    std::vector<std::uint8_t> huge = bmp2x2();
    const std::uint32_t w = 49153, h = 4098;
    std::memcpy(huge.data() + 18, &w, 4);
    std::memcpy(huge.data() + 22, &h, 4);
    std::vector<std::uint8_t> webp = {'R', 'I', 'F', 'F', 0, 0, 0, 0, 'W', 'E', 'B', 'P'};
    Files f;
    for (const std::string& image :
         {"{\"uri\":\"data:image/bmp;base64," + base64(huge) + "\"}", std::string("{\"bufferView\":5,\"mimeType\":\"image/png\"}"),
          "{\"uri\":\"data:image/webp;base64," + base64(webp) + "\"}"})
    {
        osgDB::ReaderWriter::ReadResult r = read(f.write("untextured.gltf", materialsGltf("MASK", 33071, image)));
        ASSERT_TRUE(r.validNode()) << image << ": " << r.message();
        osg::Matrixd m;
        const osg::Geode* geode = firstGeometry(r.getNode(), m)->getParent(0)->asGeode();
        ASSERT_TRUE(geode && geode->getNumDrawables() == 7u);
        const osg::StateSet* ss = geode->getDrawable(0)->asGeometry()->getStateSet();
        EXPECT_EQ(ss->getTextureAttribute(0, osg::StateAttribute::TEXTURE), nullptr) << image;
        EXPECT_NE(ss->getAttribute(osg::StateAttribute::ALPHAFUNC), nullptr) << "the rest of its material is kept";
        // The emissive texture's mean is white without its pixels: the factor alone.
        const auto* em = dynamic_cast<const osg::Material*>(
            geode->getDrawable(5)->asGeometry()->getStateSet()->getAttribute(osg::StateAttribute::MATERIAL));
        ASSERT_NE(em, nullptr);
        EXPECT_EQ(em->getEmission(osg::Material::FRONT), osg::Vec4(1.0f, 1.0f, 0.5f, 1.0f));
    }
}

// Seeds for fuzz/fuzz_gltf: the quads above in every index type and mode, JSON and glb, and
// broken ones, in <build>/fuzz-corpus/gltf.
TEST(Gltf, WritesTheFuzzSeedCorpus)
{
    const fs::path dir = fs::path(OSGRELIEF_CORPUS_DIR) / "gltf";
    fs::create_directories(dir);
    int n = 0;
    for (int type : {5121, 5123, 5125})
        for (int mode : {4, 5, 6})
        {
            Quad q;
            q.indexType = type;
            q.mode = mode;
            if (mode != 4) q.index = {0, 1, 2, 3};
            std::ofstream(dir / ("quad_" + std::to_string(type) + "_" + std::to_string(mode) + ".gltf")) << q.embedded();
            const std::vector<std::uint8_t> glb = q.glb();
            std::ofstream(dir / ("quad_" + std::to_string(type) + "_" + std::to_string(mode) + ".glb"), std::ios::binary)
                .write(reinterpret_cast<const char*>(glb.data()), std::streamsize(glb.size()));
            n += 2;
        }
    Quad bad;
    bad.positionType = "VEC2";
    std::ofstream(dir / "bad_type.gltf") << bad.embedded();
    bad = Quad();
    bad.index = {0, 1, 9};
    std::ofstream(dir / "bad_index.gltf") << bad.embedded();
    std::ofstream(dir / "materials.gltf") << materialsGltf("MASK", 33071);
    std::ofstream(dir / "quantized.gltf") << quantizedGltf(2, 5123);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), n + 4);
}

// Inputs that crashed fuzz_gltf once (fuzz/regressions/gltf): a clear error now, no crash.
TEST(Gltf, FuzzRegressionsGiveErrorsNotCrashes)
{
    int n = 0;
    for (const auto& e : fs::directory_iterator(fs::path(OSGRELIEF_SOURCE_DIR) / "fuzz" / "regressions" / "gltf"))
    {
        osgDB::ReaderWriter::ReadResult r = read(e.path().string());
        EXPECT_FALSE(r.validNode()) << e.path();
        EXPECT_FALSE(r.message().empty()) << e.path();
        ++n;
    }
    EXPECT_GE(n, 1);
    osgDB::ReaderWriter::ReadResult r =
        read((fs::path(OSGRELIEF_SOURCE_DIR) / "fuzz/regressions/gltf/four-triangle-indices.gltf").string());
    EXPECT_NE(r.message().find("do not make whole primitives"), std::string::npos) << r.message();
    // A BIN chunk whose length runs 4 bytes past the end: tinygltf read past the buffer.
    r = read((fs::path(OSGRELIEF_SOURCE_DIR) / "fuzz/regressions/gltf/bin-chunk-past-the-end.glb").string());
    EXPECT_NE(r.message().find("glb chunk 1 at offset 664: length 56 runs past the end of the data (724 bytes)"), std::string::npos)
        << r.message();
    // An accessor count no buffer holds: refused by its byte range before anything is allocated.
    r = read((fs::path(OSGRELIEF_SOURCE_DIR) / "fuzz/regressions/gltf/accessor-count-beyond-its-buffer.gltf").string());
    EXPECT_NE(r.message().find("POSITION: accessor 0 needs"), std::string::npos) << r.message();
}
