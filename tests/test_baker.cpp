// Baking analytic meshes on the headless GPU context, checked against a CPU ray cast of the mesh.
#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefBaker>

#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Material>
#include <osgUtil/LineSegmentIntersector>

#include <glm/geometric.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace osgRelief;

namespace {

// Triangle-soup builder with outward normals.
struct Mesh
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec3Array> n = new osg::Vec3Array;
    void tri(const osg::Vec3& a, const osg::Vec3& b, const osg::Vec3& c)
    {
        osg::Vec3 nn = (b - a) ^ (c - a);
        nn.normalize();
        for (const osg::Vec3& p : {a, b, c})
        {
            v->push_back(p);
            n->push_back(nn);
        }
    }
    void quad(const osg::Vec3& a, const osg::Vec3& b, const osg::Vec3& c, const osg::Vec3& d)
    {
        tri(a, b, c);
        tri(a, c, d);
    }
    void box(const osg::Vec3& lo, const osg::Vec3& hi)
    {
        const osg::Vec3 p[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), lo.z()}, {lo.x(), hi.y(), lo.z()},
                                {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()}, {hi.x(), hi.y(), hi.z()}, {lo.x(), hi.y(), hi.z()}};
        quad(p[0], p[3], p[2], p[1]);
        quad(p[4], p[5], p[6], p[7]);
        quad(p[0], p[1], p[5], p[4]);
        quad(p[1], p[2], p[6], p[5]);
        quad(p[2], p[3], p[7], p[6]);
        quad(p[3], p[0], p[4], p[7]);
    }
    osg::ref_ptr<osg::Geode> node(const osg::Vec4& color = osg::Vec4(0.8f, 0.5f, 0.2f, 1.0f))
    {
        osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
        g->setVertexArray(v.get());
        g->setNormalArray(n.get(), osg::Array::BIND_PER_VERTEX);
        g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, GLsizei(v->size())));
        osg::ref_ptr<osg::Material> m = new osg::Material;
        m->setDiffuse(osg::Material::FRONT_AND_BACK, color);
        g->getOrCreateStateSet()->setAttribute(m.get());
        osg::ref_ptr<osg::Geode> geode = new osg::Geode;
        geode->addDrawable(g.get());
        return geode;
    }
};

Mesh sphere(const osg::Vec3& c, float r, int slices = 48, int stacks = 24)
{
    Mesh m;
    auto p = [&](int i, int j) {
        const double th = M_PI * j / stacks, ph = 2 * M_PI * i / slices;
        return c + osg::Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)) * r;
    };
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i)
        {
            if (j > 0) m.tri(p(i, j), p(i, j + 1), p(i + 1, j + 1)); // wound outward
            if (j + 1 < stacks) m.tri(p(i, j), p(i + 1, j + 1), p(i + 1, j));
        }
    return m;
}

Mesh staircase()
{
    Mesh m;
    for (int s = 0; s < 4; ++s) m.box({0.25f * s, 0.0f, 0.0f}, {0.25f * s + 0.25f, 1.0f, 0.25f * (s + 1)});
    return m;
}

// Hollow square tube along x: outer side 1, wall 0.2, open ends.
Mesh tube()
{
    Mesh m;
    const float a = 0.5f, b = 0.3f, L = 1.5f;
    auto wall = [&](Mesh& into, float y0, float z0, float y1, float z1, bool out) {
        if (out) into.quad({-L, y0, z0}, {L, y0, z0}, {L, y1, z1}, {-L, y1, z1});
        else into.quad({-L, y0, z0}, {-L, y1, z1}, {L, y1, z1}, {L, y0, z0});
    };
    wall(m, -a, a, a, a, false); // top
    wall(m, a, -a, -a, -a, false); // bottom
    wall(m, a, a, a, -a, false); // +y side
    wall(m, -a, -a, -a, a, false); // -y side
    // inner faces and end rings
    wall(m, -b, b, b, b, true);
    wall(m, b, -b, -b, -b, true);
    wall(m, b, b, b, -b, true);
    wall(m, -b, -b, -b, b, true);
    return m;
}

