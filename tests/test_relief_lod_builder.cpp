// ReliefLODBuilder: a user's scene in, the same scene with one ReliefLOD per object out; shared
// and equal objects baked once, a content-addressed cache, shards, and bad scenes.
#include "City.h"
#include "Objects.h"

#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>
#include <osgRelief/ReliefLODBuilder>

#include <osg/Geode>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osg/ShapeDrawable>
#include <osg/Texture2D>
#include <osgDB/ReadFile>
#include <osgDB/Registry>
#include <osgDB/WriteFile>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sys/wait.h>
#include <limits>

namespace fs = std::filesystem;
using namespace osgRelief;

namespace {

struct TempDir
{
    fs::path path;
    explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid())))
    {
        fs::remove_all(path);
    }
    ~TempDir() { fs::remove_all(path); }
};

// Quick bakes: the builder's logic is under test here, not the bake.
ReliefLODBuilderOptions quick(const std::string& cache)
{
    ReliefLODBuilderOptions o;
    o.bake.layout = BakeLayout::Box6;
    o.bake.depthResolution = 32;
    o.bake.colorResolution = 32;
    o.bake.measure = false;
    o.minTriangles = 100;
    o.cacheDir = cache;
    o.jobs = 2;
    return o;
}

osg::ref_ptr<osg::MatrixTransform> place(osg::Node* n, double x, double y, const std::string& name = std::string())
{
    osg::ref_ptr<osg::MatrixTransform> t = new osg::MatrixTransform(osg::Matrix::translate(x, y, 0.0));
    t->setName(name);
    t->addChild(n);
    return t;
}

osg::ref_ptr<osg::Node> archetype(int a)
{
    return osgReliefScenes::buildArchetypeMesh(osgReliefScenes::archetypeParams(a));
}

// A room: one shared building placed 6 times, a second one twice by pointer and once as an equal
// copy made by deep copy, a car (unique), a tiny box (12 triangles: stays a mesh), a nested
// transform holding two things (one object), and an empty group.
osg::ref_ptr<osg::Group> scene(osg::ref_ptr<osg::Node>& shared)
{
    osg::ref_ptr<osg::Group> root = new osg::Group;
    shared = archetype(0);
    for (int k = 0; k < 6; ++k) root->addChild(place(shared.get(), 40.0 * k, 0.0, "tower " + std::to_string(k)));
    osg::ref_ptr<osg::Node> second = archetype(1);
    root->addChild(place(second.get(), 0.0, 60.0));
    root->addChild(place(second.get(), 40.0, 60.0));
    root->addChild(place(static_cast<osg::Node*>(second->clone(osg::CopyOp::DEEP_COPY_ALL)), 80.0, 60.0));
    root->addChild(place(osgReliefScenes::object("car").get(), 0.0, 120.0, "car"));
    osg::ref_ptr<osg::Geode> tiny = new osg::Geode;
    tiny->addDrawable(new osg::ShapeDrawable(new osg::Box(osg::Vec3(), 1.0f)));
    root->addChild(place(tiny.get(), 0.0, 160.0, "tiny box"));
    osg::ref_ptr<osg::MatrixTransform> pair = place(archetype(2).get(), 100.0, 120.0, "pair");
    pair->addChild(place(osgReliefScenes::object("statue").get(), 5.0, 0.0).get());
    root->addChild(pair.get());
    root->addChild(new osg::Group);
    return root;
}

std::vector<ReliefLOD*> lodsUnder(osg::Group* root)
{
    std::vector<ReliefLOD*> out;
    for (unsigned k = 0; k < root->getNumChildren(); ++k)
        if (osg::Group* t = root->getChild(k)->asGroup())
            for (unsigned j = 0; j < t->getNumChildren(); ++j)
                if (ReliefLOD* l = dynamic_cast<ReliefLOD*>(t->getChild(j))) out.push_back(l);
    return out;
}

}

