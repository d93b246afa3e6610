// Loading relief assets as a user does: readNodeFile("x.relief") gives a ReliefLOD whose mesh the
// DatabasePager loads only when a camera wants it; "model.osgt.relief" bakes on load and caches;
// osgconv bakes a glTF into a .relief that records its source.
#include "LodView.h"

#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>

#include <osg/PagedLOD>
#include <osgDB/ReadFile>
#include <osgDB/Registry>
#include <osgDB/WriteFile>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <thread>

namespace fs = std::filesystem;
using namespace osgRelief;
using osgRelief::test::ball;
using osgRelief::test::View;

namespace {

struct Dir
{
    fs::path path;
    explicit Dir(const std::string& name) : path(fs::temp_directory_path() / (name + std::to_string(::getpid())))
    {
        fs::remove_all(path);
        fs::create_directories(path / "assets");
    }
    ~Dir() { fs::remove_all(path); }
};

ReliefLOD* asLOD(osg::Node* n) { return dynamic_cast<ReliefLOD*>(n); }

osg::PagedLOD* pagedMesh(osg::Node* n)
{
    ReliefLOD* l = asLOD(n);
    return l && l->getNumChildren() == 2 ? dynamic_cast<osg::PagedLOD*>(l->getChild(0)) : nullptr;
}

// A box as glTF with an external buffer: 8 corners, 12 triangles.
void writeGltfBox(const fs::path& dir)
{
    std::vector<float> p;
    for (int k = 0; k < 8; ++k)
    {
        p.push_back(k & 1 ? 2.0f : 0.0f);
        p.push_back(k & 2 ? 1.0f : 0.0f);
        p.push_back(k & 4 ? 3.0f : 0.0f);
    }
    const std::uint16_t idx[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                   2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    std::ofstream bin(dir / "box.bin", std::ios::binary);
    bin.write(reinterpret_cast<const char*>(p.data()), 96);
    bin.write(reinterpret_cast<const char*>(idx), 72);
    std::ofstream(dir / "box.gltf")
        << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
           R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
           R"("accessors":[{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[0,0,0],"max":[2,1,3]},)"
           R"({"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}],)"
           R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":96},{"buffer":0,"byteOffset":96,"byteLength":72}],)"
           R"("buffers":[{"byteLength":168,"uri":"box.bin"}]})";
}

// The mesh file (d/ball.osgt) is a red ball; `asset` is baked from a green one and names that
// file as its source (from d/assets), so what is drawn says which child drew it.
void redMeshGreenImposter(HeadlessContext* ctx, const Dir& d, ReliefAsset& asset)
{
    ASSERT_TRUE(osgDB::writeNodeFile(*ball({1, 0, 0, 1}, 1.0f), (d.path / "ball.osgt").string()));
    BakeOptions o;
    o.depthResolution = 32;
    o.colorResolution = 32;
    BakeReport report;
    std::string error;
    osg::ref_ptr<osg::Node> green = ball({0, 1, 0, 1}, 1.0f);
    ASSERT_TRUE(ReliefBaker(ctx).bake(green.get(), o, asset, report, error)) << error;
    asset.source = "../ball.osgt";
}

#ifndef OSGRELIEF_TOOL_PREFIX
#define OSGRELIEF_TOOL_PREFIX ""
#endif

