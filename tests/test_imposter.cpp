// ReliefImposter's shaders against the CPU reference of each method, pixel by pixel.
#include <osgRelief/HeadlessContext>
#include <osgRelief/Heightfield>
#include <osgRelief/Intersection>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefProjection>
#include <osgRelief/SafetyRadius>

#include "ReferenceHeightfields.h"

#include <osg/MatrixTransform>
#include <osgDB/FileUtils>
#include <osgUtil/RenderStage>
#include <osgUtil/SceneView>
#include <osgViewer/Renderer>
#include <osgViewer/Viewer>

#include <filesystem>
#include <fstream>

#include <glm/geometric.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace osgRelief;

namespace {

ReliefAsset assetOf(const Heightfield& f)
{
    ReliefAsset a;
    a.boundsMax = glm::dvec3(1.0);
    a.methods = {Method::Robust, Method::MaxMip};
    ReliefView v;
    v.kind = ReliefProjection::Kind::Orthographic;
    v.worldToNormalized = ReliefProjection::box(glm::dvec3(0.0), glm::dvec3(1.0)).worldToNormalized();
    v.heights = f;
    v.radius = SafetyRadius::compute(f).data();
    a.views.push_back(v);
    return a;
}

struct Frame
{
    osg::ref_ptr<osg::Image> color, depth;
    osg::Matrixd view, projection;
};

// One viewer for every frame: OSG keeps GL objects per context id, and a new viewer on the same
// EGL context would get a recycled id whose objects the old one deleted.
struct Renderer
{
    osgViewer::Viewer viewer;
    Frame f;
    int w, h;
    Renderer(HeadlessContext* ctx, osg::Node* scene, int width, int height) : w(width), h(height)
    {
        ctx->setUpViewer(viewer, w, h);
        f.color = new osg::Image;
        f.color->allocateImage(w, h, 1, GL_RGBA, GL_FLOAT);
        f.color->setInternalTextureFormat(GL_RGBA32F_ARB);
        f.depth = new osg::Image;
        f.depth->allocateImage(w, h, 1, GL_DEPTH_COMPONENT, GL_FLOAT);
        f.depth->setInternalTextureFormat(GL_DEPTH_COMPONENT32F);
        osg::Camera* cam = viewer.getCamera();
        cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        cam->attach(osg::Camera::COLOR_BUFFER, f.color.get());
        cam->attach(osg::Camera::DEPTH_BUFFER, f.depth.get());
        cam->setClearColor(osg::Vec4(0, 0, 0, 0));
        cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        viewer.setSceneData(scene);
        viewer.realize();
    }
    const Frame& look(const osg::Vec3d& eye, const osg::Vec3d& centre, double zNear)
    {
        f.view = osg::Matrixd::lookAt(eye, centre, osg::Vec3d(0, 0, 1));
        f.projection = osg::Matrixd::perspective(60.0, double(w) / h, zNear, 10.0);
        viewer.getCamera()->setViewMatrix(f.view);
        viewer.getCamera()->setProjectionMatrix(f.projection);
        viewer.frame();
        return f;
    }
    const Frame& render(double angleDeg)
    {
        const double th = osg::DegreesToRadians(angleDeg), ph = osg::DegreesToRadians(30.0);
        const osg::Vec3d centre(0.5, 0.5, 0.3);
        const osg::Vec3d eye = centre + osg::Vec3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)) * 2.2;
        f.view = osg::Matrixd::lookAt(eye, centre, angleDeg < 1 ? osg::Vec3d(0, 1, 0) : osg::Vec3d(0, 0, 1));
        f.projection = osg::Matrixd::perspective(38.0, double(w) / h, 0.5, 10.0);
        viewer.getCamera()->setViewMatrix(f.view);
        viewer.getCamera()->setProjectionMatrix(f.projection);
        viewer.frame();
        return f;
    }
};

struct Comparison
{
    int covered = 0, bothHit = 0, mismatched = 0, far = 0;
    double maxDepthError = 0.0;
};