osg::ref_ptr<HeadlessContext> context()
{
    static osg::ref_ptr<HeadlessContext> ctx;
    if (!ctx)
    {
        std::string error;
        ctx = HeadlessContext::create(error);
        EXPECT_TRUE(ctx.valid()) << error;
    }
    return ctx;
}

// CPU ray cast along the view's projection line through texel centre (i, j): the normalized
// height of the first mesh hit from the far face, 0 when none.
double castHeight(osg::Node* node, const ReliefView& view, double u, double v)
{
    const ReliefProjection p = view.projection();
    // From just beyond the far face, so a surface lying on it is not at the segment's very start.
    const glm::dvec3 top = p.toWorld({u, v, 1.0 + 1e-4}), bottom = p.toWorld({u, v, 0.0});
    osg::ref_ptr<osgUtil::LineSegmentIntersector> isect =
        new osgUtil::LineSegmentIntersector(osg::Vec3d(top.x, top.y, top.z), osg::Vec3d(bottom.x, bottom.y, bottom.z));
    osgUtil::IntersectionVisitor iv(isect.get());
    node->accept(iv);
    if (!isect->containsIntersections()) return 0.0;
    const osg::Vec3d w = isect->getFirstIntersection().getWorldIntersectPoint();
    return std::min(1.0, p.toNormalized({w.x(), w.y(), w.z()}).z);
}

// Every interior texel's baked height equals the CPU cast at its centre, or lies between the
// casts half a texel away (an edge between texel centres).
void expectHeightsMatchCast(osg::Node* node, const ReliefView& view, const char* what)
{
    const Heightfield& h = view.heights;
    const int W = h.width(), H = h.height();
    int mismatches = 0;
    for (int j = 1; j < H - 1; ++j)
        for (int i = 1; i < W - 1; ++i)
        {
            const double u = (i + 0.5) / W, v = (j + 0.5) / H;
            const double baked = h.at(i, j), cast = castHeight(node, view, u, v);
            if (std::fabs(baked - cast) < 1e-3) continue;
            double lo = cast, hi = cast;
            for (int k = 0; k < 4; ++k)
            {
                const double c = castHeight(node, view,
                                            u +
                                                (k == 0       ? 0.5
                                                     : k == 1 ? -0.5
                                                              : 0.0) /
                                                    W,
                                            v +
                                                (k == 2       ? 0.5
                                                     : k == 3 ? -0.5
                                                              : 0.0) /
                                                    H);
                lo = std::min(lo, c);
                hi = std::max(hi, c);
            }
            if (baked < lo - 1e-3 || baked > hi + 1e-3)
            {
                if (++mismatches < 5) ADD_FAILURE() << what << ": texel (" << i << ", " << j << ") baked " << baked << ", cast " << cast;
            }
        }
    EXPECT_EQ(mismatches, 0) << what;
}

BakeOptions options(BakeLayout layout, int n = 48)
{
    BakeOptions o;
    o.layout = layout;
    o.depthResolution = n;
    o.colorResolution = 2 * n;
    o.methods = {Method::Robust, Method::MaxMip};
    return o;
}

}

TEST(Baker, BoxSphereStaircaseMatchACpuRayCastWithinHalfATexel)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    ReliefBaker baker(ctx.get());
    Mesh box;
    box.box({0.0f, 0.0f, 0.0f}, {2.0f, 1.0f, 0.5f});
    const std::pair<const char*, osg::ref_ptr<osg::Node>> cases[] = {
        {"box", box.node()}, {"sphere", sphere({0, 0, 0}, 1.0f).node()}, {"staircase", staircase().node()}};
    for (const auto& c : cases)
    {
        ReliefAsset asset;
        BakeReport report;
        std::string error;
        ASSERT_TRUE(baker.bake(c.second.get(), options(BakeLayout::Box), asset, report, error)) << error;
        ASSERT_EQ(asset.views.size(), 1u);
        const ReliefView& v = asset.views[0];
        EXPECT_TRUE(v.heights.hasZeroBorder());
        EXPECT_EQ(v.radius.size(), v.heights.size());
        // Normals are shading data: at the colour resolution.
        EXPECT_EQ(v.normalWidth, v.colorWidth);
        EXPECT_EQ(v.normals.size(), std::size_t(v.colorWidth) * v.colorHeight);
        EXPECT_EQ(int(v.colorRGBA.size()), 96 * 96 * 4);
        expectHeightsMatchCast(c.second.get(), v, c.first);
        std::cout << c.first << ": " << report.text();
    }
}

