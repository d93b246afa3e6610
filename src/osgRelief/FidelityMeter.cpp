#include <osgRelief/FidelityMeter>
#include <osgRelief/ReliefImposter>

#include <osg/AlphaFunc>
#include <osg/ComputeBoundsVisitor>
#include <osg/Light>
#include <osg/LightSource>
#include <osgViewer/Viewer>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace osgRelief {

const char* fidelityLightsName(FidelityLights lights)
{
    switch (lights)
    {
    case FidelityLights::Headlight: return "headlight";
    case FidelityLights::Sun: return "sun";
    }
    return "unknown";
}

bool parseFidelityLights(const std::string& name, FidelityLights& lights)
{
    for (FidelityLights l : {FidelityLights::Headlight, FidelityLights::Sun})
        if (name == fidelityLightsName(l))
        {
            lights = l;
            return true;
        }
    return false;
}

std::vector<osg::Vec3d> fidelityDirections()
{
    std::vector<osg::Vec3d> d = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int k = 0; k < 8; ++k)
    {
        osg::Vec3d v(k & 1 ? -1 : 1, k & 2 ? -1 : 1, k & 4 ? -1 : 1);
        v.normalize();
        d.push_back(v);
    }
    return d;
}

std::vector<osg::Vec3d> fidelityDirectionsOffGrid()
{
    const osg::Matrixd turn = osg::Matrixd::rotate(osg::DegreesToRadians(23.0), osg::Vec3d(0, 0, 1)) *
        osg::Matrixd::rotate(osg::DegreesToRadians(17.0), osg::Vec3d(1, 0, 0));
    std::vector<osg::Vec3d> d = fidelityDirections();
    for (osg::Vec3d& v : d) v = osg::Matrixd::transform3x3(v, turn);
    return d;
}

namespace {

double median(std::vector<double> v)
{
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Switches the ReliefImposters of a graph to exact depth for one pass, and back.
class ExactDepth : public osg::NodeVisitor
{
public:
    explicit ExactDepth(bool on) : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN), _on(on) {}
    void apply(osg::Group& g) override
    {
        if (auto* r = dynamic_cast<ReliefImposter*>(&g))
        {
            if (_on)
            {
                if (!r->getExactDepth())
                {
                    r->setExactDepth(true);
                    _switched.push_back(r);
                }
            }
        }
        traverse(g);
    }
    void restore()
    {
        for (ReliefImposter* r : _switched) r->setExactDepth(false);
        _switched.clear();
    }

private:
    bool _on;
    std::vector<ReliefImposter*> _switched;
};

}

// One viewer rendering to an FBO of a fixed size: RGBA8 colour, float depth.
struct FidelityMeter::Pass
{
    osgViewer::Viewer viewer;
    osg::ref_ptr<osg::Image> color, depth;
    osg::ref_ptr<osg::Group> root, content;
    int width = 0, height = 0;