Comparison compare(const Heightfield& field, const Frame& f, Method method, int w, int h)
{
    const MinMaxPyramid pyramid(field);
    const SafetyRadius radius = SafetyRadius::compute(field);
    const osg::Matrixd vp = f.view * f.projection, inv = osg::Matrixd::inverse(vp);
    const osg::Vec3d eye = osg::Matrixd::inverse(f.view).getTrans();
    Comparison c;
    const double n = field.width();
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px)
        {
            const osg::Vec3d farPoint = osg::Vec3d((px + 0.5) / w * 2 - 1, (py + 0.5) / h * 2 - 1, 1.0) * inv;
            const osg::Vec3d d = farPoint - eye;
            const Ray r{{eye.x(), eye.y(), eye.z()}, {d.x(), d.y(), d.z()}};
            Hit cpu;
            switch (method)
            {
            case Method::Binary: cpu = intersectBinary(field, r); break;
            case Method::Exact: cpu = intersectExact(field, r); break;
            case Method::Robust: cpu = intersectRobust(field, radius, r); break;
            case Method::Analytic: cpu = intersectAnalytic(field, r); break;
            case Method::MaxMip: cpu = intersectMaxMip(field, pyramid, r); break;
            }
            const float* rgba = reinterpret_cast<const float*>(f.color->data(px, py));
            const bool gpu = rgba[3] > 0.5f;
            if (gpu || cpu.hit) ++c.covered;
            if (gpu != cpu.hit)
            {
                ++c.mismatched;
                continue;
            }
            if (!gpu) continue;
            ++c.bothHit;
            const glm::dvec3 g(rgba[0], rgba[1], rgba[2]);
            if (glm::length(g - cpu.uvw) * n > 0.05) ++c.far;
            else
            {
                const osg::Vec3d hp = osg::Vec3d(cpu.uvw.x, cpu.uvw.y, cpu.uvw.z) * vp;
                const double depth = 0.5 * hp.z() + 0.5;
                c.maxDepthError = std::max(c.maxDepthError, std::fabs(depth - *reinterpret_cast<const float*>(f.depth->data(px, py))));
            }
        }
    return c;
}

}

TEST(ReliefImposter, EveryMethodMatchesItsCpuReferencePerPixel)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    const int w = 160, h = 120;
    for (const char* name : {"grid", "terrain"})
    {
        const Heightfield field = osgReliefScenes::reference(name, 48);
        osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
        ASSERT_TRUE(imposter->setAsset(assetOf(field), error)) << error;
        imposter->setOutputHit(true);
        imposter->setExactDepth(true);
        Renderer renderer(ctx.get(), imposter.get(), w, h);
        for (Method m : {Method::Binary, Method::Exact, Method::Robust, Method::Analytic, Method::MaxMip})
            for (double angle : {0.0, 45.0, 80.0})
            {
                imposter->setMethod(m);
                const Frame& f = renderer.render(angle);
                const Comparison c = compare(field, f, m, w, h);
                std::cout << name << " " << methodName(m) << " " << angle << " deg: " << c.covered << " covered, " << c.mismatched
                          << " hit/miss differ, " << c.far << " hits > 0.05 texel apart, max depth error " << c.maxDepthError << "\n";
                EXPECT_GT(c.bothHit, 1000) << name << " " << methodName(m);
                // float on the GPU, double on the CPU: only rays that graze an edge may differ.
                EXPECT_LE(c.mismatched + c.far, c.covered / 200 + 2) << name << " " << methodName(m) << " " << angle;
                EXPECT_LT(c.maxDepthError, 1e-4) << name << " " << methodName(m) << " " << angle;
            }
    }
}

