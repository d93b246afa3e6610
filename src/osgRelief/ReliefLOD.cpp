#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>
#include "ReliefLODAccess.h"
#include "ShaderConstants.h"

#include <osg/Notify>
#include <osg/PagedLOD>
#include <osg/PolygonStipple>
#include <osgUtil/CullVisitor>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

namespace osgRelief {

namespace {

std::atomic<int> g_override{int(ReliefLOD::Override::Automatic)};

// The 4x4 ordered-dither matrix shared with relief.frag's osgRelief_dither (detail::kBayer): the
// imposter keeps a pixel of level k (of 16) where its entry is below k, the mesh where it is not.
using detail::kBayer;

// State sets with the polygon stipple of each level, for the mesh ([0]) and the imposter ([1]).
// Built once, never changed: safe to push from any cull thread.
const std::array<std::array<osg::ref_ptr<osg::StateSet>, 17>, 2>& stipples()
{
    static const auto sets = [] {
        std::array<std::array<osg::ref_ptr<osg::StateSet>, 17>, 2> s;
        for (int side = 0; side < 2; ++side)
            for (int level = 0; level <= 16; ++level)
            {
                // 32 rows of 32 bits from the bottom row up, the most significant bit leftmost.
                GLubyte mask[128];
                for (int y = 0; y < 32; ++y)
                    for (int byte = 0; byte < 4; ++byte)
                    {
                        GLubyte b = 0;
                        for (int bit = 0; bit < 8; ++bit)
                        {
                            const int x = byte * 8 + bit;
                            const bool imposter = kBayer[(y & 3) * 4 + (x & 3)] < level;
                            if (imposter == (side == 1)) b |= GLubyte(0x80u >> bit);
                        }
                        mask[y * 4 + byte] = b;
                    }
                osg::ref_ptr<osg::StateSet> ss = new osg::StateSet;
                ss->setAttributeAndModes(new osg::PolygonStipple(mask), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
                s[side][level] = ss;
            }
        return s;
    }();
    return sets;
}

bool meshPending(osg::Node* mesh)
{
    const osg::PagedLOD* paged = dynamic_cast<const osg::PagedLOD*>(mesh);
    return paged && paged->getNumChildren() == 0 && paged->getNumFileNames() > 0;
}

}

// Per camera: showing the imposter (true) or the mesh. The observer tells a camera that was
// deleted (and whose address may come back) from a live one. A copy starts with none.
struct ReliefLOD::State
{
    struct PerCamera
    {
        osg::observer_ptr<osg::Camera> camera;
        bool imposter = false;
    };
    std::mutex mutex;
    std::map<const osg::Camera*, PerCamera> perCamera;
    std::atomic<bool> warnedNoError{false};
    std::atomic<bool> warnedChildren{false};
};

ReliefLOD::ReliefLOD() : _state(new State) {}

ReliefLOD::ReliefLOD(const ReliefLOD& other, const osg::CopyOp& copyop)
    : osg::Group(other, copyop), _threshold(other._threshold), _hysteresis(other._hysteresis), _crossFadeBand(other._crossFadeBand),
      _mode(other._mode), _maxScreenSpaceError(other._maxScreenSpaceError), _geometricError(other._geometricError), _state(new State)
{}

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

void ReliefLOD::setMaxScreenSpaceError(double pixels)
{
    if (!(pixels > 0.0) || !std::isfinite(pixels))
    {
        OSG_WARN << "osgRelief::ReliefLOD \"" << getName() << "\": maximum screen-space error " << pixels
                 << " is not a finite number of pixels > 0; keeping " << _maxScreenSpaceError << std::endl;
        return;
    }
    _maxScreenSpaceError = pixels;
}

void ReliefLOD::setGeometricError(double worldUnits)
{
    if (!std::isfinite(worldUnits))
    {
        OSG_WARN << "osgRelief::ReliefLOD \"" << getName() << "\": geometric error " << worldUnits << " is not finite; keeping "
                 << _geometricError << std::endl;
        return;
    }
    _geometricError = worldUnits;
}

namespace {
double clampBand(const char* what, const std::string& name, double band, double fallback)
{
    if (band >= 0.0 && band < 1.0) return band;
    const double clamped = std::isfinite(band) ? std::fmin(std::fmax(band, 0.0), 0.95) : fallback;
    OSG_WARN << "osgRelief::ReliefLOD \"" << name << "\": " << what << " " << band << " is outside [0, 1); using " << clamped << std::endl;
    return clamped;
}
}

void ReliefLOD::setHysteresis(double band) { _hysteresis = clampBand("hysteresis", getName(), band, 0.1); }
void ReliefLOD::setCrossFadeBand(double band) { _crossFadeBand = clampBand("cross-fade band", getName(), band, 0.0); }

void ReliefLOD::setGlobalOverride(Override o) { g_override = int(o); }
ReliefLOD::Override ReliefLOD::getGlobalOverride() { return Override(g_override.load()); }

double ReliefLOD::assetGeometricError(const ReliefAsset& asset)
{
    double measured = 0.0, texel = 0.0;
    for (const ReliefView& v : asset.views)
    {
        measured = std::max(measured, v.maxDiscrepancy);
        texel = std::max(texel, v.texelSize);
    }
    return measured > 0.0 ? measured : 0.5 * texel;
}

double ReliefLOD::getEffectiveGeometricError() const
{
    if (_geometricError >= 0.0) return _geometricError;
    const ReliefImposter* imposter = getNumChildren() > 1 ? dynamic_cast<const ReliefImposter*>(getChild(1)) : nullptr;
    if (imposter && imposter->getAsset()) return assetGeometricError(*imposter->getAsset());
    return -1.0;
}

double ReliefLOD::getSwitchDiameter() const
{
    if (_mode == ThresholdMode::Pixels) return _threshold;
    const double e = getEffectiveGeometricError();
    if (e < 0.0)
    {
        if (!_state->warnedNoError.exchange(true))
            OSG_WARN << "osgRelief::ReliefLOD \"" << getName() << "\": geometric-error threshold asked for, but no "
                     << "error is set and child 1 is not a ReliefImposter with an asset; switching at " << _threshold << " px instead"
                     << std::endl;
        return _threshold;
    }
    if (e == 0.0) return std::numeric_limits<double>::infinity();
    // e at the sphere's distance projects to D e / (2 r) pixels when the sphere's diameter
    // projects to D (both scale as f / sqrt(d^2 - r^2), or f for orthographic cameras).
    return _maxScreenSpaceError * 2.0 * getBound().radius() / e;
}

int ReliefLOD::fadeLevel(double pixels) const
{
    const double t = getSwitchDiameter();
    if (_crossFadeBand <= 0.0 || !std::isfinite(t) || t <= 0.0) return pixels < t ? 16 : 0;
    const double s = (t * (1.0 + _crossFadeBand) - pixels) / (2.0 * _crossFadeBand * t);
    return int(std::lround(16.0 * std::clamp(s, 0.0, 1.0)));
}

double ReliefLOD::projectedDiameter(const osgUtil::CullVisitor& cv, const osg::BoundingSphere& sphere)
{
    const osg::Viewport* vp = cv.getViewport();
    const osg::Matrixd& p = *cv.getProjectionMatrix();
    const double height = vp ? vp->height() : 0.0;
    if (height <= 0.0 || !sphere.valid()) return 0.0;
    // The radius in eye space: the model-view may scale (a placement scaled up or down); the
    // largest axis scale bounds a non-uniform one.
    const osg::Matrixd& mv = *cv.getModelViewMatrix();
    double axisScale = 0.0;
    for (int i = 0; i < 3; ++i) axisScale = std::max(axisScale, osg::Vec3d(mv(i, 0), mv(i, 1), mv(i, 2)).length());
    const double r = sphere.radius() * axisScale;
    // The focal length in pixels, vertically, from the projection matrix (row-vector layout).
    const double focal = 0.5 * height * p(1, 1);
    double pixels;
    if (p(2, 3) == 0.0) pixels = 2.0 * r * focal; // orthographic: p(1,1) = 2 / (top - bottom)
    else
    {
        // The cone tangent to the sphere has half-angle asin(r / d); on the image plane its
        // diameter is 2 f tan(asin(r / d)) = 2 f r / sqrt(d^2 - r^2).
        const osg::Vec3d centre = osg::Vec3d(sphere.center()) * mv;
        const double d = centre.length();
        pixels = d > r ? 2.0 * focal * r / std::sqrt(d * d - r * r) : std::numeric_limits<double>::infinity();
    }
    const double scale = cv.getLODScale();
    return scale > 0.0 ? pixels / scale : pixels;
}

std::size_t detail::ReliefLODAccess::camerasRemembered(const ReliefLOD& lod)
{
    std::lock_guard<std::mutex> lock(lod._state->mutex);
    return lod._state->perCamera.size();
}

osg::BoundingSphere ReliefLOD::computeBound() const
{
    // The union first, as osg::Group: it settles every child's bound (the mesh's too) here, where
    // bounds are computed, so that no cull thread computes a child's lazily while another camera's
    // reads it (two views racing on a shared mesh's bound).
    const osg::BoundingSphere all = osg::Group::computeBound();
    const ReliefImposter* relief = getNumChildren() > 1 ? dynamic_cast<const ReliefImposter*>(getChild(1)) : nullptr;
    if (relief && relief->getAsset()) return relief->getBound();
    return all;
}

void ReliefLOD::traverse(osg::NodeVisitor& nv)
{
    osgUtil::CullVisitor* cv = nv.asCullVisitor();
    if (!cv)
    {
        // As osg::LOD: visitors that want every child (update, compiling GL objects) get both;
        // those that want the active one (intersections, picking) get the mesh, never the
        // imposter's proxy volumes, which are boxes nobody sees.
        if (nv.getTraversalMode() == osg::NodeVisitor::TRAVERSE_ALL_CHILDREN) osg::Group::traverse(nv);
        else if (nv.getTraversalMode() == osg::NodeVisitor::TRAVERSE_ACTIVE_CHILDREN && getNumChildren() > 0) getChild(0)->accept(nv);
        return;
    }
    if (getNumChildren() < 2)
    {
        if (!_state->warnedChildren.exchange(true))
            OSG_WARN << "osgRelief::ReliefLOD \"" << getName() << "\": " << getNumChildren()
                     << " child(ren), expected 2 (mesh, imposter); drawing what there is whatever its size" << std::endl;
        if (getNumChildren() == 1) getChild(0)->accept(nv);
        return;
    }
    int level; // the imposter's share in 16ths
    const Override o = getGlobalOverride();
    if (o != Override::Automatic) level = o == Override::AlwaysImposter ? 16 : 0;
    else
    {
        const double pixels = projectedDiameter(*cv, getBound());
        if (_crossFadeBand > 0.0) level = fadeLevel(pixels);
        else
        {
            const double t = getSwitchDiameter();
            osg::Camera* camera = cv->getCurrentCamera();
            std::lock_guard<std::mutex> lock(_state->mutex);
            auto found = _state->perCamera.find(camera);
            if (found != _state->perCamera.end() && !found->second.camera.valid())
            {
                _state->perCamera.erase(found); // that camera was deleted; this one only shares its address
                found = _state->perCamera.end();
            }
            if (found == _state->perCamera.end())
            {
                // A new camera: forget the deleted ones first, so the map only holds live cameras.
                for (auto it = _state->perCamera.begin(); it != _state->perCamera.end();)
                    it = it->second.camera.valid() ? std::next(it) : _state->perCamera.erase(it);
                found = _state->perCamera.emplace(camera, State::PerCamera{camera, pixels < t}).first;
            }
            bool& imposter = found->second.imposter;
            imposter = imposter ? pixels < t * (1.0 + _hysteresis) : pixels < t * (1.0 - _hysteresis);
            level = imposter ? 16 : 0;
        }
    }
    osg::Node* mesh = getChild(0);
    osg::Node* imposter = getChild(1);
    // An imposter that cannot draw (its program failed, or it holds no asset because its file
    // was damaged; whoever found out has said why, once): the mesh stands in for it.
    if (level > 0)
    {
        const ReliefImposter* relief = dynamic_cast<const ReliefImposter*>(imposter);
        if (relief && (!relief->getAsset() || relief->getShaderFailures() > 0)) level = 0;
    }
    if (level < 16 && meshPending(mesh))
    {
        mesh->accept(nv); // asks the DatabasePager for the mesh; draws nothing yet
        level = 16;
    }
    if (level == 16) imposter->accept(nv);
    else if (level == 0) mesh->accept(nv);
    else
    {
        const auto& sets = stipples();
        cv->pushStateSet(sets[0][level].get());
        mesh->accept(nv);
        cv->popStateSet();
        cv->pushStateSet(sets[1][level].get());
        imposter->accept(nv);
        cv->popStateSet();
    }
}

}
