// ReliefLOD: which child the renderer actually drew, against the sphere's projected size.
#include "LodView.h"
#include "ReliefLODAccess.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>

#include <osg/Geode>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osg/ShapeDrawable>
#include <osgDB/FileUtils>
#include <osgUtil/IntersectionVisitor>
#include <osgUtil/LineSegmentIntersector>
#include <osgUtil/Optimizer>
#include <osgViewer/CompositeViewer>
#include <osgViewer/Viewer>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

using namespace osgRelief;
using osgRelief::test::ball;
using osgRelief::test::View;

namespace {

// Non-black pixels of the last frame.
std::vector<bool> coverage(const View& v)
{
    std::vector<bool> c(std::size_t(v.w) * v.h);
    for (int y = 0; y < v.h; ++y)
        for (int x = 0; x < v.w; ++x)
        {
            const unsigned char* p = v.image->data(x, y);
            c[std::size_t(y) * v.w + x] = p[0] > 8 || p[1] > 8 || p[2] > 8;
        }
    return c;
}

// The imposter of a ball, baked on the headless context (its error is what the bake measured).
osg::ref_ptr<ReliefImposter> bakedBall(HeadlessContext* ctx, const osg::Vec4& color)
{
    BakeOptions o;
    o.depthResolution = 64;
    o.colorResolution = 64;
    o.methods = {Method::MaxMip};
    o.layout = BakeLayout::Box6; // six views around it, and no measuring against the mesh: quick
    o.measure = false;
    ReliefAsset asset;
    BakeReport report;
    std::string error;
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    osg::ref_ptr<osg::Node> mesh = ball(color, 1.0f);
    if (!ReliefBaker(ctx).bake(mesh.get(), o, asset, report, error) || !imposter->setAsset(asset, error))
    {
        ADD_FAILURE() << error;
        return nullptr;
    }
    return imposter;
}

// The same, made while a relief.frag that does not compile is first on osgDB's data path.
osg::ref_ptr<ReliefImposter> bakedBallWithBrokenShader(HeadlessContext* ctx)
{
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("osgrelief_badshader_" + std::to_string(::getpid()));
    fs::create_directories(dir / "osgRelief" / "shaders");
    std::ofstream(dir / "osgRelief" / "shaders" / "relief.frag") << "#version 330 compatibility\nvoid main() { not glsl }\n";
    osgDB::getDataFilePathList().push_front(dir.string());
    osg::ref_ptr<ReliefImposter> imposter = bakedBall(ctx, {0, 1, 0, 1});
    osgDB::getDataFilePathList().pop_front();
    fs::remove_all(dir);
    return imposter;
}

osg::ref_ptr<ReliefLOD> lod(double threshold, double band)
{
    osg::ref_ptr<ReliefLOD> l = new ReliefLOD;
    l->addChild(ball({1, 0, 0, 1}, 1.0f).get());
    l->addChild(ball({0, 1, 0, 1}, 1.0f).get());
    l->setThreshold(threshold);
    l->setHysteresis(band);
    return l;
}

}

TEST(ReliefLOD, TheMetricIsTheSpheresRenderedDiameter)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    for (double fov : {30.0, 60.0, 90.0})
    {
        View v(ctx.get(), ball({1, 0, 0, 1}, 1.0f).get(), 200, 300);
        for (double px : {40.0, 120.0, 250.0})
        {
            v.frameAt(fov, 1.0, px);
            EXPECT_NEAR(v.drawnHeight(), px, 2.5) << "fov " << fov << " target " << px;
        }
    }
}

TEST(ReliefLOD, SwitchesAtTheThresholdWithHysteresisAtAnyFieldOfView)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    for (double fov : {30.0, 60.0, 90.0})
        for (int height : {120, 300})
        {
            osg::ref_ptr<ReliefLOD> l = lod(100.0, 0.1);
            View v(ctx.get(), l.get(), 160, height);
            // Down through the band, then back up: one switch each way, at 90 and at 110 pixels.
            const double path[] = {150, 105, 95, 91, 89, 85, 95, 105, 109, 111, 150};
            const char expect[] = {'m', 'm', 'm', 'm', 'i', 'i', 'i', 'i', 'i', 'm', 'm'};
            for (std::size_t k = 0; k < sizeof(path) / sizeof(path[0]); ++k)
            {
                v.frameAt(fov, l->getBound().radius(), path[k]);
                EXPECT_EQ(v.drawn(), expect[k]) << "fov " << fov << " height " << height << " at " << path[k] << " px";
            }
        }
}