TEST(ReliefImposter, ConservativeDepthNeverInFrontOfTheHitAndEyeInsideStillDraws)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    const int w = 160, h = 120;
    const Heightfield field = osgReliefScenes::reference("grid", 48);
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    ASSERT_TRUE(imposter->setAsset(assetOf(field), error)) << error;
    imposter->setOutputHit(true);
    imposter->setMethod(Method::Analytic);
    Renderer renderer(ctx.get(), imposter.get(), w, h);

    // Default: the proxy's front-face depth, which no hit is in front of; the same pixels drawn.
    const Frame& f = renderer.render(45.0);
    const osg::Matrixd vp = f.view * f.projection;
    int covered = 0, behind = 0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px)
        {
            const float* rgba = reinterpret_cast<const float*>(f.color->data(px, py));
            if (rgba[3] < 0.5f) continue;
            ++covered;
            const osg::Vec3d hp = osg::Vec3d(rgba[0], rgba[1], rgba[2]) * vp;
            if (*reinterpret_cast<const float*>(f.depth->data(px, py)) > 0.5 * hp.z() + 0.5 + 1e-6) ++behind;
        }
    EXPECT_GT(covered, 1000);
    EXPECT_EQ(behind, 0) << "proxy depth must be conservative";
    const Comparison c = compare(field, f, Method::Analytic, w, h);
    EXPECT_EQ(c.mismatched, 0) << "conservative mode draws the same pixels";

    // Eyes inside the volume, and just outside with the near plane cutting it: every pixel still
    // matches the CPU reference with the ray starting at the eye.
    for (const auto& setup : {std::pair{osg::Vec3d(0.55, 0.3, 0.7), osg::Vec3d(0.5, 0.9, 0.1)},
                              std::pair{osg::Vec3d(0.06, 0.06, 0.95), osg::Vec3d(0.9, 0.9, 0.0)},
                              std::pair{osg::Vec3d(0.5, -0.05, 0.6), osg::Vec3d(0.5, 1.0, 0.2)}})
    {
        const Frame& g = renderer.look(setup.first, setup.second, 0.1);
        const Comparison ci = compare(field, g, Method::Analytic, w, h);
        std::cout << "eye (" << setup.first.x() << ", " << setup.first.y() << ", " << setup.first.z() << "): " << ci.covered << " covered, "
                  << ci.mismatched << " differ, " << ci.far << " far\n";
        EXPECT_GT(ci.bothHit, 1000);
        EXPECT_LE(ci.mismatched + ci.far, ci.covered / 200 + 2);
    }
}

TEST(ReliefImposter, EveryShaderVariantLinksAndABrokenOneDrawsNothing)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    const Heightfield field = osgReliefScenes::reference("grid", 32);
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    ASSERT_TRUE(imposter->setAsset(assetOf(field), error)) << error;
    Renderer renderer(ctx.get(), imposter.get(), 64, 48);
    int variants = 0;
    for (Method m : {Method::Binary, Method::Exact, Method::Robust, Method::Analytic, Method::MaxMip})
        for (bool exact : {false, true})
            for (bool hit : {false, true})
                for (bool clamp : {false, true})
                    for (bool shadow : {false, true})
                    {
                        imposter->setSelfShadow(shadow);
                        imposter->setCrossFade(shadow && clamp ? 0.5f : 1.0f);
                        imposter->setMethod(m);
                        imposter->setExactDepth(exact);
                        imposter->setOutputHit(hit);
                        imposter->setClampZeroRadius(clamp);
                        renderer.render(45.0);
                        renderer.look(osg::Vec3d(0.5, 0.3, 0.7), osg::Vec3d(0.5, 0.9, 0.1), 0.1); // eye inside: the back-face variant
                        ++variants;
                    }
    EXPECT_EQ(variants, 80);
    EXPECT_EQ(imposter->getShaderFailures(), 0u);

    // A shader override that does not compile, found on the data path (OSG_FILE_PATH).
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("osgrelief_shaders_" + std::to_string(::getpid()));
    fs::create_directories(dir / "osgRelief" / "shaders");
    std::ofstream(dir / "osgRelief" / "shaders" / "relief.frag") << "#version 330 compatibility\nvoid main() { this is not glsl; }\n";
    osgDB::getDataFilePathList().push_front(dir.string());
    osg::ref_ptr<ReliefImposter> broken = new ReliefImposter;
    ASSERT_TRUE(broken->setAsset(assetOf(field), error)) << error;
    broken->setOutputHit(true);
    osgDB::getDataFilePathList().pop_front();
    fs::remove_all(dir);
    // Beside it, a working imposter moved aside: the frame still draws it.
    osg::ref_ptr<osg::MatrixTransform> aside = new osg::MatrixTransform(osg::Matrix::translate(3.0, 0.0, 0.0));
    osg::ref_ptr<ReliefImposter> good = new ReliefImposter;
    ASSERT_TRUE(good->setAsset(assetOf(field), error)) << error;
    good->setOutputHit(true);
    aside->addChild(good.get());
    osg::ref_ptr<osg::Group> both = new osg::Group;
    both->addChild(broken.get());
    both->addChild(aside.get());
    Renderer second(ctx.get(), both.get(), 160, 120);
    const Frame& f = second.look(osg::Vec3d(2.0, -4.0, 3.0), osg::Vec3d(2.0, 0.5, 0.3), 0.5);
    EXPECT_GT(broken->getShaderFailures(), 0u);
    EXPECT_EQ(good->getShaderFailures(), 0u);
    int drawn = 0, leftHalf = 0;
    for (int y = 0; y < 120; ++y)
        for (int x = 0; x < 160; ++x)
            if (reinterpret_cast<const float*>(f.color->data(x, y))[3] > 0.5f)
            {
                ++drawn;
                if (x < 80) ++leftHalf;
            }
    EXPECT_GT(drawn, 100) << "the working imposter still draws";
    EXPECT_LT(leftHalf, drawn / 4) << "the broken one draws nothing, not even its proxy box";
}

