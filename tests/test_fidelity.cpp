// Fidelity (doc/design.md, Measurement, Shading, Layouts): the measure itself, imposters of boxes
// lit as fixed function lights their meshes for each material case, the depth hull holding every
// part of a mesh, and a mesh drawing the same pixels after an imposter as alone.
#include "City.h"
#include "Quantize.h"

#include <osgRelief/FidelityMeter>
#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>

#include <osg/AlphaFunc>
#include <osg/BlendFunc>
#include <osg/CullFace>
#include <osg/Geode>
#include <osg/io_utils>
#include <osg/Geometry>
#include <osg/LightModel>
#include <osg/LightSource>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osg/TexEnv>
#include <osg/Texture2D>
#include <osg/TriangleFunctor>
#include <osgViewer/Viewer>

#include <gtest/gtest.h>

#include <map>

#include <cmath>
#include <functional>
#include <iostream>
#include <limits>

using namespace osgRelief;

namespace {

osg::ref_ptr<HeadlessContext> context()
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    EXPECT_TRUE(ctx.valid()) << error;
    return ctx;
}

// A box of separate faces: per-face normals, texture coordinates 0..1 on each face, and (with
// `faceColours`) a colour per face as per-vertex colours. Each face is `cells` x `cells` quads:
// fixed function lights per vertex, the imposter per pixel, and the two agree as the mesh is
// tessellated (a positional light over one quad per face is Gouraud's, not the lighting's).
osg::ref_ptr<osg::Geometry> boxGeometry(const osg::Vec3& lo, const osg::Vec3& hi, bool faceColors, int cells = 1)
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array, n = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec2Array> t = new osg::Vec2Array;
    osg::ref_ptr<osg::Vec4Array> c = new osg::Vec4Array;
    const osg::Vec3 p[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), lo.z()}, {lo.x(), hi.y(), lo.z()},
                            {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()}, {hi.x(), hi.y(), hi.z()}, {lo.x(), hi.y(), hi.z()}};
    const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    const osg::Vec4 colors[6] = {{0.9f, 0.2f, 0.2f, 1}, {0.2f, 0.9f, 0.2f, 1}, {0.2f, 0.2f, 0.9f, 1},
                                 {0.9f, 0.9f, 0.2f, 1}, {0.2f, 0.9f, 0.9f, 1}, {0.9f, 0.2f, 0.9f, 1}};
    const osg::Vec2 uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int f = 0; f < 6; ++f)
    {
        const osg::Vec3 a = p[faces[f][0]], b = p[faces[f][1]], d = p[faces[f][3]];
        osg::Vec3 nn = (b - a) ^ (d - a);
        nn.normalize();
        for (int j = 0; j < cells; ++j)
            for (int i = 0; i < cells; ++i)
                for (int k : {0, 1, 2, 0, 2, 3})
                {
                    const float s = (float(i) + uv[k].x()) / float(cells), r = (float(j) + uv[k].y()) / float(cells);
                    v->push_back(a + (b - a) * s + (d - a) * r);
                    n->push_back(nn);
                    t->push_back(osg::Vec2(s, r));
                    c->push_back(colors[f]);
                }
    }
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(v.get());
    g->setNormalArray(n.get(), osg::Array::BIND_PER_VERTEX);
    g->setTexCoordArray(0, t.get(), osg::Array::BIND_PER_VERTEX);
    if (faceColors) g->setColorArray(c.get(), osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, GLsizei(v->size())));
    return g;
}

osg::ref_ptr<osg::Geode> geode(osg::Drawable* d)
{
    osg::ref_ptr<osg::Geode> g = new osg::Geode;
    g->addDrawable(d);
    return g;
}

// A smooth texture (ramps in red and green), so that the comparison is of shading, not of
// aliasing along sharp texture edges.
// 64^2 texels, alpha 255 where `opaque` says so and 0 elsewhere.
osg::ref_ptr<osg::Image> rampImage(const std::function<bool(int, int)>& opaque)
{
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(64, 64, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
        {
            unsigned char* px = image->data(x, y);
            px[0] = (unsigned char)(64 + 3 * x);
            px[1] = (unsigned char)(64 + 3 * y);
            px[2] = 160;
            px[3] = opaque(x, y) ? 255 : 0;
        }
    return image;
}

osg::ref_ptr<osg::Texture2D> rampTexture(bool alphaCutOut)
{
    // The cut-out: a square hole in the middle of each face.
    osg::ref_ptr<osg::Image> image = rampImage([&](int x, int y) { return !(alphaCutOut && x >= 20 && x < 44 && y >= 20 && y < 44); });
    osg::ref_ptr<osg::Texture2D> t = new osg::Texture2D(image.get());
    t->setFilter(osg::Texture::MIN_FILTER, osg::Texture::LINEAR);
    t->setFilter(osg::Texture::MAG_FILTER, osg::Texture::NEAREST);
    // Clamped to the edge texels, as the model readers set it: OSG's default (GL_CLAMP) blends
    // the black border into a face's edges wherever the texture is minified, that is at some
    // screen sizes and not at others, which no bake at one resolution can follow.
    t->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
    t->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
    return t;
}

osg::ref_ptr<osg::Material> material()
{
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setEmission(osg::Material::FRONT_AND_BACK, osg::Vec4(0.1f, 0.05f, 0.0f, 1));
    m->setAmbient(osg::Material::FRONT_AND_BACK, osg::Vec4(0.3f, 0.2f, 0.1f, 1));
    m->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(0.5f, 0.6f, 0.7f, 1));
    m->setSpecular(osg::Material::FRONT_AND_BACK, osg::Vec4(0.4f, 0.4f, 0.4f, 1));
    m->setShininess(osg::Material::FRONT_AND_BACK, 24.0f);
    return m;
}

struct Baked
{
    osg::ref_ptr<ReliefImposter> imposter;
    ReliefAsset asset;
    BakeReport report;
};

// A bake with these options, unmeasured, and its imposter.
Baked bake(HeadlessContext* ctx, osg::Node* mesh, BakeOptions o)
{
    o.measure = false;
    Baked b;
    std::string error;
    EXPECT_TRUE(ReliefBaker(ctx).bake(mesh, o, b.asset, b.report, error)) << error;
    b.imposter = new ReliefImposter;
    EXPECT_TRUE(b.imposter->setAsset(b.asset, error)) << error;
    return b;
}

// A hull of `views` views at n^2 (heights and colour), or at the default resolutions for n = 0.
BakeOptions hullOptions(int views, int n = 0)
{
    BakeOptions o;
    o.layout = BakeLayout::Hull;
    o.hullViews = views;
    if (n > 0) o.depthResolution = o.colorResolution = n;
    return o;
}

// A hull bake (or another layout's) at n^2 (heights and colour), or at the default resolutions
// for n = 0.
Baked bake(HeadlessContext* ctx, osg::Node* mesh, int n = 128, BakeLayout layout = BakeLayout::Hull,
           int carveResolution = BakeOptions().carveResolution)
{
    BakeOptions o;
    o.layout = layout;
    o.carveResolution = carveResolution;
    if (n > 0)
    {
        o.depthResolution = n;
        o.colorResolution = n;
    }
    return bake(ctx, mesh, o);
}

// The mesh against the imposter at `diameter` px, 2 x 2 samples, from `directions` (empty: the
// 14 of FidelityMeter), printed; the imposter's GL objects released from the meter afterwards.
FidelitySummary measureAgainst(HeadlessContext* ctx, osg::Node* mesh, osg::Node* imposter, std::vector<osg::Vec3d> directions = {},
                               int diameter = 160)
{
    FidelityOptions o;
    o.diameter = diameter;
    o.supersample = 2;
    o.directions = std::move(directions);
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx, o);
    const FidelitySummary s = meter->measure(mesh, imposter);
    std::cout << s.text() << std::endl;
    meter->release(imposter);
    return s;
}

// The mesh's world-space triangle corners, centroids and edge midpoints.
std::vector<glm::dvec3> meshPoints(osg::Node* node)
{
    struct Collect
    {
        std::vector<glm::dvec3>* out = nullptr;
        void operator()(const osg::Vec3& a, const osg::Vec3& b, const osg::Vec3& c)
        {
            for (const osg::Vec3& p : {a, b, c, (a + b) * 0.5f, (b + c) * 0.5f, (c + a) * 0.5f, (a + b + c) / 3.0f})
                out->push_back({p.x(), p.y(), p.z()});
        }
    };
    struct Visitor : osg::NodeVisitor
    {
        std::vector<glm::dvec3> points;
        Visitor() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
        void apply(osg::Drawable& d) override
        {
            osg::TriangleFunctor<Collect> f;
            std::vector<glm::dvec3> local;
            f.out = &local;
            d.accept(f);
            const osg::Matrixd m = osg::computeLocalToWorld(getNodePath());
            for (const glm::dvec3& p : local)
            {
                const osg::Vec3d w = osg::Vec3d(p.x, p.y, p.z) * m;
                points.push_back({w.x(), w.y(), w.z()});
            }
        }
    } v;
    node->accept(v);
    return v.points;
}

// How far a point lies outside the hull: the largest, over the views, of how far it is in front
// of the view's surface (w - h, in normalized units of that view); negative inside all.
double outsideHull(const ReliefAsset& a, const glm::dvec3& p)
{
    double worst = -std::numeric_limits<double>::infinity();
    for (const ReliefView& v : a.views)
    {
        // The cover to its exactness (half a bake sample: one sub-square); the heights exactly.
        const glm::dvec4 q = v.worldToNormalized * glm::dvec4(p, 1.0);
        worst = std::max(worst, q.z - v.solidTop(q.x, q.y, 1));
    }
    return worst;
}

}

TEST(Fidelity, TheDirectionsAreTheSixAxesAndTheEightDiagonals)
{
    const std::vector<osg::Vec3d> d = fidelityDirections(), off = fidelityDirectionsOffGrid();
    ASSERT_EQ(d.size(), 14u);
    ASSERT_EQ(off.size(), 14u);
    int axes = 0, below = 0;
    for (std::size_t k = 0; k < d.size(); ++k)
    {
        EXPECT_NEAR(d[k].length(), 1.0, 1e-12);
        EXPECT_NEAR(off[k].length(), 1.0, 1e-12);
        const double big = std::max({std::fabs(d[k].x()), std::fabs(d[k].y()), std::fabs(d[k].z())});
        axes += big > 0.999;
        below += d[k].z() < 0.0;
        // Turned off the axes: no direction within 10 degrees of an axis or a diagonal.
        for (const osg::Vec3d& g : d) EXPECT_LT(off[k] * g, std::cos(osg::DegreesToRadians(10.0)));
        for (std::size_t j = 0; j < k; ++j) EXPECT_LT(d[k] * d[j], 0.99);
    }
    EXPECT_EQ(axes, 6);
    EXPECT_EQ(below, 5); // -z and the four lower diagonals
}