TEST(ReliefLOD, OrthographicCamerasGlobalOverrideAndBadSettings)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> l = lod(100.0, 0.0);
    View v(ctx.get(), l.get(), 200, 200);
    const double r = l->getBound().radius();
    for (double px : {80.0, 120.0})
    {
        // Orthographic: the sphere's diameter over the view height, in pixels.
        const double half = r * 200.0 / px;
        v.viewer.getCamera()->setProjectionMatrixAsOrtho(-half, half, -half, half, -100.0, 100.0);
        v.viewer.getCamera()->setViewMatrixAsLookAt(osg::Vec3d(0, -5, 0), osg::Vec3d(), osg::Vec3d(0, 0, 1));
        v.viewer.frame();
        EXPECT_EQ(v.drawn(), px < 100.0 ? 'i' : 'm') << px;
        // The drawn ball has radius 1; the node's bounding sphere (the metric's) radius r.
        EXPECT_NEAR(v.drawnHeight(), px / r, 2.5);
    }
    ReliefLOD::setGlobalOverride(ReliefLOD::Override::AlwaysImposter);
    v.frameAt(30.0, r, 500.0);
    EXPECT_EQ(v.drawn(), 'i');
    ReliefLOD::setGlobalOverride(ReliefLOD::Override::AlwaysMesh);
    v.frameAt(30.0, r, 5.0);
    EXPECT_EQ(v.drawn(), 'm');
    ReliefLOD::setGlobalOverride(ReliefLOD::Override::Automatic);
    l->setThreshold(-3.0);
    EXPECT_EQ(l->getThreshold(), 100.0);
    l->setThreshold(NAN);
    EXPECT_EQ(l->getThreshold(), 100.0);
    l->setHysteresis(1.5);
    EXPECT_LT(l->getHysteresis(), 1.0);
    // One child only: it is drawn whatever the size, with one warning; none: nothing, no crash.
    std::string captured;
    {
        osgRelief::test::NotifyCapture capture;
        osg::ref_ptr<ReliefLOD> lone = new ReliefLOD;
        lone->setName("lone");
        lone->addChild(ball({1, 0, 0, 1}, 1.0f).get());
        View w1(ctx.get(), lone.get(), 100, 100);
        w1.frameAt(30.0, 1.0, 10.0);
        w1.frameAt(30.0, 1.0, 10.0);
        EXPECT_EQ(w1.drawn(), 'm');
        osg::ref_ptr<ReliefLOD> empty = new ReliefLOD;
        View w0(ctx.get(), empty.get(), 100, 100);
        w0.frameAt(30.0, 1.0, 10.0);
        EXPECT_EQ(w0.drawn(), '-');
        captured = capture.text();
    }
    const std::string expected = "ReliefLOD \"lone\": 1 child(ren), expected 2";
    const std::size_t at = captured.find(expected);
    EXPECT_NE(at, std::string::npos) << captured;
    EXPECT_EQ(captured.find(expected, at + 1), std::string::npos) << "warned once, not every frame";
}