TEST(Baker, BoxTopIsFlatWithUpwardNormalsAndItsColor)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    Mesh box;
    box.box({0.0f, 0.0f, 0.0f}, {2.0f, 1.0f, 0.5f});
    ReliefBaker baker(ctx.get());
    ReliefAsset asset;
    BakeReport report;
    std::string error;
    ASSERT_TRUE(baker.bake(box.node(osg::Vec4(0.8f, 0.5f, 0.2f, 1.0f)).get(), options(BakeLayout::Box), asset, report, error)) << error;
    const ReliefView& v = asset.views[0];
    const int n = v.heights.width();
    // The centre texel is on the top face: w = 1, normal +z; the material's diffuse colour is in
    // the material table, the texel holds texture 0's colour (white: none) at full coverage.
    EXPECT_NEAR(v.heights.at(n / 2, n / 2), 1.0, 1e-5);
    const int cn = v.colorWidth;
    const glm::vec3 nz = v.normals[std::size_t(cn / 2) * cn + cn / 2];
    EXPECT_NEAR(nz.z, 1.0, 1e-4);
    const std::uint8_t* px = &v.colorRGBA[(std::size_t(cn / 2) * cn + cn / 2) * 4];
    EXPECT_EQ(px[0], 255);
    EXPECT_EQ(px[3], 255);
    ASSERT_EQ(asset.materials.size(), 1u);
    EXPECT_FALSE(asset.materials[0].inherit);
    EXPECT_NEAR(asset.materials[0].diffuse[0].r, 0.8, 1e-6);
    EXPECT_NEAR(asset.materials[0].diffuse[0].g, 0.5, 1e-6);
    EXPECT_NEAR(asset.materials[0].diffuse[0].b, 0.2, 1e-6);
    // One texel of zero border beyond the footprint, and the discrepancy within a texel.
    EXPECT_EQ(v.heights.at(0, n / 2), 0.0f);
    EXPECT_GT(v.heights.at(1, n / 2), 0.99f);
    EXPECT_LE(v.maxDiscrepancy, 1.5 * v.texelSize);
    EXPECT_GT(v.texelSize, 0.0);
}

TEST(Baker, Cube6CoversAHollowTubeThatOneBoxCannot)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    osg::ref_ptr<osg::Node> node = tube().node();
    ReliefBaker baker(ctx.get());
    auto coverage = [&](BakeLayout layout) {
        ReliefAsset asset;
        BakeReport report;
        std::string error;
        EXPECT_TRUE(baker.bake(node.get(), options(layout, 64), asset, report, error)) << error;
        std::cout << bakeLayoutName(layout) << ": " << report.text();
        // Each view's heights are the mesh's along its own projection lines, frusta included.
        for (const ReliefView& v : asset.views) expectHeightsMatchCast(node.get(), v, bakeLayoutName(layout));
        // Fraction of points on the outer faces within 1.5 texels of some view's surface.
        int near = 0, total = 0;
        for (int face = 0; face < 4; ++face)
            for (int i = 0; i < 30; ++i)
                for (int k = 0; k < 10; ++k)
                {
                    const double x = -1.45 + 2.9 * i / 29.0, t = -0.45 + 0.9 * k / 9.0;
                    const glm::dvec3 q = face == 0 ? glm::dvec3(x, t, 0.5)
                        : face == 1                ? glm::dvec3(x, t, -0.5)
                        : face == 2                ? glm::dvec3(x, 0.5, t)
                                                   : glm::dvec3(x, -0.5, t);
                    ++total;
                    for (const ReliefView& v : asset.views)
                    {
                        const ReliefProjection pr = v.projection();
                        const glm::dvec3 nq = pr.toNormalized(q);
                        if (nq.x < 0 || nq.x > 1 || nq.y < 0 || nq.y > 1) continue;
                        const glm::dvec3 s = pr.toWorld({nq.x, nq.y, v.heights.sampleUV(nq.x, nq.y)});
                        if (glm::length(s - q) <= 1.5 * v.texelSize)
                        {
                            ++near;
                            break;
                        }
                    }
                }
        return double(near) / total;
    };
    const double box = coverage(BakeLayout::Box), cube = coverage(BakeLayout::Cube6);
    std::cout << "outer surface within 1.5 texels of a view: box " << box << ", cube6 " << cube << std::endl;
    EXPECT_LT(box, 0.6);
    EXPECT_GT(cube, 0.97);
}

