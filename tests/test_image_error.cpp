// Image error of imposters against the meshes they were baked from (doc/design.md, Measurement):
// coverage mismatch, depth error relative to the bounding-box diagonal, colour PSNR (OpenImageIO).
#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>

#include "ImageError.h"

#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osgViewer/Viewer>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace osgRelief;
using osgReliefScenes::ErrorCamera;
using osgReliefScenes::ImageMetrics;
using osgReliefScenes::Shot;

namespace {

osg::ref_ptr<osg::Node> triangles(osg::Vec3Array* v, osg::Vec3Array* n, const osg::Vec4& color)
{
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(v);
    g->setNormalArray(n, osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, GLsizei(v->size())));
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setDiffuse(osg::Material::FRONT_AND_BACK, color);
    m->setAmbient(osg::Material::FRONT_AND_BACK, color);
    g->getOrCreateStateSet()->setAttribute(m.get());
    osg::ref_ptr<osg::Geode> geode = new osg::Geode;
    geode->addDrawable(g.get());
    return geode;
}

void addBox(osg::Vec3Array* v, osg::Vec3Array* n, const osg::Vec3& lo, const osg::Vec3& hi)
{
    const osg::Vec3 p[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), lo.z()}, {lo.x(), hi.y(), lo.z()},
                            {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()}, {hi.x(), hi.y(), hi.z()}, {lo.x(), hi.y(), hi.z()}};
    const int q[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    for (const auto& f : q)
    {
        osg::Vec3 nn = (p[f[1]] - p[f[0]]) ^ (p[f[2]] - p[f[0]]);
        nn.normalize();
        for (int k : {0, 1, 2, 0, 2, 3})
        {
            v->push_back(p[f[k]]);
            n->push_back(nn);
        }
    }
}

osg::ref_ptr<osg::Node> boxMesh()
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array, n = new osg::Vec3Array;
    addBox(v.get(), n.get(), {0, 0, 0}, {2, 1, 0.6f});
    return triangles(v.get(), n.get(), {0.8f, 0.6f, 0.4f, 1});
}

osg::ref_ptr<osg::Node> sphereMesh(float bump)
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array, n = new osg::Vec3Array;
    const int slices = 96, stacks = 64;
    auto p = [&](int i, int j, osg::Vec3& normal) {
        const double th = M_PI * j / stacks, ph = 2 * M_PI * i / slices;
        const osg::Vec3 d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
        normal = d;
        return d * (1.0f + bump * float(std::sin(7 * ph) * std::sin(5 * th)));
    };
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i)
        {
            osg::Vec3 na, nb, nc, nd;
            const osg::Vec3 a = p(i, j, na), b = p(i, j + 1, nb), c = p(i + 1, j + 1, nc), d = p(i + 1, j, nd);
            for (auto pr : {std::pair{a, na}, {b, nb}, {c, nc}, {a, na}, {c, nc}, {d, nd}})
            {
                v->push_back(pr.first);
                n->push_back(pr.second);
            }
        }
    return triangles(v.get(), n.get(), {0.5f, 0.7f, 0.9f, 1});
}

// A building with steps, a recessed entrance and window ledges: detail at a few texels' scale.
osg::ref_ptr<osg::Node> buildingMesh()
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array, n = new osg::Vec3Array;
    addBox(v.get(), n.get(), {-1, -1, 0}, {1, 1, 1.2f});
    addBox(v.get(), n.get(), {-0.7f, -0.7f, 1.2f}, {0.7f, 0.7f, 2.0f});
    addBox(v.get(), n.get(), {-0.3f, -0.3f, 2.0f}, {0.3f, 0.3f, 2.4f});
    for (int k = 0; k < 5; ++k)
        for (int floor = 0; floor < 2; ++floor)
            addBox(v.get(), n.get(), {-0.8f + 0.35f * k, -1.08f, 0.25f + 0.5f * floor}, {-0.6f + 0.35f * k, -1.0f, 0.3f + 0.5f * floor});
    return triangles(v.get(), n.get(), {0.85f, 0.8f, 0.7f, 1});
}

osg::ref_ptr<osg::Node> flattened(osg::Node* n, float z)
{
    osg::ref_ptr<osg::MatrixTransform> t = new osg::MatrixTransform(osg::Matrix::scale(1.0f, 1.0f, z));
    // Fixed-function lighting needs its normals renormalized under a non-uniform scale.
    t->getOrCreateStateSet()->setMode(GL_NORMALIZE, osg::StateAttribute::ON);
    t->addChild(n);
    return t;
}

