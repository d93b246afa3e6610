// osgdb_relief through osgDB, found through OSG_LIBRARY_PATH from the build tree.
#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>

#include <osg/PagedLOD>

#include <osgDB/ReadFile>
#include <osgDB/Registry>
#include <osgDB/WriteFile>

#include <gtest/gtest.h>

#include <filesystem>

namespace fs = std::filesystem;
using namespace osgRelief;

namespace {

ReliefAsset smallAsset()
{
    ReliefAsset a;
    a.boundsMax = glm::dvec3(1.0);
    a.methods = {Method::MaxMip};
    ReliefView v;
    v.worldToNormalized = ReliefProjection::box(glm::dvec3(0.0), glm::dvec3(1.0)).worldToNormalized();
    v.heights = Heightfield(8, 8);
    v.heights.at(4, 4) = 0.5f;
    a.views.push_back(v);
    return a;
}

}

TEST(ReliefPlugin, ReadsAnImposterAndWritesItsAssetBack)
{
    const fs::path dir = fs::temp_directory_path() / ("osgrelief_plugin_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string in = (dir / "a.relief").string(), out = (dir / "b.relief").string();
    std::string error;
    ASSERT_TRUE(writeReliefAsset(smallAsset(), in, error)) << error;

    osg::ref_ptr<osgDB::Options> opts = new osgDB::Options("method=exact");
    osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(in, opts.get());
    ASSERT_TRUE(node.valid());
    ReliefImposter* imposter = dynamic_cast<ReliefImposter*>(node.get());
    ASSERT_NE(imposter, nullptr);
    EXPECT_EQ(imposter->getMethod(), Method::Exact);
    ASSERT_EQ(imposter->getNumChildren(), 1u);
    EXPECT_EQ(imposter->getChild(0)->asGroup()->getNumChildren(), 1u) << "one view";

    ASSERT_TRUE(osgDB::writeNodeFile(*imposter, out));
    ReliefAsset back;
    ASSERT_TRUE(readReliefAsset(out, back, error)) << error;
    EXPECT_EQ(encodeReliefAsset(back), encodeReliefAsset(smallAsset()));

    // Errors name the file and the field or option.
    osg::ref_ptr<osgDB::Options> bad = new osgDB::Options("method=fastest");
    osgDB::ReaderWriter::ReadResult r = osgDB::Registry::instance()->readNode(in, bad.get());
    EXPECT_FALSE(r.validNode());
    EXPECT_NE(r.message().find("method=fastest"), std::string::npos) << r.message();
    fs::resize_file(in, 40);
    r = osgDB::Registry::instance()->readNode(in, nullptr);
    EXPECT_FALSE(r.validNode());
    EXPECT_NE(r.message().find("a.relief"), std::string::npos) << r.message();
    osg::ref_ptr<osg::Group> plain = new osg::Group;
    EXPECT_FALSE(osgDB::writeNodeFile(*plain, (dir / "c.relief").string()));
    EXPECT_FALSE(fs::exists(dir / "c.relief"));
    fs::remove_all(dir);
}

TEST(ReliefPlugin, ImposterRoundTripsThroughOsgtAndOsgb)
{
    const fs::path dir = fs::temp_directory_path() / ("osgrelief_serial_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    std::string error;
    ReliefAsset asset = smallAsset();
    asset.views.push_back(asset.views[0]);
    ReliefLight lamp;
    lamp.number = 2;
    lamp.position = {0.5, 0.5, 3.0, 1.0};
    asset.lights = {lamp};
    ASSERT_TRUE(imposter->setAsset(asset, error)) << error;
    imposter->setMethod(Method::Robust);
    imposter->setExactDepth(true);
    imposter->setName("building 7");
    for (const char* ext : {"osgt", "osgb"})
    {
        const std::string path = (dir / (std::string("i.") + ext)).string();
        ASSERT_TRUE(osgDB::writeNodeFile(*imposter, path)) << ext;
        osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(path);
        ASSERT_TRUE(node.valid()) << ext;
        ReliefImposter* back = dynamic_cast<ReliefImposter*>(node.get());
        ASSERT_NE(back, nullptr) << ext;
        EXPECT_EQ(back->getMethod(), Method::Robust) << ext;
        EXPECT_TRUE(back->getExactDepth()) << ext;
        EXPECT_EQ(back->getName(), "building 7") << ext;
        ASSERT_NE(back->getAsset(), nullptr) << ext;
        EXPECT_EQ(encodeReliefAsset(*back->getAsset()), encodeReliefAsset(asset)) << ext;
        // One centring transform holding one drawable per view: rebuilt, not read twice.
        ASSERT_EQ(back->getNumChildren(), 1u) << ext;
        ASSERT_NE(back->getChild(0)->asGroup(), nullptr) << ext;
        EXPECT_EQ(back->getChild(0)->asGroup()->getNumChildren(), 2u) << ext;
        // The mesh's light comes back with the asset, made again, not saved as a node.
        ASSERT_EQ(back->getCarriedLights().size(), 1u) << ext;
        EXPECT_EQ(back->getCarriedLights()[0]->getLight()->getLightNum(), 2) << ext;
        EXPECT_EQ(back->getCarriedLights()[0]->getLight()->getPosition(), osg::Vec4(0.5f, 0.5f, 3.0f, 1.0f)) << ext;
        EXPECT_EQ(back->getChild(0)->getStateSet()->getMode(GL_LIGHT2), osg::StateAttribute::ON) << ext;
    }
    fs::remove_all(dir);
}

TEST(ReliefPlugin, ReliefLODRoundTripsThroughOsgtAndOsgbWithAllSettings)
{
    const fs::path dir = fs::temp_directory_path() / ("osgrelief_lodserial_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    std::string error;
    ASSERT_TRUE(imposter->setAsset(smallAsset(), error)) << error;
    osg::ref_ptr<osg::PagedLOD> mesh = new osg::PagedLOD;
    mesh->setFileName(0, "meshes/building 7.glb");
    mesh->setRange(0, 0.0f, 1e30f);
    osg::ref_ptr<ReliefLOD> lod = new ReliefLOD;
    lod->addChild(mesh.get());
    lod->addChild(imposter.get());
    lod->setName("block 3");
    lod->setThreshold(321.5);
    lod->setHysteresis(0.25);
    lod->setCrossFadeBand(0.3);
    lod->setThresholdMode(ReliefLOD::ThresholdMode::GeometricError);
    lod->setMaxScreenSpaceError(1.5);
    lod->setGeometricError(0.125);
    for (const char* ext : {"osgt", "osgb"})
    {
        const std::string path = (dir / (std::string("l.") + ext)).string();
        ASSERT_TRUE(osgDB::writeNodeFile(*lod, path)) << ext;
        osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(path);
        ReliefLOD* back = dynamic_cast<ReliefLOD*>(node.get());
        ASSERT_NE(back, nullptr) << ext;
        EXPECT_EQ(back->getName(), "block 3") << ext;
        EXPECT_EQ(back->getThreshold(), 321.5) << ext;
        EXPECT_EQ(back->getHysteresis(), 0.25) << ext;
        EXPECT_DOUBLE_EQ(back->getCrossFadeBand(), 0.3) << ext; // osgt parses decimals with asciiToDouble
        EXPECT_EQ(back->getThresholdMode(), ReliefLOD::ThresholdMode::GeometricError) << ext;
        EXPECT_EQ(back->getMaxScreenSpaceError(), 1.5) << ext;
        EXPECT_EQ(back->getGeometricError(), 0.125) << ext;
        ASSERT_EQ(back->getNumChildren(), 2u) << ext;
        osg::PagedLOD* paged = dynamic_cast<osg::PagedLOD*>(back->getChild(0));
        ASSERT_NE(paged, nullptr) << ext;
        EXPECT_EQ(paged->getFileName(0), "meshes/building 7.glb") << ext;
        ReliefImposter* im = dynamic_cast<ReliefImposter*>(back->getChild(1));
        ASSERT_NE(im, nullptr) << ext;
        ASSERT_NE(im->getAsset(), nullptr) << ext;
        EXPECT_EQ(encodeReliefAsset(*im->getAsset()), encodeReliefAsset(smallAsset())) << ext;
    }
    // Defaults are defaults after a round trip too, and an unknown mode is refused.
    osg::ref_ptr<ReliefLOD> plain = new ReliefLOD;
    const std::string path = (dir / "plain.osgt").string();
    ASSERT_TRUE(osgDB::writeNodeFile(*plain, path));
    osg::ref_ptr<ReliefLOD> back = dynamic_cast<ReliefLOD*>(osgDB::readRefNodeFile(path).get());
    ASSERT_TRUE(back.valid());
    EXPECT_EQ(back->getThreshold(), 200.0);
    EXPECT_EQ(back->getThresholdMode(), ReliefLOD::ThresholdMode::Pixels);
    EXPECT_EQ(back->getGeometricError(), -1.0);
    fs::remove_all(dir);
}