TEST(ReliefLOD, TwoViewsOnTwoThreadsEachGetTheirOwnChild)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> l = lod(100.0, 0.1);
    const double r = l->getBound().radius();
    osgViewer::CompositeViewer viewer;
    viewer.setThreadingModel(osgViewer::ViewerBase::CullThreadPerCameraDrawThreadPerContext);
    osg::ref_ptr<osg::Image> images[2];
    const double pixels[2] = {150.0, 60.0};
    for (int k = 0; k < 2; ++k)
    {
        osg::ref_ptr<osgViewer::View> view = new osgViewer::View;
        osg::Camera* cam = view->getCamera();
        ASSERT_TRUE(ctx->setUpCamera(*cam, 160, 120));
        images[k] = new osg::Image;
        images[k]->allocateImage(160, 120, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        cam->attach(osg::Camera::COLOR_BUFFER, images[k].get());
        cam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
        cam->setClearColor(osg::Vec4(0, 0, 0, 1));
        cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        cam->setProjectionMatrixAsPerspective(45.0, 160.0 / 120.0, 0.01, 1000.0);
        const double f = 0.5 * 120 / std::tan(osg::DegreesToRadians(45.0) / 2.0);
        const double d = std::sqrt(r * r + std::pow(2.0 * f * r / pixels[k], 2.0));
        cam->setViewMatrixAsLookAt(osg::Vec3d(0, -d, 0), osg::Vec3d(), osg::Vec3d(0, 0, 1));
        view->setSceneData(l.get());
        viewer.addView(view.get());
    }
    viewer.realize();
    for (int frame = 0; frame < 30; ++frame) viewer.frame();
    // Draw threads may still be finishing a frame when frame() returns: stop them, then look.
    viewer.stopThreading();
    const unsigned char* near = images[0]->data(80, 60);
    const unsigned char* far = images[1]->data(80, 60);
    EXPECT_TRUE(near[0] > 128 && near[1] < 64) << "the near view draws the mesh";
    EXPECT_TRUE(far[1] > 128 && far[0] < 64) << "the far view draws the imposter";
}

TEST(ReliefLOD, CrossFadeMasksAreComplementary)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefImposter> imposter = bakedBall(ctx.get(), {0, 1, 0, 1});
    ASSERT_TRUE(imposter.valid());
    osg::ref_ptr<osg::Node> mesh = ball({1, 0, 0, 1}, 1.0f);
    osg::ref_ptr<ReliefLOD> l = new ReliefLOD;
    l->addChild(mesh.get());
    l->addChild(imposter.get());
    l->setThreshold(100.0);
    l->setCrossFadeBand(0.5);
    const double r = l->getBound().radius();
    View v(ctx.get(), l.get(), 160, 160);
    // What each child draws on its own, at the same size: node masks hide one child from the
    // cull without changing the node's bound, so the fade level is the same.
    auto render = [&](double pixels, bool showMesh, bool showImposter) {
        mesh->setNodeMask(showMesh ? ~0u : 0u);
        imposter->setNodeMask(showImposter ? ~0u : 0u);
        v.frameAt(45.0, r, pixels);
        return coverage(v);
    };
    for (double pixels : {60.0, 90.0, 100.0, 120.0, 160.0})
    {
        const int level = l->fadeLevel(pixels);
        ReliefLOD::setGlobalOverride(ReliefLOD::Override::AlwaysMesh);
        const std::vector<bool> meshAll = render(pixels, true, true);
        ReliefLOD::setGlobalOverride(ReliefLOD::Override::AlwaysImposter);
        const std::vector<bool> imposterAll = render(pixels, true, true);
        ReliefLOD::setGlobalOverride(ReliefLOD::Override::Automatic);
        const std::vector<bool> meshPart = render(pixels, true, false);
        const std::vector<bool> imposterPart = render(pixels, false, true);
        const std::vector<bool> both = render(pixels, true, true);
        int shared = 0, fromMesh = 0, twice = 0, neither = 0, strays = 0, extra = 0;
        for (std::size_t k = 0; k < both.size(); ++k)
        {
            strays += (meshPart[k] && !meshAll[k]) || (imposterPart[k] && !imposterAll[k]);
            extra += both[k] && !meshAll[k] && !imposterAll[k];
            if (!meshAll[k] || !imposterAll[k]) continue;
            ++shared;
            fromMesh += meshPart[k];
            twice += meshPart[k] && imposterPart[k];
            neither += !meshPart[k] && !imposterPart[k];
        }
        ASSERT_GT(shared, 500) << pixels;
        EXPECT_EQ(twice, 0) << "pixels drawn by both at " << pixels << " px (level " << level << ")";
        EXPECT_EQ(neither, 0) << "pixels drawn by neither at " << pixels << " px (level " << level << ")";
        EXPECT_EQ(strays, 0) << pixels;
        EXPECT_EQ(extra, 0) << pixels;
        // The mesh's share is the level's, to the dither's granularity on this footprint.
        EXPECT_NEAR(double(fromMesh) / shared, (16 - level) / 16.0, 0.03) << pixels << " px, level " << level;
        if (pixels <= 50.0 || pixels >= 150.0) EXPECT_TRUE(level == 0 || level == 16) << pixels;
        else EXPECT_TRUE(level > 0 && level < 16) << pixels;
    }
    mesh->setNodeMask(~0u);
    imposter->setNodeMask(~0u);
}

