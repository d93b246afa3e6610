#include "Objects.h"

#include "City.h"
#include "MeshBuilder.h"

#include <stdexcept>

namespace osgReliefScenes {

osg::ref_ptr<osg::Geode> carMesh()
{
    MeshBuilder m;
    const osg::Vec4 paint(0.72f, 0.12f, 0.1f, 1), glass(0.15f, 0.18f, 0.22f, 1), rubber(0.08f, 0.08f, 0.08f, 1),
        chrome(0.75f, 0.75f, 0.78f, 1), light(0.95f, 0.92f, 0.7f, 1);
    const osg::Vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    // Lower body between the axles, the nose and the tail above the wheels.
    m.box(osg::Vec3(0, 0, 0.55f), X * 1.3f, Y * 0.9f, Z * 0.3f, paint);
    for (float e : {-1.0f, 1.0f})
    {
        m.box(osg::Vec3(e * 1.75f, 0, 0.62f), X * 0.45f, Y * 0.9f, Z * 0.23f, paint);
        m.box(osg::Vec3(e * 2.22f, 0, 0.45f), X * 0.04f, Y * 0.85f, Z * 0.12f, chrome); // bumpers
        for (float s : {-1.0f, 1.0f}) m.box(osg::Vec3(e * 2.2f, s * 0.6f, 0.68f), X * 0.03f, Y * 0.15f, Z * 0.06f, light);
    }
    // Cabin: pillars and roof over dark glass.
    m.box(osg::Vec3(-0.15f, 0, 1.12f), X * 0.95f, Y * 0.78f, Z * 0.26f, glass);
    m.box(osg::Vec3(-0.15f, 0, 1.41f), X * 1.0f, Y * 0.82f, Z * 0.04f, paint);
    for (float e : {-1.0f, 1.0f})
        for (float s : {-1.0f, 1.0f}) m.box(osg::Vec3(-0.15f + e * 0.95f, s * 0.78f, 1.12f), X * 0.06f, Y * 0.05f, Z * 0.27f, paint);
    // Mirrors.
    for (float s : {-1.0f, 1.0f}) m.box(osg::Vec3(0.75f, s * 0.98f, 0.98f), X * 0.08f, Y * 0.08f, Z * 0.06f, paint);
    // Wheels with hubs, under the arches.
    for (float e : {-1.0f, 1.0f})
        for (float s : {-1.0f, 1.0f})
        {
            const osg::Vec3 c(e * 1.45f, s * 0.8f, 0.36f);
            m.tube(c - Y * 0.14f, c + Y * 0.14f, 0.36f, 28, rubber);
            m.tube(c + Y * (s * 0.14f), c + Y * (s * 0.17f), 0.2f, 20, chrome);
        }
    return toGeode(m, "car");
}

osg::ref_ptr<osg::Geode> statueMesh()
{
    MeshBuilder m;
    const osg::Vec4 stone(0.7f, 0.68f, 0.62f, 1), bronze(0.45f, 0.35f, 0.22f, 1);
    const osg::Vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    // Stepped pedestal.
    m.box(osg::Vec3(0, 0, 0.1f), X * 0.6f, Y * 0.6f, Z * 0.1f, stone);
    m.box(osg::Vec3(0, 0, 0.35f), X * 0.45f, Y * 0.45f, Z * 0.15f, stone);
    m.box(osg::Vec3(0, 0, 0.55f), X * 0.52f, Y * 0.52f, Z * 0.05f, stone);
    // The figure: legs apart, torso, head, one arm raised, one on the hip.
    const float base = 0.6f;
    for (float s : {-1.0f, 1.0f})
    {
        m.tube(osg::Vec3(0.05f * s, s * 0.16f, base), osg::Vec3(0.0f, s * 0.11f, base + 0.85f), 0.075f, 20, bronze);
        m.ellipsoid(osg::Vec3(0.06f * s, s * 0.16f, base + 0.03f), osg::Vec3(0.13f, 0.06f, 0.04f), 16, 8, bronze); // feet
    }
    m.ellipsoid(osg::Vec3(0, 0, base + 1.2f), osg::Vec3(0.17f, 0.24f, 0.38f), 32, 20, bronze);
    m.ellipsoid(osg::Vec3(0, 0, base + 1.78f), osg::Vec3(0.11f, 0.1f, 0.13f), 24, 16, bronze);
    m.tube(osg::Vec3(0, 0, base + 1.55f), osg::Vec3(0, 0, base + 1.68f), 0.05f, 16, bronze); // neck
    m.tube(osg::Vec3(0, 0.24f, base + 1.45f), osg::Vec3(0.1f, 0.45f, base + 1.85f), 0.055f, 20, bronze);
    m.tube(osg::Vec3(0.1f, 0.45f, base + 1.85f), osg::Vec3(0.12f, 0.5f, base + 2.05f), 0.045f, 20, bronze); // raised forearm
    m.tube(osg::Vec3(0, -0.24f, base + 1.45f), osg::Vec3(0.15f, -0.38f, base + 1.15f), 0.055f, 20, bronze);
    m.tube(osg::Vec3(0.15f, -0.38f, base + 1.15f), osg::Vec3(0.12f, -0.22f, base + 1.0f), 0.045f, 20, bronze); // hand on hip
    return toGeode(m, "statue");
}

osg::ref_ptr<osg::Geode> buildingMesh()
{
    osg::ref_ptr<osg::Geode> g = buildArchetypeMesh(archetypeParams(3));
    g->setName("building");
    return g;
}

osg::ref_ptr<osg::Geode> heightfieldMesh(const osgRelief::Heightfield& f)
{
    MeshBuilder m;
    const int W = f.width(), H = f.height();
    const osg::Vec4 grey(0.8f, 0.8f, 0.8f, 1.0f);
    auto P = [&](int i, int j) { return osg::Vec3((i + 0.5f) / W, (j + 0.5f) / H, f.at(i, j)); };
    auto N = [&](int i, int j) {
        const float dx = (f.clampedAt(i + 1, j) - f.clampedAt(i - 1, j)) * 0.5f * W, dy = (f.clampedAt(i, j + 1) - f.clampedAt(i, j - 1)) * 0.5f * H;
        osg::Vec3 n(-dx, -dy, 1.0f);
        n.normalize();
        return n;
    };
    for (int j = 0; j + 1 < H; ++j)
        for (int i = 0; i + 1 < W; ++i)
        {
            const int q[6][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j}, {i + 1, j + 1}, {i, j + 1}};
            for (const auto& k : q)
            {
                m.v->push_back(P(k[0], k[1]));
                m.n->push_back(N(k[0], k[1]));
                m.c->push_back(grey);
            }
        }
    return toGeode(m, "heightfield");
}

const std::vector<std::string>& objectNames()
{
    static const std::vector<std::string> names{"car", "statue", "building"};
    return names;
}

osg::ref_ptr<osg::Geode> object(const std::string& name)
{
    if (name == "car") return carMesh();
    if (name == "statue") return statueMesh();
    if (name == "building") return buildingMesh();
    throw std::invalid_argument("no object named '" + name + "' (car, statue, building)");
}

}