// The shared metrics' PSNR, checked against OpenImageIO's on the same pair.
double oiioPsnr(const Shot& a, const Shot& b)
{
    const OIIO::ImageSpec spec(a.width, a.height, 3, OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf A(spec, const_cast<float*>(a.rgb.data())), B(spec, const_cast<float*>(b.rgb.data()));
    return OIIO::ImageBufAlgo::compare(A, B, 0.0f, 0.0f).PSNR;
}

}

TEST(ImageError, ImpostersMatchTheirMeshes)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    struct Case
    {
        const char* name;
        osg::ref_ptr<osg::Node> mesh;
        BakeLayout layout;
        double coverage, depth, psnr;
        bool userFrustum = false;
    };
    const Case cases[] = {{"box", boxMesh(), BakeLayout::Box, 0.02, 0.002, 30.0},
                          {"sphere", sphereMesh(0.0f), BakeLayout::Cube6, 0.02, 0.002, 28.0},
                          {"building", buildingMesh(), BakeLayout::Auto, 0.04, 0.004, 24.0},
                          {"bumpy sphere", sphereMesh(0.06f), BakeLayout::Auto, 0.04, 0.004, 24.0},
                          {"box in a frustum", boxMesh(), BakeLayout::Frustum, 0.02, 0.002, 30.0, true},
                          {"flat ellipsoid", flattened(sphereMesh(0.0f), 0.4f), BakeLayout::Cube6, 0.02, 0.002, 28.0}};
    ErrorCamera scene(ctx.get(), 200, 150);
    for (const Case& c : cases)
    {
        ReliefBaker baker(ctx.get());
        BakeOptions o;
        o.layout = c.layout;
        if (c.userFrustum)
        {
            // A reverse frustum well larger than the box: its proxy is clipped to the box.
            o.frustum.baseCentre = {1.0, 0.5, -0.1};
            o.frustum.uEdge = {2.6, 0.0, 0.0};
            o.frustum.vEdge = {0.0, 1.6, 0.0};
            o.frustum.normal = {0.0, 0.0, 1.0};
            o.frustum.apexDistance = 3.0;
            o.frustum.height = 0.9;
        }
        o.depthResolution = 256;
        o.colorResolution = 256;
        ReliefAsset asset;
        BakeReport report;
        ASSERT_TRUE(baker.bake(c.mesh.get(), o, asset, report, error)) << error;
        osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
        ASSERT_TRUE(imposter->setAsset(asset, error)) << error;
        imposter->setExactDepth(true);
        {
            // Every view's proxy is its volume clipped to the object's bounds (paper section
            // 4.1), drawn relative to the bounds' centre under one transform; the cube views
            // keep a margin of 1% of the diagonal.
            const osg::Group* centred = imposter->getChild(0)->asGroup();
            ASSERT_NE(centred, nullptr);
            const glm::dvec3 centre = 0.5 * (asset.boundsMin + asset.boundsMax);
            const double margin = 0.011 * glm::length(asset.boundsMax - asset.boundsMin);
            for (unsigned k = 0; k < centred->getNumChildren(); ++k)
            {
                const osg::BoundingBox pb = centred->getChild(k)->asGeode()->getDrawable(0)->getBoundingBox();
                for (int a = 0; a < 3; ++a)
                {
                    EXPECT_GE(pb._min[a], asset.boundsMin[a] - centre[a] - margin) << c.name << " view " << k;
                    EXPECT_LE(pb._max[a], asset.boundsMax[a] - centre[a] + margin) << c.name << " view " << k;
                }
            }
            if (c.userFrustum)
            {
                const osg::BoundingBox pb = centred->getChild(0)->asGeode()->getDrawable(0)->getBoundingBox();
                EXPECT_NEAR(pb.xMin(), asset.boundsMin.x - centre.x, 1e-3);
                EXPECT_NEAR(pb.zMax(), asset.boundsMax.z - centre.z, 1e-3);
            }
        }
        const osg::BoundingSphere bs = c.mesh->getBound();
        const double diagonal = glm::length(asset.boundsMax - asset.boundsMin);
        for (double angle : {0.0, 45.0, 80.0})
        {
            scene.aim(bs, angle);
            const Shot mesh = scene.shoot(c.mesh.get()), imp = scene.shoot(imposter.get());
            const ImageMetrics m = scene.compare(mesh, imp, diagonal);
            const double oiio = oiioPsnr(mesh, imp);
            if (std::isinf(m.psnr) || std::isinf(oiio)) EXPECT_EQ(m.psnr, oiio) << c.name << " " << angle; // identical images
            else EXPECT_NEAR(m.psnr, oiio, 0.01) << c.name << " " << angle;
            EXPECT_LE(m.missRate, 2.0 * m.coverageMismatch + 1e-9) << c.name << " " << angle;
            if (const char* dir = std::getenv("OSGRELIEF_IMAGE_DIR"))
            {
                // Side by side, for a look: mesh left, imposter right.
                std::vector<float> both;
                for (int y = 149; y >= 0; --y)
                    for (const Shot* s : {&mesh, &imp})
                        both.insert(both.end(), s->rgb.begin() + std::size_t(y) * 200 * 3, s->rgb.begin() + std::size_t(y + 1) * 200 * 3);
                OIIO::ImageBuf out(OIIO::ImageSpec(400, 150, 3, OIIO::TypeDesc::FLOAT), both.data());
                out.write(std::string(dir) + "/" + c.name + "_" + std::to_string(int(angle)) + ".png", OIIO::TypeDesc::UINT8);
            }
            std::cout << c.name << " (" << asset.views.size() << " views) at " << angle << " deg: coverage mismatch "
                      << 100 * m.coverageMismatch << "%, depth error mean " << 100 * m.depthMean << "% max " << 100 * m.depthMax
                      << "% of the diagonal, PSNR " << m.psnr << " dB\n";
            EXPECT_LT(m.coverageMismatch, c.coverage) << c.name << " " << angle;
            EXPECT_LT(m.depthMean, c.depth) << c.name << " " << angle;
            EXPECT_GT(m.psnr, c.psnr) << c.name << " " << angle;
        }
    }
}