TEST(ReliefLOD, GeometricErrorThresholdSwitchesWhereTheErrorProjectsToTheTarget)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefImposter> imposter = bakedBall(ctx.get(), {0, 1, 0, 1});
    ASSERT_TRUE(imposter.valid());
    osg::ref_ptr<ReliefLOD> l = new ReliefLOD;
    l->addChild(ball({1, 0, 0, 1}, 1.0f).get());
    l->addChild(imposter.get());
    l->setHysteresis(0.0);
    l->setThresholdMode(ReliefLOD::ThresholdMode::GeometricError);
    // The baked error: what the bake measured, the largest over the views.
    double baked = 0.0;
    for (const ReliefView& view : imposter->getAsset()->views) baked = std::max(baked, view.maxDiscrepancy);
    ASSERT_GT(baked, 0.0);
    EXPECT_DOUBLE_EQ(l->getEffectiveGeometricError(), baked);
    const double r = l->getBound().radius();
    for (double e : {baked, 0.02})
        for (double target : {1.0, 3.0})
            for (double fov : {30.0, 75.0})
            {
                l->setGeometricError(e == baked ? -1.0 : e);
                l->setMaxScreenSpaceError(target);
                View v(ctx.get(), l.get(), 200, 150);
                // Where e, at the sphere's distance d, projects to q pixels: e f / sqrt(d^2 - r^2) = q.
                for (double q : {target - 0.5, target + 0.5})
                {
                    const double s = e * v.focal(fov) / q; // sqrt(d^2 - r^2)
                    v.viewer.getCamera()->setProjectionMatrixAsPerspective(fov, 200.0 / 150.0, 0.01, 1e5);
                    v.viewer.getCamera()->setViewMatrixAsLookAt(osg::Vec3d(0, -std::sqrt(s * s + r * r), 0), osg::Vec3d(),
                                                                osg::Vec3d(0, 0, 1));
                    v.viewer.frame();
                    // The ball may be under a pixel far away: look for any drawn pixel.
                    char drawn = '-';
                    for (int y = 0; y < v.h && drawn == '-'; ++y)
                        for (int x = 0; x < v.w && drawn == '-'; ++x)
                        {
                            const unsigned char* p = v.image->data(x, y);
                            drawn = p[0] > 40 && p[1] < p[0] / 2 ? 'm' : p[1] > 40 && p[0] < p[1] / 2 ? 'i' : '-';
                        }
                    EXPECT_EQ(drawn, q < target ? 'i' : 'm')
                        << "e " << e << " target " << target << " px, fov " << fov << ", error projects to " << q << " px";
                }
            }
    // No error known: the pixel threshold, with a warning.
    osg::ref_ptr<ReliefLOD> plain = lod(100.0, 0.0);
    plain->setThresholdMode(ReliefLOD::ThresholdMode::GeometricError);
    EXPECT_LT(plain->getEffectiveGeometricError(), 0.0);
    EXPECT_EQ(plain->getSwitchDiameter(), 100.0);
    plain->setGeometricError(0.01);
    plain->setMaxScreenSpaceError(2.0);
    EXPECT_DOUBLE_EQ(plain->getSwitchDiameter(), 2.0 * 2.0 * plain->getBound().radius() / 0.01);
    plain->setMaxScreenSpaceError(-1.0);
    EXPECT_EQ(plain->getMaxScreenSpaceError(), 2.0);
    plain->setGeometricError(INFINITY);
    EXPECT_EQ(plain->getGeometricError(), 0.01);
    plain->setCrossFadeBand(2.0);
    EXPECT_LT(plain->getCrossFadeBand(), 1.0);
}