TEST(ReliefLODBuilder, EachPlacementGetsAReliefLODAndEqualObjectsShareOneBake)
{
    TempDir cache("osgrelief_builder_cache");
    osg::ref_ptr<osg::Node> shared;
    osg::ref_ptr<osg::Group> root = scene(shared);
    int calls = 0;
    ReliefLODBuilderOptions o = quick(cache.path.string());
    o.progress = [&](int done, int total, int) {
        ++calls;
        EXPECT_LE(done, total);
    };
    ReliefLODBuilderReport report;
    std::string error;
    osg::ref_ptr<osg::Node> out = ReliefLODBuilder(o).build(root.get(), report, error);
    ASSERT_TRUE(out.valid()) << error;
    EXPECT_EQ(out.get(), root.get()) << "the scene is changed in place and keeps its root";
    SCOPED_TRACE(report.text());
    // Unique: tower, the second building (pointer-shared and deep-copied alike), the car, the pair.
    EXPECT_EQ(report.objects.size(), 4u);
    EXPECT_EQ(report.baked, 4);
    EXPECT_EQ(report.cached, 0);
    EXPECT_EQ(report.failed, 0);
    EXPECT_EQ(report.placements, 6 + 3 + 1 + 1);
    EXPECT_EQ(calls, 4) << "progress after each unique object";
    EXPECT_EQ(std::distance(fs::directory_iterator(cache.path), fs::directory_iterator()), 4);
    ASSERT_GE(report.leftAsMesh.size(), 1u);
    EXPECT_NE(report.text().find("tiny box: 12 triangles, fewer than 100"), std::string::npos) << report.text();

    const std::vector<ReliefLOD*> lods = lodsUnder(root.get());
    ASSERT_EQ(lods.size(), 11u);
    // The six towers: six ReliefLODs over the same mesh node and the same imposter.
    for (int k = 0; k < 6; ++k)
    {
        ASSERT_EQ(lods[std::size_t(k)]->getNumChildren(), 2u);
        EXPECT_EQ(lods[std::size_t(k)]->getChild(0), shared.get());
        EXPECT_EQ(lods[std::size_t(k)]->getChild(1), lods[0]->getChild(1));
        EXPECT_NE(dynamic_cast<ReliefImposter*>(lods[std::size_t(k)]->getChild(1)), nullptr);
    }
    EXPECT_EQ(std::set<ReliefLOD*>(lods.begin(), lods.end()).size(), lods.size()) << "a ReliefLOD per placement";
    // The deep copy is a different node with the same content: same imposter as the original.
    EXPECT_NE(lods[6]->getChild(0), lods[8]->getChild(0));
    EXPECT_EQ(lods[6]->getChild(1), lods[8]->getChild(1));
    EXPECT_NE(lods[6]->getChild(1), lods[0]->getChild(1));
    // The nested transform's two children became one object under one ReliefLOD.
    osg::Group* pair = root->getChild(11)->asGroup();
    ASSERT_EQ(pair->getNumChildren(), 1u);
    ASSERT_NE(dynamic_cast<ReliefLOD*>(pair->getChild(0)), nullptr);
    EXPECT_EQ(static_cast<ReliefLOD*>(pair->getChild(0))->getChild(0)->asGroup()->getNumChildren(), 2u);
    // The tiny box is untouched.
    osg::Group* tiny = root->getChild(10)->asGroup();
    EXPECT_NE(tiny->getChild(0)->asGeode(), nullptr);
    for (ReliefLOD* l : lods) EXPECT_DOUBLE_EQ(l->getThreshold(), 200.0);

    // Again on a fresh copy of the scene: everything from the cache, nothing baked.
    osg::ref_ptr<osg::Node> shared2;
    osg::ref_ptr<osg::Group> root2 = scene(shared2);
    ReliefLODBuilderReport again;
    ASSERT_TRUE(ReliefLODBuilder(quick(cache.path.string())).build(root2.get(), again, error).valid()) << error;
    EXPECT_EQ(again.baked, 0) << again.text();
    EXPECT_EQ(again.cached, 4);
    EXPECT_EQ(lodsUnder(root2.get()).size(), 11u);
}

