#include <osgRelief/ReliefImposter>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/SafetyRadius>
#include <osgRelief/ShaderSource>

#include <osg/CullFace>
#include <osgUtil/CullVisitor>
#include <osg/Geode>
#include <osg/Geometry>
#include <osg/MatrixTransform>
#include <osg/Program>
#include <osg/Texture2D>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>

namespace osgRelief {

namespace {

osg::ref_ptr<osg::Texture2D> floatTexture(int w, int h, const std::vector<float>& values)
{
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(w, h, 1, GL_RED, GL_FLOAT);
    image->setInternalTextureFormat(GL_R32F);
    std::copy(values.begin(), values.end(), reinterpret_cast<float*>(image->data()));
    osg::ref_ptr<osg::Texture2D> t = new osg::Texture2D(image.get());
    t->setInternalFormat(GL_R32F);
    t->setSourceFormat(GL_RED);
    t->setSourceType(GL_FLOAT);
    t->setFilter(osg::Texture::MIN_FILTER, osg::Texture::NEAREST);
    t->setFilter(osg::Texture::MAG_FILTER, osg::Texture::NEAREST);
    t->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
    t->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
    t->setResizeNonPowerOfTwoHint(false);
    t->setUseHardwareMipMapGeneration(false);
    return t;
}

osg::ref_ptr<osg::Texture2D> normalTexture(const ReliefView& v)
{
    const int W = v.heights.width(), H = v.heights.height();
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(W, H, 1, GL_RGB, GL_FLOAT);
    image->setInternalTextureFormat(GL_RGB32F_ARB);
    float* d = reinterpret_cast<float*>(image->data());
    for (std::size_t t = 0; t < v.heights.size(); ++t)
        for (int k = 0; k < 3; ++k) d[3 * t + k] = v.normals.empty() ? 0.0f : v.normals[t][k];
    osg::ref_ptr<osg::Texture2D> tex = new osg::Texture2D(image.get());
    tex->setInternalFormat(GL_RGB32F_ARB);
    tex->setFilter(osg::Texture::MIN_FILTER, osg::Texture::LINEAR);
    tex->setFilter(osg::Texture::MAG_FILTER, osg::Texture::LINEAR);
    tex->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
    tex->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
    tex->setResizeNonPowerOfTwoHint(false);
    return tex;
}

osg::ref_ptr<osg::Texture2D> colorTexture(const ReliefView& v)
{
    osg::ref_ptr<osg::Image> image = new osg::Image;
    const int w = std::max(1, v.colorWidth), h = std::max(1, v.colorHeight);
    image->allocateImage(w, h, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    if (!v.colorRGBA.empty()) std::copy(v.colorRGBA.begin(), v.colorRGBA.end(), image->data());
    else std::fill(image->data(), image->data() + 4, 204);
    osg::ref_ptr<osg::Texture2D> tex = new osg::Texture2D(image.get());
    tex->setFilter(osg::Texture::MIN_FILTER, osg::Texture::LINEAR);
    tex->setFilter(osg::Texture::MAG_FILTER, osg::Texture::LINEAR);
    tex->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
    tex->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
    tex->setResizeNonPowerOfTwoHint(false);
    return tex;
}

// Chooses, per camera, between the view's front faces (conservative depth) and its back faces
// (the eye inside the volume, or so close that the near plane may cut it). Reads only its own
// members: safe with several cameras culling at once.
class ChooseFaces : public osg::NodeCallback
{
public:
    ChooseFaces(const glm::dmat4& toNormalized, double inset, const osg::BoundingBox& proxyBox, osg::StateSet* inside)
        : _toNormalized(toNormalized), _inset(inset), _box(proxyBox), _inside(inside) {}

    void operator()(osg::Node* node, osg::NodeVisitor* nv) override
    {
        osgUtil::CullVisitor* cv = nv->asCullVisitor();
        if (!cv) { traverse(node, nv); return; }
        const osg::Matrixd& mv = *cv->getModelViewMatrix();
        const osg::Matrixd& p = *cv->getProjectionMatrix();
        bool inside = false;
        if (p(2, 3) != 0.0) // perspective; an orthographic near plane is handled by its own clipping
        {
            const osg::Vec3d eye = osg::Vec3d(0, 0, 0) * osg::Matrixd::inverse(mv);
            const glm::dvec4 h = _toNormalized * glm::dvec4(eye.x(), eye.y(), eye.z(), 1.0);
            if (std::fabs(h.w) > 1e-300)
            {
                const glm::dvec3 n = glm::dvec3(h) / h.w;
                inside = n.x >= _inset && n.x <= 1.0 - _inset && n.y >= _inset && n.y <= 1.0 - _inset && n.z >= 0.0 && n.z <= 1.0;
            }
            if (!inside)
            {
                // Near plane distance in local units (the model-view's scale), times the factor
                // that reaches the near rectangle's corners for fields of view up to 120 degrees.
                const double zNear = std::fabs(p(3, 2) / (p(2, 2) - 1.0));
                const double scale = osg::Vec3d(mv(0, 0), mv(0, 1), mv(0, 2)).length();
                const double reach = 2.5 * zNear / (scale > 0.0 ? scale : 1.0);
                const double dx = std::max({_box.xMin() - eye.x(), 0.0, eye.x() - _box.xMax()});
                const double dy = std::max({_box.yMin() - eye.y(), 0.0, eye.y() - _box.yMax()});
                const double dz = std::max({_box.zMin() - eye.z(), 0.0, eye.z() - _box.zMax()});
                inside = dx * dx + dy * dy + dz * dz < reach * reach;
            }
        }
        if (inside) cv->pushStateSet(_inside.get());
        traverse(node, nv);
        if (inside) cv->popStateSet();
    }

private:
    glm::dmat4 _toNormalized;
    double _inset;
    osg::BoundingBox _box;
    osg::ref_ptr<osg::StateSet> _inside;
};

// Draws a proxy only when the relief program linked: otherwise OSG would draw the proxy with
// fixed function, a solid box. The first failure is logged with the GLSL log.
class DrawIfLinked : public osg::Drawable::DrawCallback
{
public:
    explicit DrawIfLinked(std::shared_ptr<std::atomic<unsigned>> failures) : _failures(std::move(failures)) {}

    void drawImplementation(osg::RenderInfo& info, const osg::Drawable* drawable) const override
    {
        const osg::Program::PerContextProgram* pcp = info.getState()->getLastAppliedProgramObject();
        if (pcp && pcp->isLinked())
        {
            drawable->drawImplementation(info);
            return;
        }
        if (_failures->fetch_add(1) == 0)
        {
            std::string log;
            if (pcp) pcp->getInfoLog(log);
            OSG_WARN << "osgRelief::ReliefImposter: the relief shader did not " << (pcp ? "link" : "compile")
                     << "; its views are not drawn" << (log.empty() ? std::string(".") : ":\n" + log) << std::endl;
        }
    }

private:
    std::shared_ptr<std::atomic<unsigned>> _failures;
};

osg::Matrixf toOsg(const glm::dmat4& m)
{
    return osg::Matrixf(osg::Matrixd(glm::value_ptr(m)));
}

// Convex polytope as faces (each a convex polygon, any winding) clipped by half-spaces.
using Polygon = std::vector<glm::dvec3>;

void clipPolytope(std::vector<Polygon>& faces, const glm::dvec3& n, double d)
{
    // Keep n.x <= d. Each face is clipped (Sutherland-Hodgman); the cut points close a new face.
    std::vector<Polygon> out;
    Polygon cap;
    for (const Polygon& f : faces)
    {
        Polygon kept;
        for (std::size_t i = 0; i < f.size(); ++i)
        {
            const glm::dvec3 &a = f[i], &b = f[(i + 1) % f.size()];
            const double da = glm::dot(n, a) - d, db = glm::dot(n, b) - d;
            if (da <= 0.0) kept.push_back(a);
            if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))
            {
                const glm::dvec3 p = a + (b - a) * (da / (da - db));
                kept.push_back(p);
                cap.push_back(p);
            }
        }
        if (kept.size() >= 3) out.push_back(kept);
    }
    if (cap.size() >= 3)
    {
        // Order the cap's points around their centroid in the plane.
        glm::dvec3 c(0.0);
        for (const glm::dvec3& p : cap) c += p;
        c /= double(cap.size());
        const glm::dvec3 e1 = glm::normalize(glm::length(cap[0] - c) > 0.0 ? cap[0] - c : glm::dvec3(1, 0, 0));
        const glm::dvec3 e2 = glm::cross(n, e1);
        std::sort(cap.begin(), cap.end(), [&](const glm::dvec3& p, const glm::dvec3& q) {
            return std::atan2(glm::dot(p - c, e2), glm::dot(p - c, e1)) < std::atan2(glm::dot(q - c, e2), glm::dot(q - c, e1));
        });
        Polygon unique;
        for (const glm::dvec3& p : cap)
            if (unique.empty() || glm::length(p - unique.back()) > 1e-12 * (1.0 + glm::length(p))) unique.push_back(p);
        if (unique.size() >= 3) out.push_back(unique);
    }
    faces = std::move(out);
}

// The proxy: the view's volume (the unit cube of normalized coordinates, less the inset) in local
// space, clipped to the object's bounds (paper section 4.1: a frustum larger than the object
// would otherwise rasterize fragments whose rays cannot hit). Faces wound outward.
osg::ref_ptr<osg::Geometry> proxy(const ReliefView& v, const glm::dvec3& boundsMin, const glm::dvec3& boundsMax)
{
    const glm::dmat4 toLocal = glm::inverse(v.worldToNormalized);
    glm::dvec3 corner[8];
    for (int k = 0; k < 8; ++k)
    {
        const double lo = v.inset, hi = 1.0 - v.inset;
        const glm::dvec4 h = toLocal * glm::dvec4(k & 1 ? hi : lo, (k >> 1) & 1 ? hi : lo, (k >> 2) & 1, 1.0);
        corner[k] = glm::dvec3(h) / h.w;
    }
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    std::vector<Polygon> faces;
    for (const auto& q : quads) faces.push_back({corner[q[0]], corner[q[1]], corner[q[2]], corner[q[3]]});
    // A little beyond the bounds, so surfaces lying on them stay inside. The cube views keep 1% of
    // the diagonal: their far faces lie just outside the bounds, and cutting them a hair inside
    // left slivers that drew wrong images.
    const glm::dvec3 extent = boundsMax - boundsMin;
    if (extent.x >= 0.0 && extent.y >= 0.0 && extent.z >= 0.0)
    {
        const double pad = (v.inset > 0.0 ? 1e-2 : 1e-4) * std::max(1e-12, glm::length(extent));
        for (int a = 0; a < 3; ++a)
        {
            glm::dvec3 n(0.0);
            n[a] = 1.0;
            clipPolytope(faces, n, boundsMax[a] + pad);
            clipPolytope(faces, -n, -(boundsMin[a] - pad));
        }
    }
    glm::dvec3 centre(0.0);
    std::size_t count = 0;
    for (const Polygon& f : faces)
        for (const glm::dvec3& p : f) { centre += p; ++count; }
    if (count) centre /= double(count);
    osg::ref_ptr<osg::Vec3Array> vertices = new osg::Vec3Array;
    for (const Polygon& f : faces)
    {
        // Newell's normal: right even when a clip left collinear points at the polygon's start.
        glm::dvec3 normal(0.0);
        for (std::size_t i = 0; i < f.size(); ++i) normal += glm::cross(f[i], f[(i + 1) % f.size()]);
        const bool flip = glm::dot(normal, f[0] - centre) < 0.0;
        for (std::size_t i = 1; i + 1 < f.size(); ++i)
            for (const glm::dvec3& p : {f[0], flip ? f[i + 1] : f[i], flip ? f[i] : f[i + 1]})
                vertices->push_back(osg::Vec3(float(p.x), float(p.y), float(p.z)));
    }
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(vertices.get());
    g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, GLsizei(vertices->size())));
    g->setUseDisplayList(false);
    g->setUseVertexBufferObjects(true);
    return g;
}


}