TEST(Baker, AutoKeepsTheCandidateWithTheBestRenderedErrorWithinTheBudget)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    ReliefBaker baker(ctx.get());
    osg::ref_ptr<osg::Node> node = staircase().node();
    // Unlimited: the depth hull, which a single box view cannot match from below.
    BakeOptions o = options(BakeLayout::Auto);
    ReliefAsset asset;
    BakeReport report;
    std::string error;
    ASSERT_TRUE(baker.bake(node.get(), o, asset, report, error)) << error;
    EXPECT_EQ(report.layout, "hull") << report.text();
    EXPECT_EQ(asset.combine, ReliefAsset::Combine::Intersection);
    ASSERT_EQ(report.candidates.size(), 2u) << report.text();
    EXPECT_EQ(report.candidates[0].rfind("hull: PSNR", 0), 0u) << report.candidates[0];
    EXPECT_EQ(report.candidates[1].rfind("box: PSNR", 0), 0u) << report.candidates[1];
    EXPECT_TRUE(report.measured);
    EXPECT_EQ(report.fidelity.directions.size(), 14u);
    EXPECT_FALSE(report.verdict.empty());
    EXPECT_NE(report.text().find("auto kept hull"), std::string::npos) << report.text();
    // The report lists the kept views alone, one line each (it listed those of every family of
    // diagonals that had been the best so far), and says which family it kept of the four.
    EXPECT_EQ(report.views.size(), asset.views.size()) << report.text();
    for (std::size_t k = 0; k < report.views.size(); ++k)
        for (std::size_t j = 0; j < k; ++j) EXPECT_NE(report.views[j].name, report.views[k].name) << report.text();
    EXPECT_NE(report.text().find("toward the corners"), std::string::npos) << report.text();
    const std::size_t hullBytes = encodeReliefAsset(asset).size();
    // A budget below the hull's size: the box, which fits.
    o.byteBudget = hullBytes / 2;
    ASSERT_TRUE(baker.bake(node.get(), o, asset, report, error)) << error;
    EXPECT_EQ(report.layout, "box") << report.text();
    EXPECT_EQ(asset.views.size(), 1u);
    EXPECT_LE(encodeReliefAsset(asset).size(), o.byteBudget);
    EXPECT_NE(report.text().find("(over the budget)"), std::string::npos) << report.text();
    // A budget nothing fits: the smallest, and the report says so.
    o.byteBudget = 16;
    ASSERT_TRUE(baker.bake(node.get(), o, asset, report, error)) << error;
    EXPECT_EQ(report.layout, "box") << report.text();
    EXPECT_NE(report.text().find("none within the byte budget"), std::string::npos) << report.text();
}

TEST(Baker, APoorBakeSaysSoAndStrictFails)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    ReliefBaker baker(ctx.get());
    // A tube along x in one box view: from the sides and below it is not there at all.
    BakeOptions o = options(BakeLayout::Box, 32);
    ReliefAsset asset;
    BakeReport report;
    std::string error;
    ASSERT_TRUE(baker.bake(tube().node().get(), o, asset, report, error)) << error;
    EXPECT_TRUE(report.measured);
    EXPECT_TRUE(report.poor) << report.verdict;
    EXPECT_EQ(report.verdict.rfind("POOR: ", 0), 0u) << report.verdict;
    EXPECT_GT(report.fidelity.worstCoverageMismatch, 0.02);
    o.strict = true;
    EXPECT_FALSE(baker.bake(tube().node().get(), o, asset, report, error));
    EXPECT_NE(error.find("the bake is poor (strict)"), std::string::npos) << error;
    // The same object as a hull at the default resolutions is good.
    o = BakeOptions();
    o.layout = BakeLayout::Hull;
    o.strict = true;
    ASSERT_TRUE(baker.bake(tube().node().get(), o, asset, report, error)) << error << report.text();
    EXPECT_FALSE(report.poor) << report.verdict;
    EXPECT_EQ(report.verdict.rfind("good: ", 0), 0u) << report.verdict;
}