TEST(Fidelity, AMeshAgainstItselfIsExact)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    osg::ref_ptr<osg::Geometry> box = boxGeometry({0, 0, 0}, {2, 1, 0.5f}, true);
    osg::ref_ptr<osg::Node> mesh = geode(box.get());
    FidelityOptions o;
    o.diameter = 64;
    o.supersample = 2;
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary s = meter->measure(mesh.get(), mesh.get());
    ASSERT_EQ(s.directions.size(), 14u);
    for (const FidelityFigures& f : s.directions)
    {
        EXPECT_EQ(f.coverageMismatch, 0.0);
        EXPECT_TRUE(std::isinf(f.psnr));
        EXPECT_EQ(f.p99, 0.0);
        EXPECT_EQ(f.depthError, 0.0);
        EXPECT_GT(f.unionPixels, 100u);
    }
    // And the measure does see a difference: the box against a box one tenth longer.
    osg::ref_ptr<osg::Node> longer = geode(boxGeometry({0, 0, 0}, {2.2f, 1, 0.5f}, true).get());
    const FidelitySummary d = meter->measure(mesh.get(), longer.get());
    EXPECT_GT(d.worstCoverageMismatch, 0.02);
    EXPECT_LT(d.medianPsnr, 30.0);
}

TEST(Fidelity, AReferenceShotOnceMeasuresCandidatesAsAFreshMeasureDoes)
{
    // The bake's own measure shoots the mesh once and compares every candidate with it.
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    FidelityOptions o;
    o.diameter = 64;
    o.supersample = 2;
    osg::ref_ptr<osg::Node> candidates[2] = {geode(boxGeometry({0, 0, 0}, {2.2f, 1, 0.5f}, true).get()),
                                             geode(boxGeometry({0.1f, 0, 0}, {2, 1.1f, 0.4f}, true).get())};
    FidelitySummary fresh[2];
    for (int k = 0; k < 2; ++k)
    {
        osg::ref_ptr<osg::Node> mesh = geode(boxGeometry({0, 0, 0}, {2, 1, 0.5f}, true).get());
        fresh[k] = osg::ref_ptr<FidelityMeter>(new FidelityMeter(ctx.get(), o))->measure(mesh.get(), candidates[k].get());
    }
    osg::ref_ptr<osg::Node> mesh = geode(boxGeometry({0, 0, 0}, {2, 1, 0.5f}, true).get());
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelityReference reference = meter->shootReference(mesh.get());
    ASSERT_EQ(reference.images.size(), 14u);
    for (int k = 0; k < 2; ++k)
    {
        const FidelitySummary s = meter->measure(reference, candidates[k].get());
        ASSERT_EQ(s.directions.size(), fresh[k].directions.size());
        for (std::size_t d = 0; d < s.directions.size(); ++d)
        {
            EXPECT_EQ(s.directions[d].coverageMismatch, fresh[k].directions[d].coverageMismatch) << k << " " << d;
            EXPECT_EQ(s.directions[d].psnr, fresh[k].directions[d].psnr) << k << " " << d;
            EXPECT_EQ(s.directions[d].depthError, fresh[k].directions[d].depthError) << k << " " << d;
        }
        EXPECT_GT(s.worstCoverageMismatch, 0.02) << "the candidates differ from the mesh";
    }
}

TEST(Fidelity, CoverageIsWhatAViewerSeesNotWhatWritesDepth)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // The same box, once with a blended texture whose middle is transparent: the transparent
    // texels write depth but are not covered.
    osg::ref_ptr<osg::Node> solid = geode(boxGeometry({0, 0, 0}, {1, 1, 1}, false).get());
    osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {1, 1, 1}, false);
    g->getOrCreateStateSet()->setTextureAttributeAndModes(0, rampTexture(true).get());
    g->getOrCreateStateSet()->setMode(GL_BLEND, osg::StateAttribute::ON);
    osg::ref_ptr<osg::Node> holed = geode(g.get());
    FidelityOptions o;
    o.diameter = 64;
    o.supersample = 2;
    o.directions = {osg::Vec3d(0, 0, 1)};
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary s = meter->measure(solid.get(), holed.get());
    // The hole is (24/64)^2 of the face, 14%, seen through to the back face's hole: covered
    // less by about that share of the union.
    EXPECT_GT(s.directions[0].coverageMismatch, 0.08);
    EXPECT_LT(s.directions[0].coverageMismatch, 0.2);
}

// The cases: a box's imposter against the box, each material case, at least 40 dB.
TEST(Shading, ImpostersOfBoxesLookLikeTheirMeshesForEachMaterialCase)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    struct Case
    {
        const char* name;
        std::function<osg::ref_ptr<osg::Node>()> mesh;
        FidelityLights lights = FidelityLights::Headlight;
        int resolution = 128; // 0: the default bake's
    };
    auto withState = [](bool colors, const std::function<void(osg::StateSet*)>& set) {
        osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {2, 1, 0.6f}, colors);
        set(g->getOrCreateStateSet());
        return osg::ref_ptr<osg::Node>(geode(g.get()));
    };
    auto withColorMode = [&](bool colors, osg::Material::ColorMode mode) {
        return withState(colors, [mode](osg::StateSet* s) {
            osg::ref_ptr<osg::Material> m = material();
            m->setColorMode(mode);
            s->setAttribute(m.get());
        });
    };
    const std::vector<Case> cases = {
        {"material: emission, ambient, diffuse, specular, shininess",
         [&] { return withState(false, [](osg::StateSet* s) { s->setAttribute(material().get()); }); }},
        {"colour mode diffuse, per-vertex colours", [&] { return withColorMode(true, osg::Material::DIFFUSE); }},
        {"colour mode ambient and diffuse, one colour (as the AC3D reader sets it)",
         [&] {
             osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {2, 1, 0.6f}, false);
             osg::ref_ptr<osg::Vec4Array> c = new osg::Vec4Array;
             c->push_back(osg::Vec4(0.7f, 0.4f, 0.2f, 1));
             g->setColorArray(c.get(), osg::Array::BIND_OVERALL);
             osg::ref_ptr<osg::Material> m = material();
             m->setColorMode(osg::Material::AMBIENT_AND_DIFFUSE);
             g->getOrCreateStateSet()->setAttribute(m.get());
             return osg::ref_ptr<osg::Node>(geode(g.get()));
         }},
        {"no material: OSG's default, ambient and diffuse from the vertex colours", [&] { return withState(true, [](osg::StateSet*) {}); }},
        // No colour array: fixed function draws with the current colour, which the material in
        // force set (OBJ without MTL, STL, PLY: no material either, OSG's default in force).
        {"no material, no colours: the material in force, OSG's default", [&] { return withState(false, [](osg::StateSet*) {}); }},
        {"colour mode ambient and diffuse, no colours: the material's diffuse",
         [&] { return withColorMode(false, osg::Material::AMBIENT_AND_DIFFUSE); }},
        {"lighting off, a material, no colours: its diffuse",
         [&] {
             return withState(false, [](osg::StateSet* s) {
                 s->setAttribute(material().get());
                 s->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
             });
         }},
        {"lighting off: the vertex colours as they are",
         [&] { return withState(true, [](osg::StateSet* s) { s->setMode(GL_LIGHTING, osg::StateAttribute::OFF); }); }},
        {"texture 0 modulating a material",
         [&] {
             return withState(false, [](osg::StateSet* s) {
                 s->setAttribute(material().get());
                 s->setTextureAttributeAndModes(0, rampTexture(false).get());
             });
         }},
        {"texture 0 replacing",
         [&] {
             return withState(false, [](osg::StateSet* s) {
                 s->setAttribute(material().get());
                 s->setTextureAttributeAndModes(0, rampTexture(false).get());
                 s->setTextureAttribute(0, new osg::TexEnv(osg::TexEnv::REPLACE));
             });
         }},
        // A panel (a railing, a leaf) with a hole: what the test cuts out stays out. (A closed
        // box with holes would show its inside through them, which views from outside see
        // only in part: a hull's limit, not the shading's.)
        {"an alpha-tested cut-out",
         [&] {
             osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {2, 1, 0.02f}, false);
             osg::StateSet* s = g->getOrCreateStateSet();
             s->setAttribute(material().get());
             s->setTextureAttributeAndModes(0, rampTexture(true).get());
             s->setAttributeAndModes(new osg::AlphaFunc(osg::AlphaFunc::GREATER, 0.5f));
             return osg::ref_ptr<osg::Node>(geode(g.get()));
         },
         FidelityLights::Headlight, 0}, // the hole's edges: the silhouette at 128^2 is 37 dB
        {"a sun, a positional fill light, and a material",
         [&] {
             osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {2, 1, 0.6f}, false, 16);
             g->getOrCreateStateSet()->setAttribute(material().get());
             return osg::ref_ptr<osg::Node>(geode(g.get()));
         },
         FidelityLights::Sun},
        {"a parent's material over a part with none (inherited where it is drawn)",
         [&] {
             osg::ref_ptr<osg::Group> parent = new osg::Group;
             osg::ref_ptr<osg::Material> m = material();
             m->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(0.9f, 0.3f, 0.1f, 1));
             parent->getOrCreateStateSet()->setAttribute(m.get());
             parent->addChild(geode(boxGeometry({0, 0, 0}, {2, 1, 0.6f}, false).get()));
             return osg::ref_ptr<osg::Node>(parent.get());
         }},
    };
    for (const Case& c : cases)
    {
        osg::ref_ptr<osg::Node> mesh = c.mesh();
        // A box needs no diagonal views: the six axis views hold it (a third of the bake time;
        // the shading is what is tested).
        Baked b = bake(ctx.get(), mesh.get(), hullOptions(6, c.resolution));
        ASSERT_TRUE(b.imposter.valid()) << c.name;
        FidelityOptions o;
        o.diameter = 96;
        o.supersample = 2;
        o.lights = c.lights;
        osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
        const FidelitySummary s = meter->measure(mesh.get(), b.imposter.get());
        std::cout << c.name << ": " << s.text() << ", shading alone " << s.medianInteriorPsnr << " dB median" << std::endl;
        EXPECT_GE(s.medianPsnr, 40.0) << c.name;
        EXPECT_GE(s.worstPsnr, 35.0) << c.name; // every side (a bare box's first one was 24 dB)
        EXPECT_GE(s.medianInteriorPsnr, 40.0) << c.name;
        EXPECT_LT(s.worstCoverageMismatch, 0.01) << c.name;
    }
}