TEST(ReliefLOD, ForgetsDeletedCameras)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> l = lod(100.0, 0.1);
    {
        std::vector<std::unique_ptr<View>> views;
        for (int k = 0; k < 4; ++k)
        {
            views.emplace_back(new View(ctx.get(), l.get(), 64, 64));
            views.back()->frameAt(45.0, l->getBound().radius(), 50.0);
        }
        EXPECT_EQ(osgRelief::detail::ReliefLODAccess::camerasRemembered(*l), 4u);
    }
    // Those cameras are gone; a new one (perhaps at one of their addresses) is the only one left.
    View v(ctx.get(), l.get(), 64, 64);
    v.frameAt(45.0, l->getBound().radius(), 150.0);
    EXPECT_EQ(osgRelief::detail::ReliefLODAccess::camerasRemembered(*l), 1u);
    EXPECT_EQ(v.drawn(), 'm') << "a new camera starts from its own size, not a deleted camera's choice";
}

TEST(ReliefLOD, ScaledPlacementsAreMeasuredAtTheirDrawnSize)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> l = lod(100.0, 0.0);
    osg::ref_ptr<osg::MatrixTransform> placed = new osg::MatrixTransform(osg::Matrix::scale(3, 3, 3));
    placed->addChild(l.get());
    View v(ctx.get(), placed.get(), 160, 120);
    const double r = 3.0 * l->getBound().radius();
    for (double px : {80.0, 95.0, 105.0, 130.0})
    {
        v.frameAt(45.0, r, px);
        EXPECT_EQ(v.drawn(), px < 100.0 ? 'i' : 'm') << px << " px";
    }
}

TEST(ReliefLOD, AnImposterThatCannotDrawLeavesTheMeshWithOneMessage)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    // A shader override that does not compile, as a broken install or an old GL would give.
    osg::ref_ptr<ReliefImposter> imposter = bakedBallWithBrokenShader(ctx.get());
    ASSERT_TRUE(imposter.valid());
    osg::ref_ptr<ReliefLOD> l = new ReliefLOD;
    l->addChild(ball({1, 0, 0, 1}, 1.0f).get());
    l->addChild(imposter.get());
    l->setThreshold(100.0);
    std::string captured;
    View v(ctx.get(), l.get(), 120, 120);
    {
        osgRelief::test::NotifyCapture capture(osg::WARN);
        for (int f = 0; f < 10; ++f) v.frameAt(45.0, l->getBound().radius(), 50.0); // imposter-sized
        captured = capture.text();
    }
    EXPECT_GT(imposter->getShaderFailures(), 0u);
    EXPECT_EQ(v.drawn(), 'm') << "the mesh stands in for the imposter that cannot draw";
    const std::string ours = "osgRelief::ReliefImposter: the relief shader did not";
    const std::size_t at = captured.find(ours);
    EXPECT_NE(at, std::string::npos) << captured;
    EXPECT_EQ(captured.find(ours, at + 1), std::string::npos) << "one message, not one per frame";
}

namespace {

// The hits of a line through the scene, nearest first.
osgUtil::LineSegmentIntersector::Intersections pick(osg::Node* scene, const osg::Vec3d& from, const osg::Vec3d& to)
{
    osg::ref_ptr<osgUtil::LineSegmentIntersector> line = new osgUtil::LineSegmentIntersector(from, to);
    osgUtil::IntersectionVisitor iv(line.get());
    scene->accept(iv);
    return line->getIntersections();
}

// A red mesh ball over the imposter of a green one, the imposter's sphere the switch sphere.
osg::ref_ptr<ReliefLOD> bakedLod(HeadlessContext* ctx, double threshold)
{
    osg::ref_ptr<ReliefImposter> imposter = bakedBall(ctx, {0, 1, 0, 1});
    if (!imposter) return nullptr;
    osg::ref_ptr<ReliefLOD> l = new ReliefLOD;
    l->addChild(ball({1, 0, 0, 1}, 1.0f).get());
    l->addChild(imposter.get());
    l->setThreshold(threshold);
    l->setHysteresis(0.0);
    return l;
}

}

TEST(ReliefLOD, PickingHitsTheMeshNeverTheProxyVolumes)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> l = bakedLod(ctx.get(), 100.0);
    ASSERT_TRUE(l.valid());
    // Through a corner of the bounding box, outside the ball: the proxy box is there, the mesh not.
    const osg::Vec3d from(0.85, -5.0, 0.85), to(0.85, 5.0, 0.85);
    EXPECT_FALSE(pick(l->getChild(1), from, to).empty()) << "the line crosses the imposter's proxy (the test can fail)";
    EXPECT_TRUE(pick(l.get(), from, to).empty()) << "a ReliefLOD is picked by its mesh";
    // Through the centre: the mesh's front, at y = -1.
    const auto hits = pick(l.get(), osg::Vec3d(0, -5, 0), osg::Vec3d(0, 5, 0));
    ASSERT_FALSE(hits.empty());
    EXPECT_NEAR(hits.begin()->getWorldIntersectPoint().y(), -1.0, 0.02);
    // A visitor that wants every child still gets both.
    struct Count : osg::NodeVisitor
    {
        int geodes = 0;
        Count() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
        void apply(osg::Geode&) override { ++geodes; }
    } all;
    l->accept(all);
    EXPECT_GE(all.geodes, 2);
}