TEST(Baker, BadInputGetsAClearError)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    ReliefBaker baker(ctx.get());
    ReliefAsset asset;
    BakeReport report;
    std::string error;
    osg::ref_ptr<osg::Group> empty = new osg::Group;
    EXPECT_FALSE(baker.bake(empty.get(), options(BakeLayout::Box), asset, report, error));
    EXPECT_NE(error.find("no triangles"), std::string::npos) << error;
    BakeOptions bad = options(BakeLayout::Box);
    bad.depthResolution = 1;
    Mesh box;
    box.box({0, 0, 0}, {1, 1, 1});
    EXPECT_FALSE(baker.bake(box.node().get(), bad, asset, report, error));
    EXPECT_NE(error.find("depthResolution 1"), std::string::npos) << error;
    // NaN and infinite vertices are left out and reported; the rest bakes.
    Mesh mixed;
    mixed.box({0, 0, 0}, {1, 1, 1});
    mixed.tri({NAN, 0, 0}, {1, 0, 0}, {0, 1, 0});
    mixed.tri({INFINITY, 0, 0}, {1, 0, 0}, {0, 1, 0});
    ASSERT_TRUE(baker.bake(mixed.node().get(), options(BakeLayout::Box), asset, report, error)) << error;
    EXPECT_NE(report.text().find("2 triangles with NaN or infinite vertices"), std::string::npos) << report.text();
    EXPECT_GT(asset.views[0].heights.at(24, 24), 0.99f) << "the finite triangles of that geometry still bake";
    // A zero-thickness box (a flat square) still bakes: the thin side gets a small thickness.
    Mesh flat;
    flat.quad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});
    ASSERT_TRUE(baker.bake(flat.node().get(), options(BakeLayout::Box), asset, report, error)) << error;
    EXPECT_GT(asset.views[0].heights.at(24, 24), 0.0f);
}

// The default depth resolution follows the switch size: 512 at the default 200 px (measured:
// 256 loses 1-2 dB there), 256 at 100 px, 1024 at 400 px; an explicit one wins; a switch size
// that is not a positive number is refused by name.
TEST(Baker, TheDefaultResolutionFollowsTheSwitchSize)
{
    EXPECT_EQ(depthResolutionForSwitch(200.0), 512);
    EXPECT_EQ(depthResolutionForSwitch(100.0), 256);
    EXPECT_EQ(depthResolutionForSwitch(400.0), 1024);
    EXPECT_EQ(depthResolutionForSwitch(0.0), 32);
    EXPECT_EQ(depthResolutionForSwitch(1e9), 4096);
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    Mesh box;
    box.box({0, 0, 0}, {1, 1, 1});
    BakeOptions o;
    o.layout = BakeLayout::Box;
    o.colorResolution = 16;
    o.measure = false;
    EXPECT_EQ(o.depthResolution, 0);
    for (const auto& [diameter, texels] : {std::pair<double, int>{200.0, 512}, {60.0, 256}})
    {
        o.switchDiameter = diameter;
        ReliefAsset asset;
        BakeReport report;
        std::string error;
        ASSERT_TRUE(ReliefBaker(ctx.get()).bake(box.node().get(), o, asset, report, error)) << error;
        EXPECT_EQ(asset.views[0].heights.width(), texels) << diameter;
    }
    o.depthResolution = 64;
    ReliefAsset asset;
    BakeReport report;
    std::string error;
    ASSERT_TRUE(ReliefBaker(ctx.get()).bake(box.node().get(), o, asset, report, error)) << error;
    EXPECT_EQ(asset.views[0].heights.width(), 64);
    o.switchDiameter = -1.0;
    EXPECT_FALSE(ReliefBaker(ctx.get()).bake(box.node().get(), o, asset, report, error));
    EXPECT_NE(error.find("switchDiameter -1"), std::string::npos) << error;
}