TEST(Shading, TwoSidedLightingGivesTheBackItsOwnMaterial)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A thin plate: its front red, its back blue under two-sided lighting.
    osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {1, 1, 0.02f}, false);
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setDiffuse(osg::Material::FRONT, osg::Vec4(0.9f, 0.1f, 0.1f, 1));
    m->setDiffuse(osg::Material::BACK, osg::Vec4(0.1f, 0.1f, 0.9f, 1));
    g->getOrCreateStateSet()->setAttribute(m.get());
    osg::ref_ptr<osg::Group> mesh = new osg::Group;
    mesh->addChild(geode(g.get()).get());
    Baked b = bake(ctx.get(), mesh.get());
    ASSERT_TRUE(b.imposter.valid());
    osg::ref_ptr<osg::LightModel> lm = new osg::LightModel;
    lm->setTwoSided(true);
    lm->setAmbientIntensity(osg::Vec4(0.1f, 0.1f, 0.1f, 1));
    for (osg::Node* n : {static_cast<osg::Node*>(mesh.get()), static_cast<osg::Node*>(b.imposter.get())})
        n->getOrCreateStateSet()->setAttributeAndModes(lm.get());
    FidelityOptions o;
    o.diameter = 96;
    o.supersample = 2;
    o.directions = {osg::Vec3d(0, 0, 1), osg::Vec3d(0, 0, -1)};
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary s = meter->measure(mesh.get(), b.imposter.get());
    for (const FidelityFigures& f : s.directions) EXPECT_GE(f.interiorPsnr, 40.0) << "from z " << f.direction.z();
}

// The PSNR where both cover from each direction, printed; the worst of them.
double worstInterior(const FidelitySummary& s)
{
    double worst = std::numeric_limits<double>::infinity();
    for (const FidelityFigures& f : s.directions)
    {
        std::cout << "from " << f.direction << ": " << f.interiorPsnr << " dB where both cover\n";
        worst = std::min(worst, f.interiorPsnr);
    }
    return worst;
}

// A ball of `segments` x `segments / 2` quads with one normal per vertex (the sphere's), as a
// reader smooths a coarse model: fixed function lights it per vertex, so a highlight spreads
// over the quads around the vertex that catches it, fading across them.
osg::ref_ptr<osg::Geometry> coarseBall(int segments, float radius)
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array, n = new osg::Vec3Array;
    const int rings = segments / 2;
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i <= segments; ++i)
        {
            const double theta = osg::PI * double(j) / rings, phi = 2.0 * osg::PI * double(i) / segments;
            const osg::Vec3 d(float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)));
            v->push_back(d * radius);
            n->push_back(d);
        }
    osg::ref_ptr<osg::DrawElementsUInt> tris = new osg::DrawElementsUInt(GL_TRIANGLES);
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < segments; ++i)
        {
            const unsigned a = unsigned(j * (segments + 1) + i), b = a + 1, c = a + unsigned(segments + 1), d = c + 1;
            for (unsigned k : {a, c, b, b, c, d}) tris->push_back(k);
        }
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(v.get());
    g->setNormalArray(n.get(), osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(tris.get());
    return g;
}

TEST(Shading, AHighlightWhereTheVertexNormalsDisagreeIsLitPerVertexAsTheMeshIs)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A shiny coarse ball: fixed function lights each vertex and mixes the colours across the
    // quads, so a highlight spreads over the quads around the vertex that catches it, fading
    // linearly. Lit per pixel from the interpolated normal it was one small bright spot (16.3 dB
    // from the axes); with Toksvig's spread, 19.1 from the axes and 30.9 from the diagonals. The
    // baked vertex normals light it as the mesh is lit (doc/design.md, "Lit as the mesh is lit,
    // per vertex"): 50.8 / 54.6 dB from the axes, 46.6 / 50.6 from the diagonals here.
    osg::ref_ptr<osg::Geometry> g = coarseBall(12, 1.0f);
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setAmbient(osg::Material::FRONT_AND_BACK, osg::Vec4(0.2f, 0.1f, 0.1f, 1));
    m->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(0.5f, 0.25f, 0.2f, 1));
    m->setSpecular(osg::Material::FRONT_AND_BACK, osg::Vec4(0.9f, 0.9f, 0.9f, 1));
    m->setShininess(osg::Material::FRONT_AND_BACK, 64.0f);
    g->getOrCreateStateSet()->setAttribute(m.get());
    osg::ref_ptr<osg::Group> mesh = new osg::Group;
    mesh->addChild(geode(g.get()).get());
    Baked b = bake(ctx.get(), mesh.get(), hullOptions(6, 256));
    ASSERT_TRUE(b.imposter.valid());
    ASSERT_FALSE(b.asset.views[0].vertexNormals.empty()) << "the ball's vertex normals disagree: the bake keeps them";
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(),
                                             {osg::Vec3d(0, 0, 1), osg::Vec3d(1, 0, 0), osg::Vec3d(1, -1, 1), osg::Vec3d(-1, 1, -1)}, 160);
    const double worst = worstInterior(s);
    EXPECT_GT(worst, 40.0) << s.text();
    EXPECT_GT(s.medianInteriorPsnr, 44.0) << s.text();
}

TEST(Shading, AShinyBallWithZeroVertexNormalsIsLitPerVertexAsTheMeshIs)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // OSG's OBJ reader, smoothing faces modelled on both sides with shared vertices, gives those
    // vertices zero normals, the faces' cancelled (261 of a shiny can's 389 in the corpus): fixed
    // function lights such a vertex with the emission and ambient terms only and mixes it dark
    // into its triangles. A black shiny ball with every other
    // vertex's normal zero: the mesh's highlights are linear bands fading to those vertices.
    osg::ref_ptr<osg::Geometry> g = coarseBall(12, 1.0f);
    auto* normals = static_cast<osg::Vec3Array*>(g->getNormalArray());
    for (std::size_t k = 0; k < normals->size(); k += 2) (*normals)[k] = osg::Vec3(0, 0, 0);
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setAmbient(osg::Material::FRONT_AND_BACK, osg::Vec4(0.1f, 0.1f, 0.1f, 1));
    m->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(0.05f, 0.05f, 0.05f, 1));
    m->setSpecular(osg::Material::FRONT_AND_BACK, osg::Vec4(0.9f, 0.9f, 0.9f, 1));
    m->setShininess(osg::Material::FRONT_AND_BACK, 32.0f);
    g->getOrCreateStateSet()->setAttribute(m.get());
    osg::ref_ptr<osg::Group> mesh = new osg::Group;
    mesh->addChild(geode(g.get()).get());
    Baked b = bake(ctx.get(), mesh.get(), hullOptions(6, 256));
    ASSERT_TRUE(b.imposter.valid());
    ASSERT_TRUE(b.asset.zeroNormalCode);
    // The triangles with zero normals are kept, their zero normals in the code set aside for them.
    std::size_t named = 0, zeros = 0;
    for (const ReliefView& v : b.asset.views)
        for (std::size_t t = 0; 8 * t + 7 < v.vertexNormals.size(); ++t)
        {
            const std::uint8_t* o = &v.vertexNormals[8 * t];
            if (o[6] == 255 && o[7] == 255) continue;
            ++named;
            for (int k = 0; k < 3; ++k)
                zeros += o[2 * k] == detail::kZeroNormalCode[0] && o[2 * k + 1] == detail::kZeroNormalCode[1];
        }
    EXPECT_GT(named, 0u);
    EXPECT_GT(zeros, named / 2) << "every triangle has a vertex of zero normal";
    // Against the asset as the baker coded it before: those texels named no triangle and were
    // lit from the interpolated normal, shortened toward the zero vertices (a highlight a third
    // as wide as the mesh's).
    ReliefAsset before = b.asset;
    before.zeroNormalCode = false;
    for (ReliefView& v : before.views)
        for (std::size_t t = 0; 8 * t + 7 < v.vertexNormals.size(); ++t)
        {
            std::uint8_t* o = &v.vertexNormals[8 * t];
            bool zero = false;
            for (int k = 0; k < 3; ++k) zero = zero || (o[2 * k] == detail::kZeroNormalCode[0] && o[2 * k + 1] == detail::kZeroNormalCode[1]);
            if (zero) o[6] = o[7] = 255;
        }
    osg::ref_ptr<ReliefImposter> old = new ReliefImposter;
    std::string error;
    ASSERT_TRUE(old->setAsset(before, error)) << error;
    const std::vector<osg::Vec3d> directions = {osg::Vec3d(0, 0, 1), osg::Vec3d(1, 0, 0), osg::Vec3d(1, -1, 1), osg::Vec3d(-1, 1, -1)};
    const FidelitySummary now = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(), directions, 160);
    const FidelitySummary then = measureAgainst(ctx.get(), mesh.get(), old.get(), directions, 160);
    const double worstNow = worstInterior(now), worstThen = worstInterior(then);
    std::cout << "zero normals coded: worst " << worstNow << " dB, median " << now.medianInteriorPsnr << " dB; lit from the interpolated normal: worst "
              << worstThen << " dB, median " << then.medianInteriorPsnr << " dB\n";
    // 39.8 dB at worst / 48.9 median here, against 14.0 / 19.9.
    EXPECT_GT(worstNow, 35.0) << now.text();
    EXPECT_GT(worstNow, worstThen + 10.0) << now.text() << then.text();
}

// A box whose eight corners each have one normal, the mean of its three faces' (as OSG's OBJ
// reader smooths a model that has none, and as 45 of the corpus's 70 OBJ models are): every face
// is lit from normals tilted by 55 degrees, and the mesh shows it in bands along its triangles'
// diagonals, clamped where a corner faces away from the light.
osg::ref_ptr<osg::Geometry> smoothedBox(const osg::Vec3& lo, const osg::Vec3& hi)
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array, n = new osg::Vec3Array;
    for (int k = 0; k < 8; ++k)
    {
        const osg::Vec3 p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
        v->push_back(p);
        osg::Vec3 d((k & 1) ? 1.0f : -1.0f, (k & 2) ? 1.0f : -1.0f, (k & 4) ? 1.0f : -1.0f);
        d.normalize();
        n->push_back(d);
    }
    // Each face as two triangles, counter-clockwise from outside.
    const unsigned faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    osg::ref_ptr<osg::DrawElementsUInt> tris = new osg::DrawElementsUInt(GL_TRIANGLES);
    for (const auto& f : faces)
        for (unsigned k : {f[0], f[1], f[2], f[0], f[2], f[3]}) tris->push_back(k);
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(v.get());
    g->setNormalArray(n.get(), osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(tris.get());
    return g;
}

TEST(Shading, ABoxWhoseCornersWereSmoothedIsLitInTheMeshsBands)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A cupboard-like box with a mildly shiny material, from six directions (axes and diagonals,
    // below too).
    osg::ref_ptr<osg::Geometry> g = smoothedBox({0, 0, 0}, {1.0f, 0.6f, 1.6f});
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(0.7f, 0.55f, 0.4f, 1));
    m->setSpecular(osg::Material::FRONT_AND_BACK, osg::Vec4(0.4f, 0.4f, 0.4f, 1));
    m->setShininess(osg::Material::FRONT_AND_BACK, 24.0f);
    g->getOrCreateStateSet()->setAttribute(m.get());
    osg::ref_ptr<osg::Group> mesh = new osg::Group;
    mesh->addChild(geode(g.get()).get());
    Baked b = bake(ctx.get(), mesh.get(), hullOptions(6, 256));
    ASSERT_TRUE(b.imposter.valid());
    ASSERT_FALSE(b.asset.views[0].vertexNormals.empty());
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(),
                                             {osg::Vec3d(1, 0, 0), osg::Vec3d(0, -1, 0), osg::Vec3d(0, 0, -1), osg::Vec3d(1, -1, 1),
                                              osg::Vec3d(-1, 1, 1), osg::Vec3d(-1, -1, -1)},
                                             160);
    const double worst = worstInterior(s);
    // 56.2 / 56.1 / 50.6 dB from the axes, 57.1 / 58.0 / 54.7 from the diagonals here; the
    // interpolated normal lit per pixel gave 31.4 / 31.5 / 31.5 and 16.5 / 17.6 / 14.8 (a corner
    // that faces away from the light darkens the mesh's triangle toward it, clamped per vertex).
    EXPECT_GT(worst, 45.0) << s.text();
    EXPECT_GT(s.medianInteriorPsnr, 50.0) << s.text();
}

