// The procedural city: archetypes in the triangle range asked for, with the facade detail they
// claim, and a layout without overlaps.
#include "City.h"

#include <osg/Geometry>

#include <gtest/gtest.h>

#include <set>

using namespace osgReliefScenes;

TEST(City, TwentyArchetypesEachBetween5kAnd50kTriangles)
{
    std::set<std::string> keys;
    for (int i = 0; i < 20; ++i)
    {
        const ArchetypeParams p = archetypeParams(i);
        osg::ref_ptr<osg::Geode> mesh = buildArchetypeMesh(p);
        const unsigned n = countTriangles(*mesh);
        EXPECT_GE(n, 5000u) << "archetype " << i;
        EXPECT_LE(n, 50000u) << "archetype " << i;
        keys.insert(p.key());
        // Base on z = 0, centred, as tall as its floors (plus roof equipment).
        const osg::BoundingBox b = mesh->getBoundingBox();
        EXPECT_NEAR(b.zMin(), 0.0, 1e-4) << i;
        EXPECT_GE(b.zMax(), p.height()) << i;
        EXPECT_NEAR(b.center().x(), 0.0, 0.5) << i;
        // Recessed windows: glass lies behind the wall plane, so the mesh has vertices strictly
        // inside the footprint at facade heights.
        const osg::Geometry* g = mesh->getDrawable(0)->asGeometry();
        const osg::Vec3Array* v = static_cast<const osg::Vec3Array*>(g->getVertexArray());
        ASSERT_EQ(v->size(), n * 3u);
        int recessed = 0;
        for (const osg::Vec3& q : *v)
            recessed += std::fabs(std::fabs(q.y()) - float(p.depth / 2 - p.recess)) < 1e-3f && q.z() > 1.0f && q.z() < p.floorHeight;
        EXPECT_GT(recessed, 0) << i;
        // Deterministic.
        EXPECT_EQ(countTriangles(*buildArchetypeMesh(archetypeParams(i))), n);
    }
    EXPECT_EQ(keys.size(), 20u) << "twenty different archetypes";
}

TEST(City, LayoutPlacesEveryBuildingOnItsOwnLot)
{
    for (int buildings : {1, 37, 1000, 10000})
    {
        const CityLayout c = layoutCity(buildings, 20);
        ASSERT_EQ(int(c.placements.size()), buildings);
        std::set<std::pair<long, long>> lots;
        std::set<int> kinds;
        for (const Placement& p : c.placements)
        {
            lots.insert({std::lround(p.position.x()), std::lround(p.position.y())});
            kinds.insert(p.archetype);
            EXPECT_TRUE(c.bounds.contains(p.position)) << buildings;
            EXPECT_GE(p.scale, 0.85);
            EXPECT_LE(p.scale, 1.15);
        }
        EXPECT_EQ(int(lots.size()), buildings) << "no two on one lot";
        if (buildings >= 1000) { EXPECT_EQ(kinds.size(), 20u); }
        // About square.
        const double ratio = (c.bounds.xMax() - c.bounds.xMin()) / (c.bounds.yMax() - c.bounds.yMin());
        if (buildings >= 1000) { EXPECT_NEAR(ratio, 1.0, 0.35) << buildings; }
    }
    EXPECT_EQ(cityPath(layoutCity(1000, 20), 50).size(), 50u);
}
