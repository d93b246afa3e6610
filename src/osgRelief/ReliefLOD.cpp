#include <osgRelief/ReliefLOD>

#include <osg/Notify>
#include <osgUtil/CullVisitor>

#include <atomic>
#include <cmath>
#include <limits>

namespace osgRelief {

namespace {
std::atomic<int> g_override{int(ReliefLOD::Override::Automatic)};
}

ReliefLOD::ReliefLOD() = default;

ReliefLOD::ReliefLOD(const ReliefLOD& other, const osg::CopyOp& copyop)
    : osg::Group(other, copyop), _threshold(other._threshold), _hysteresis(other._hysteresis)
{
}

ReliefLOD::~ReliefLOD() = default;

void ReliefLOD::setThreshold(double pixels)
{
    if (!(pixels >= 0.0) || !std::isfinite(pixels))
    {
        OSG_WARN << "osgRelief::ReliefLOD \"" << getName() << "\": threshold " << pixels
                 << " is not a finite number of pixels >= 0; keeping " << _threshold << std::endl;
        return;
    }
    _threshold = pixels;
}

void ReliefLOD::setHysteresis(double band)
{
    if (!(band >= 0.0 && band < 1.0))
    {
        const double clamped = std::isfinite(band) ? std::fmin(std::fmax(band, 0.0), 0.95) : 0.1;
        OSG_WARN << "osgRelief::ReliefLOD \"" << getName() << "\": hysteresis " << band << " is outside [0, 1); using "
                 << clamped << std::endl;
        band = clamped;
    }
    _hysteresis = band;
}

void ReliefLOD::setGlobalOverride(Override o) { g_override = int(o); }
ReliefLOD::Override ReliefLOD::getGlobalOverride() { return Override(g_override.load()); }

double ReliefLOD::projectedDiameter(const osgUtil::CullVisitor& cv, const osg::BoundingSphere& sphere)
{
    const osg::Viewport* vp = cv.getViewport();
    const osg::Matrixd& p = *cv.getProjectionMatrix();
    const double height = vp ? vp->height() : 0.0;
    if (height <= 0.0 || !sphere.valid()) return 0.0;
    const double r = sphere.radius();
    // The focal length in pixels, vertically, from the projection matrix (row-vector layout).
    const double focal = 0.5 * height * p(1, 1);
    double pixels;
    if (p(2, 3) == 0.0)
        pixels = 2.0 * r * focal; // orthographic: p(1,1) = 2 / (top - bottom)
    else
    {
        // The cone tangent to the sphere has half-angle asin(r / d); on the image plane its
        // diameter is 2 f tan(asin(r / d)) = 2 f r / sqrt(d^2 - r^2).
        const osg::Vec3d centre = osg::Vec3d(sphere.center()) * *cv.getModelViewMatrix();
        const double d = centre.length();
        pixels = d > r ? 2.0 * focal * r / std::sqrt(d * d - r * r) : std::numeric_limits<double>::infinity();
    }
    const double scale = cv.getLODScale();
    return scale > 0.0 ? pixels / scale : pixels;
}

void ReliefLOD::traverse(osg::NodeVisitor& nv)
{
    osgUtil::CullVisitor* cv = nv.asCullVisitor();
    if (!cv || getNumChildren() < 2)
    {
        if (cv && getNumChildren() == 1) getChild(0)->accept(nv);
        else osg::Group::traverse(nv);
        return;
    }
    bool imposter;
    const Override o = getGlobalOverride();
    if (o != Override::Automatic)
        imposter = o == Override::AlwaysImposter;
    else
    {
        const double pixels = projectedDiameter(*cv, getBound());
        const osg::Camera* camera = cv->getCurrentCamera();
        std::lock_guard<std::mutex> lock(_mutex);
        auto found = _showingImposter.find(camera);
        const bool was = found != _showingImposter.end() ? found->second : pixels < _threshold;
        imposter = was ? pixels < _threshold * (1.0 + _hysteresis) : pixels < _threshold * (1.0 - _hysteresis);
        _showingImposter[camera] = imposter;
    }
    getChild(imposter ? 1 : 0)->accept(nv);
}

}