TEST(Hull, HoldsEveryPartOfTheMeshAndCarvesWhatTheViewsSeeThrough)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A table: a top, four legs, and a wire one fiftieth of a texel thick between two legs.
    osg::ref_ptr<osg::Geode> table = new osg::Geode;
    table->addDrawable(boxGeometry({0, 0, 0.7f}, {1.2f, 0.8f, 0.75f}, false).get());
    for (float x : {0.0f, 1.15f})
        for (float y : {0.0f, 0.75f}) table->addDrawable(boxGeometry({x, y, 0}, {x + 0.05f, y + 0.05f, 0.7f}, false).get());
    const float wire = 1.25f / 128 / 50;
    table->addDrawable(boxGeometry({0.05f, 0.02f, 0.3f}, {1.15f, 0.02f + wire, 0.3f + wire}, false).get());
    Baked b = bake(ctx.get(), table.get(), 128);
    ASSERT_EQ(b.asset.combine, ReliefAsset::Combine::Intersection);
    // Every point of the mesh, the wire's included, is inside every view's solid.
    int outside = 0;
    for (const glm::dvec3& p : meshPoints(table.get())) outside += outsideHull(b.asset, p) > 1e-4;
    EXPECT_EQ(outside, 0);
    EXPECT_EQ(b.report.text().find("lie outside it"), std::string::npos) << b.report.text();
    // What the views see through is carved: under the top between the legs, beside the wire.
    for (const glm::dvec3& p : {glm::dvec3(0.6, 0.4, 0.35), glm::dvec3(0.6, 0.4, 0.1), glm::dvec3(0.6, 0.2, 0.5)})
        EXPECT_GT(outsideHull(b.asset, p), 0.0) << p.x << " " << p.y << " " << p.z;
    // And drawn, the wire is there from the front: some pixels along it.
    FidelityOptions o;
    o.diameter = 400;
    o.supersample = 1;
    o.depth = false;
    o.directions = {osg::Vec3d(0, -1, 0)};
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const osg::BoundingSphere bs = FidelityMeter::frame(table.get());
    const FidelityImage im = meter->shoot(b.imposter.get(), bs, o.directions[0]);
    // The wire's row: between the legs, at a third of the table's height.
    int row = -1;
    for (int y = 0; y < im.height && row < 0; ++y)
    {
        int run = 0;
        for (int x = 0; x < im.width; ++x) run += im.coverage[std::size_t(y) * im.width + x] > 0.0f;
        if (run > im.width / 3 && y < im.height / 2) row = y; // the legs alone cover far less
    }
    EXPECT_GE(row, 0) << "the wire was not drawn";
    meter->release(b.imposter.get());
}

// Two crossed cut-out cards (a tree's billboard, a sign, a railing): quads of no thickness whose
// texture is clear around an opaque middle, one alpha-tested and one blended. Each is seen
// edge-on by two of the axis views, which get of it only its outline, clear in the texture:
// those views held nothing of it, and the hull cut both cards away (a frequency board's pegs, a
// poplar's crossed cards). Their outline is now kept there; the views that see them square cut
// the clear border.
TEST(Hull, CutOutCardsSeenEdgeOnStayWhole)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    osg::ref_ptr<osg::Image> image = rampImage([](int x, int y) { return x >= 12 && x < 52 && y >= 12 && y < 52; });
    // In 16 x 16 quads, so that the mesh's lighting per vertex is near the imposter's per pixel.
    auto card = [&](const osg::Vec3& o, const osg::Vec3& across, const osg::Vec3& up, bool blended) {
        osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
        osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array, normals = new osg::Vec3Array;
        osg::ref_ptr<osg::Vec2Array> t = new osg::Vec2Array;
        osg::Vec3 n = across ^ up;
        n.normalize();
        const int cells = 16;
        for (int j = 0; j < cells; ++j)
            for (int i = 0; i < cells; ++i)
                for (const osg::Vec2& c : {osg::Vec2(0, 0), osg::Vec2(1, 0), osg::Vec2(1, 1), osg::Vec2(0, 1)})
                {
                    const osg::Vec2 uv((float(i) + c.x()) / cells, (float(j) + c.y()) / cells);
                    v->push_back(o + across * uv.x() + up * uv.y());
                    normals->push_back(n);
                    t->push_back(uv);
                }
        g->setVertexArray(v.get());
        g->setNormalArray(normals.get(), osg::Array::BIND_PER_VERTEX);
        g->setTexCoordArray(0, t.get(), osg::Array::BIND_PER_VERTEX);
        g->addPrimitiveSet(new osg::DrawArrays(GL_QUADS, 0, GLsizei(v->size()))); // as the AC3D reader draws
        osg::StateSet* s = g->getOrCreateStateSet();
        s->setAttribute(material().get());
        osg::ref_ptr<osg::Texture2D> texture = new osg::Texture2D(image.get());
        texture->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
        texture->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
        s->setTextureAttributeAndModes(0, texture.get());
        if (blended)
        {
            s->setMode(GL_BLEND, osg::StateAttribute::ON);
            s->setRenderingHint(osg::StateSet::TRANSPARENT_BIN);
        }
        else s->setAttributeAndModes(new osg::AlphaFunc(osg::AlphaFunc::GREATER, 0.5f));
        return g;
    };
    osg::ref_ptr<osg::Geode> cards = new osg::Geode;
    cards->addDrawable(card({0, 0, 0}, {2, 0, 0}, {0, 0, 2}, false).get()); // in y = 0
    cards->addDrawable(card({1, -1, 0}, {0, 2, 0}, {0, 0, 2}, true).get()); // in x = 1
    Baked b = bake(ctx.get(), cards.get(), 128);
    ASSERT_EQ(b.asset.combine, ReliefAsset::Combine::Intersection);
    FidelityOptions o;
    o.diameter = 96;
    o.supersample = 2;
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary s = meter->measure(cards.get(), b.imposter.get());
    std::cout << "crossed cut-out cards: " << s.text() << std::endl;
    // (Was 95.6% median.) From +z and -z both cards are edge-on: a few pixels, not counted.
    EXPECT_LT(s.medianCoverageMismatch, 0.01);
    for (const FidelityFigures& f : s.directions)
    {
        if (f.unionPixels >= 100) { EXPECT_LT(f.coverageMismatch, 0.02) << f.direction; }
    }
    EXPECT_GE(s.medianPsnr, 30.0);
}

// A line in a geometry of triangles (an antenna on a slab, drawn as GL_LINES): seen end-on from
// above it gives no fragment, so the view from above held nothing of it and the hull cut it
// off at the slab; its ends are drawn as points too now.
TEST(Hull, ALineSeenEndOnIsHeld)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A slab and a post at one corner (the bounds come from triangles), the line in the middle.
    osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {1, 1, 0.2f}, false);
    osg::ref_ptr<osg::Geometry> post = boxGeometry({0.9f, 0.9f, 0}, {1, 1, 1.5f}, false);
    osg::Vec3Array* v = static_cast<osg::Vec3Array*>(g->getVertexArray());
    osg::Vec3Array* n = static_cast<osg::Vec3Array*>(g->getNormalArray());
    osg::Vec2Array* t = static_cast<osg::Vec2Array*>(g->getTexCoordArray(0));
    const osg::Vec3Array* pv = static_cast<const osg::Vec3Array*>(post->getVertexArray());
    const osg::Vec3Array* pn = static_cast<const osg::Vec3Array*>(post->getNormalArray());
    for (std::size_t k = 0; k < pv->size(); ++k)
    {
        v->push_back((*pv)[k]);
        n->push_back((*pn)[k]);
        t->push_back(osg::Vec2(0, 0));
    }
    static_cast<osg::DrawArrays*>(g->getPrimitiveSet(0))->setCount(GLsizei(v->size()));
    const GLint first = GLint(v->size());
    for (const osg::Vec3& p : {osg::Vec3(0.5f, 0.5f, 0.2f), osg::Vec3(0.5f, 0.5f, 1.4f)})
    {
        v->push_back(p);
        n->push_back(osg::Vec3(1, 0, 0));
        t->push_back(osg::Vec2(0, 0));
    }
    g->addPrimitiveSet(new osg::DrawArrays(GL_LINES, first, 2));
    osg::ref_ptr<osg::Geode> mesh = geode(g.get());
    Baked b = bake(ctx.get(), mesh.get(), 128);
    ASSERT_EQ(b.asset.combine, ReliefAsset::Combine::Intersection);
    for (float z : {0.5f, 1.0f, 1.35f}) EXPECT_LE(outsideHull(b.asset, glm::dvec3(0.5, 0.5, z)), 1e-4) << z;
    for (const glm::dvec3& p : meshPoints(mesh.get())) EXPECT_LE(outsideHull(b.asset, p), 1e-4);
    EXPECT_GT(outsideHull(b.asset, glm::dvec3(0.7, 0.3, 1.0)), 0.0); // beside the antenna: carved
}