// Shards bake disjoint parts into the shared cache and wrap nothing; a last pass assembles
// from the cache alone.
TEST(ReliefLODBuilder, ShardsBakeDisjointPartsAndAFinalPassAssembles)
{
    TempDir cache("osgrelief_builder_shards");
    int bakedByShards = 0;
    for (int k = 0; k < 2; ++k)
    {
        osg::ref_ptr<osg::Node> shared;
        osg::ref_ptr<osg::Group> root = scene(shared);
        ReliefLODBuilderOptions o = quick(cache.path.string());
        o.shardIndex = k;
        o.shardCount = 2;
        ReliefLODBuilderReport report;
        std::string error;
        ASSERT_TRUE(ReliefLODBuilder(o).build(root.get(), report, error).valid()) << error;
        EXPECT_EQ(lodsUnder(root.get()).size(), 0u) << "a shard wraps nothing";
        EXPECT_EQ(report.baked, 2) << report.text();
        bakedByShards += report.baked;
    }
    EXPECT_EQ(bakedByShards, 4);
    osg::ref_ptr<osg::Node> shared;
    osg::ref_ptr<osg::Group> root = scene(shared);
    ReliefLODBuilderReport report;
    std::string error;
    ASSERT_TRUE(ReliefLODBuilder(quick(cache.path.string())).build(root.get(), report, error).valid()) << error;
    EXPECT_EQ(report.baked, 0) << report.text();
    EXPECT_EQ(report.cached, 4);
    EXPECT_EQ(lodsUnder(root.get()).size(), 11u);

    ReliefLODBuilderOptions bad = quick(cache.path.string());
    bad.shardIndex = 2;
    bad.shardCount = 2;
    EXPECT_FALSE(ReliefLODBuilder(bad).build(root.get(), report, error).valid());
    EXPECT_NE(error.find("shard 3/2"), std::string::npos) << error;
}

// A cycle, NaN placements, an object that cannot be baked, an unusable cache folder: each is said
// and the rest goes on (or, for the folder, nothing starts).
TEST(ReliefLODBuilder, BadScenesAreReportedAndTheRestGoesOn)
{
    TempDir cache("osgrelief_builder_bad");
    osg::ref_ptr<osg::Group> root = new osg::Group;
    osg::ref_ptr<osg::Node> good = archetype(3);
    root->addChild(place(good.get(), 0.0, 0.0, "good"));
    // A transform whose matrix is NaN: its object's bound is not finite.
    osg::ref_ptr<osg::MatrixTransform> nan = place(archetype(4).get(), 0.0, 0.0, "nan");
    const double q = std::numeric_limits<double>::quiet_NaN();
    nan->setMatrix(osg::Matrix::translate(q, 0.0, 0.0));
    osg::ref_ptr<osg::Group> holder = new osg::Group;
    holder->addChild(nan.get());
    root->addChild(holder.get());
    // A cycle: a group that holds its own parent.
    osg::ref_ptr<osg::Group> a = new osg::Group, b = new osg::Group;
    a->setName("loop a");
    a->addChild(b.get());
    b->addChild(a.get());
    root->addChild(a.get());
    ReliefLODBuilderReport report;
    std::string error;
    osg::ref_ptr<osg::Node> out = ReliefLODBuilder(quick(cache.path.string())).build(root.get(), report, error);
    b->removeChildren(0, 1); // (break the cycle so the graph can be freed)
    ASSERT_TRUE(out.valid()) << error;
    SCOPED_TRACE(report.text());
    EXPECT_EQ(report.baked, 1);
    EXPECT_NE(report.text().find("cycle"), std::string::npos);
    EXPECT_NE(report.text().find("nan: its transform is not finite"), std::string::npos);
    EXPECT_EQ(dynamic_cast<ReliefLOD*>(nan->getChild(0)), nullptr) << "a broken placement stays as it was";
    ASSERT_EQ(root->getChild(0)->asGroup()->getNumChildren(), 1u);
    EXPECT_NE(dynamic_cast<ReliefLOD*>(root->getChild(0)->asGroup()->getChild(0)), nullptr);

    // A cycle in a scene without transforms (whose root would be the one object): no bound of it
    // is taken, nothing hangs, the cycle is said.
    {
        osg::ref_ptr<osg::Group> top = new osg::Group, c = new osg::Group;
        top->addChild(archetype(3).get());
        top->addChild(c.get());
        c->addChild(top.get());
        ReliefLODBuilderReport r;
        osg::ref_ptr<osg::Node> o2 = ReliefLODBuilder(quick(cache.path.string())).build(top.get(), r, error);
        c->removeChildren(0, 1);
        ASSERT_TRUE(o2.valid()) << error;
        EXPECT_NE(r.text().find("cycle"), std::string::npos) << r.text();
        EXPECT_EQ(r.baked + r.cached, 1) << "the archetype beside the cycle is still an object: " << r.text();
    }

    // An unusable cache: refused before anything is baked, and the scene is untouched.
    const fs::path file = cache.path / "not-a-folder";
    fs::create_directories(cache.path);
    { std::ofstream(file.string()) << "x"; }
    osg::ref_ptr<osg::Group> other = new osg::Group;
    other->addChild(place(archetype(3).get(), 0.0, 0.0));
    EXPECT_FALSE(ReliefLODBuilder(quick(file.string())).build(other.get(), report, error).valid());
    EXPECT_NE(error.find("not-a-folder"), std::string::npos) << error;
    EXPECT_EQ(dynamic_cast<ReliefLOD*>(other->getChild(0)->asGroup()->getChild(0)), nullptr);
    EXPECT_FALSE(ReliefLODBuilder(quick(cache.path.string())).build(nullptr, report, error).valid());
    ReliefLODBuilderOptions pattern = quick(cache.path.string());
    pattern.namePattern = "([unclosed";
    EXPECT_FALSE(ReliefLODBuilder(pattern).build(other.get(), report, error).valid());
    EXPECT_NE(error.find("name pattern"), std::string::npos) << error;
}