// The bake's own measure (auto's choice, the verdict) renders at the switch size, within [32, 400]
// pixels, unless one is given: the verdict names the size it measured at; a bad size is refused
// by name.
TEST(Baker, TheMeasureRendersAtTheSwitchSize)
{
    BakeOptions o;
    EXPECT_EQ(o.measureDiameter, 0);
    EXPECT_EQ(o.measureDiameterUsed(), 200);
    o.switchDiameter = 90.0;
    EXPECT_EQ(o.measureDiameterUsed(), 90);
    o.switchDiameter = 5000.0;
    EXPECT_EQ(o.measureDiameterUsed(), 400);
    o.switchDiameter = 3.0;
    EXPECT_EQ(o.measureDiameterUsed(), 32);
    o.measureDiameter = 64;
    EXPECT_EQ(o.measureDiameterUsed(), 64);
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    Mesh box;
    box.box({0, 0, 0}, {1, 1, 1});
    o = BakeOptions();
    o.layout = BakeLayout::Box;
    o.depthResolution = 32;
    o.colorResolution = 16;
    for (const auto& [diameter, text] : {std::pair<double, const char*>{120.0, "120 px"}, {200.0, "200 px"}})
    {
        o.switchDiameter = diameter;
        ReliefAsset asset;
        BakeReport report;
        std::string error;
        ASSERT_TRUE(ReliefBaker(ctx.get()).bake(box.node().get(), o, asset, report, error)) << error;
        EXPECT_NE(report.verdict.find(text), std::string::npos) << report.verdict;
    }
    EXPECT_NE(bakeOptionsKey(o), [&] { BakeOptions b = o; b.measureDiameter = 64; return bakeOptionsKey(b); }());
    o.measureDiameter = 4;
    ReliefAsset asset;
    BakeReport report;
    std::string error;
    EXPECT_FALSE(ReliefBaker(ctx.get()).bake(box.node().get(), o, asset, report, error));
    EXPECT_NE(error.find("measureDiameter 4"), std::string::npos) << error;
}

TEST(Baker, Box6FitsTheSixFrustaToTheBoundingBox)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    // A tower four times as tall as wide, a ledge round it at every storey.
    Mesh m;
    m.box({0, 0, 0}, {1, 1, 4});
    for (float z : {0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.0f, 3.5f}) m.box({-0.08f, -0.08f, z}, {1.08f, 1.08f, z + 0.04f});
    for (BakeLayout layout : {BakeLayout::Cube6, BakeLayout::Box6})
    {
        ReliefAsset asset;
        BakeReport report;
        ASSERT_TRUE(ReliefBaker(ctx.get()).bake(m.node().get(), options(layout, 64), asset, report, error)) << error;
        ASSERT_EQ(asset.views.size(), 6u) << bakeLayoutName(layout);
        // The +x view's far face (w = 1): on the cube's face 2 from the centre (cube6), or on
        // the box's face, spanning its whole height (box6), where it sees the facade head-on.
        const ReliefView& px = asset.views[0];
        const glm::dmat4 toWorld = glm::inverse(px.worldToNormalized);
        auto world = [&](double u, double v, double w) {
            const glm::dvec4 q = toWorld * glm::dvec4(u, v, w, 1.0);
            return glm::dvec3(q) / q.w;
        };
        const glm::dvec3 a = world(0.5, 0.5, 1.0), lo = world(0.0, 0.0, 1.0), hi = world(1.0, 1.0, 1.0);
        const bool box6 = layout == BakeLayout::Box6;
        EXPECT_NEAR(a.x, box6 ? 1.08 : 0.5 + 2.0, 0.01) << bakeLayoutName(layout);
        EXPECT_NEAR(std::fabs(hi.z - lo.z), 4.0, 0.2) << bakeLayoutName(layout);
        EXPECT_NEAR(std::fabs(hi.y - lo.y), box6 ? 1.16 : 4.0, 0.2) << bakeLayoutName(layout);
        for (const BakeReport::View& v : report.views) EXPECT_GT(v.coverage, 0.5) << bakeLayoutName(layout) << " " << v.name;
    }
    BakeLayout parsed;
    ASSERT_TRUE(parseBakeLayout("box6", parsed));
    EXPECT_EQ(parsed, BakeLayout::Box6);
}