ReliefImposter::ReliefImposter() = default;

ReliefImposter::ReliefImposter(const ReliefImposter& other, const osg::CopyOp& copyop)
    : osg::Group(other, copyop), _asset(other._asset), _method(other._method), _clampZeroRadius(other._clampZeroRadius),
      _outputHit(other._outputHit), _outputIterations(other._outputIterations), _exactDepth(other._exactDepth),
      _selfShadow(other._selfShadow), _crossFade(other._crossFade),
      _shaderFailures(std::make_shared<std::atomic<unsigned>>(0))
{
    // The settings live in the top state set (defines, uniforms): a copy gets its own, so that
    // setting one does not change the other; textures and the program stay shared.
    if (getStateSet()) setStateSet(new osg::StateSet(*getStateSet(), osg::CopyOp::DEEP_COPY_UNIFORMS));
}

ReliefImposter::~ReliefImposter() = default;

bool ReliefImposter::setAsset(const ReliefAsset& asset, std::string& error)
{
    if (asset.views.empty())
    {
        error = "osgRelief::ReliefImposter: the asset has no views";
        return false;
    }
    removeChildren(0, getNumChildren());
    _asset = std::make_shared<ReliefAsset>(asset);
    osg::ref_ptr<osg::Program> program = new osg::Program;
    program->setName("osgRelief_relief");
    program->addShader(new osg::Shader(osg::Shader::VERTEX, shaderSource("relief.vert")));
    program->addShader(new osg::Shader(osg::Shader::FRAGMENT, shaderSource("relief.frag")));
    osg::StateSet* shared = getOrCreateStateSet();
    shared->setAttributeAndModes(program.get());
    shared->setAttributeAndModes(new osg::CullFace(osg::CullFace::BACK));
    // For a view whose volume holds the eye: back faces, exact depth.
    osg::ref_ptr<osg::StateSet> inside = new osg::StateSet;
    inside->setAttributeAndModes(new osg::CullFace(osg::CullFace::FRONT), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
    inside->setDefine("OSGRELIEF_EXACT_DEPTH", osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
    inside->setDefine("OSGRELIEF_FROM_EYE", osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);

    // Float precision: the views are drawn relative to the bounds' centre, under a transform
    // that OSG composes into the model-view matrix in double, so an asset 10^6 from the origin
    // keeps its detail.
    const glm::dvec3 centre = 0.5 * (_asset->boundsMin + _asset->boundsMax);
    const glm::dmat4 fromCentred = glm::translate(glm::dmat4(1.0), centre);
    osg::ref_ptr<osg::MatrixTransform> centred = new osg::MatrixTransform(osg::Matrixd::translate(centre.x, centre.y, centre.z));
    centred->setName("osgRelief centred views");
    for (const ReliefView& original : _asset->views)
    {
        ReliefView v; // the view's maps, in centred coordinates (the heavy data is not needed here)
        v.kind = original.kind;
        v.inset = original.inset;
        v.worldToNormalized = original.worldToNormalized * fromCentred;
        osg::ref_ptr<osg::Geode> geode = new osg::Geode;
        osg::ref_ptr<osg::Geometry> box = proxy(v, _asset->boundsMin - centre, _asset->boundsMax - centre);
        box->setDrawCallback(new DrawIfLinked(_shaderFailures));
        geode->addDrawable(box.get());
        osg::StateSet* ss = geode->getOrCreateStateSet();
        const int W = original.heights.width(), H = original.heights.height();
        ss->setTextureAttribute(0, floatTexture(W, H, original.heights.data()).get());
        ss->addUniform(new osg::Uniform("osgRelief_height", 0));
        // Robust: the packed radius the walk reads (min over the texel and its +x, +y neighbours).
        std::vector<float> packed(original.heights.size(), 0.0f);
        if (!original.radius.empty())
        {
            SafetyRadius r(W, H, original.radiusEpsilon);
            for (int j = 0; j < H; ++j)
                for (int i = 0; i < W; ++i) r.set(i, j, original.radius[std::size_t(j) * W + i]);
            for (int j = 0; j < H; ++j)
                for (int i = 0; i < W; ++i) packed[std::size_t(j) * W + i] = float(r.packedAt(i, j));
        }
        ss->setTextureAttribute(1, floatTexture(W, H, packed).get());
        ss->addUniform(new osg::Uniform("osgRelief_radius", 1));
        // Maxmip: every pyramid level side by side in one texture.
        const MinMaxPyramid pyramid(original.heights);
        osg::ref_ptr<osg::Uniform> offsets = new osg::Uniform(osg::Uniform::INT, "osgRelief_levelOffset", 16);
        int width = 0;
        for (int l = 0; l < pyramid.levels() && l < 16; ++l)
        {
            offsets->setElement(l, width);
            width += pyramid.nodesX(l);
        }
        std::vector<float> atlas(std::size_t(width) * pyramid.nodesY(0), 0.0f);
        for (int l = 0, x0 = 0; l < pyramid.levels() && l < 16; x0 += pyramid.nodesX(l), ++l)
            for (int j = 0; j < pyramid.nodesY(l); ++j)
                for (int i = 0; i < pyramid.nodesX(l); ++i) atlas[std::size_t(j) * width + x0 + i] = pyramid.maxAt(l, i, j);
        ss->setTextureAttribute(2, floatTexture(width, pyramid.nodesY(0), atlas).get());
        ss->addUniform(new osg::Uniform("osgRelief_pyramid", 2));
        ss->addUniform(offsets.get());
        ss->addUniform(new osg::Uniform("osgRelief_levels", std::min(pyramid.levels(), 16)));
        ss->setTextureAttribute(3, normalTexture(original).get());
        ss->addUniform(new osg::Uniform("osgRelief_normals", 3));
        if (!original.normals.empty()) ss->setDefine("OSGRELIEF_NORMALS");
        ss->setTextureAttribute(4, colorTexture(original).get());
        ss->addUniform(new osg::Uniform("osgRelief_color", 4));
        if (!original.colorRGBA.empty()) ss->setDefine("OSGRELIEF_COLOR");
        if (v.kind == ReliefProjection::Kind::Perspective) ss->setDefine("OSGRELIEF_PERSPECTIVE_VIEW");
        ss->addUniform(new osg::Uniform("osgRelief_inset", float(v.inset)));
        ss->addUniform(new osg::Uniform("osgRelief_toNormalized", toOsg(v.worldToNormalized)));
        ss->addUniform(new osg::Uniform("osgRelief_toLocal", toOsg(glm::inverse(v.worldToNormalized))));
        geode->setCullCallback(new ChooseFaces(v.worldToNormalized, v.inset, box->getBoundingBox(), inside.get()));
        centred->addChild(geode.get());
    }
    addChild(centred.get());
    applySettings();
    return true;
}

void ReliefImposter::setMethod(Method method)
{
    _method = method;
    applySettings();
}

void ReliefImposter::setClampZeroRadius(bool clamp)
{
    _clampZeroRadius = clamp;
    applySettings();
}

void ReliefImposter::setExactDepth(bool exact)
{
    _exactDepth = exact;
    applySettings();
}

osg::BoundingSphere ReliefImposter::computeBound() const
{
    if (!_asset) return osg::Group::computeBound();
    const glm::dvec3 lo = _asset->boundsMin, hi = _asset->boundsMax;
    osg::BoundingBox box(osg::Vec3(float(lo.x), float(lo.y), float(lo.z)), osg::Vec3(float(hi.x), float(hi.y), float(hi.z)));
    return box.valid() ? osg::BoundingSphere(box) : osg::Group::computeBound();
}

void ReliefImposter::setCrossFade(float fraction)
{
    _crossFade = std::clamp(std::isfinite(fraction) ? fraction : 1.0f, 0.0f, 1.0f);
    applySettings();
}

void ReliefImposter::setSelfShadow(bool shadow)
{
    _selfShadow = shadow;
    applySettings();
}

void ReliefImposter::setOutputIterations(bool iterations)
{
    _outputIterations = iterations;
    applySettings();
}

void ReliefImposter::setOutputHit(bool hit)
{
    _outputHit = hit;
    applySettings();
}

void ReliefImposter::applySettings()
{
    osg::StateSet* ss = getOrCreateStateSet();
    auto define = [ss](const char* name, bool on) {
        if (on) ss->setDefine(name);
        else ss->removeDefine(name);
    };
    ss->setDefine("OSGRELIEF_METHOD", std::to_string(int(_method)));
    define("OSGRELIEF_OUTPUT_HIT", _outputHit);
    define("OSGRELIEF_OUTPUT_ITERATIONS", _outputIterations);
    define("OSGRELIEF_CROSSFADE", _crossFade < 1.0f);
    define("OSGRELIEF_SELF_SHADOW", _selfShadow);
    define("OSGRELIEF_EXACT_DEPTH", _exactDepth);
    ss->getOrCreateUniform("osgRelief_fade", osg::Uniform::FLOAT)->set(_crossFade);
    // A placement above may recolour the shared imposter by overriding this one.
    if (!ss->getUniform("osgRelief_tint")) ss->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(1, 1, 1, 1)));
    const BinaryParams bp;
    ss->getOrCreateUniform("osgRelief_linearSteps", osg::Uniform::INT)->set(bp.linearSteps);
    ss->getOrCreateUniform("osgRelief_binarySteps", osg::Uniform::INT)->set(bp.binarySteps);
    ss->getOrCreateUniform("osgRelief_clampZeroRadius", osg::Uniform::BOOL)->set(_clampZeroRadius);
}

}