// Options choose the objects: a name pattern, a size range; a scene without transforms is one object.
// The cache's key changes with every bake option that changes the asset (a bake without the
// carve once read the carved one from the cache) and not with those that do not.
TEST(ReliefLODBuilder, TheCacheKeyFollowsEveryOptionTheBakeDependsOn)
{
    osg::ref_ptr<osg::Node> node = archetype(0);
    ReliefLODBuilderOptions base;
    const std::uint64_t key = ReliefLODBuilder(base).contentKey(node.get());
    std::vector<std::pair<std::string, std::function<void(BakeOptions&)>>> changes{
        {"carve", [](BakeOptions& b) { b.carveResolution = 0; }},
        {"measure", [](BakeOptions& b) { b.measure = false; }},
        {"measure size", [](BakeOptions& b) { b.measureDiameter = 64; }},
        {"measure samples", [](BakeOptions& b) { b.measureSupersample = 1; }},
        {"byte budget", [](BakeOptions& b) { b.byteBudget = 1 << 20; }},
        {"hull views", [](BakeOptions& b) { b.hullViews = 18; }},
        {"depth", [](BakeOptions& b) { b.depthResolution = 256; }},
        {"colour", [](BakeOptions& b) { b.colorResolution = 128; }},
        {"epsilon", [](BakeOptions& b) { b.epsilon = 0.02; }},
    };
    for (const auto& [what, change] : changes)
    {
        ReliefLODBuilderOptions o = base;
        change(o.bake);
        EXPECT_NE(ReliefLODBuilder(o).contentKey(node.get()), key) << what;
    }
    ReliefLODBuilderOptions same = base;
    same.bake.threads = 1;
    same.bake.strict = true;
    same.jobs = 1;
    EXPECT_EQ(ReliefLODBuilder(same).contentKey(node.get()), key);
    // The frustum's shape counts only for the frustum layout.
    ReliefLODBuilderOptions f = base;
    f.bake.layout = BakeLayout::Frustum;
    const std::uint64_t frustum = ReliefLODBuilder(f).contentKey(node.get());
    f.bake.frustum.height = 2.0;
    EXPECT_NE(ReliefLODBuilder(f).contentKey(node.get()), frustum);
    same.bake.frustum.height = 2.0;
    EXPECT_EQ(ReliefLODBuilder(same).contentKey(node.get()), key);
    EXPECT_NE(bakeOptionsKey(base.bakeOptions()).find("bake " + std::to_string(kBakeRevision)), std::string::npos);
}

