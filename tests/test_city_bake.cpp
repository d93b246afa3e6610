// The city's bake: each archetype once, cached, and a second run bakes only what is new; every
// placement is a ReliefLOD sharing its archetype's mesh and imposter.
#include "City.h"

#include <osg/PagedLOD>
#include <osgDB/ReadFile>

#include <gtest/gtest.h>

#include <filesystem>

namespace fs = std::filesystem;
using namespace osgReliefScenes;

TEST(CityBake, BakesEachArchetypeOnceAndReusesTheCache)
{
    const fs::path cache = fs::temp_directory_path() / ("osgrelief_citycache_" + std::to_string(::getpid()));
    fs::remove_all(cache);
    CityOptions o;
    o.buildings = 40;
    o.archetypes = 3;
    o.depthResolution = 32;
    o.colorResolution = 32;
    o.cacheDir = cache.string();
    o.jobs = 2;
    int calls = 0;
    o.progress = [&](int done, int total, int) {
        ++calls;
        EXPECT_LE(done, total);
    };
    City city;
    std::string error;
    ASSERT_TRUE(buildCity(o, city, error)) << error;
    EXPECT_EQ(city.baked, 3);
    EXPECT_EQ(city.cached, 0);
    EXPECT_EQ(calls, 3) << "progress after every archetype";
    EXPECT_EQ(std::distance(fs::directory_iterator(cache), fs::directory_iterator()), 3);
    // Every placement: a ReliefLOD whose children are its archetype's shared mesh and imposter.
    ASSERT_EQ(city.lods.size(), 40u);
    for (std::size_t k = 0; k < city.lods.size(); ++k)
    {
        const Archetype& a = city.archetypes[std::size_t(city.layout.placements[k].archetype)];
        ASSERT_EQ(city.lods[k]->getNumChildren(), 2u);
        EXPECT_EQ(city.lods[k]->getChild(0), a.mesh.get());
        EXPECT_EQ(city.lods[k]->getChild(1), a.imposter.get());
    }
    for (const Archetype& a : city.archetypes)
    {
        ASSERT_TRUE(a.imposter.valid());
        ASSERT_NE(a.imposter->getAsset(), nullptr);
        EXPECT_EQ(a.imposter->getAsset()->views.size(), 6u) << "box6";
    }

    // Again, with one archetype more: three from the cache, one baked.
    o.archetypes = 4;
    City again;
    ASSERT_TRUE(buildCity(o, again, error)) << error;
    EXPECT_EQ(again.cached, 3);
    EXPECT_EQ(again.baked, 1);
    // A damaged cache file is baked again (with a warning), not trusted.
    for (const auto& e : fs::directory_iterator(cache)) fs::resize_file(e.path(), 100);
    City damaged;
    ASSERT_TRUE(buildCity(o, damaged, error)) << error;
    EXPECT_EQ(damaged.baked, 4);
    // A cache folder that cannot be made is an error naming it.
    o.cacheDir = "/proc/osgrelief-no-such-place/cache";
    City none;
    EXPECT_FALSE(buildCity(o, none, error));
    EXPECT_NE(error.find("/proc/osgrelief-no-such-place/cache"), std::string::npos) << error;
    fs::remove_all(cache);
}

TEST(CityBake, PagedTilesHoldTheirBlocksBuildings)
{
    CityOptions o;
    o.buildings = 95;
    o.archetypes = 2;
    o.depthResolution = 16;
    o.colorResolution = 16;
    o.tileBlocks = 2;
    for (int pass = 0; pass < 2; ++pass) // two cities in one process: each pages its own tiles
    {
        o.buildings = pass == 0 ? 95 : 40;
        City city;
        std::string error;
        ASSERT_TRUE(buildCity(o, city, error)) << error;
        EXPECT_TRUE(city.lods.empty()) << "paged placements are made when their tile loads";
        std::size_t placed = 0;
        int tiles = 0;
        for (unsigned k = 0; k < city.root->getNumChildren(); ++k)
        {
            osg::PagedLOD* tile = dynamic_cast<osg::PagedLOD*>(city.root->getChild(k));
            if (!tile) continue;
            ++tiles;
            osg::ref_ptr<osg::Node> loaded = osgDB::readRefNodeFile(tile->getFileName(0));
            ASSERT_TRUE(loaded.valid()) << tile->getFileName(0);
            placed += loaded->asGroup()->getNumChildren();
            // Every building of the tile lies within the tile's sphere.
            const osg::BoundingSphere b = loaded->getBound();
            EXPECT_LE((b.center() - tile->getCenter()).length() + b.radius(), tile->getRadius() * 1.3f) << tile->getFileName(0);
        }
        EXPECT_GT(tiles, 1);
        EXPECT_EQ(placed, std::size_t(o.buildings)) << "pass " << pass;
    }
    EXPECT_FALSE(osgDB::readRefNodeFile("0_0_0.osgreliefcitytile").valid()) << "the first city is gone";
}