TEST(ReliefLOD, OneSwitchSphereHoweverItWasBuilt)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> l = bakedLod(ctx.get(), 100.0);
    ASSERT_TRUE(l.valid());
    const osg::BoundingSphere baked = l->getChild(1)->getBound();
    // A mesh reaching beyond the bake (a tall building's union is larger) does not move it.
    osg::ref_ptr<osg::Group> bigger = new osg::Group;
    bigger->addChild(ball({1, 0, 0, 1}, 1.0f).get());
    osg::ref_ptr<osg::MatrixTransform> up = new osg::MatrixTransform(osg::Matrix::translate(0.0, 0.0, 1.5));
    up->addChild(ball({1, 0, 0, 1}, 0.5f).get());
    bigger->addChild(up.get());
    l->setChild(0, bigger.get());
    EXPECT_GT(l->getChild(0)->getBound().radius(), 1.1f * baked.radius()) << "the union would be larger";
    EXPECT_EQ(l->getBound().center(), baked.center());
    EXPECT_FLOAT_EQ(l->getBound().radius(), baked.radius());
    // Without an imposter with an asset: the children's union, as osg::Group.
    osg::ref_ptr<ReliefLOD> plain = lod(100.0, 0.0);
    EXPECT_FLOAT_EQ(plain->getBound().radius(), plain->getChild(0)->getBound().radius());
}

// A geode that counts how often its bound is computed.
struct CountingGeode : osg::Geode
{
    mutable int computed = 0;
    osg::BoundingSphere computeBound() const override
    {
        ++computed;
        return osg::Geode::computeBound();
    }
};

TEST(ReliefLOD, ItsBoundSettlesTheChildrensBoundsSoNoCullThreadComputesThem)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> l = bakedLod(ctx.get(), 100.0);
    ASSERT_TRUE(l.valid());
    auto* imposter = dynamic_cast<ReliefImposter*>(l->getChild(1));
    ASSERT_NE(imposter, nullptr);
    osg::ref_ptr<CountingGeode> mesh = new CountingGeode, inImposter = new CountingGeode;
    mesh->addDrawable(new osg::ShapeDrawable(new osg::Sphere(osg::Vec3(), 1.0f)));
    inImposter->addDrawable(new osg::ShapeDrawable(new osg::Sphere(osg::Vec3(), 1.0f)));
    l->setChild(0, mesh.get());
    imposter->addChild(inImposter.get());
    l->getBound();
    // The LOD's sphere is the imposter's baked box, yet both children's bounds were computed with it
    // (before the fix the mesh's waited for the first cull, where two camera threads raced on it).
    EXPECT_EQ(mesh->computed, 1);
    EXPECT_EQ(inImposter->computed, 1);
    EXPECT_FLOAT_EQ(l->getBound().radius(), imposter->getBound().radius());
    EXPECT_EQ(mesh->computed, 1) << "computed once, then kept";
}