TEST(ReliefImposter, SelfShadowDarkensWhatTheHeightfieldHidesFromTheLight)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    // A plateau with a tall block in the middle; the light low from -x, the camera on the +x side.
    Heightfield field(64, 64, 0.2f);
    for (int j = 24; j < 40; ++j)
        for (int i = 24; i < 40; ++i) field.at(i, j) = 1.0f;
    field.clearBorder();
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    ASSERT_TRUE(imposter->setAsset(assetOf(field), error)) << error;
    const int w = 160, h = 120;
    Renderer renderer(ctx.get(), imposter.get(), w, h);
    renderer.viewer.setLightingMode(osg::View::SKY_LIGHT);
    renderer.viewer.getLight()->setPosition(osg::Vec4(-1.0f, -0.15f, 0.5f, 0.0f));
    auto shot = [&](bool shadow) {
        imposter->setSelfShadow(shadow);
        const Frame& f = renderer.render(30.0);
        std::vector<float> lum(std::size_t(w) * h, -1.0f);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
            {
                const float* p = reinterpret_cast<const float*>(f.color->data(x, y));
                if (p[3] > 0.5f) lum[std::size_t(y) * w + x] = p[0] + p[1] + p[2];
            }
        return lum;
    };
    const std::vector<float> plain = shot(false), shadowed = shot(true);
    int covered = 0, darker = 0, brighter = 0;
    for (std::size_t k = 0; k < plain.size(); ++k)
    {
        if (plain[k] < 0.0f) continue;
        ++covered;
        if (shadowed[k] < 0.7f * plain[k]) ++darker;
        if (shadowed[k] > plain[k] * 1.001f + 1e-4f) ++brighter;
    }
    std::cout << covered << " covered, " << darker << " in the block's shadow\n";
    EXPECT_GT(darker, covered / 50) << "the block casts a shadow on the plateau";
    EXPECT_LT(darker, covered / 2);
    EXPECT_EQ(brighter, 0);
    EXPECT_EQ(imposter->getShaderFailures(), 0u);
}

TEST(ReliefImposter, OrthographicCameraMatchesTheCpuReference)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    const Heightfield field = osgReliefScenes::reference("grid", 48);
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    ASSERT_TRUE(imposter->setAsset(assetOf(field), error)) << error;
    imposter->setOutputHit(true);
    imposter->setExactDepth(true);
    const int w = 160, h = 120;
    Renderer renderer(ctx.get(), imposter.get(), w, h);
    const MinMaxPyramid pyramid(field);
    for (Method m : {Method::Analytic, Method::MaxMip, Method::Exact})
    {
        imposter->setMethod(m);
        renderer.f.view = osg::Matrixd::lookAt(osg::Vec3d(2.0, -1.5, 2.2), osg::Vec3d(0.5, 0.5, 0.3), osg::Vec3d(0, 0, 1));
        renderer.f.projection = osg::Matrixd::ortho(-0.9, 0.9, -0.675, 0.675, 0.1, 10.0);
        renderer.viewer.getCamera()->setViewMatrix(renderer.f.view);
        renderer.viewer.getCamera()->setProjectionMatrix(renderer.f.projection);
        renderer.viewer.frame();
        const osg::Matrixd inv = osg::Matrixd::inverse(renderer.f.view * renderer.f.projection);
        int covered = 0, differ = 0;
        for (int py = 0; py < h; ++py)
            for (int px = 0; px < w; ++px)
            {
                // Parallel rays: from the near plane through each pixel centre.
                const double nx = (px + 0.5) / w * 2 - 1, ny = (py + 0.5) / h * 2 - 1;
                const osg::Vec3d a = osg::Vec3d(nx, ny, -1.0) * inv, b = osg::Vec3d(nx, ny, 1.0) * inv;
                const Ray r{{a.x(), a.y(), a.z()}, {b.x() - a.x(), b.y() - a.y(), b.z() - a.z()}};
                const Hit cpu = m == Method::Analytic ? intersectAnalytic(field, r)
                    : m == Method::Exact              ? intersectExact(field, r)
                                                      : intersectMaxMip(field, pyramid, r);
                const float* rgba = reinterpret_cast<const float*>(renderer.f.color->data(px, py));
                const bool gpu = rgba[3] > 0.5f;
                if (gpu || cpu.hit) ++covered;
                if (gpu != cpu.hit || (gpu && glm::length(glm::dvec3(rgba[0], rgba[1], rgba[2]) - cpu.uvw) * 48 > 0.05)) ++differ;
            }
        std::cout << methodName(m) << " orthographic: " << covered << " covered, " << differ << " differ\n";
        EXPECT_GT(covered, 2000);
        EXPECT_LE(differ, covered / 200 + 2) << methodName(m);
    }
}