int run(const std::string& command)
{
    const int status = std::system((command + " > /dev/null 2>&1").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}

TEST(ReliefLoading, MeshIsPagedInOnlyWhenACameraWantsIt)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    Dir d("osgrelief_paged_");
    ReliefAsset asset;
    ASSERT_NO_FATAL_FAILURE(redMeshGreenImposter(ctx.get(), d, asset));
    const std::string file = (d.path / "assets" / "ball.relief").string();
    ASSERT_TRUE(writeReliefAsset(asset, file, error)) << error;

    osg::ref_ptr<osgDB::Options> opts = new osgDB::Options("threshold=100 hysteresis=0 crossFade=0");
    osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(file, opts.get());
    ReliefLOD* l = asLOD(node.get());
    ASSERT_NE(l, nullptr);
    EXPECT_EQ(l->getThreshold(), 100.0);
    EXPECT_EQ(l->getHysteresis(), 0.0);
    osg::PagedLOD* paged = pagedMesh(node.get());
    ASSERT_NE(paged, nullptr);
    EXPECT_EQ(fs::path(paged->getFileName(0)), (d.path / "ball.osgt").lexically_normal());
    EXPECT_EQ(paged->getNumChildren(), 0u);
    ASSERT_NE(dynamic_cast<ReliefImposter*>(l->getChild(1)), nullptr);
    // The sphere around the baked box, as osg::Geode bounds the ball's mesh (radius sqrt 3).
    const osg::BoundingSphere before = l->getBound();
    EXPECT_NEAR(before.radius(), std::sqrt(3.0), 0.01);

    View v(ctx.get(), node.get(), 120, 120);
    const double r = l->getBound().radius();
    // Small on screen: the imposter, and the mesh is never asked for.
    for (int f = 0; f < 20; ++f) v.frameAt(45.0, r, 60.0);
    EXPECT_EQ(v.drawn(), 'i');
    EXPECT_EQ(paged->getNumChildren(), 0u) << "an imposter-only view loads no mesh";
    // Large: the imposter stays until the pager has the mesh, then the mesh.
    v.frameAt(45.0, r, 110.0);
    EXPECT_EQ(v.drawn(), 'i') << "drawn while the mesh loads";
    for (int f = 0; f < 500 && paged->getNumChildren() == 0; ++f)
    {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        v.frameAt(45.0, r, 110.0);
    }
    ASSERT_EQ(paged->getNumChildren(), 1u) << "the DatabasePager loaded the mesh";
    EXPECT_NEAR(l->getBound().radius(), before.radius(), 0.01) << "the same sphere, so the switch does not move";
    v.frameAt(45.0, r, 110.0);
    EXPECT_EQ(v.drawn(), 'm');

    // imposterOnly: the bare imposter; and bad options name themselves.
    node = osgDB::readRefNodeFile(file, osg::ref_ptr<osgDB::Options>(new osgDB::Options("imposterOnly")).get());
    EXPECT_NE(dynamic_cast<ReliefImposter*>(node.get()), nullptr);
    osgDB::ReaderWriter::ReadResult rr = osgDB::Registry::instance()->readNode(file, osg::ref_ptr<osgDB::Options>(new osgDB::Options("threshold=far")).get());
    EXPECT_FALSE(rr.validNode());
    EXPECT_NE(rr.message().find("threshold=far"), std::string::npos) << rr.message();
}