    // coverage: what a viewer sees as covered, not what writes depth: fragments below half
    // opacity (the transparent texels of a cut-out leaf, glass) do not count.
    Pass(HeadlessContext* ctx, int w, int h, FidelityLights lights, bool coverage) : width(w), height(h)
    {
        ctx->setUpViewer(viewer, w, h);
        color = new osg::Image;
        color->allocateImage(w, h, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        depth = new osg::Image;
        depth->allocateImage(w, h, 1, GL_DEPTH_COMPONENT, GL_FLOAT);
        depth->setInternalTextureFormat(GL_DEPTH_COMPONENT32F);
        osg::Camera* cam = viewer.getCamera();
        cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        cam->attach(osg::Camera::COLOR_BUFFER, color.get());
        cam->attach(osg::Camera::DEPTH_BUFFER, depth.get());
        cam->setClearColor(osg::Vec4(0, 0, 0, 0));
        cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        cam->setCullingMode(cam->getCullingMode() & ~osg::CullSettings::SMALL_FEATURE_CULLING);
        root = new osg::Group;
        content = new osg::Group;
        if (lights == FidelityLights::Sun)
        {
            // A sun fixed in the world (light 0) and a dim positional fill from below (light 1):
            // the imposter must follow every enabled light, not only light 0.
            viewer.setLightingMode(osg::View::SKY_LIGHT);
            osg::Light* sun = viewer.getLight();
            sun->setPosition(osg::Vec4(0.35f, 0.5f, 0.79f, 0.0f));
            sun->setAmbient(osg::Vec4(0.15f, 0.15f, 0.15f, 1.0f));
            sun->setDiffuse(osg::Vec4(0.85f, 0.82f, 0.75f, 1.0f));
            sun->setSpecular(osg::Vec4(0.6f, 0.6f, 0.6f, 1.0f));
            fill = new osg::LightSource;
            osg::Light* l = fill->getLight();
            l->setLightNum(1);
            l->setAmbient(osg::Vec4(0, 0, 0, 1));
            l->setDiffuse(osg::Vec4(0.25f, 0.3f, 0.4f, 1.0f));
            l->setSpecular(osg::Vec4(0, 0, 0, 1));
            l->setConstantAttenuation(0.6f);
            fill->setReferenceFrame(osg::LightSource::ABSOLUTE_RF);
            root->addChild(fill.get());
            fill->setStateSetModes(*root->getOrCreateStateSet(), osg::StateAttribute::ON);
        }
        if (coverage)
        {
            osg::StateSet* ss = content->getOrCreateStateSet();
            ss->setAttributeAndModes(new osg::AlphaFunc(osg::AlphaFunc::GREATER, 0.5f),
                                     osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
            ss->setMode(GL_BLEND, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
        }
        root->addChild(content.get());
        viewer.setSceneData(root.get());
        viewer.realize();
        // One frame drawing an empty drawable first: the state a mesh meets in its first frame
        // differs from every later one (llvmpipe gives a part without colours under OSG's
        // default material an ambient of 0.8 in the first frame, 0.2 after), and a measure is of
        // what a viewer shows over frames, not of the first.
        osg::ref_ptr<osg::Geode> warm = new osg::Geode;
        warm->addDrawable(new osg::Geometry);
        draw(warm.get());
    }

    osg::ref_ptr<osg::LightSource> fill;

    void aim(const osg::BoundingSphere& bs, const osg::Vec3d& direction, double fovDeg, double diameter)
    {
        // The sphere's true projected diameter is 2 f r / sqrt(d^2 - r^2) (ReliefLOD's metric).
        const double r = std::max(1e-12, double(bs.radius()));
        const double f = 0.5 * height / std::tan(osg::DegreesToRadians(0.5 * fovDeg));
        const double d = r * std::sqrt(1.0 + std::pow(2.0 * f / diameter, 2.0));
        osg::Vec3d dir = direction;
        dir.normalize();
        const osg::Vec3d up = std::fabs(dir.z()) > 0.99 ? osg::Vec3d(0, 1, 0) : osg::Vec3d(0, 0, 1);
        const osg::Vec3d c(bs.center());
        osg::Camera* cam = viewer.getCamera();
        cam->setViewMatrixAsLookAt(c + dir * d, c, up);
        cam->setProjectionMatrixAsPerspective(fovDeg, double(width) / height, std::max(1e-3 * r, d - 1.25 * r), d + 1.25 * r);
        if (fill.valid())
        {
            const osg::Vec3d p = c + osg::Vec3d(-0.4, -0.3, -1.0) * (3.0 * r);
            fill->getLight()->setPosition(osg::Vec4(float(p.x()), float(p.y()), float(p.z()), 1.0f));
        }
    }

    // GL objects the node made on this context (display lists, textures): released, so that a
    // later context given the same id does not take them for its own.
    void release(osg::Node* node)
    {
        if (osg::GraphicsContext* gc = viewer.getCamera()->getGraphicsContext())
            if (gc->getState()) node->releaseGLObjects(gc->getState());
    }

    void draw(osg::Node* node)
    {
        content->removeChildren(0, content->getNumChildren());
        content->addChild(node);
        viewer.frame();
        content->removeChildren(0, content->getNumChildren());
    }
};

FidelityMeter::FidelityMeter(HeadlessContext* context, const FidelityOptions& options) : _context(context), _options(options)
{
    _options.diameter = std::clamp(_options.diameter, 8, 4096);
    _options.supersample = std::clamp(_options.supersample, 1, 8);
    if (!(_options.fieldOfView > 1.0 && _options.fieldOfView < 150.0)) _options.fieldOfView = 30.0;
    if (_options.directions.empty()) _options.directions = fidelityDirections();
    const int size = int(std::ceil(1.1 * _options.diameter)) + 2;
    _color = std::make_unique<Pass>(context, size * _options.supersample, size * _options.supersample, _options.lights, false);
    _coverage = std::make_unique<Pass>(context, size * _options.supersample, size * _options.supersample, _options.lights, true);
}

FidelityMeter::~FidelityMeter() = default;

void FidelityMeter::release(osg::Node* node)
{
    if (!node) return;
    _color->release(node);
    _coverage->release(node);
}

osg::BoundingSphere FidelityMeter::frame(osg::Node* node)
{
    osg::ComputeBoundsVisitor cbv;
    node->accept(cbv);
    const osg::BoundingBox& bb = cbv.getBoundingBox();
    return bb.valid() ? osg::BoundingSphere(bb) : node->getBound();
}

FidelityImage FidelityMeter::shoot(osg::Node* node, const osg::BoundingSphere& sphere, const osg::Vec3d& direction)
{
    const int s = _options.supersample;
    Pass& p = *_color;
    p.aim(sphere, direction, _options.fieldOfView, double(_options.diameter) * s);
    p.draw(node);
    // Coverage and depth in a second pass: alpha-tested at one half, blending off, the
    // imposters with exact depth (their default depth is the proxy's, conservative, not the
    // surface's).
    Pass& c = *_coverage;
    c.aim(sphere, direction, _options.fieldOfView, double(_options.diameter) * s);
    if (_options.depth)
    {
        ExactDepth exact(true);
        node->accept(exact);
        c.draw(node);
        exact.restore();
    }
    else c.draw(node);
    FidelityImage im;
    im.width = p.width / s;
    im.height = p.height / s;
    const std::size_t n = std::size_t(im.width) * im.height;
    im.rgb.assign(3 * n, 0.0f);
    im.coverage.assign(n, 0.0f);
    im.distance.assign(n, -1.0f);
    std::vector<double> distance(_options.depth ? n : 0, 0.0);
    const float inv = 1.0f / float(s * s);
    const osg::Camera* cam = c.viewer.getCamera();
    const osg::Matrixd toWorld = osg::Matrixd::inverse(cam->getViewMatrix() * cam->getProjectionMatrix());
    const osg::Vec3d eye = osg::Matrixd::inverse(cam->getViewMatrix()).getTrans();
    for (int y = 0; y < p.height; ++y)
        for (int x = 0; x < p.width; ++x)
        {
            const std::size_t i = std::size_t(y / s) * im.width + x / s;
            const unsigned char* col = p.color->data(x, y);
            for (int k = 0; k < 3; ++k) im.rgb[3 * i + k] += inv * (col[k] / 255.0f);
            const float z = *reinterpret_cast<const float*>(c.depth->data(x, y));
            if (!(z < 1.0f)) continue;
            im.coverage[i] += inv;
            if (_options.depth)
            {
                const osg::Vec3d q = osg::Vec3d((x + 0.5) / c.width * 2 - 1, (y + 0.5) / c.height * 2 - 1, 2.0 * z - 1.0) * toWorld;
                distance[i] += (q - eye).length();
            }
        }
    // The mean eye distance over a pixel's covered samples.
    for (std::size_t i = 0; i < distance.size(); ++i)
        if (im.coverage[i] > 0.0f) im.distance[i] = float(distance[i] / (double(im.coverage[i]) / inv));
    return im;
}

FidelityFigures FidelityMeter::compare(const FidelityImage& ref, const FidelityImage& other, double diagonal)
{
    FidelityFigures f;
    const std::size_t n = std::min(ref.coverage.size(), other.coverage.size());
    double mismatch = 0.0, unionCoverage = 0.0, se = 0.0, depthSum = 0.0, interiorSe = 0.0;
    std::size_t depthCount = 0, interior = 0;
    std::vector<double> worst;
    worst.reserve(n / 4);
    for (std::size_t i = 0; i < n; ++i)
    {
        const double a = ref.coverage[i], b = other.coverage[i];
        double m = 0.0, pixel = 0.0;
        for (int k = 0; k < 3; ++k)
        {
            const double d = double(ref.rgb[3 * i + k]) - double(other.rgb[3 * i + k]);
            pixel += d * d;
            m = std::max(m, std::fabs(d));
        }
        // Colour counts over the covered pixels and wherever the colours differ visibly: a
        // blended surface under half opacity covers nothing but still shows (a glass left out,
        // or drawn where the mesh has none, is an error).
        if (a > 0.0 || b > 0.0 || m > 1.0 / 255.0)
        {
            mismatch += std::fabs(a - b);
            unionCoverage += std::max(a, b);
            se += pixel;
            if (a >= 1.0 && b >= 1.0)
            {
                interiorSe += pixel;
                ++interior;
            }
            worst.push_back(255.0 * m);
        }
        if (i < ref.distance.size() && i < other.distance.size() && ref.distance[i] >= 0.0f && other.distance[i] >= 0.0f)
        {
            depthSum += std::fabs(double(ref.distance[i]) - double(other.distance[i]));
            ++depthCount;
        }
    }
    f.unionPixels = worst.size();
    f.coverageMismatch = unionCoverage > 0.0 ? mismatch / unionCoverage : 0.0;
    const double mse = worst.empty() ? 0.0 : se / (3.0 * double(worst.size()));
    f.psnr = mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
    const double interiorMse = interior ? interiorSe / (3.0 * double(interior)) : 0.0;
    f.interiorPsnr = interiorMse > 0.0 ? 10.0 * std::log10(1.0 / interiorMse) : std::numeric_limits<double>::infinity();
    f.edgeShare = se > 0.0 ? 1.0 - interiorSe / se : 0.0;
    if (!worst.empty())
    {
        const std::size_t k = std::min(worst.size() - 1, std::size_t(std::floor(0.99 * double(worst.size()))));
        std::nth_element(worst.begin(), worst.begin() + std::ptrdiff_t(k), worst.end());
        f.p99 = worst[k];
    }
    f.depthError = depthCount && diagonal > 0.0 ? depthSum / double(depthCount) / diagonal : 0.0;
    return f;
}

FidelityReference FidelityMeter::shootReference(osg::Node* reference)
{
    FidelityReference r = shootAll(reference);
    release(reference);
    return r;
}

FidelityReference FidelityMeter::shootAll(osg::Node* reference)
{
    FidelityReference r;
    r.sphere = frame(reference);
    for (const osg::Vec3d& dir : _options.directions) r.images.push_back(shoot(reference, r.sphere, dir));
    return r;
}

FidelitySummary FidelityMeter::compareAll(const FidelityReference& reference, osg::Node* other,
                                          std::vector<std::pair<FidelityImage, FidelityImage>>* images)
{
    const double diagonal = 2.0 * reference.sphere.radius();
    FidelitySummary s;
    if (images) images->clear();
    const std::size_t n = std::min(reference.images.size(), _options.directions.size());
    for (std::size_t k = 0; k < n; ++k)
    {
        const osg::Vec3d& dir = _options.directions[k];
        FidelityImage b = shoot(other, reference.sphere, dir);
        FidelityFigures f = compare(reference.images[k], b, diagonal);
        f.direction = dir;
        s.directions.push_back(f);
        if (images) images->emplace_back(reference.images[k], std::move(b));
    }
    s.summarise();
    return s;
}

FidelitySummary FidelityMeter::measure(const FidelityReference& reference, osg::Node* other,
                                       std::vector<std::pair<FidelityImage, FidelityImage>>* images)
{
    FidelitySummary s = compareAll(reference, other, images);
    release(other);
    return s;
}

FidelitySummary FidelityMeter::measure(osg::Node* reference, osg::Node* other, std::vector<std::pair<FidelityImage, FidelityImage>>* images)
{
    // Released after both are drawn: a node released on a meter and then drawn by it again (the
    // mesh against itself) crashed llvmpipe.
    FidelitySummary s = compareAll(shootAll(reference), other, images);
    release(other);
    if (other != reference) release(reference);
    return s;
}

void FidelitySummary::summarise()
{
    std::vector<double> psnr, cov, p99, depth, interior, edge;
    worstPsnr = std::numeric_limits<double>::infinity();
    worstCoverageMismatch = 0.0;
    for (std::size_t k = 0; k < directions.size(); ++k)
    {
        const FidelityFigures& f = directions[k];
        psnr.push_back(f.psnr);
        cov.push_back(f.coverageMismatch);
        p99.push_back(f.p99);
        depth.push_back(f.depthError);
        interior.push_back(f.interiorPsnr);
        edge.push_back(f.edgeShare);
        if (f.psnr < worstPsnr)
        {
            worstPsnr = f.psnr;
            worstDirection = k;
        }
        worstCoverageMismatch = std::max(worstCoverageMismatch, f.coverageMismatch);
    }
    medianPsnr = median(psnr);
    medianCoverageMismatch = median(cov);
    medianP99 = median(p99);
    medianDepthError = median(depth);
    medianInteriorPsnr = median(interior);
    medianEdgeShare = median(edge);
}

std::string FidelitySummary::text() const
{
    std::ostringstream s;
    s << std::fixed << std::setprecision(1) << "PSNR " << medianPsnr << " dB median, " << worstPsnr << " worst; coverage mismatch "
      << std::setprecision(2) << 100.0 * medianCoverageMismatch << "% median, " << 100.0 * worstCoverageMismatch << "% worst";
    return s.str();
}

}