TEST(Hull, ACarveKeepsThinBarsThinAndTheMeshInside)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A railing: two posts, a top rail and eight bars a quarter of a texel thick (at 128^2).
    osg::ref_ptr<osg::Geode> railing = new osg::Geode;
    railing->addDrawable(boxGeometry({0, 0, 0}, {0.06f, 0.06f, 1.0f}, false).get());
    railing->addDrawable(boxGeometry({1.14f, 0, 0}, {1.2f, 0.06f, 1.0f}, false).get());
    railing->addDrawable(boxGeometry({0, 0, 0.94f}, {1.2f, 0.06f, 1.0f}, false).get());
    const float bar = 1.2f / 128 / 4;
    for (int k = 1; k <= 8; ++k)
    {
        const float x = 0.06f + k * (1.08f / 9);
        railing->addDrawable(boxGeometry({x, 0.02f, 0}, {x + bar, 0.02f + bar, 0.94f}, false).get());
    }
    Baked plain = bake(ctx.get(), railing.get(), 128, BakeLayout::Hull, 0), carved = bake(ctx.get(), railing.get(), 128, BakeLayout::Hull, 1);
    ASSERT_TRUE(plain.asset.views[0].carve.empty());
    ASSERT_EQ(carved.asset.views[0].carve.size(), carved.asset.views[0].heights.size());
    ASSERT_EQ(carved.asset.views[0].cover.size(), carved.asset.views[0].heights.size());
    // Conservative still: every point of the mesh lies inside every view's carved solid (the
    // cover to half a bake sample).
    int outside = 0;
    for (const glm::dvec3& p : meshPoints(railing.get())) outside += outsideHull(carved.asset, p) > 1e-4;
    EXPECT_EQ(outside, 0);
    EXPECT_EQ(carved.report.text().find("lie outside it"), std::string::npos) << carved.report.text();
    // From the front and from a diagonal the bars drawn are narrower: less coverage mismatch
    // (measured 9.8 -> 4.6% and 1.09 -> 0.43% with the carve and its cover; 7.7% and 0.75% with
    // the carve alone; without either the two are the same).
    FidelityOptions o;
    o.diameter = 200;
    o.supersample = 4;
    o.depth = false;
    o.directions = {osg::Vec3d(0, -1, 0), osg::Vec3d(0.577, -0.577, 0.577)};
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary p = meter->measure(railing.get(), plain.imposter.get());
    const FidelitySummary c = meter->measure(railing.get(), carved.imposter.get());
    for (std::size_t d = 0; d < 2; ++d)
    {
        std::cout << "direction " << d << ": coverage mismatch " << 100 * p.directions[d].coverageMismatch << "% plain, "
                  << 100 * c.directions[d].coverageMismatch << "% carved; PSNR " << p.directions[d].psnr << " / "
                  << c.directions[d].psnr << " dB" << std::endl;
        EXPECT_LT(c.directions[d].coverageMismatch, 0.7 * p.directions[d].coverageMismatch) << "direction " << d;
    }
}

TEST(Hull, WhatTheCoverOpensIsShadedFromAViewThatSeesIt)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A radiator: a block and forty fins a texel thick (at 128^2) with a texel between them.
    // The cover opens the gaps; a view that looks across them sees the next fin within its
    // two-texel tolerance, so what the cover exposes counts as seen only within a quarter of it
    // (else the hit of the solids without the cover shades the pixel).
    osg::ref_ptr<osg::Geode> radiator = new osg::Geode;
    // Matte: what is measured is which view shades the hits, not highlights. (A fin a texel thick
    // has texels whose box-filtered normal is short, the mean of its top and sides; the imposter
    // widens the highlight there as where vertex normals disagree, while the mesh shows each
    // face's own: doc/design.md, "Lit as the mesh is lit, per vertex"; its box's normals agree,
    // so the bake keeps no vertex normals.)
    osg::ref_ptr<osg::Material> matte = material();
    matte->setSpecular(osg::Material::FRONT_AND_BACK, osg::Vec4(0, 0, 0, 1));
    radiator->getOrCreateStateSet()->setAttribute(matte.get());
    radiator->addDrawable(boxGeometry({0, 0, 0}, {1.2f, 0.3f, 0.3f}, false).get());
    const float texel = 1.2f / 128;
    for (int k = 0; k < 40; ++k)
    {
        const float x = 0.02f + k * 2 * texel;
        radiator->addDrawable(boxGeometry({x, 0.02f, 0.3f}, {x + texel, 0.28f, 0.6f}, false).get());
    }
    Baked plain = bake(ctx.get(), radiator.get(), 128, BakeLayout::Hull, 0), carved = bake(ctx.get(), radiator.get(), 128, BakeLayout::Hull, 1);
    ASSERT_EQ(carved.asset.views[0].cover.size(), carved.asset.views[0].heights.size());
    FidelityOptions o;
    o.diameter = 200;
    o.supersample = 4;
    o.depth = false;
    o.directions = {osg::Vec3d(0.577, -0.577, 0.577), osg::Vec3d(-0.577, 0.577, 0.577), osg::Vec3d(0.577, 0.577, -0.577)};
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary p = meter->measure(radiator.get(), plain.imposter.get());
    const FidelitySummary c = meter->measure(radiator.get(), carved.imposter.get());
    for (std::size_t d = 0; d < o.directions.size(); ++d)
    {
        std::cout << "direction " << d << ": PSNR " << p.directions[d].psnr << " dB plain, " << c.directions[d].psnr
                  << " dB carved and covered; coverage mismatch " << 100 * p.directions[d].coverageMismatch << " / "
                  << 100 * c.directions[d].coverageMismatch << "%" << std::endl;
        // Measured +5.8, +6.7 and +8.3 dB, coverage mismatch 0.19 -> 0.07, 0.28 -> 0.11 and
        // 0.22 -> 0.08%; with every exposed hit shaded from the uncovered solid instead, +1.7,
        // +2.1 and +5.9 dB.
        EXPECT_GT(c.directions[d].psnr, p.directions[d].psnr + 3.0) << "direction " << d;
        EXPECT_LT(c.directions[d].coverageMismatch, 0.7 * p.directions[d].coverageMismatch) << "direction " << d;
    }
}

TEST(Layouts, EveryViewOfASixViewBakeDrawsAtTheSwitchSize)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A stepped tower. Seen at 200 px the camera's near plane is about three radii away, closer
    // than the imposter by less than its size: each view must still draw its own part (a test
    // by distance took the views for cut by the near plane and drew them from the eye, and of
    // cube6 from the side only the middle third was left).
    osg::ref_ptr<osg::Geode> tower = new osg::Geode;
    tower->addDrawable(boxGeometry({0, 0, 0}, {1.0f, 0.8f, 2.0f}, true).get());
    tower->addDrawable(boxGeometry({0.2f, 0.2f, 2.0f}, {0.8f, 0.6f, 3.0f}, true).get());
    for (BakeLayout layout : {BakeLayout::Cube6, BakeLayout::Box6, BakeLayout::Faces})
    {
        Baked b = bake(ctx.get(), tower.get(), 128, layout);
        FidelityOptions o;
        o.diameter = 200;
        o.supersample = 1;
        osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
        const FidelitySummary s = meter->measure(tower.get(), b.imposter.get());
        std::cout << bakeLayoutName(layout) << ": " << s.text() << std::endl;
        EXPECT_LT(s.worstCoverageMismatch, 0.05) << bakeLayoutName(layout) << ": " << s.text();
        EXPECT_GT(s.medianPsnr, 20.0) << bakeLayoutName(layout) << ": " << s.text();
        meter->release(b.imposter.get());
    }
}

TEST(Layouts, FacesKeepLedgesAtTheirWallsWhereBox6SmearsThem)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A tower with a thin ledge round it at every storey, the city's balconies and cornices. A
    // box6 view's rays run toward the centre, so under each ledge its solid reaches down the
    // wall; the faces layout looks at each wall square on, and a ledge is extruded straight back.
    osg::ref_ptr<osg::Geode> tower = new osg::Geode;
    tower->addDrawable(boxGeometry({0, 0, 0}, {1.0f, 1.0f, 4.0f}, true).get());
    for (float z : {0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.0f, 3.5f})
        tower->addDrawable(boxGeometry({-0.08f, -0.08f, z}, {1.08f, 1.08f, z + 0.04f}, true).get());
    FidelityOptions o;
    o.diameter = 200;
    o.supersample = 2;
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    FidelitySummary s[2];
    const BakeLayout layouts[2] = {BakeLayout::Box6, BakeLayout::Faces};
    for (int k = 0; k < 2; ++k)
    {
        Baked b = bake(ctx.get(), tower.get(), 128, layouts[k]);
        ASSERT_TRUE(b.imposter.valid()) << bakeLayoutName(layouts[k]);
        EXPECT_EQ(b.asset.combine, layouts[k] == BakeLayout::Faces ? ReliefAsset::Combine::Partition : ReliefAsset::Combine::Union);
        s[k] = meter->measure(tower.get(), b.imposter.get());
        std::cout << bakeLayoutName(layouts[k]) << ": " << s[k].text() << std::endl;
        meter->release(b.imposter.get());
    }
    // Measured (llvmpipe): box6 18.9 / 17.9 dB, 1.42 / 1.51%; faces 21.3 / 18.4 dB, 0.42 / 0.59%.
    EXPECT_GT(s[1].medianPsnr, s[0].medianPsnr + 1.5) << s[0].text() << " | " << s[1].text();
    EXPECT_GE(s[1].worstPsnr, s[0].worstPsnr) << s[0].text() << " | " << s[1].text();
    EXPECT_LT(s[1].worstCoverageMismatch, 0.5 * s[0].worstCoverageMismatch) << s[0].text() << " | " << s[1].text();
}

TEST(Shading, TheMeshsOwnLightTravelsWithTheImposter)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A box lit by the headlight and by a warm positional light of its own, placed by a
    // transform and switched on at the mesh's root, as Collada and .osgt scenes carry them.
    osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {2, 1, 0.6f}, false);
    g->getOrCreateStateSet()->setAttribute(material().get());
    osg::ref_ptr<osg::Light> light = new osg::Light(1);
    light->setPosition(osg::Vec4(0, 0, 0, 1));
    light->setDiffuse(osg::Vec4(0.9f, 0.5f, 0.2f, 1));
    light->setSpecular(osg::Vec4(0, 0, 0, 1));
    light->setAmbient(osg::Vec4(0, 0, 0, 1));
    osg::ref_ptr<osg::LightSource> source = new osg::LightSource;
    source->setLight(light.get());
    osg::ref_ptr<osg::MatrixTransform> place = new osg::MatrixTransform(osg::Matrix::translate(3, -2, 1.5));
    place->addChild(source.get());
    osg::ref_ptr<osg::Group> mesh = new osg::Group;
    mesh->addChild(geode(g.get()).get());
    mesh->addChild(place.get());
    mesh->getOrCreateStateSet()->setMode(GL_LIGHT1, osg::StateAttribute::ON);
    Baked b = bake(ctx.get(), mesh.get());
    ASSERT_TRUE(b.imposter.valid());
    ASSERT_EQ(b.asset.lights.size(), 1u);
    EXPECT_EQ(b.asset.lights[0].number, 1);
    EXPECT_EQ(b.asset.lights[0].position, glm::dvec4(3, -2, 1.5, 1));
    ASSERT_EQ(b.report.carried.size(), 1u);
    EXPECT_NE(b.report.text().find("carried: the mesh's light GL_LIGHT1 (positional)"), std::string::npos) << b.report.text();
    ASSERT_EQ(b.imposter->getCarriedLights().size(), 1u);
    // The same asset without its light, as imposters were before.
    ReliefAsset unlit = b.asset;
    unlit.lights.clear();
    osg::ref_ptr<ReliefImposter> bare = new ReliefImposter;
    std::string error;
    ASSERT_TRUE(bare->setAsset(unlit, error)) << error;
    FidelityOptions o;
    o.diameter = 96;
    o.supersample = 2;
    o.directions = {osg::Vec3d(0, 0, 1), osg::Vec3d(1, -1, 1), osg::Vec3d(1, 0, 0), osg::Vec3d(0, -1, 0)};
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary with = meter->measure(mesh.get(), b.imposter.get());
    const FidelitySummary without = meter->measure(mesh.get(), bare.get());
    for (std::size_t k = 0; k < with.directions.size(); ++k)
    {
        EXPECT_GE(with.directions[k].interiorPsnr, 35.0) << "from " << with.directions[k].direction;
        EXPECT_LT(without.directions[k].interiorPsnr, with.directions[k].interiorPsnr - 6.0) << "from " << with.directions[k].direction;
    }
    std::cout << "a box with its own light, interior PSNR median: " << with.medianInteriorPsnr << " dB carried, "
              << without.medianInteriorPsnr << " dB without\n";
}

