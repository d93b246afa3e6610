#include "ImageError.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace osgReliefScenes {

ErrorCamera::ErrorCamera(osgRelief::HeadlessContext* ctx, int w, int h) : _w(w), _h(h)
{
    ctx->setUpViewer(_viewer, w, h);
    _color = new osg::Image;
    _color->allocateImage(w, h, 1, GL_RGBA, GL_FLOAT);
    _color->setInternalTextureFormat(GL_RGBA32F_ARB);
    _depth = new osg::Image;
    _depth->allocateImage(w, h, 1, GL_DEPTH_COMPONENT, GL_FLOAT);
    _depth->setInternalTextureFormat(GL_DEPTH_COMPONENT32F);
    osg::Camera* cam = _viewer.getCamera();
    cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
    cam->attach(osg::Camera::COLOR_BUFFER, _color.get());
    cam->attach(osg::Camera::DEPTH_BUFFER, _depth.get());
    cam->setClearColor(osg::Vec4(0, 0, 0, 0));
    cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
    _root = new osg::Group;
    _viewer.setSceneData(_root.get());
    _viewer.realize();
}

void ErrorCamera::aim(const osg::BoundingSphere& bs, double angleDeg, double distance, double fovDeg)
{
    const double th = osg::DegreesToRadians(angleDeg), ph = osg::DegreesToRadians(35.0);
    const osg::Vec3d dir(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    _view = osg::Matrixd::lookAt(osg::Vec3d(bs.center()) + dir * (distance * bs.radius()), osg::Vec3d(bs.center()),
                                 angleDeg < 1 ? osg::Vec3d(0, 1, 0) : osg::Vec3d(0, 0, 1));
    _projection = osg::Matrixd::perspective(fovDeg, double(_w) / _h, std::max(0.05, 0.5 * (distance - 2.0)) * bs.radius(),
                                            (distance + 5.0) * bs.radius());
    _viewer.getCamera()->setViewMatrix(_view);
    _viewer.getCamera()->setProjectionMatrix(_projection);
}

Shot ErrorCamera::shoot(osg::Node* node)
{
    _root->removeChildren(0, _root->getNumChildren());
    _root->addChild(node);
    _viewer.frame();
    Shot s;
    s.width = _w;
    s.height = _h;
    s.rgb.reserve(std::size_t(_w) * _h * 3);
    s.depth.reserve(std::size_t(_w) * _h);
    for (int y = 0; y < _h; ++y)
        for (int x = 0; x < _w; ++x)
        {
            const float* c = reinterpret_cast<const float*>(_color->data(x, y));
            const bool covered = c[3] > 0.5f;
            for (int k = 0; k < 3; ++k) s.rgb.push_back(covered ? c[k] : 0.0f);
            s.depth.push_back(covered ? *reinterpret_cast<const float*>(_depth->data(x, y)) : 1.0f);
        }
    _root->removeChildren(0, _root->getNumChildren());
    return s;
}

double ErrorCamera::time(osg::Node* node, int frames)
{
    _root->removeChildren(0, _root->getNumChildren());
    _root->addChild(node);
    _viewer.frame();
    std::vector<double> ms;
    for (int k = 0; k < std::max(1, frames); ++k)
    {
        const auto start = std::chrono::steady_clock::now();
        _viewer.frame();
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
    _root->removeChildren(0, _root->getNumChildren());
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
}

double ErrorCamera::distance(const osg::Matrixd& toWorld, const osg::Vec3d& eye, int x, int y, float depth) const
{
    const osg::Vec3d p = osg::Vec3d((x + 0.5) / _w * 2 - 1, (y + 0.5) / _h * 2 - 1, 2.0 * depth - 1.0) * toWorld;
    return (p - eye).length();
}

ImageMetrics ErrorCamera::compare(const Shot& ref, const Shot& other, double diagonal) const
{
    ImageMetrics m;
    std::size_t either = 0, one = 0, both = 0, refCovered = 0, missed = 0;
    double sum = 0.0, se = 0.0;
    // Once per comparison, not per pixel.
    const osg::Matrixd toWorld = osg::Matrixd::inverse(_view * _projection);
    const osg::Vec3d eye = osg::Matrixd::inverse(_view).getTrans();
    for (int y = 0; y < _h; ++y)
        for (int x = 0; x < _w; ++x)
        {
            const std::size_t i = std::size_t(y) * _w + x;
            for (int k = 0; k < 3; ++k)
            {
                const double d = double(ref.rgb[i * 3 + k]) - double(other.rgb[i * 3 + k]);
                se += d * d;
            }
            const bool a = ref.covered(i), b = other.covered(i);
            either += a || b;
            one += a != b;
            refCovered += a;
            missed += a && !b;
            if (!(a && b)) continue;
            ++both;
            const double e =
                std::fabs(distance(toWorld, eye, x, y, ref.depth[i]) - distance(toWorld, eye, x, y, other.depth[i])) / diagonal;
            sum += e;
            m.depthMax = std::max(m.depthMax, e);
        }
    m.coverageMismatch = either ? double(one) / double(either) : 0.0;
    m.depthMean = both ? sum / double(both) : 0.0;
    m.missRate = refCovered ? double(missed) / double(refCovered) : 0.0;
    const double mse = se / (3.0 * double(_w) * double(_h));
    m.psnr = mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
    return m;
}

}