TEST(ReliefLoading, ADamagedAssetDrawsItsMeshWithOneWarning)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    Dir d("osgrelief_damaged_");
    ReliefAsset asset;
    ASSERT_NO_FATAL_FAILURE(redMeshGreenImposter(ctx.get(), d, asset));
    const std::vector<std::uint8_t> good = encodeReliefAsset(asset);
    const std::string file = (d.path / "assets" / "ball.relief").string();
    auto install = [&](const std::vector<std::uint8_t>& bytes) {
        std::ofstream(file, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    };
    std::vector<std::uint8_t> flipped = good;
    flipped[good.size() * 3 / 4] ^= 0x10; // inside the last view's data
    const std::vector<std::uint8_t> truncated(good.begin(), good.begin() + std::ptrdiff_t(good.size() - 1000));
    struct Case { const char* what; std::vector<std::uint8_t> bytes; const char* says; };
    for (const Case& c : {Case{"a flipped bit", flipped, "the file is corrupt"}, Case{"a truncated copy", truncated, "truncated"}})
    {
        SCOPED_TRACE(c.what);
        install(c.bytes);
        osgRelief::test::NotifyCapture warnings(osg::WARN);
        osg::ref_ptr<osgDB::Options> opts = new osgDB::Options("threshold=100");
        osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(file, opts.get());
        ReliefLOD* l = asLOD(node.get());
        ASSERT_NE(l, nullptr) << warnings.text();
        osg::PagedLOD* paged = pagedMesh(node.get());
        ASSERT_NE(paged, nullptr);
        EXPECT_EQ(fs::path(paged->getFileName(0)), (d.path / "ball.osgt").lexically_normal());
        // Well inside the imposter's range: the pager brings the mesh and the mesh is drawn.
        View v(ctx.get(), node.get(), 120, 120);
        const double r = std::sqrt(3.0);
        for (int f = 0; f < 500 && paged->getNumChildren() == 0; ++f)
        {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
            v.frameAt(45.0, r, 40.0);
        }
        ASSERT_EQ(paged->getNumChildren(), 1u) << "the DatabasePager loaded the mesh";
        for (int f = 0; f < 3; ++f) v.frameAt(45.0, r, 40.0);
        EXPECT_EQ(v.drawn(), 'm');
        v.frameAt(45.0, r, 110.0);
        EXPECT_EQ(v.drawn(), 'm');
        // One message, naming the file, what is wrong and what is drawn instead.
        const std::string& text = warnings.text();
        EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
        EXPECT_NE(text.find(file), std::string::npos) << text;
        EXPECT_NE(text.find(c.says), std::string::npos) << text;
        EXPECT_NE(text.find("drawing its mesh " + (d.path / "ball.osgt").string()), std::string::npos) << text;
        std::vector<std::uint8_t> after(c.bytes.size());
        std::ifstream(file, std::ios::binary).read(reinterpret_cast<char*>(after.data()), std::streamsize(after.size()));
        EXPECT_EQ(after, c.bytes) << "the damaged file is left as it was";
    }

    // Where the mesh cannot stand in, the read fails and says why, both ways.
    install(flipped);
    osgDB::ReaderWriter::ReadResult rr =
        osgDB::Registry::instance()->readNode(file, osg::ref_ptr<osgDB::Options>(new osgDB::Options("imposterOnly")).get());
    EXPECT_FALSE(rr.validNode());
    EXPECT_NE(rr.message().find("the file is corrupt"), std::string::npos) << rr.message();
    fs::remove(d.path / "ball.osgt");
    rr = osgDB::Registry::instance()->readNode(file, nullptr);
    EXPECT_FALSE(rr.validNode());
    EXPECT_NE(rr.message().find("is not there to draw instead"), std::string::npos) << rr.message();
    // A damaged header names no mesh: the header's own error.
    std::vector<std::uint8_t> header = good;
    header[8] = std::uint8_t(kReliefAssetVersion + 1);
    install(header);
    rr = osgDB::Registry::instance()->readNode(file, nullptr);
    EXPECT_NE(rr.message().find("version " + std::to_string(kReliefAssetVersion + 1) + " is not supported"), std::string::npos) << rr.message();
}