TEST(ReliefLOD, TheDefaultOptimizerKeepsWhatIsDrawnAndPicked)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefLOD> before = bakedLod(ctx.get(), 100.0), after = bakedLod(ctx.get(), 100.0);
    ASSERT_TRUE(before.valid() && after.valid());
    // As osgviewer does to every model it loads, placed off the origin so a flattened
    // transform would show.
    osg::ref_ptr<osg::MatrixTransform> a = new osg::MatrixTransform(osg::Matrix::translate(0.3, 0.0, 0.2));
    osg::ref_ptr<osg::MatrixTransform> b = new osg::MatrixTransform(osg::Matrix::translate(0.3, 0.0, 0.2));
    a->addChild(before.get());
    b->addChild(after.get());
    osg::ref_ptr<osg::Group> optimized = new osg::Group;
    optimized->addChild(b.get());
    osgUtil::Optimizer().optimize(optimized.get());
    for (ReliefLOD::Override o : {ReliefLOD::Override::AlwaysImposter, ReliefLOD::Override::AlwaysMesh})
    {
        ReliefLOD::setGlobalOverride(o);
        View va(ctx.get(), a.get(), 96, 96), vb(ctx.get(), optimized.get(), 96, 96);
        va.frameAt(45.0, 1.8, 90.0);
        vb.frameAt(45.0, 1.8, 90.0);
        int differ = 0, drawn = 0;
        for (int y = 0; y < 96; ++y)
            for (int x = 0; x < 96; ++x)
            {
                const unsigned char *p = va.image->data(x, y), *q = vb.image->data(x, y);
                drawn += p[0] > 8 || p[1] > 8;
                differ += std::abs(int(p[0]) - int(q[0])) > 2 || std::abs(int(p[1]) - int(q[1])) > 2;
            }
        EXPECT_GT(drawn, 500);
        EXPECT_EQ(differ, 0) << (o == ReliefLOD::Override::AlwaysImposter ? "imposter" : "mesh");
    }
    ReliefLOD::setGlobalOverride(ReliefLOD::Override::Automatic);
    EXPECT_TRUE(pick(optimized.get(), osg::Vec3d(1.15, -5.0, 1.05), osg::Vec3d(1.15, 5.0, 1.05)).empty());
    EXPECT_FALSE(pick(optimized.get(), osg::Vec3d(0.3, -5.0, 0.2), osg::Vec3d(0.3, 5.0, 0.2)).empty());
}

TEST(ReliefLOD, ACopiedImposterReportsShaderFailuresAndItsLODFallsBack)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefImposter> original = bakedBallWithBrokenShader(ctx.get());
    ASSERT_TRUE(original.valid());
    for (osg::CopyOp op : {osg::CopyOp(osg::CopyOp::SHALLOW_COPY), osg::CopyOp(osg::CopyOp::DEEP_COPY_ALL)})
    {
        osg::ref_ptr<ReliefImposter> copy = static_cast<ReliefImposter*>(original->clone(op));
        osg::ref_ptr<ReliefLOD> l = new ReliefLOD;
        l->addChild(ball({1, 0, 0, 1}, 1.0f).get());
        l->addChild(copy.get());
        l->setThreshold(100.0);
        osgRelief::test::NotifyCapture quiet(osg::WARN);
        View v(ctx.get(), l.get(), 96, 96);
        for (int f = 0; f < 4; ++f) v.frameAt(45.0, l->getBound().radius(), 50.0);
        EXPECT_GT(copy->getShaderFailures(), 0u);
        EXPECT_EQ(v.drawn(), 'm') << "the mesh stands in for the copy that cannot draw";
    }
}

TEST(ReliefLOD, ImpostersShareOneProgram)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefImposter> a = bakedBall(ctx.get(), {0, 1, 0, 1}), b = bakedBall(ctx.get(), {0, 0, 1, 1});
    ASSERT_TRUE(a.valid() && b.valid());
    b->setMethod(Method::Binary); // other defines, the same program object
    const osg::StateAttribute* pa = a->getStateSet()->getAttribute(osg::StateAttribute::PROGRAM);
    const osg::StateAttribute* pb = b->getStateSet()->getAttribute(osg::StateAttribute::PROGRAM);
    ASSERT_NE(pa, nullptr);
    EXPECT_EQ(pa, pb);
}

TEST(ReliefImposter, RobustWithoutRadiiSaysSoOnce)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    osg::ref_ptr<ReliefImposter> a = bakedBall(ctx.get(), {0, 1, 0, 1}); // maxmip only: no radii
    ASSERT_TRUE(a.valid());
    osgRelief::test::NotifyCapture capture(osg::WARN);
    a->setMethod(Method::Robust);
    a->setExactDepth(true);
    const std::string said = capture.text();
    const std::size_t at = said.find("robust asked for, but the asset holds no safety radii");
    EXPECT_NE(at, std::string::npos) << said;
    EXPECT_EQ(said.find("robust asked for", at + 1), std::string::npos) << said;
}