// osg::Texture2D records its size when first applied, and the osgb writer writes it: a scene
// drawn before it is built must still key as it did when read (the cache would miss otherwise).
TEST(ReliefLODBuilder, TheCacheKeyIsTheSameBeforeAndAfterTheSceneIsDrawn)
{
    osg::ref_ptr<osg::Node> node = archetype(0);
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(8, 8, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    std::fill(image->data(), image->data() + image->getTotalSizeInBytes(), std::uint8_t(200));
    osg::ref_ptr<osg::Texture2D> texture = new osg::Texture2D(image.get());
    node->getOrCreateStateSet()->setTextureAttributeAndModes(0, texture.get());
    const ReliefLODBuilder builder{ReliefLODBuilderOptions()};
    const std::uint64_t read = builder.contentKey(node.get());
    texture->setTextureSize(8, 8); // what Texture2D::apply does on the first draw
    EXPECT_EQ(builder.contentKey(node.get()), read);
    EXPECT_EQ(texture->getTextureWidth(), 8) << "the key must put the texture's size back";
    EXPECT_EQ(texture->getTextureHeight(), 8);
    // The pixels still count.
    image->data()[0] = 10;
    image->dirty();
    EXPECT_NE(builder.contentKey(node.get()), read);
}

TEST(ReliefLODBuilder, OptionsChooseTheObjects)
{
    TempDir cache("osgrelief_builder_options");
    osg::ref_ptr<osg::Node> shared;
    osg::ref_ptr<osg::Group> root = scene(shared);
    ReliefLODBuilderOptions o = quick(cache.path.string());
    o.namePattern = "^tower";
    ReliefLODBuilderReport report;
    std::string error;
    ASSERT_TRUE(ReliefLODBuilder(o).build(root.get(), report, error).valid()) << error;
    EXPECT_EQ(report.objects.size(), 1u) << report.text();
    EXPECT_EQ(lodsUnder(root.get()).size(), 6u);

    // One model, no transforms: the whole of it is the one object, and the root is a ReliefLOD.
    osg::ref_ptr<osg::Group> model = new osg::Group;
    model->addChild(archetype(0).get());
    model->addChild(osgReliefScenes::object("car").get());
    ReliefLODBuilderReport one;
    osg::ref_ptr<osg::Node> out = ReliefLODBuilder(quick(cache.path.string())).build(model.get(), one, error);
    ASSERT_TRUE(out.valid()) << error;
    ASSERT_NE(dynamic_cast<ReliefLOD*>(out.get()), nullptr) << one.text();
    EXPECT_EQ(static_cast<ReliefLOD*>(out.get())->getChild(0), model.get());
}

// Rooms: a transform holding placements spread out is a collection, not one object; each of
// its things gets its own ReliefLOD (one bake for the shared one), through nested rooms too. A
// transform whose parts overlap (a building with a statue beside it inside its bounds) stays one.
TEST(ReliefLODBuilder, ARoomOfThingsIsSplitIntoItsThings)
{
    TempDir cache("osgrelief_builder_rooms");
    osg::ref_ptr<osg::Node> building = archetype(0);
    osg::ref_ptr<osg::Group> root = new osg::Group;
    osg::ref_ptr<osg::MatrixTransform> block = place(new osg::Group, 0.0, 0.0, "block");
    for (int r = 0; r < 2; ++r)
    {
        osg::ref_ptr<osg::MatrixTransform> room = place(new osg::Group, 0.0, 200.0 * r, "room " + std::to_string(r));
        for (int k = 0; k < 3; ++k) room->addChild(place(building.get(), 60.0 * k, 0.0, "house " + std::to_string(k)).get());
        block->addChild(room.get());
    }
    root->addChild(block.get());
    osg::ref_ptr<osg::MatrixTransform> pair = place(archetype(2).get(), 0.0, -200.0, "pair");
    pair->addChild(place(osgReliefScenes::object("statue").get(), 5.0, 0.0).get());
    root->addChild(pair.get());
    ReliefLODBuilderReport report;
    std::string error;
    ASSERT_TRUE(ReliefLODBuilder(quick(cache.path.string())).build(root.get(), report, error).valid()) << error;
    EXPECT_EQ(report.placements, 7) << report.text();
    ASSERT_EQ(report.objects.size(), 2u) << report.text();
    EXPECT_EQ(report.objects[0].placements, 6) << report.text();
    EXPECT_EQ(report.objects[1].placements, 1) << report.text();
    EXPECT_EQ(report.objects[1].name, "pair") << report.text();
}

// The command: a scene file in, shards baked side by side by GNU parallel (where installed;
// one after the other otherwise), a last run assembling, and the written scene read back with
// its ReliefLODs and imposters.
TEST(ReliefizeProgram, ShardsInParallelThenAssembleAndTheSceneReadsBack)
{
    TempDir dir("osgrelief_reliefize");
    fs::create_directories(dir.path);
    osg::ref_ptr<osg::Node> shared;
    osg::ref_ptr<osg::Group> root = scene(shared);
    const std::string in = (dir.path / "town.osgb").string(), out = (dir.path / "town-relief.osgb").string();
    ASSERT_TRUE(osgDB::writeNodeFile(*root, in));
    const std::string common = " --min-triangles 100 --layout box6 --depth-res 32 --color-res 32 --no-measure --quiet --jobs 1";
    const std::string prog = OSGRELIEFIZE;
    const bool gnuParallel = std::system("parallel --version 2>/dev/null | grep -q 'GNU parallel'") == 0;
    const std::string shards = gnuParallel ? "parallel --halt now,fail=1 " + prog + " " + in + " " + out + common + " --shard {}/2 ::: 1 2"
                                           : prog + " " + in + " " + out + common + " --shard 1/2 && " + prog + " " + in + " " + out + common +
                                                 " --shard 2/2";
    ASSERT_EQ(std::system((shards + " > " + (dir.path / "shards.log").string() + " 2>&1").c_str()), 0) << shards;
    EXPECT_FALSE(fs::exists(out)) << "a shard writes no scene";
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path / "town-relief-relief"), fs::directory_iterator()), 4) << "the shared cache";
    const std::string assemble = prog + " " + in + " " + out + common + " > " + (dir.path / "assemble.log").string() + " 2>&1";
    ASSERT_EQ(std::system(assemble.c_str()), 0);
    std::ifstream log(dir.path / "assemble.log");
    const std::string said((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_NE(said.find("0 baked, 4 from the cache, 0 failed"), std::string::npos) << said;
    osg::ref_ptr<osg::Node> back = osgDB::readRefNodeFile(out);
    ASSERT_TRUE(back.valid());
    std::vector<ReliefLOD*> lods = lodsUnder(back->asGroup());
    ASSERT_EQ(lods.size(), 11u);
    std::set<osg::Node*> imposters;
    for (ReliefLOD* l : lods)
    {
        ASSERT_EQ(l->getNumChildren(), 2u);
        auto* imp = dynamic_cast<ReliefImposter*>(l->getChild(1));
        ASSERT_NE(imp, nullptr);
        EXPECT_NE(imp->getAsset(), nullptr);
        imposters.insert(imp);
    }
    EXPECT_EQ(imposters.size(), 4u) << "shared imposters stay shared in the written file";
    // An output that cannot be written is refused before any bake.
    const std::string refused = prog + " " + in + " " + (dir.path / "no" / "such" / "x.osgb").string() + common + " > /dev/null 2>&1";
    const int status = std::system(refused.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2);
}

// Stock tools: the pseudo-loader "<scene>.reliefize" reads the scene with its objects wrapped,
// taking the builder's options from -O, and a bad option value is an error naming it.
TEST(ReliefizeLoader, ReadsASceneWithItsObjectsWrapped)
{
    TempDir dir("osgrelief_reliefize_loader");
    fs::create_directories(dir.path);
    osg::ref_ptr<osg::Node> shared;
    osg::ref_ptr<osg::Group> root = scene(shared);
    const std::string in = (dir.path / "room.osgb").string();
    ASSERT_TRUE(osgDB::writeNodeFile(*root, in));
    osg::ref_ptr<osgDB::Options> o = new osgDB::Options("minTriangles=100 layout=box6 depthRes=32 colorRes=32 noMeasure jobs=1");
    osg::ref_ptr<osg::Node> back = osgDB::readRefNodeFile(in + ".reliefize", o.get());
    ASSERT_TRUE(back.valid()) << "osgdb_reliefize (OSG_LIBRARY_PATH) did not read it";
    EXPECT_EQ(lodsUnder(back->asGroup()).size(), 11u);
    EXPECT_TRUE(fs::is_directory(dir.path / "room-relief")) << "the cache beside the scene";
    osgDB::ReaderWriter* rw = osgDB::Registry::instance()->getReaderWriterForExtension("reliefize");
    ASSERT_NE(rw, nullptr);
    EXPECT_TRUE(rw->readObject(in + ".reliefize", o.get()).validNode()) << "osgconv reads objects (all from the cache now)";
    osg::ref_ptr<osgDB::Options> bad = new osgDB::Options("depthRes=abc");
    const osgDB::ReaderWriter::ReadResult r = rw->readNode(in + ".reliefize", bad.get());
    EXPECT_FALSE(r.success());
    EXPECT_NE(r.message().find("depthRes=abc"), std::string::npos) << r.message();
}
