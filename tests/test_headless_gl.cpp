// The headless EGL context renders through osgViewer into an FBO with an attached image.
#include <osgRelief/HeadlessContext>

#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Image>
#include <osgViewer/Viewer>

#include <gtest/gtest.h>

#include <cstdlib>

namespace {

osg::ref_ptr<osg::Geode> leftHalfQuad(const osg::Vec4& color)
{
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
    v->push_back({0.0f, 0.0f, 0.0f});
    v->push_back({0.5f, 0.0f, 0.0f});
    v->push_back({0.5f, 1.0f, 0.0f});
    v->push_back({0.0f, 1.0f, 0.0f});
    g->setVertexArray(v.get());
    osg::ref_ptr<osg::Vec4Array> c = new osg::Vec4Array;
    c->push_back(color);
    g->setColorArray(c.get(), osg::Array::BIND_OVERALL);
    g->addPrimitiveSet(new osg::DrawArrays(GL_QUADS, 0, 4));
    g->getOrCreateStateSet()->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
    osg::ref_ptr<osg::Geode> geode = new osg::Geode;
    geode->addDrawable(g.get());
    return geode;
}

}

TEST(HeadlessContext, CreatesAnOpenGL33PlusContext)
{
    std::string error;
    osg::ref_ptr<osgRelief::HeadlessContext> ctx = osgRelief::HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    EXPECT_TRUE(error.empty());
    EXPECT_TRUE(ctx->majorVersion() > 3 || (ctx->majorVersion() == 3 && ctx->minorVersion() >= 3)) << ctx->version();
    EXPECT_FALSE(ctx->renderer().empty());
    std::cout << "renderer: " << ctx->description() << std::endl;
    RecordProperty("renderer", ctx->description());
}

TEST(HeadlessContext, ViewerRendersIntoAnImage)
{
    std::string error;
    osg::ref_ptr<osgRelief::HeadlessContext> ctx = osgRelief::HeadlessContext::create(error);
    ASSERT_TRUE(ctx.valid()) << error;
    const int w = 64, h = 48;
    osgViewer::Viewer viewer;
    ctx->setUpViewer(viewer, w, h);
    osg::Camera* cam = viewer.getCamera();
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(w, h, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
    cam->attach(osg::Camera::COLOR_BUFFER, image.get());
    cam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
    cam->setClearColor({0.0f, 0.0f, 1.0f, 1.0f});
    cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
    cam->setProjectionMatrixAsOrtho(0.0, 1.0, 0.0, 1.0, -1.0, 1.0);
    cam->setViewMatrix(osg::Matrix::identity());
    viewer.setSceneData(leftHalfQuad({1.0f, 0.0f, 0.0f, 1.0f}).get());
    viewer.realize();
    ASSERT_TRUE(viewer.isRealized());
    viewer.frame();

    const unsigned char* left = image->data(w / 4, h / 2);
    const unsigned char* right = image->data(3 * w / 4, h / 2);
    EXPECT_EQ(int(left[0]), 255);
    EXPECT_EQ(int(left[2]), 0);
    EXPECT_EQ(int(right[0]), 0);
    EXPECT_EQ(int(right[2]), 255);
    // Every pixel is one of the two: nothing half-drawn.
    int red = 0, blue = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
        {
            const unsigned char* p = image->data(x, y);
            red += p[0] == 255 && p[2] == 0;
            blue += p[0] == 0 && p[2] == 255;
        }
    EXPECT_EQ(red, w * h / 2);
    EXPECT_EQ(blue, w * h / 2);
}

TEST(HeadlessContext, ForcedPlatformIsHonouredOrExplained)
{
    ::setenv("OSGRELIEF_EGL_PLATFORM", "device", 1);
    std::string error;
    osg::ref_ptr<osgRelief::HeadlessContext> ctx = osgRelief::HeadlessContext::create(error);
    ::unsetenv("OSGRELIEF_EGL_PLATFORM");
    if (ctx.valid()) EXPECT_EQ(ctx->platform(), "device"); // a machine with a GPU driver
    else EXPECT_NE(error.find("no headless OpenGL context"), std::string::npos) << error;
    // An impossible minimum version is refused with the version in the message.
    osgRelief::HeadlessContext::Options tooNew;
    tooNew.minMajor = 9;
    osg::ref_ptr<osgRelief::HeadlessContext> none = osgRelief::HeadlessContext::create(tooNew, error);
    EXPECT_FALSE(none.valid());
    EXPECT_NE(error.find("9.3"), std::string::npos) << error;
}

TEST(HeadlessContext, AContextBelowTheNeededVersionIsRefusedWithAReason)
{
    std::string error;
    osgRelief::HeadlessContext::Options o;
    o.minMajor = 9;
    o.minMinor = 9;
    osg::ref_ptr<osgRelief::HeadlessContext> ctx = osgRelief::HeadlessContext::create(o, error);
    EXPECT_FALSE(ctx.valid());
    EXPECT_NE(error.find("9.9"), std::string::npos) << error;
    // And the program goes on: a context of the usual version still comes.
    ctx = osgRelief::HeadlessContext::create(error);
    EXPECT_TRUE(ctx.valid()) << error;
}