TEST(Hull, TheSideOfASurfaceTheMeshCullsIsSeenThrough)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A one-sided floor (facing +z, under GL_CULL_FACE, as Collada and AC3D scenes have them)
    // over a block: from above the floor hides the block, from below the mesh shows the block
    // alone. With osg::CullFace FRONT instead, the other way round.
    auto scene = [](osg::CullFace::Mode mode) {
        osg::ref_ptr<osg::Geometry> floor = new osg::Geometry;
        osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
        for (const osg::Vec3& p : {osg::Vec3(-2, -2, 1), osg::Vec3(2, -2, 1), osg::Vec3(2, 2, 1), osg::Vec3(-2, 2, 1)}) v->push_back(p);
        osg::ref_ptr<osg::Vec3Array> n = new osg::Vec3Array;
        n->push_back(osg::Vec3(0, 0, 1));
        floor->setVertexArray(v.get());
        floor->setNormalArray(n.get(), osg::Array::BIND_OVERALL);
        floor->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLE_FAN, 0, 4));
        floor->getOrCreateStateSet()->setAttributeAndModes(new osg::CullFace(mode), osg::StateAttribute::ON);
        floor->getOrCreateStateSet()->setAttribute(material().get());
        osg::ref_ptr<osg::Geometry> block = boxGeometry({-0.5f, -0.5f, 0}, {0.5f, 0.5f, 0.6f}, true);
        osg::ref_ptr<osg::Geode> g = new osg::Geode;
        g->addDrawable(floor.get());
        g->addDrawable(block.get());
        return g;
    };
    FidelityOptions o;
    o.diameter = 96;
    o.supersample = 2;
    osg::ref_ptr<FidelityMeter> meter;
    // Turned so that the floor faces +z, -x and +y: every pair of the hull's views sees it.
    const std::pair<osg::CullFace::Mode, osg::Matrix> cases[] = {
        {osg::CullFace::BACK, osg::Matrix::identity()},
        {osg::CullFace::FRONT, osg::Matrix::identity()},
        {osg::CullFace::BACK, osg::Matrix::rotate(osg::PI_2, osg::Y_AXIS)},
        {osg::CullFace::BACK, osg::Matrix::rotate(-osg::PI_2, osg::X_AXIS)}};
    for (const auto& [mode, turn] : cases)
    {
        osg::ref_ptr<osg::MatrixTransform> mesh = new osg::MatrixTransform(turn);
        mesh->addChild(scene(mode));
        o.directions.clear();
        for (const osg::Vec3d& d : {osg::Vec3d(0, 0, 1), osg::Vec3d(0, 0, -1), osg::Vec3d(1, 1, -1), osg::Vec3d(-1, 0.5, 1)})
            o.directions.push_back(osg::Matrix::transform3x3(d, turn));
        meter = new FidelityMeter(ctx.get(), o);
        Baked b = bake(ctx.get(), mesh.get());
        ASSERT_TRUE(b.imposter.valid());
        ASSERT_TRUE(std::any_of(b.asset.materials.begin(), b.asset.materials.end(), [](const ReliefMaterial& m) { return m.hidden; }));
        // See-through views where the culled side covers something: the front-culled floor's top
        // hides the block from above; the back-culled floor's underside hides nothing (the block is
        // in front of it from below) and the hull's own views already look through it.
        EXPECT_EQ(b.asset.seeThrough, mode == osg::CullFace::FRONT) << b.report.text();
        // The same asset with every side drawn, as imposters were before.
        ReliefAsset drawn = b.asset;
        for (ReliefMaterial& m : drawn.materials) m.hidden = false;
        osg::ref_ptr<ReliefImposter> old = new ReliefImposter;
        std::string error;
        ASSERT_TRUE(old->setAsset(drawn, error)) << error;
        const FidelitySummary now = meter->measure(mesh.get(), b.imposter.get()), before = meter->measure(mesh.get(), old.get());
        for (std::size_t k = 0; k < now.directions.size(); ++k)
        {
            const FidelityFigures &f = now.directions[k], &g = before.directions[k];
            const osg::Vec3d up = osg::Matrix::transform3x3(osg::Vec3d(0, 0, 1), turn);
            const bool seesCulledSide = (f.direction * up < 0) == (mode == osg::CullFace::BACK);
            EXPECT_LT(f.coverageMismatch, 0.05) << (mode == osg::CullFace::BACK ? "back" : "front") << " culled, from " << f.direction;
            if (seesCulledSide)
            {
                EXPECT_GT(g.coverageMismatch, 0.3) << "drawn, from " << g.direction;
                // ... and what the culled side covers in its own colours, from the see-through
                // views (the block's top under a front-culled floor took the floor's terms: 6.1 dB).
                EXPECT_GT(f.psnr, 20.0) << (mode == osg::CullFace::BACK ? "back" : "front") << " culled, from " << f.direction;
            }
            std::cout << (mode == osg::CullFace::BACK ? "back" : "front") << " culled, from " << f.direction << ": coverage mismatch "
                      << 100 * f.coverageMismatch << "% (every side drawn: " << 100 * g.coverageMismatch << "%), PSNR " << f.psnr << " dB\n";
        }
    }
}

TEST(Shading, TexturesAboveUnitZeroModulateAsFixedFunctionDoes)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A box, and beside it a plate whose opacity map sits on unit 1 with no coordinates of its
    // own, as OSG's OBJ reader loads a map_d: fixed function reads the map's (0, 0) texel, here
    // transparent, and with blending on the plate is not drawn at all. The imposter must leave
    // it out too (before, the bake looked at unit 0 only and drew it opaque).
    osg::ref_ptr<osg::Geode> mesh = new osg::Geode;
    mesh->addDrawable(boxGeometry({0, 0, 0}, {0.6f, 0.6f, 0.6f}, true).get());
    osg::ref_ptr<osg::Geometry> plate = boxGeometry({0.8f, 0, 0}, {1.6f, 0.6f, 0.6f}, true);
    osg::ref_ptr<osg::Image> opacity = new osg::Image;
    opacity->allocateImage(2, 2, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    for (int k = 0; k < 4; ++k)
    {
        unsigned char* p = opacity->data() + 4 * k;
        p[0] = p[1] = p[2] = 255;
        p[3] = k == 0 ? 0 : 255;
    }
    osg::ref_ptr<osg::Texture2D> map = new osg::Texture2D(opacity.get());
    map->setFilter(osg::Texture::MIN_FILTER, osg::Texture::NEAREST);
    map->setFilter(osg::Texture::MAG_FILTER, osg::Texture::NEAREST);
    osg::StateSet* ss = plate->getOrCreateStateSet();
    ss->setTextureAttributeAndModes(1, map.get());
    ss->setMode(GL_BLEND, osg::StateAttribute::ON);
    ss->setRenderingHint(osg::StateSet::TRANSPARENT_BIN);
    mesh->addDrawable(plate.get());
    Baked b = bake(ctx.get(), mesh.get(), 128);
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get());
    EXPECT_LT(s.worstCoverageMismatch, 0.05) << s.text();
    EXPECT_GT(s.medianPsnr, 35.0) << s.text();
}

// A blue glass: material alpha `alpha`, blended in the transparent bin.
void makeGlass(osg::Drawable* d, float alpha)
{
    osg::ref_ptr<osg::Material> glass = new osg::Material;
    glass->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(0.3f, 0.4f, 0.8f, alpha));
    glass->setAmbient(osg::Material::FRONT_AND_BACK, osg::Vec4(0.3f, 0.4f, 0.8f, alpha));
    osg::StateSet* ss = d->getOrCreateStateSet();
    ss->setAttributeAndModes(glass.get());
    ss->setAttributeAndModes(new osg::BlendFunc(osg::BlendFunc::SRC_ALPHA, osg::BlendFunc::ONE_MINUS_SRC_ALPHA));
    ss->setRenderingHint(osg::StateSet::TRANSPARENT_BIN);
}

TEST(Shading, WhatLiesBehindGlassShowsThroughIt)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A box behind a pane of glass (a thin blended box, alpha 0.6: over half, so the bake keeps
    // it as a surface) with a gap between them, as in a window: the mesh shows the box through
    // the pane. In the hull the pane is a thin sheet; the imposter used to stop there and draw
    // the glass alone, over nothing. The pane is smaller than the box's face, so the diagonal
    // views see the face behind it past its edges and hold its colour.
    osg::ref_ptr<osg::Geode> mesh = new osg::Geode;
    mesh->addDrawable(boxGeometry({0, 0.3f, 0}, {1, 1, 1}, true).get());
    osg::ref_ptr<osg::Geometry> pane = boxGeometry({0.25f, 0, 0.25f}, {0.75f, 0.02f, 0.75f}, false);
    makeGlass(pane.get(), 0.6f);
    mesh->addDrawable(pane.get());
    Baked b = bake(ctx.get(), mesh.get(), 128);
    // Through the pane: head-on and at an angle (the box's near faces behind the glass).
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(), {osg::Vec3d(0, -1, 0), osg::Vec3d(0.5, -1, 0.4)});
    EXPECT_LT(s.worstCoverageMismatch, 0.05) << s.text();
    EXPECT_GT(s.worstPsnr, 28.0) << s.text();
}

