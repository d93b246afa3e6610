// Shared by the ReliefLOD tests: a coloured ball and a viewer that renders into an image.
#pragma once

#include <osgRelief/HeadlessContext>

#include <osg/Geode>
#include <osg/ShapeDrawable>
#include <osgViewer/Viewer>

#include <cmath>
#include <string>

namespace osgRelief::test {

/** An unlit ball of one colour. */
inline osg::ref_ptr<osg::Geode> ball(const osg::Vec4& color, float radius)
{
    osg::ref_ptr<osg::TessellationHints> hints = new osg::TessellationHints;
    hints->setDetailRatio(4.0f);
    osg::ref_ptr<osg::ShapeDrawable> d = new osg::ShapeDrawable(new osg::Sphere(osg::Vec3(), radius), hints.get());
    d->setColor(color);
    d->getOrCreateStateSet()->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
    osg::ref_ptr<osg::Geode> g = new osg::Geode;
    g->addDrawable(d.get());
    return g;
}

/** A viewer on its own headless window, rendering into `image` (RGBA8) through an FBO. */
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
    double focal(double fovY) const { return 0.5 * h / std::tan(osg::DegreesToRadians(fovY) / 2.0); }
    // Camera on the axis at the distance where a sphere of radius r projects to `pixels`.
    void frameAt(double fovY, double r, double pixels)
    {
        const double d = std::sqrt(r * r + std::pow(2.0 * focal(fovY) * r / pixels, 2.0));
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

/** Collects OSG's notify messages at `level` or more severe while it lives. */
struct NotifyCapture
{
    struct Handler : osg::NotifyHandler
    {
        osg::NotifySeverity level;
        std::string text;
        explicit Handler(osg::NotifySeverity l) : level(l) {}
        void notify(osg::NotifySeverity s, const char* message) override
        {
            if (s <= level) text += message;
        }
    };
    osg::ref_ptr<Handler> handler;
    osg::ref_ptr<osg::NotifyHandler> previous = osg::getNotifyHandler();
    explicit NotifyCapture(osg::NotifySeverity level = osg::DEBUG_FP) : handler(new Handler(level))
    {
        osg::setNotifyHandler(handler.get());
    }
    ~NotifyCapture() { osg::setNotifyHandler(previous.get()); }
    const std::string& text() const { return handler->text; }
};

}
