// ReliefLOD: which child the renderer actually drew, against the sphere's projected size.
#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefLOD>

#include <osg/Geode>
#include <osg/Material>
#include <osg/ShapeDrawable>
#include <osgViewer/CompositeViewer>
#include <osgViewer/Viewer>

#include <gtest/gtest.h>

#include <cmath>

using namespace osgRelief;

namespace {

osg::ref_ptr<osg::Geode> ball(const osg::Vec4& colour, float radius)
{
    osg::ref_ptr<osg::TessellationHints> hints = new osg::TessellationHints;
    hints->setDetailRatio(4.0f);
    osg::ref_ptr<osg::ShapeDrawable> d = new osg::ShapeDrawable(new osg::Sphere(osg::Vec3(), radius), hints.get());
    d->setColor(colour);
    d->getOrCreateStateSet()->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
    osg::ref_ptr<osg::Geode> g = new osg::Geode;
    g->addDrawable(d.get());
    return g;
}

struct View
{
    osgViewer::Viewer viewer;
    osg::ref_ptr<osg::Image> image = new osg::Image;
    int w, h;
    View(HeadlessContext* ctx, osg::Node* scene, int width, int height) : w(width), h(height)
    {
        ctx->setUpViewer(viewer, w, h);
        image->allocateImage(w, h, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        viewer.getCamera()->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        viewer.getCamera()->attach(osg::Camera::COLOR_BUFFER, image.get());
        viewer.getCamera()->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
        viewer.getCamera()->setClearColor(osg::Vec4(0, 0, 0, 1));
        viewer.getCamera()->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        viewer.setSceneData(scene);
        viewer.realize();
    }
    // Camera on the axis at the distance where a sphere of radius r projects to `pixels`.
    void frameAt(double fovY, double r, double pixels)
    {
        const double f = 0.5 * h / std::tan(osg::DegreesToRadians(fovY) / 2.0);
        const double d = std::sqrt(r * r + std::pow(2.0 * f * r / pixels, 2.0));
        viewer.getCamera()->setProjectionMatrixAsPerspective(fovY, double(w) / h, 0.01, 1000.0);
        viewer.getCamera()->setViewMatrixAsLookAt(osg::Vec3d(0, -d, 0), osg::Vec3d(), osg::Vec3d(0, 0, 1));
        viewer.frame();
    }
    // 'm' (mesh, red), 'i' (imposter, green) or '-' at the centre.
    char drawn() const
    {
        const unsigned char* p = image->data(w / 2, h / 2);
        return p[0] > 128 && p[1] < 64 ? 'm' : p[1] > 128 && p[0] < 64 ? 'i' : '-';
    }
    // Height in pixels of what is drawn in the centre column.
    int drawnHeight() const
    {
        int n = 0;
        for (int y = 0; y < h; ++y) n += image->data(w / 2, y)[0] > 128 || image->data(w / 2, y)[1] > 128;
        return n;
    }
};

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
    // One child only: it is drawn whatever the size.
    osg::ref_ptr<ReliefLOD> lone = new ReliefLOD;
    lone->addChild(ball({1, 0, 0, 1}, 1.0f).get());
    View w1(ctx.get(), lone.get(), 100, 100);
    w1.frameAt(30.0, 1.0, 10.0);
    EXPECT_EQ(w1.drawn(), 'm');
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
        osg::ref_ptr<osgViewer::GraphicsWindow> window = ctx->createWindow(160, 120);
        ASSERT_TRUE(window.valid());
        osg::Camera* cam = view->getCamera();
        cam->setGraphicsContext(window.get());
        cam->setViewport(0, 0, 160, 120);
        cam->setDrawBuffer(GL_COLOR_ATTACHMENT0_EXT);
        cam->setReadBuffer(GL_COLOR_ATTACHMENT0_EXT);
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