TEST(ReliefLoading, PseudoLoaderBakesOnLoadAndCachesNextToTheModel)
{
    Dir d("osgrelief_pseudo_");
    const fs::path model = d.path / "ball.osgt", cache = d.path / "ball.osgt.relief";
    ASSERT_TRUE(osgDB::writeNodeFile(*ball({1, 0, 0, 1}, 1.0f), model.string()));
    osg::ref_ptr<osgDB::Options> opts = new osgDB::Options("layout=box depthRes=32 colorRes=16");
    // Without `cache`: baked, nothing written.
    osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(cache.string(), opts.get());
    ASSERT_NE(asLOD(node.get()), nullptr);
    EXPECT_EQ(pagedMesh(node.get()), nullptr) << "the model just read is the mesh child";
    EXPECT_FALSE(fs::exists(cache));

    opts = new osgDB::Options("layout=box depthRes=32 colorRes=16 cache");
    node = osgDB::readRefNodeFile(cache.string(), opts.get());
    ASSERT_NE(asLOD(node.get()), nullptr);
    ASSERT_TRUE(fs::exists(cache));
    ReliefAsset asset;
    std::string error;
    ASSERT_TRUE(readReliefAsset(cache.string(), asset, error)) << error;
    EXPECT_EQ(asset.source, "ball.osgt");
    ASSERT_EQ(asset.views.size(), 1u);
    EXPECT_EQ(asset.views[0].heights.width(), 32);
    const auto cachedAt = fs::last_write_time(cache);

    // Second load: the cache, as an asset (mesh paged), not re-baked.
    node = osgDB::readRefNodeFile(cache.string(), opts.get());
    EXPECT_NE(pagedMesh(node.get()), nullptr);
    EXPECT_EQ(fs::last_write_time(cache), cachedAt);

    // The model changed after the bake: baked again, cache rewritten.
    fs::last_write_time(model, cachedAt + std::chrono::seconds(5));
    node = osgDB::readRefNodeFile(cache.string(), opts.get());
    ASSERT_NE(asLOD(node.get()), nullptr);
    EXPECT_EQ(pagedMesh(node.get()), nullptr);
    EXPECT_NE(fs::last_write_time(cache), cachedAt);

    // Other bake options than the cached bake's: baked again with them, and the cache replaced.
    fs::last_write_time(model, cachedAt - std::chrono::seconds(10)); // the cache is the newer again
    const auto rebakedAt = fs::last_write_time(cache);
    {
        osgRelief::test::NotifyCapture capture(osg::NOTICE);
        node = osgDB::readRefNodeFile(cache.string(), osg::ref_ptr<osgDB::Options>(new osgDB::Options("layout=box depthRes=48 colorRes=16 cache")).get());
        EXPECT_NE(capture.text().find("baked with other options (depthRes=48, cached 32)"), std::string::npos) << capture.text();
        EXPECT_NE(capture.text().find("osgdb_relief: baking ball.osgt"), std::string::npos) << "progress at NOTICE: " << capture.text();
    }
    ASSERT_NE(asLOD(node.get()), nullptr);
    EXPECT_EQ(pagedMesh(node.get()), nullptr) << "baked, not read from the cache";
    ASSERT_TRUE(readReliefAsset(cache.string(), asset, error)) << error;
    EXPECT_EQ(asset.views[0].heights.width(), 48);
    EXPECT_NE(fs::last_write_time(cache), rebakedAt);
    // The same options again, or none that concern the bake: the cache.
    node = osgDB::readRefNodeFile(cache.string(), osg::ref_ptr<osgDB::Options>(new osgDB::Options("depthRes=48 cache")).get());
    EXPECT_NE(pagedMesh(node.get()), nullptr);
    node = osgDB::readRefNodeFile(cache.string(), osg::ref_ptr<osgDB::Options>(new osgDB::Options("threshold=150")).get());
    EXPECT_NE(pagedMesh(node.get()), nullptr);

    // A misspelt option is named, once per option string, with the known ones.
    {
        osgRelief::test::NotifyCapture capture(osg::WARN);
        for (int k = 0; k < 3; ++k)
            node = osgDB::readRefNodeFile(cache.string(), osg::ref_ptr<osgDB::Options>(new osgDB::Options("depthres=64")).get());
        const std::string said = capture.text();
        const std::size_t at = said.find("option 'depthres=64' is not one of osgdb_relief's");
        EXPECT_NE(at, std::string::npos) << said;
        EXPECT_NE(said.find("did you mean depthRes?"), std::string::npos) << said;
        EXPECT_EQ(said.find("depthres=64", at + 20), std::string::npos) << "once: " << said;
    }

    // Bad bake options: an error naming the option, no cache written.
    fs::remove(cache);
    for (const char* bad : {"depthRes=many cache", "depthRes=1 cache", "layout=sphere cache"})
    {
        osgDB::ReaderWriter::ReadResult rr = osgDB::Registry::instance()->readNode(cache.string(), osg::ref_ptr<osgDB::Options>(new osgDB::Options(bad)).get());
        EXPECT_FALSE(rr.validNode()) << bad;
        EXPECT_FALSE(rr.message().empty()) << bad;
        EXPECT_FALSE(fs::exists(cache)) << bad;
    }
    osgDB::ReaderWriter::ReadResult rr = osgDB::Registry::instance()->readNode(cache.string(), osg::ref_ptr<osgDB::Options>(new osgDB::Options("depthRes=many")).get());
    EXPECT_NE(rr.message().find("depthRes=many"), std::string::npos) << rr.message();
    EXPECT_FALSE(osgDB::readRefNodeFile((d.path / "nothing.osgt.relief").string()).valid());
}