TEST(Shading, WhatGlassEnclosesShowsThroughIt)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A block inside a closed case of glass (alpha 0.6: over half, so the hull holds the glass),
    // as a vehicle's seats in its cab or a table in a glass case. Every view sees the glass, so
    // the hull's solids hold the whole case and the block is in none of its surfaces: the
    // imposter drew the glass alone, over nothing, from every side. The see-through views see
    // the block.
    auto scene = [](float glassAlpha) {
        osg::ref_ptr<osg::Geode> mesh = new osg::Geode;
        mesh->addDrawable(boxGeometry({0.3f, 0.3f, 0.3f}, {0.7f, 0.7f, 0.7f}, true).get());
        osg::ref_ptr<osg::Geometry> box = boxGeometry({0, 0, 0}, {1, 1, 1}, false);
        makeGlass(box.get(), glassAlpha);
        mesh->addDrawable(box.get());
        return mesh;
    };
    osg::ref_ptr<osg::Geode> mesh = scene(0.6f);
    Baked b = bake(ctx.get(), mesh.get(), 128);
    EXPECT_TRUE(b.asset.seeThrough);
    ASSERT_EQ(b.asset.views.size() % 2, 0u);
    // The views behind the glass hold the block: their heights differ from the hull's.
    const std::size_t n = b.asset.views.size() / 2;
    EXPECT_NE(b.asset.views[0].heights.data(), b.asset.views[n].heights.data());
    EXPECT_NE(b.report.text().find("what glass and culled sides cover"), std::string::npos) << b.report.text();
    FidelityOptions o;
    o.diameter = 160;
    o.supersample = 2;
    o.directions = {osg::Vec3d(0, -1, 0), osg::Vec3d(0, 0, 1), osg::Vec3d(0, 0, -1), osg::Vec3d(1, 1, 1), osg::Vec3d(-1, 0.5, -0.7)};
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary s = meter->measure(mesh.get(), b.imposter.get());
    std::cout << s.text() << std::endl;
    EXPECT_LT(s.worstCoverageMismatch, 0.03) << s.text();
    EXPECT_GT(s.worstPsnr, 28.0) << s.text();
    meter->release(b.imposter.get());
    // The same asset without its see-through views draws the case alone: what it measured before.
    ReliefAsset without = b.asset;
    without.views.resize(n);
    without.seeThrough = false;
    osg::ref_ptr<ReliefImposter> alone = new ReliefImposter;
    std::string error;
    ASSERT_TRUE(alone->setAsset(without, error)) << error;
    const FidelitySummary a = meter->measure(mesh.get(), alone.get());
    std::cout << "without the see-through views: " << a.text() << std::endl;
    EXPECT_LT(a.worstPsnr, s.worstPsnr - 6.0) << a.text();
    meter->release(alone.get());
    // Faint glass (0.3, under the blend threshold) was left out of the hull, the block drawn
    // untinted; with see-through views it is kept and drawn with its alpha over the block.
    osg::ref_ptr<osg::Geode> faint = scene(0.3f);
    Baked f = bake(ctx.get(), faint.get(), 128);
    EXPECT_TRUE(f.asset.seeThrough);
    const FidelitySummary fs = meter->measure(faint.get(), f.imposter.get());
    std::cout << "glass at 0.3: " << fs.text() << std::endl;
    EXPECT_GT(fs.worstPsnr, 30.0) << fs.text();
    meter->release(f.imposter.get());
    // Glass at full opacity (blended, as a cut-out's texture is) covers nothing: no see-through views.
    osg::ref_ptr<osg::Geode> opaque = scene(1.0f);
    Baked c = bake(ctx.get(), opaque.get(), 64);
    EXPECT_FALSE(c.asset.seeThrough);
    EXPECT_NE(c.report.text().find("see-through views: glass and culled sides hide next to nothing"), std::string::npos) << c.report.text();
}

TEST(Shading, UnderGlassACulledPartKeepsTheSidesItShows)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A one-sided box open below (its five faces back-culled, as an AC3D motor under a rotor
    // disc) under a faint sheet of glass. From above the mesh shows the box's top through the
    // glass; the see-through view from below looks up through the open box and its top's culled
    // underside, so its solid holds nothing there, and a ray from above that cast it lost the
    // top: a quadcopter's motors were missing under their rotors (the worst direction's
    // coverage 3.75 -> 7.06%).
    osg::ref_ptr<osg::Geode> mesh = new osg::Geode;
    osg::ref_ptr<osg::Geometry> cup = boxGeometry({0.3f, 0.3f, 0}, {0.7f, 0.7f, 0.5f}, true);
    cup->setPrimitiveSet(0, new osg::DrawArrays(GL_TRIANGLES, 6, 30)); // without the bottom face
    cup->getOrCreateStateSet()->setAttributeAndModes(new osg::CullFace(osg::CullFace::BACK), osg::StateAttribute::ON);
    mesh->addDrawable(cup.get());
    osg::ref_ptr<osg::Geometry> sheet = boxGeometry({0, 0, 0.7f}, {1, 1, 0.72f}, false);
    makeGlass(sheet.get(), 0.25f);
    mesh->addDrawable(sheet.get());
    Baked b = bake(ctx.get(), mesh.get(), 128);
    ASSERT_TRUE(b.imposter.valid());
    EXPECT_TRUE(b.asset.seeThrough) << b.report.text();
    // From above (from below the mesh shows the glass through the open box, which no view's
    // solid can hold: doc/design.md, Known limits).
    const FidelitySummary s =
        measureAgainst(ctx.get(), mesh.get(), b.imposter.get(), {osg::Vec3d(0, 0, 1), osg::Vec3d(0.4, -0.3, 1), osg::Vec3d(-1, 1, 1)});
    EXPECT_LT(s.worstCoverageMismatch, 0.03) << s.text();
    EXPECT_GT(s.worstPsnr, 28.0) << s.text();
}

TEST(Shading, ABlendedCutOutCardKeepsItsHoles)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A card of leaves, its texture's alpha 0 or 1 in blobs, blended (as OSG's AC3D reader draws
    // every texture with alpha): the whole object is blended, which kept every texel over 1/255
    // as a surface, for objects all of glass. So the texture's filtered edges round every hole
    // (alpha under half, not covered in the mesh) were covered: here 5.24 -> 0.65% coverage
    // mismatch face-on; a larger card at the default bake 2.40 -> 0.24%, with soft-edged
    // leaves 61 -> 11% (median).
    const int n = 64;
    osg::ref_ptr<osg::Image> leaves = new osg::Image;
    leaves->allocateImage(n, n, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
        {
            unsigned char* p = leaves->data(x, y);
            const unsigned h = unsigned(x / 3) * 73856093u ^ unsigned(y / 3) * 19349663u;
            p[0] = 70;
            p[1] = 160;
            p[2] = 40;
            p[3] = ((h >> 3) & 3u) != 0 ? 255 : 0;
        }
    osg::ref_ptr<osg::Geometry> card = new osg::Geometry;
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
    for (const osg::Vec3& c : {osg::Vec3(-1, -2, 0), osg::Vec3(1, -2, 0), osg::Vec3(1, 2, 0), osg::Vec3(-1, 2, 0)}) v->push_back(c);
    osg::ref_ptr<osg::Vec2Array> t = new osg::Vec2Array;
    for (const osg::Vec2& c : {osg::Vec2(0, 0), osg::Vec2(1, 0), osg::Vec2(1, 1), osg::Vec2(0, 1)}) t->push_back(c);
    osg::ref_ptr<osg::Vec3Array> normal = new osg::Vec3Array;
    normal->push_back(osg::Vec3(0, 0, 1));
    card->setVertexArray(v.get());
    card->setTexCoordArray(0, t.get());
    card->setNormalArray(normal.get(), osg::Array::BIND_OVERALL);
    card->addPrimitiveSet(new osg::DrawArrays(GL_QUADS, 0, 4));
    osg::StateSet* ss = card->getOrCreateStateSet();
    osg::ref_ptr<osg::Texture2D> texture = new osg::Texture2D(leaves.get());
    texture->setFilter(osg::Texture::MIN_FILTER, osg::Texture::LINEAR);
    ss->setTextureAttributeAndModes(0, texture.get());
    ss->setAttributeAndModes(new osg::BlendFunc(osg::BlendFunc::SRC_ALPHA, osg::BlendFunc::ONE_MINUS_SRC_ALPHA));
    ss->setRenderingHint(osg::StateSet::TRANSPARENT_BIN);
    osg::ref_ptr<osg::Geode> mesh = new osg::Geode;
    mesh->addDrawable(card.get());
    Baked b = bake(ctx.get(), mesh.get(), 256);
    ASSERT_TRUE(b.imposter.valid());
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(), {osg::Vec3d(0, 0, 1), osg::Vec3d(0, 0, -1)});
    EXPECT_LT(s.worstCoverageMismatch, 0.01) << s.text();
}

TEST(Shading, AnOpeningIntoAOneSidedShellShowsWhatTheMeshShows)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A one-sided box (back faces culled, as a Collada teapot) with a square opening in its top,
    // a lid sitting in the opening with a narrow gap round it. Through the gap the mesh shows its
    // inside from behind, culled: nothing. The view from above sees the inside bottom through the
    // gap, culled; the hull fills the gap's sides, which no view sees, and the imposter drew them
    // lit, a bright ring round the lid (the corpus's teapots from above: 6.08% coverage mismatch,
    // 30.7 dB).
    osg::ref_ptr<osg::Geode> mesh = new osg::Geode;
    osg::ref_ptr<osg::Geometry> shell = boxGeometry({0, 0, 0}, {1, 1, 0.6f}, true);
    shell->setPrimitiveSet(0, new osg::DrawArrays(GL_TRIANGLES, 0, 6)); // the bottom
    shell->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 12, 24));  // the sides; no top
    std::vector<osg::ref_ptr<osg::Geometry>> parts{shell};
    // The top round the opening, four slabs; the lid 0.03 inside them.
    parts.push_back(boxGeometry({0, 0, 0.58f}, {1, 0.2f, 0.6f}, true));
    parts.push_back(boxGeometry({0, 0.8f, 0.58f}, {1, 1, 0.6f}, true));
    parts.push_back(boxGeometry({0, 0.2f, 0.58f}, {0.2f, 0.8f, 0.6f}, true));
    parts.push_back(boxGeometry({0.8f, 0.2f, 0.58f}, {1, 0.8f, 0.6f}, true));
    parts.push_back(boxGeometry({0.23f, 0.23f, 0.5f}, {0.77f, 0.77f, 0.64f}, true));
    for (osg::Geometry* g : parts)
    {
        g->getOrCreateStateSet()->setAttributeAndModes(new osg::CullFace(osg::CullFace::BACK), osg::StateAttribute::ON);
        mesh->addDrawable(g);
    }
    Baked b = bake(ctx.get(), mesh.get(), 128);
    ASSERT_TRUE(b.imposter.valid());
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(),
                                             {osg::Vec3d(0, 0, 1), osg::Vec3d(0.3, -0.2, 1), osg::Vec3d(-1, 1, 1), osg::Vec3d(1, 0.4, 0.8)});
    // 1.81% worst (from above, 5.28% before); from the diagonals the lid's sides, which no view
    // sees either, go too (0.07 -> 0.31%).
    EXPECT_LT(s.worstCoverageMismatch, 0.03) << s.text();
    EXPECT_GT(s.medianPsnr, 28.0) << s.text();
}

// City archetype k under a colour-mode material, lit as the city lights it.
static osg::ref_ptr<osg::Node> archetypeMesh(int k)
{
    osg::ref_ptr<osg::Group> mesh = new osg::Group;
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setColorMode(osg::Material::AMBIENT_AND_DIFFUSE);
    mesh->getOrCreateStateSet()->setAttributeAndModes(m.get());
    mesh->addChild(osgReliefScenes::buildArchetypeMesh(osgReliefScenes::archetypeParams(k)).get());
    return mesh;
}