TEST(ReliefImposter, CrossFadeKeepsExactlyTheDitherMasksPixels)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    ASSERT_TRUE(imposter->setAsset(assetOf(osgReliefScenes::reference("terrain", 32)), error)) << error;
    imposter->setOutputHit(true);
    const int w = 160, h = 120;
    Renderer renderer(ctx.get(), imposter.get(), w, h);
    std::vector<bool> full(std::size_t(w) * h);
    const Frame& f = renderer.render(45.0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) full[std::size_t(y) * w + x] = reinterpret_cast<const float*>(f.color->data(x, y))[3] > 0.5f;
    const int bayer[16] = {0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5};
    for (float fade : {0.25f, 0.5f, 0.8f})
    {
        imposter->setCrossFade(fade);
        const Frame& g = renderer.render(45.0);
        int wrong = 0, kept = 0, covered = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
            {
                if (!full[std::size_t(y) * w + x]) continue;
                ++covered;
                const bool keep = (bayer[(y & 3) * 4 + (x & 3)] + 0.5f) / 16.0f < fade;
                const bool drawn = reinterpret_cast<const float*>(g.color->data(x, y))[3] > 0.5f;
                kept += drawn;
                wrong += keep != drawn;
            }
        EXPECT_EQ(wrong, 0) << fade;
        EXPECT_NEAR(double(kept) / covered, fade, 0.05) << fade;
    }
    EXPECT_EQ(imposter->getShaderFailures(), 0u);
}

TEST(ReliefImposter, AMillionUnitsFromTheOriginKeepsItsDetail)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    const Heightfield field = osgReliefScenes::reference("grid", 48);
    const glm::dvec3 lo(1e6, -2e6, 1e6);
    const ReliefProjection proj = ReliefProjection::box(lo, lo + glm::dvec3(1.0));
    ReliefAsset asset = assetOf(field);
    asset.boundsMin = lo;
    asset.boundsMax = lo + glm::dvec3(1.0);
    asset.views[0].worldToNormalized = proj.worldToNormalized();
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    ASSERT_TRUE(imposter->setAsset(asset, error)) << error;
    imposter->setOutputHit(true);
    imposter->setExactDepth(true);
    imposter->setMethod(Method::Analytic);
    const int w = 160, h = 120;
    Renderer renderer(ctx.get(), imposter.get(), w, h);
    const osg::Vec3d centre(lo.x + 0.5, lo.y + 0.5, lo.z + 0.3), eye = centre + osg::Vec3d(1.2, -1.1, 1.4);
    const Frame& f = renderer.look(eye, centre, 0.1);
    const osg::Matrixd inv = osg::Matrixd::inverse(f.view * f.projection);
    int covered = 0, differ = 0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px)
        {
            const osg::Vec3d far = osg::Vec3d((px + 0.5) / w * 2 - 1, (py + 0.5) / h * 2 - 1, 1.0) * inv;
            Ray r;
            ASSERT_TRUE(proj.toNormalizedRay({eye.x(), eye.y(), eye.z()}, {far.x() - eye.x(), far.y() - eye.y(), far.z() - eye.z()}, r));
            const Hit cpu = intersectAnalytic(field, r);
            const float* rgba = reinterpret_cast<const float*>(f.color->data(px, py));
            const bool gpu = rgba[3] > 0.5f;
            if (gpu || cpu.hit) ++covered;
            if (gpu != cpu.hit || (gpu && glm::length(glm::dvec3(rgba[0], rgba[1], rgba[2]) - cpu.uvw) * 48 > 0.05)) ++differ;
        }
    std::cout << "at 1e6 from the origin: " << covered << " covered, " << differ << " differ\n";
    EXPECT_GT(covered, 2000);
    EXPECT_LE(differ, covered / 200 + 2);
}