TEST(ReliefLoading, AnAssetWhoseMeshIsMissingSaysSoOnceAndDrawsItsImposter)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    Dir d("osgrelief_nomesh_");
    ReliefAsset asset;
    redMeshGreenImposter(ctx.get(), d, asset);
    fs::remove(d.path / "ball.osgt"); // the model renamed, or the asset copied without it
    const std::string file = (d.path / "assets" / "green.relief").string();
    ASSERT_TRUE(writeReliefAsset(asset, file, error)) << error;
    std::string said;
    osg::ref_ptr<osg::Node> node;
    {
        osgRelief::test::NotifyCapture capture(osg::WARN);
        node = osgDB::readRefNodeFile(file);
        said = capture.text();
    }
    ASSERT_TRUE(node.valid());
    EXPECT_NE(dynamic_cast<ReliefImposter*>(node.get()), nullptr) << "the imposter alone, no pager asked for a mesh";
    EXPECT_NE(said.find("its mesh " + (d.path / "ball.osgt").string()), std::string::npos) << said;
    EXPECT_NE(said.find("is not there"), std::string::npos) << said;
    // Drawn at a mesh-sized distance for many frames: nothing more is said, the imposter draws.
    {
        osgRelief::test::NotifyCapture capture(osg::WARN);
        View v(ctx.get(), node.get(), 96, 96);
        for (int f = 0; f < 20; ++f) v.frameAt(45.0, node->getBound().radius(), 80.0);
        EXPECT_EQ(v.drawn(), 'i');
        EXPECT_EQ(capture.text(), "") << capture.text();
    }
}

TEST(ReliefLoading, OsgconvBakesAGltfIntoAReliefThatNamesIt)
{
    if (run("command -v osgconv") != 0) GTEST_SKIP() << "osgconv (Debian package openscenegraph) is not installed";
    Dir d("osgrelief_osgconv_");
    writeGltfBox(d.path);
    const fs::path out = d.path / "assets" / "box.relief";
    ASSERT_EQ(run(std::string(OSGRELIEF_TOOL_PREFIX) + "osgconv -O 'depthRes=32 colorRes=16' " + (d.path / "box.gltf").string() + " " + out.string()), 0);
    ReliefAsset asset;
    std::string error;
    ASSERT_TRUE(readReliefAsset(out.string(), asset, error)) << error;
    EXPECT_EQ(asset.source, "../box.gltf");
    ASSERT_FALSE(asset.views.empty());
    EXPECT_EQ(asset.views[0].heights.width(), 32);
    EXPECT_NEAR(asset.boundsMax.z - asset.boundsMin.z, 3.0, 1e-3);
    // And it reads back as a ReliefLOD paging in that glTF.
    osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(out.string());
    ASSERT_NE(pagedMesh(node.get()), nullptr);
    EXPECT_EQ(fs::path(pagedMesh(node.get())->getFileName(0)), (d.path / "box.gltf").lexically_normal());
}