TEST(ImageError, AMeshPenetratingTheProxy)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    // A plateau (as a relief, and as the mesh it stands for) and a red pole through it.
    osg::ref_ptr<osg::Vec3Array> pv = new osg::Vec3Array, pn = new osg::Vec3Array;
    addBox(pv.get(), pn.get(), {0.1f, 0.1f, 0.0f}, {0.9f, 0.9f, 0.3f});
    addBox(pv.get(), pn.get(), {0.1f, 0.75f, 0.3f}, {0.25f, 0.9f, 1.0f}); // a corner tower: the relief box is 1 tall
    osg::ref_ptr<osg::Node> plateau = triangles(pv.get(), pn.get(), {0.6f, 0.6f, 0.6f, 1});
    osg::ref_ptr<osg::Vec3Array> qv = new osg::Vec3Array, qn = new osg::Vec3Array;
    addBox(qv.get(), qn.get(), {0.45f, 0.45f, 0.0f}, {0.55f, 0.55f, 0.8f});
    osg::ref_ptr<osg::Node> pole = triangles(qv.get(), qn.get(), {0.9f, 0.1f, 0.1f, 1});

    ReliefBaker baker(ctx.get());
    BakeOptions o;
    o.layout = BakeLayout::Box;
    o.depthResolution = 128;
    o.colorResolution = 128;
    ReliefAsset asset;
    BakeReport report;
    ASSERT_TRUE(baker.bake(plateau.get(), o, asset, report, error)) << error;
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    ASSERT_TRUE(imposter->setAsset(asset, error)) << error;

    ErrorCamera scene(ctx.get(), 200, 150);
    const osg::BoundingSphere bs(osg::Vec3(0.5f, 0.5f, 0.3f), 0.8f);
    auto polePixels = [](const Shot& s) {
        int n = 0;
        for (std::size_t k = 0; k + 2 < s.rgb.size(); k += 3) n += s.rgb[k] > 2.0f * s.rgb[k + 1] + 0.05f;
        return n;
    };
    osg::ref_ptr<osg::Group> meshes = new osg::Group, exact = new osg::Group, conservative = new osg::Group;
    meshes->addChild(plateau.get());
    meshes->addChild(pole.get());
    osg::ref_ptr<ReliefImposter> exactImposter = static_cast<ReliefImposter*>(imposter->clone(osg::CopyOp::SHALLOW_COPY));
    exactImposter->setExactDepth(true);
    exact->addChild(exactImposter.get());
    exact->addChild(pole.get());
    conservative->addChild(imposter.get());
    conservative->addChild(pole.get());
    scene.aim(bs, 50.0);
    const Shot reference = scene.shoot(meshes.get());
    const Shot withExact = scene.shoot(exact.get()), withConservative = scene.shoot(conservative.get());
    const int ref = polePixels(reference), ex = polePixels(withExact), co = polePixels(withConservative);
    std::cout << "pole pixels: meshes " << ref << ", imposter with exact depth " << ex << ", with conservative depth " << co << "\n";
    ASSERT_GT(ref, 300);
    // Exact depth: the pole shows where it would among the meshes.
    EXPECT_LT(std::abs(ex - ref), ref / 50 + 5);
    // Conservative depth: inside the relief box the proxy's front face hides the pole (the
    // paper's caveat: visibility is right only for objects that stay out of the volume).
    EXPECT_LT(co, ref - ref / 4);
}