TEST(Shading, AWindowsRevealTakesTheWallsColourNotThePanes)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A city tower: rows of windows set into its walls, each a pane at the back of a recess.
    // From a diagonal the viewer sees each recess's sides (its reveal), which every view sees
    // edge-on or not at all: the hull's wall there is a cliff of the view facing the wall. The
    // mesh draws the reveal in the wall's colour; the imposter used to take the pane's, which the
    // nearest view sees beyond the cliff, and every window looked too big and too dark.
    osg::ref_ptr<osg::Node> mesh = archetypeMesh(3);
    Baked b = bake(ctx.get(), mesh.get(), 0); // the default bake: 512^2 heights, 256^2 colour
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(), {osg::Vec3d(1, 1, 1)}, 200);
    EXPECT_GT(s.worstPsnr, 25.0) << s.text(); // 25.3 dB; 24.6 with the pane's colour
}

TEST(Shading, FromBelowAFloorlessBuildingShowsTheBackOfItsRoof)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A city tower has no floor: from below the viewer looks into it, at the insides of its walls
    // and the underside of a roof, backs the mesh lights as fronts facing away (dark). The hull
    // there is the bottom view's surface, the roof, where no view sees the hit within its
    // tolerance; it was lit with the hull's own normal (facing the viewer) in the nearest side
    // view's colour, the wall outside: bright patches across the open bottom.
    osg::ref_ptr<osg::Node> mesh = archetypeMesh(0);
    // Six views at the default resolutions (512^2 heights, 256^2 colour): the diagonals' choice
    // measures four families and would take most of the test's time.
    Baked b = bake(ctx.get(), mesh.get(), hullOptions(6));
    ASSERT_TRUE(b.imposter.valid());
    const FidelitySummary s = measureAgainst(ctx.get(), mesh.get(), b.imposter.get(), {osg::Vec3d(1, 1, -1), osg::Vec3d(-1, -1, -1)}, 200);
    EXPECT_GT(s.worstPsnr, 21.3) << s.text(); // 22.3 dB; 20.2 lit as before (the default 10 views: 24.0, 21.9)
}

// A chair-like object: seat, back and four thin legs.
static osg::ref_ptr<osg::Geode> chairMesh()
{
    osg::ref_ptr<osg::Geode> chair = new osg::Geode;
    chair->addDrawable(boxGeometry({0, 0, 0.45f}, {0.5f, 0.5f, 0.5f}, true).get());
    chair->addDrawable(boxGeometry({0, 0.45f, 0.5f}, {0.5f, 0.5f, 1.0f}, true).get());
    for (float x : {0.0f, 0.45f})
        for (float y : {0.0f, 0.45f}) chair->addDrawable(boxGeometry({x, y, 0}, {x + 0.05f, y + 0.05f, 0.45f}, true).get());
    return chair;
}

TEST(Hull, NeedsNoUpAxis)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A chair-like object, and the same turned on its side (z up becomes y up): their hulls
    // render as alike to their meshes, from directions turned with them.
    osg::ref_ptr<osg::Geode> chair = chairMesh();
    const osg::Matrixd turn = osg::Matrixd::rotate(osg::DegreesToRadians(-90.0), osg::Vec3d(1, 0, 0));
    osg::ref_ptr<osg::MatrixTransform> turned = new osg::MatrixTransform(turn);
    turned->addChild(chair.get());
    double medians[2];
    int k = 0;
    for (osg::Node* mesh : {static_cast<osg::Node*>(chair.get()), static_cast<osg::Node*>(turned.get())})
    {
        Baked b = bake(ctx.get(), mesh, 128);
        FidelityOptions o;
        o.diameter = 96;
        o.supersample = 2;
        for (const osg::Vec3d& d : fidelityDirectionsOffGrid()) o.directions.push_back(k == 0 ? d : osg::Matrixd::transform3x3(d, turn));
        osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
        const FidelitySummary s = meter->measure(mesh, b.imposter.get());
        std::cout << (k == 0 ? "z up: " : "y up: ") << s.text() << std::endl;
        medians[k++] = s.medianPsnr;
    }
    EXPECT_NEAR(medians[0], medians[1], 1.5);
}

// Each hull size the baker offers (6, 10, 18 views) is drawn by the imposter (18 once failed:
// the imposter refused more than 16 views), and 18 carves no less than 6.
TEST(Hull, EveryViewCountTheBakerOffersDraws)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    osg::ref_ptr<osg::Geode> chair = chairMesh();
    std::map<int, double> mismatch;
    for (int views : {6, 10, 18})
    {
        BakeOptions o;
        o.layout = BakeLayout::Hull;
        o.hullViews = views;
        o.depthResolution = o.colorResolution = 64;
        o.measure = false;
        ReliefAsset asset;
        BakeReport report;
        std::string error;
        ASSERT_TRUE(ReliefBaker(ctx.get()).bake(chair.get(), o, asset, report, error)) << views << ": " << error;
        EXPECT_EQ(int(asset.views.size()), views);
        osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
        ASSERT_TRUE(imposter->setAsset(asset, error)) << views << ": " << error;
        FidelityOptions f;
        f.diameter = 64;
        f.supersample = 1;
        osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), f);
        const FidelitySummary s = meter->measure(chair.get(), imposter.get());
        std::cout << views << " views: " << s.text() << std::endl;
        EXPECT_GT(s.medianPsnr, 15.0) << views; // (nothing drawn: coverage mismatch 100%)
        EXPECT_LT(s.medianCoverageMismatch, 0.05) << views;
        mismatch[views] = s.medianCoverageMismatch;
    }
    EXPECT_LE(mismatch[18], mismatch[6] + 0.005);
}

// The imposter uploads the file's own encodings (16-bit depths rounded as the writer rounds
// them, 8-bit normals), so an asset draws the same pixels as baked and as read back from its
// deflated file; and its textures take at most 24 bytes per height texel per view, all of them
// together, here with colour and per-vertex colour at the height resolution (R32F heights,
// pyramid and surfaces and RGB32F normals took 39).
TEST(Hull, DrawsTheSameAsBakedAndAsReadBack)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    osg::ref_ptr<osg::Geode> chair = chairMesh();
    osg::ref_ptr<osg::Material> red = new osg::Material;
    red->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(0.8f, 0.2f, 0.1f, 1));
    chair->getDrawable(1)->getOrCreateStateSet()->setAttribute(red.get()); // two materials: an index per texel
    Baked b = bake(ctx.get(), chair.get(), 128);
    const std::vector<std::uint8_t> bytes = encodeReliefAsset(b.asset);
    ReliefAsset back;
    std::string error;
    ASSERT_TRUE(parseReliefAsset(bytes.data(), bytes.size(), "chair.relief", back, error)) << error;
    osg::ref_ptr<ReliefImposter> read = new ReliefImposter;
    ASSERT_TRUE(read->setAsset(back, error)) << error;
    FidelityOptions o;
    o.diameter = 96;
    o.supersample = 1;
    osg::ref_ptr<FidelityMeter> meter = new FidelityMeter(ctx.get(), o);
    const FidelitySummary s = meter->measure(b.imposter.get(), read.get());
    std::cout << "baked against read back: " << s.text() << std::endl;
    EXPECT_EQ(s.worstCoverageMismatch, 0.0) << s.text();
    EXPECT_TRUE(std::isinf(s.worstPsnr)) << s.text();
    const FidelitySummary m = meter->measure(chair.get(), read.get());
    EXPECT_GT(m.medianPsnr, 20.0) << m.text(); // it is the chair
    const std::size_t gpu = read->getTextureBytes();
    const double perTexel = double(gpu) / (double(back.views.size()) * 128.0 * 128.0);
    std::cout << "GPU: " << gpu << " bytes, " << perTexel << " per height texel per view (" << back.views.size() << " views, file "
              << bytes.size() << " bytes)" << std::endl;
    EXPECT_GT(perTexel, 4.0);
    EXPECT_LE(perTexel, 24.0);
    EXPECT_EQ(b.imposter->getTextureBytes(), gpu);
    EXPECT_EQ(osg::ref_ptr<ReliefImposter>(new ReliefImposter)->getTextureBytes(), 0u);
}

TEST(State, AMeshDrawsTheSamePixelsAfterAnImposterAsAlone)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    ASSERT_TRUE(ctx.valid());
    // A display-listed fixed-function mesh with the colour mode taking per-vertex colours, as
    // OSG's AC3D reader draws, beside an imposter drawn first (a lower render bin).
    osg::ref_ptr<osg::Geometry> g = boxGeometry({0, 0, 0}, {1, 1, 1}, true);
    g->setUseDisplayList(true);
    g->setUseVertexBufferObjects(false);
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setColorMode(osg::Material::DIFFUSE);
    g->getOrCreateStateSet()->setAttribute(m.get());
    osg::ref_ptr<osg::Node> mesh = geode(g.get());
    Baked b = bake(ctx.get(), geode(boxGeometry({0, 0, 0}, {1, 1, 1}, false).get()).get(), 64);
    ASSERT_TRUE(b.imposter.valid());
    osg::ref_ptr<osg::MatrixTransform> beside = new osg::MatrixTransform(osg::Matrixd::translate(-1.5, 0, 0));
    beside->addChild(b.imposter.get());
    beside->getOrCreateStateSet()->setRenderBinDetails(-1, "RenderBin");
    auto render = [&](bool withImposter) {
        osgViewer::Viewer viewer;
        ctx->setUpViewer(viewer, 160, 120);
        osg::ref_ptr<osg::Image> image = new osg::Image;
        image->allocateImage(160, 120, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        viewer.getCamera()->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        viewer.getCamera()->attach(osg::Camera::COLOR_BUFFER, image.get());
        viewer.getCamera()->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
        viewer.getCamera()->setClearColor(osg::Vec4(0, 0, 0, 1));
        viewer.getCamera()->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        viewer.getCamera()->setProjectionMatrixAsPerspective(40.0, 160.0 / 120.0, 0.1, 100.0);
        viewer.getCamera()->setViewMatrixAsLookAt(osg::Vec3d(-0.2, -5, 3), osg::Vec3d(-0.2, 0.5, 0.5), osg::Vec3d(0, 0, 1));
        osg::ref_ptr<osg::Group> root = new osg::Group;
        if (withImposter) root->addChild(beside.get());
        root->addChild(mesh.get());
        viewer.setSceneData(root.get());
        viewer.realize();
        viewer.frame();
        viewer.frame();
        return image;
    };
    osg::ref_ptr<osg::Image> alone = render(false), after = render(true);
    // The mesh's pixels (the right half of the picture, where the imposter is not).
    int differ = 0, meshPixels = 0;
    for (int y = 0; y < 120; ++y)
        for (int x = 85; x < 160; ++x)
        {
            const unsigned char *a = alone->data(x, y), *c = after->data(x, y);
            if (a[0] + a[1] + a[2] > 30) ++meshPixels;
            differ += std::abs(a[0] - c[0]) + std::abs(a[1] - c[1]) + std::abs(a[2] - c[2]) > 3;
        }
    EXPECT_GT(meshPixels, 500);
    EXPECT_EQ(differ, 0);
}