// Opaque imposters are drawn after the opaque meshes, nearest first, so that the depth test can
// reject the ray casts of what lies behind (ReliefImposter::kOpaqueImposterBin).
TEST(ReliefImposter, OpaqueImpostersAreDrawnAfterTheMeshesNearestFirst)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    const ReliefAsset asset = assetOf(osgReliefScenes::reference("grid", 32));
    osg::ref_ptr<osg::Group> root = new osg::Group;
    std::vector<osg::ref_ptr<ReliefImposter>> imposters;
    // Four along the view direction, added far to near: a state-sorted bin would keep this order.
    for (int k = 3; k >= 0; --k)
    {
        osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
        ASSERT_TRUE(imposter->setAsset(asset, error)) << error;
        imposter->setOutputHit(true);
        osg::ref_ptr<osg::MatrixTransform> placed = new osg::MatrixTransform(osg::Matrixd::translate(0.0, 1.5 * k, 0.0));
        placed->addChild(imposter.get());
        root->addChild(placed.get());
        imposters.push_back(imposter);
    }
    osg::ref_ptr<osg::Geode> mesh = new osg::Geode; // an opaque mesh beside them, in the default bin
    {
        osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
        osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
        v->push_back({-1.0f, 0.0f, 0.0f});
        v->push_back({-0.2f, 0.0f, 0.0f});
        v->push_back({-0.6f, 0.0f, 0.8f});
        g->setVertexArray(v.get());
        g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, 3));
        mesh->addDrawable(g.get());
        root->addChild(mesh.get());
    }
    const int w = 160, h = 120;
    Renderer renderer(ctx.get(), root.get(), w, h);
    const Frame& f = renderer.look(osg::Vec3d(0.5, -2.5, 1.6), osg::Vec3d(0.5, 3.0, 0.2), 0.1);
    int covered = 0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) covered += reinterpret_cast<const float*>(f.color->data(px, py))[3] > 0.5f;
    EXPECT_GT(covered, 1000) << "the imposters must still be drawn";

    auto* r = dynamic_cast<osgViewer::Renderer*>(renderer.viewer.getCamera()->getRenderer());
    ASSERT_NE(r, nullptr);
    osgUtil::RenderStage* stage = r->getSceneView(0)->getRenderStage();
    ASSERT_NE(stage, nullptr);
    const auto& bins = stage->getRenderBinList();
    const auto it = bins.find(ReliefImposter::kOpaqueImposterBin);
    ASSERT_NE(it, bins.end()) << "no render bin " << ReliefImposter::kOpaqueImposterBin;
    osgUtil::RenderBin* bin = it->second.get();
    EXPECT_EQ(bin->getSortMode(), osgUtil::RenderBin::SORT_FRONT_TO_BACK);
    // Which imposter each leaf of the bin draws, in drawing order; the mesh is not among them.
    std::vector<int> order;
    float lastDepth = -1e30f;
    for (const osgUtil::RenderLeaf* leaf : bin->getRenderLeafList())
    {
        EXPECT_GE(leaf->_depth, lastDepth);
        lastDepth = leaf->_depth;
        int which = -1;
        for (const osg::NodePath& p : leaf->getDrawable()->getParentalNodePaths())
            for (osg::Node* n : p)
                for (std::size_t k = 0; k < imposters.size(); ++k)
                    if (n == imposters[k].get()) which = int(k);
        ASSERT_GE(which, 0) << "a leaf of the imposters' bin that belongs to no imposter";
        if (order.empty() || order.back() != which) order.push_back(which);
    }
    // imposters[3] is the nearest (k = 0), imposters[0] the farthest.
    EXPECT_EQ(order, (std::vector<int>{3, 2, 1, 0}));
}
