#include <osgRelief/ReliefBaker>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/SafetyRadius>

#include "Parallel.h"

#include <osg/ComputeBoundsVisitor>
#include <osg/CullFace>
#include <osg/Depth>
#include <osg/Geometry>
#include <osg/Material>
#include <osg/Notify>
#include <osg/Program>
#include <osg/Texture>
#include <osg/TriangleFunctor>
#include <osg/TriangleIndexFunctor>
#include <osgViewer/Viewer>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace osgRelief {

const char* bakeLayoutName(BakeLayout layout)
{
    switch (layout)
    {
        case BakeLayout::Box: return "box";
        case BakeLayout::Frustum: return "frustum";
        case BakeLayout::Cube6: return "cube6";
        case BakeLayout::Box6: return "box6";
        case BakeLayout::Auto: return "auto";
    }
    return "unknown";
}

bool parseBakeLayout(const std::string& name, BakeLayout& layout)
{
    for (BakeLayout l : {BakeLayout::Box, BakeLayout::Frustum, BakeLayout::Cube6, BakeLayout::Box6, BakeLayout::Auto})
        if (name == bakeLayoutName(l)) { layout = l; return true; }
    return false;
}

std::string BakeReport::text() const
{
    std::ostringstream s;
    s << "renderer: " << renderer << "\n";
    for (const View& v : views)
        s << "view " << v.name << ": " << v.resolution << "^2 heights, " << v.colorResolution << "^2 colour, texel "
          << v.texelSize << ", max discrepancy " << v.maxDiscrepancy << ", coverage " << 100.0 * v.coverage << "%, "
          << v.bytes << " bytes\n";
    for (const std::string& l : leftOut) s << "left out: " << l << "\n";
    s << "time: " << gpuSeconds << " s GPU render, " << cpuSeconds << " s CPU precompute, " << measureSeconds
      << " s measuring the views against the mesh\n";
    return s.str();
}

namespace {

using Clock = std::chrono::steady_clock;

osg::Matrixd toOsg(const glm::dmat4& m) { return osg::Matrixd(glm::value_ptr(m)); }

// World-space triangles of a graph, for measuring the bake against the mesh.
struct TriangleCollector
{
    std::vector<glm::dvec3>* out = nullptr;
    osg::Matrixd matrix;
    void operator()(const osg::Vec3& a, const osg::Vec3& b, const osg::Vec3& c)
    {
        for (const osg::Vec3& v : {a, b, c})
        {
            const osg::Vec3d w = osg::Vec3d(v) * matrix;
            out->push_back({w.x(), w.y(), w.z()});
        }
    }
};

class CollectTriangles : public osg::NodeVisitor
{
public:
    std::vector<glm::dvec3> corners;
    CollectTriangles() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    void apply(osg::Drawable& d) override
    {
        osg::TriangleFunctor<TriangleCollector> f;
        f.out = &corners;
        f.matrix = osg::computeLocalToWorld(getNodePath());
        d.accept(f);
    }
};

// Per-drawable facts the colour shader needs, set as uniforms on a copy of the graph.
class TagColourSources : public osg::NodeVisitor
{
public:
    TagColourSources() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    void apply(osg::Node& n) override
    {
        push(n.getStateSet());
        traverse(n);
        pop(n.getStateSet());
    }
    void apply(osg::Drawable& d) override
    {
        // Pop what was pushed, not what is there after: getOrCreateStateSet below may add one.
        const osg::StateSet* own = d.getStateSet();
        push(own);
        osg::Vec4 diffuse(1, 1, 1, 1);
        bool texture = false;
        for (const osg::StateSet* s : _stack)
        {
            if (const osg::Material* m = dynamic_cast<const osg::Material*>(s->getAttribute(osg::StateAttribute::MATERIAL)))
                diffuse = m->getDiffuse(osg::Material::FRONT);
            if (s->getTextureAttribute(0, osg::StateAttribute::TEXTURE)) texture = true;
        }
        const osg::Geometry* g = d.asGeometry();
        const bool vertexColour = g && g->getColorArray() && g->getColorArray()->getBinding() != osg::Array::BIND_OFF;
        osg::StateSet* ss = d.getOrCreateStateSet();
        ss->addUniform(new osg::Uniform("osgRelief_diffuse", diffuse));
        ss->addUniform(new osg::Uniform("osgRelief_useVertexColour", vertexColour));
        ss->addUniform(new osg::Uniform("osgRelief_useTexture", texture));
        ss->addUniform(new osg::Uniform("osgRelief_texture", 0));
        pop(own);
    }

private:
    std::vector<const osg::StateSet*> _stack;
    void push(const osg::StateSet* s) { if (s) _stack.push_back(s); }
    void pop(const osg::StateSet* s) { if (s) _stack.pop_back(); }
};

// On a copy of the graph: geometries with NaN or infinite vertices keep only their finite
// triangles (OSG would cull the whole geometry, its bound being NaN); the bad vertices take the
// value of a good one so the bound stays finite.
struct CollectFiniteTriangles
{
    const osg::Vec3Array* v = nullptr;
    std::vector<unsigned>* out = nullptr;
    static bool finite(const osg::Vec3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }
    void operator()(unsigned a, unsigned b, unsigned c)
    {
        if (a >= v->size() || b >= v->size() || c >= v->size()) return;
        if (finite((*v)[a]) && finite((*v)[b]) && finite((*v)[c])) out->insert(out->end(), {a, b, c});
    }
};

class DropNonFiniteTriangles : public osg::NodeVisitor
{
public:
    DropNonFiniteTriangles() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    void apply(osg::Geometry& g) override
    {
        const osg::Vec3Array* v = dynamic_cast<const osg::Vec3Array*>(g.getVertexArray());
        if (!v) return;
        const osg::Vec3* good = nullptr;
        bool bad = false;
        for (const osg::Vec3& p : *v)
        {
            if (CollectFiniteTriangles::finite(p)) { if (!good) good = &p; }
            else bad = true;
        }
        if (!bad) return;
        std::vector<unsigned> kept;
        osg::TriangleIndexFunctor<CollectFiniteTriangles> f;
        f.v = v;
        f.out = &kept;
        g.accept(f);
        osg::ref_ptr<osg::Vec3Array> fixed = new osg::Vec3Array(*v);
        for (osg::Vec3& p : *fixed)
            if (!CollectFiniteTriangles::finite(p)) p = good ? *good : osg::Vec3();
        g.setVertexArray(fixed.get());
        g.removePrimitiveSet(0, g.getNumPrimitiveSets());
        if (!kept.empty()) g.addPrimitiveSet(new osg::DrawElementsUInt(GL_TRIANGLES, kept.begin(), kept.end()));
        g.dirtyBound();
    }
};

const char* kNormalVS = R"(#version 120
varying vec3 osgRelief_n;
void main() { osgRelief_n = gl_NormalMatrix * gl_Normal; gl_Position = ftransform(); }
)";
const char* kNormalFS = R"(#version 120
varying vec3 osgRelief_n;
void main()
{
    vec3 n = osgRelief_n;
    float l = length(n);
    n = l > 0.0 ? n / l : vec3(0.0);
    gl_FragColor = vec4(gl_FrontFacing ? n : -n, 1.0);
}
)";
const char* kColourVS = R"(#version 120
uniform bool osgRelief_useVertexColour;
varying vec4 osgRelief_c;
varying vec2 osgRelief_tc;
void main()
{
    osgRelief_c = osgRelief_useVertexColour ? gl_Color : vec4(1.0);
    osgRelief_tc = gl_MultiTexCoord0.xy;
    gl_Position = ftransform();
}
)";
const char* kColourFS = R"(#version 120
uniform vec4 osgRelief_diffuse;
uniform bool osgRelief_useTexture;
uniform sampler2D osgRelief_texture;
varying vec4 osgRelief_c;
varying vec2 osgRelief_tc;
void main()
{
    vec4 c = osgRelief_diffuse * osgRelief_c;
    if (osgRelief_useTexture) c *= texture2D(osgRelief_texture, osgRelief_tc);
    gl_FragColor = vec4(c.rgb, 1.0);
}
)";

osg::ref_ptr<osg::Program> program(const char* vs, const char* fs, const char* name)
{
    osg::ref_ptr<osg::Program> p = new osg::Program;
    p->setName(name);
    p->addShader(new osg::Shader(osg::Shader::VERTEX, vs));
    p->addShader(new osg::Shader(osg::Shader::FRAGMENT, fs));
    return p;
}

// A pre-render FBO camera whose depth buffer receives w = h(u, v): the projection is the view's
// world-to-normalized map followed by [0,1]^3 -> [-1,1]^3, the test keeps the greatest depth.
osg::ref_ptr<osg::Camera> passCamera(const glm::dmat4& worldToNormalized, int w, int h)
{
    const glm::dmat4 toNdc = glm::translate(glm::dmat4(1.0), glm::dvec3(-1.0)) * glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
    osg::ref_ptr<osg::Camera> cam = new osg::Camera;
    cam->setReferenceFrame(osg::Transform::ABSOLUTE_RF);
    cam->setProjectionMatrix(toOsg(toNdc * worldToNormalized));
    cam->setViewMatrix(osg::Matrixd::identity());
    cam->setViewport(0, 0, w, h);
    cam->setRenderOrder(osg::Camera::PRE_RENDER);
    cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
    cam->setClearColor(osg::Vec4(0, 0, 0, 0));
    cam->setClearDepth(0.0);
    cam->setClearMask(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
    cam->setCullingMode(cam->getCullingMode() & ~osg::CullSettings::SMALL_FEATURE_CULLING);
    osg::StateSet* ss = cam->getOrCreateStateSet();
    ss->setAttributeAndModes(new osg::Depth(osg::Depth::GREATER, 0.0, 1.0), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
    ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
    ss->setMode(GL_LIGHTING, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
    ss->setMode(GL_BLEND, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
    return cam;
}

struct PlannedView
{
    std::string name;
    ReliefProjection projection;
    bool cube = false; ///< one of the six cube views: a texel wider than its pyramid
};

// Widens a view's base by one texel each side so the zero border lies outside the object.
double paddedScale(int n) { return double(n) / double(std::max(1, n - 2)); }

std::vector<PlannedView> planViews(BakeLayout layout, const osg::BoundingBox& bb, const BakeOptions& o)
{
    std::vector<PlannedView> views;
    const glm::dvec3 lo(bb.xMin(), bb.yMin(), bb.zMin()), hi(bb.xMax(), bb.yMax(), bb.zMax());
    const glm::dvec3 c = 0.5 * (lo + hi);
    const double pad = paddedScale(o.depthResolution);
    if (layout == BakeLayout::Box)
    {
        glm::dvec3 e = hi - lo;
        // A flat object still needs a volume: give the thin side a small thickness.
        const double big = std::max({e.x, e.y, e.z, 1e-9});
        for (int k = 0; k < 3; ++k) e[k] = std::max(e[k], 1e-3 * big);
        const glm::dvec3 base(c.x - 0.5 * e.x * pad, c.y - 0.5 * e.y * pad, c.z - 0.5 * e.z);
        views.push_back({"box", ReliefProjection::box(base, base + glm::dvec3(e.x * pad, e.y * pad, e.z))});
    }
    else if (layout == BakeLayout::Frustum)
    {
        const FrustumSpec& f = o.frustum;
        views.push_back({"frustum", ReliefProjection::reverseFrustum(f.baseCentre, f.uEdge * pad, f.vEdge * pad, f.normal, f.apexDistance, f.height)});
    }
    else
    {
        // Six pyramids from the centre of the bounding cube (cube6) or box (box6) to its faces;
        // the apex is the centre, the base (w = 0) an eighth of the way out, the far face
        // (w = 1) the cube's or box's face. Fitted to the box, each face's pyramid reaches
        // nearly the whole of that face, so a tall building's facades are seen head-on by the
        // side views, not at grazing angles by the top and bottom ones; the cube is better for
        // objects whose detail sits at the ends of a long axis. Thin box sides are kept to a
        // twentieth of the largest so no pyramid is degenerate.
        const double big = 0.5 * std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-9}) * 1.001;
        glm::dvec3 half(big);
        if (layout == BakeLayout::Box6)
        {
            half = 0.5 * (hi - lo) * 1.001;
            for (int k = 0; k < 3; ++k) half[k] = std::max(half[k], 0.05 * big);
        }
        const char* names[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
        for (int k = 0; k < 6; ++k)
        {
            const int axis = k / 2;
            const double sign = k % 2 == 0 ? 1.0 : -1.0;
            glm::dvec3 n(0.0);
            n[axis] = sign;
            glm::dvec3 u(0.0), v(0.0);
            u[(axis + 1) % 3] = 1.0;
            v[(axis + 2) % 3] = 1.0;
            if (sign < 0) u = -u; // keep (u, v, n) right-handed
            const double s = half[axis], su = half[(axis + 1) % 3], sv = half[(axis + 2) % 3];
            const double d0 = s / 8.0;
            // The base is the far face scaled down to the base's distance from the apex.
            views.push_back({names[k],
                             ReliefProjection::reverseFrustum(c + d0 * n, u * (2.0 * su * d0 / s) * pad, v * (2.0 * sv * d0 / s) * pad, n, d0, s - d0),
                             true});
        }
    }
    return views;
}

struct Rendered
{
    Heightfield heights{1, 1};
    std::vector<glm::vec3> normals;
    std::vector<std::uint8_t> rgba;
    int colorRes = 0;
    int borderTexels = 0; ///< texels of the zero border that had geometry
};

// Gap from mesh samples to one view's relief solid {w <= h(u, v)}, in world units: the nearest
// of its top-surface points within a texel around the sample's (u, v), and of its base (w = 0,
// where covered). An upper bound of the true distance: farther surface points are not searched.
double distanceToRelief(const glm::dvec3& q, const ReliefProjection& p, const Heightfield& h, bool overlapped)
{
    const double W = h.width(), H = h.height();
    {
        const glm::dvec3 n = p.toNormalized(q);
        if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z)) return std::numeric_limits<double>::infinity();
        double best = std::numeric_limits<double>::infinity();
        // On a wall: the surface crosses the sample's height between a neighbour above it and
        // one below it, so a surface point lies between the two at that height.
        double nearestAbove = best, nearestBelow = best;
        for (int dj = -4; dj <= 4; ++dj)
            for (int di = -4; di <= 4; ++di)
            {
                const double u = n.x + 0.25 * di / W, v = n.y + 0.25 * dj / H;
                // Where views overlap (cube6), the ramps up from the forced-zero border are no
                // surface: they would cross the neighbour's interior.
                const double ring = overlapped ? 1.5 : 0.0;
                if (u < ring / W || u > 1.0 - ring / W || v < ring / H || v > 1.0 - ring / H) continue;
                const double top = h.sampleUV(u, v);
                best = std::min(best, glm::length(p.toWorld({u, v, top}) - q));
                if (top > 0.0) best = std::min(best, glm::length(p.toWorld({u, v, 0.0}) - q));
                const double atHeight = glm::length(p.toWorld({u, v, n.z}) - q);
                (top >= n.z ? nearestAbove : nearestBelow) = std::min(top >= n.z ? nearestAbove : nearestBelow, atHeight);
            }
        return std::min(best, std::max(nearestAbove, nearestBelow));
    }
}

// The mesh samples: each triangle's corners and centroid.
std::vector<glm::dvec3> meshSamples(const std::vector<glm::dvec3>& corners)
{
    std::vector<glm::dvec3> s;
    s.reserve(corners.size() / 3 * 4);
    for (std::size_t t = 0; t + 2 < corners.size(); t += 3)
    {
        s.insert(s.end(), {corners[t], corners[t + 1], corners[t + 2]});
        s.push_back((corners[t] + corners[t + 1] + corners[t + 2]) / 3.0);
    }
    return s;
}

}

ReliefBaker::ReliefBaker(HeadlessContext* context) : _context(context) {}

bool ReliefBaker::bake(osg::Node* node, const BakeOptions& o, ReliefAsset& asset, BakeReport& report, std::string& error)
{
    auto fail = [&](const std::string& what) {
        error = "osgRelief::ReliefBaker: " + what;
        OSG_WARN << error << std::endl;
        return false;
    };
    if (!_context.valid()) return fail("no GL context");
    if (!node) return fail("no node to bake");
    if (o.depthResolution < 2 || o.depthResolution > 8192) return fail("depthResolution " + std::to_string(o.depthResolution) + " is out of range [2, 8192]");
    if (o.colorResolution < 0 || o.colorResolution > 8192) return fail("colorResolution " + std::to_string(o.colorResolution) + " is out of range [0, 8192]");
    if (!(o.epsilon >= 0.0 && o.epsilon <= 1.0)) return fail("epsilon " + std::to_string(o.epsilon) + " is out of range [0, 1]");
    auto progress = [&](const std::string& stage, double f) { if (o.progress) o.progress(stage, f); };

    // Bounds from the finite vertices only: NaN or infinite ones are reported, not baked.
    CollectTriangles collect;
    node->accept(collect);
    std::vector<glm::dvec3> corners;
    std::size_t dropped = 0;
    for (std::size_t t = 0; t + 2 < collect.corners.size(); t += 3)
    {
        bool ok = true;
        for (int k = 0; k < 3; ++k)
            for (int a = 0; a < 3; ++a) ok = ok && std::isfinite(collect.corners[t + k][a]);
        if (!ok) { ++dropped; continue; }
        corners.insert(corners.end(), collect.corners.begin() + t, collect.corners.begin() + t + 3);
    }
    if (corners.empty())
        return fail(dropped ? "all " + std::to_string(dropped) + " triangles have NaN or infinite vertices" : "the node has no triangles");
    osg::BoundingBox bb;
    for (const glm::dvec3& v : corners) bb.expandBy(osg::Vec3d(v.x, v.y, v.z));
    report = BakeReport();
    report.renderer = _context->description();
    if (dropped) report.leftOut.push_back(std::to_string(dropped) + " triangles with NaN or infinite vertices");

    BakeLayout layout = o.layout;
    std::vector<PlannedView> plan;
    try
    {
        plan = planViews(layout == BakeLayout::Auto ? BakeLayout::Cube6 : layout, bb, o);
        if (layout == BakeLayout::Auto)
        {
            // Box first: if every mesh sample lies within a texel of the box view's surface, the
            // object is a heightfield over its base and one view is enough.
            std::vector<PlannedView> box = planViews(BakeLayout::Box, bb, o);
            plan.insert(plan.begin(), box.begin(), box.end());
        }
    }
    catch (const std::exception& e)
    {
        return fail(std::string("cannot place the views: ") + e.what());
    }

    // Render every planned view: heights (depth) and normals in one pass, colour in another.
    const auto gpuStart = Clock::now();
    std::vector<Rendered> rendered(plan.size());
    {
        // A copy to render: the node itself is left as it was.
        osg::ref_ptr<osg::Node> graph = static_cast<osg::Node*>(node->clone(osg::CopyOp::DEEP_COPY_NODES | osg::CopyOp::DEEP_COPY_DRAWABLES |
                                                                           osg::CopyOp::DEEP_COPY_STATESETS));
        if (dropped)
        {
            DropNonFiniteTriangles clean;
            graph->accept(clean);
        }
        osg::ref_ptr<osg::Node> colourGraph;
        if (o.colorResolution > 0)
        {
            colourGraph = graph;
            TagColourSources tag;
            colourGraph->accept(tag);
        }
        osg::ref_ptr<osg::Program> normalProgram = program(kNormalVS, kNormalFS, "osgRelief_bake_normals");
        osg::ref_ptr<osg::Program> colourProgram = program(kColourVS, kColourFS, "osgRelief_bake_colour");
        for (std::size_t k = 0; k < plan.size(); ++k)
        {
            progress("render " + plan[k].name, 0.5 * k / plan.size());
            const int n = o.depthResolution;
            osgViewer::Viewer viewer;
            _context->setUpViewer(viewer, 1, 1);
            osg::ref_ptr<osg::Image> dummy = new osg::Image;
            dummy->allocateImage(1, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE);
            viewer.getCamera()->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
            viewer.getCamera()->attach(osg::Camera::COLOR_BUFFER, dummy.get());
            osg::ref_ptr<osg::Group> root = new osg::Group;

            const glm::dmat4& M = plan[k].projection.worldToNormalized();
            osg::ref_ptr<osg::Camera> heightCam = passCamera(M, n, n);
            osg::ref_ptr<osg::Image> depth = new osg::Image, normals = new osg::Image;
            depth->allocateImage(n, n, 1, GL_DEPTH_COMPONENT, GL_FLOAT);
            depth->setInternalTextureFormat(GL_DEPTH_COMPONENT32F);
            normals->allocateImage(n, n, 1, GL_RGBA, GL_FLOAT);
            normals->setInternalTextureFormat(GL_RGBA32F_ARB);
            heightCam->attach(osg::Camera::DEPTH_BUFFER, depth.get());
            heightCam->attach(osg::Camera::COLOR_BUFFER, normals.get());
            heightCam->getOrCreateStateSet()->setAttributeAndModes(normalProgram.get(), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
            heightCam->addChild(graph.get());
            root->addChild(heightCam.get());

            osg::ref_ptr<osg::Image> colour;
            if (colourGraph.valid())
            {
                const int cr = o.colorResolution;
                osg::ref_ptr<osg::Camera> colourCam = passCamera(M, cr, cr);
                colour = new osg::Image;
                colour->allocateImage(cr, cr, 1, GL_RGBA, GL_UNSIGNED_BYTE);
                colourCam->attach(osg::Camera::COLOR_BUFFER, colour.get());
                colourCam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT32F);
                colourCam->getOrCreateStateSet()->setAttributeAndModes(colourProgram.get(), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
                colourCam->addChild(colourGraph.get());
                root->addChild(colourCam.get());
            }
            viewer.setSceneData(root.get());
            viewer.realize();
            if (!viewer.isRealized()) return fail("the headless viewer did not realize");
            viewer.frame();

            Rendered& r = rendered[k];
            r.heights = Heightfield(n, n);
            const float* d = reinterpret_cast<const float*>(depth->data());
            const float* nm = reinterpret_cast<const float*>(normals->data());
            if (o.normals) r.normals.resize(std::size_t(n) * n);
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i)
                {
                    const std::size_t t = std::size_t(j) * n + i;
                    const float h = std::clamp(d[t], 0.0f, 1.0f);
                    r.heights.at(i, j) = std::isfinite(h) ? h : 0.0f;
                    if (o.normals) r.normals[t] = nm[4 * t + 3] > 0.0f ? glm::vec3(nm[4 * t], nm[4 * t + 1], nm[4 * t + 2]) : glm::vec3(0.0f);
                    const bool border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
                    if (border && r.heights.at(i, j) > 0.0f) ++r.borderTexels;
                }
            // Box and frustum views: the zero border keeps side entries above the surface. The
            // cube views keep their real heights there and are clipped to their pyramid instead.
            if (!plan[k].cube) r.heights.clearBorder();
            if (colour.valid())
            {
                r.colorRes = o.colorResolution;
                r.rgba.assign(colour->data(), colour->data() + std::size_t(r.colorRes) * r.colorRes * 4);
            }
        }
    }
    report.gpuSeconds = std::chrono::duration<double>(Clock::now() - gpuStart).count();

    // Which view owns each mesh sample: the one it lies deepest inside (the padded cube6 views
    // overlap by a texel; the deepest is the pyramid that holds it).
    const std::vector<glm::dvec3> samples = meshSamples(corners);
    auto ownerOf = [&](const glm::dvec3& q, std::size_t first, std::size_t last) {
        int owner = -1;
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = first; k < last; ++k)
        {
            const glm::dvec3 nq = plan[k].projection.toNormalized(q);
            // Signed distance to the (u, v) square's boundary, negative inside; outside the
            // [0, 1] range of w it is positive too.
            double score = std::max({-nq.x, nq.x - 1.0, -nq.y, nq.y - 1.0});
            if (nq.z < 0.0) score = std::max(score, -nq.z);
            if (nq.z > 1.0) score = std::max(score, nq.z - 1.0);
            if (std::isfinite(score) && score < best) { best = score; owner = int(k); }
        }
        return owner;
    };
    auto texelOf = [&](std::size_t k) {
        const ReliefProjection& p = plan[k].projection;
        return glm::length(p.toWorld({1.0 / o.depthResolution, 0.0, 1.0}) - p.toWorld({0.0, 0.0, 1.0}));
    };

    const auto cpuStart = Clock::now();
    progress("measure views", 0.55);
    std::size_t first = 0, last = plan.size();
    const std::size_t cubeFirst = layout == BakeLayout::Auto ? 1 : 0;
    std::vector<double> discrepancy(plan.size(), 0.0);
    std::vector<double> boxGap(samples.size(), 0.0);
    std::vector<bool> held(samples.size(), false);
    std::vector<double> sampleGap(samples.size(), 0.0);
    std::vector<int> sampleOwner(samples.size(), -1);
    const bool overlapped = layout == BakeLayout::Cube6 || layout == BakeLayout::Box6 || layout == BakeLayout::Auto;
    const int chunk = 4096;
    detail::parallelFor(int((samples.size() + chunk - 1) / chunk), o.threads, [&](int c) {
        for (std::size_t q = std::size_t(c) * chunk; q < std::min(samples.size(), std::size_t(c + 1) * chunk); ++q)
        {
            const int k = ownerOf(samples[q], cubeFirst, plan.size());
            sampleOwner[q] = k;
            if (k >= 0) sampleGap[q] = distanceToRelief(samples[q], plan[k].projection, rendered[k].heights, overlapped);
            if (cubeFirst) boxGap[q] = distanceToRelief(samples[q], plan[0].projection, rendered[0].heights, false);
        }
    });
    for (std::size_t q = 0; q < samples.size(); ++q)
    {
        const int k = sampleOwner[q];
        if (k < 0) continue;
        discrepancy[k] = std::max(discrepancy[k], sampleGap[q]);
        held[q] = sampleGap[q] <= 1.5 * texelOf(k);
    }
    if (layout == BakeLayout::Auto)
    {
        // The box view suffices when it holds, within 1.5 of its texels, every mesh sample that
        // the six cube views hold: then the object is a heightfield over its base. Samples no
        // view holds (faces inside the mesh, hidden geometry) do not decide.
        double worst = 0.0, all = 0.0;
        std::size_t heldByCube = 0, heldByBox = 0;
        const double limit = 1.5 * texelOf(0);
        for (std::size_t q = 0; q < samples.size(); ++q)
        {
            all = std::max(all, boxGap[q]);
            if (held[q]) worst = std::max(worst, boxGap[q]);
            heldByCube += held[q];
            heldByBox += boxGap[q] <= limit;
        }
        discrepancy[0] = all;
        const double boxShare = double(heldByBox) / std::max<std::size_t>(1, samples.size());
        const double cubeShare = double(heldByCube) / std::max<std::size_t>(1, samples.size());
        std::ostringstream why;
        if (worst <= limit && rendered[0].borderTexels == 0)
        {
            last = 1;
            why << "the six cube views: the object is a heightfield over its base (every sample the cube views hold is within "
                << worst << " of the box view's surface; 1.5 texels = " << limit << ")";
        }
        else if (boxShare >= cubeShare && rendered[0].borderTexels == 0)
        {
            // Neither holds everything; the box holds more of the mesh (cube6 fills what is not
            // star-shaped from its centre, the box what lies under overhangs).
            last = 1;
            why << "the six cube views: the box view holds " << 100.0 * boxShare << "% of the mesh samples within 1.5 texels, the six "
                << 100.0 * cubeShare << "%";
        }
        else
        {
            first = 1;
            why << "the box view: it holds " << 100.0 * boxShare << "% of the mesh samples within 1.5 texels, the six cube views "
                << 100.0 * cubeShare << "% (samples up to " << worst << " from the box surface)";
        }
        report.leftOut.push_back(why.str());
    }

    report.measureSeconds = std::chrono::duration<double>(Clock::now() - cpuStart).count();
    const auto precomputeStart = Clock::now();
    asset = ReliefAsset();
    asset.boundsMin = {bb.xMin(), bb.yMin(), bb.zMin()};
    asset.boundsMax = {bb.xMax(), bb.yMax(), bb.zMax()};
    asset.methods = o.methods;
    std::sort(asset.methods.begin(), asset.methods.end());
    asset.methods.erase(std::unique(asset.methods.begin(), asset.methods.end()), asset.methods.end());
    const bool needRadius = std::find(asset.methods.begin(), asset.methods.end(), Method::Robust) != asset.methods.end();
    const bool maxmip = std::find(asset.methods.begin(), asset.methods.end(), Method::MaxMip) != asset.methods.end();
    if (!needRadius) report.leftOut.push_back("safety radius: robust is not among the methods");
    if (maxmip) report.leftOut.push_back("max-mip pyramid: not stored, built when the asset is loaded (cheap)");
    if (!o.normals) report.leftOut.push_back("normals: not asked for (lighting off)");
    if (o.colorResolution == 0) report.leftOut.push_back("colour: not asked for");

    for (std::size_t k = first; k < last; ++k)
    {
        Rendered& r = rendered[k];
        double covered = 0;
        for (float h : r.heights.data()) covered += h > 0.0f;
        const double coverage = covered / r.heights.size();
        if (layout == BakeLayout::Auto && coverage == 0.0)
        {
            report.leftOut.push_back("view " + plan[k].name + ": holds nothing");
            continue;
        }
        // (In cube6 the border overlaps the neighbouring view, which holds that geometry.)
        if (r.borderTexels && (layout == BakeLayout::Box || layout == BakeLayout::Frustum || (layout == BakeLayout::Auto && k == 0)))
            report.leftOut.push_back("view " + plan[k].name + ": " + std::to_string(r.borderTexels) +
                                     " texels of geometry on the zero border (outside the view's padded volume)");
        progress("precompute " + plan[k].name, 0.65 + 0.35 * (k - first) / std::max<std::size_t>(1, last - first));
        ReliefView v;
        v.kind = plan[k].projection.kind();
        v.worldToNormalized = plan[k].projection.worldToNormalized();
        v.heights = r.heights;
        v.normals = std::move(r.normals);
        if (needRadius)
        {
            SafetyRadiusParams sp;
            sp.epsilon = o.epsilon;
            sp.threads = o.threads;
            v.radius = SafetyRadius::compute(v.heights, sp).data();
            v.radiusEpsilon = o.epsilon;
        }
        v.colorWidth = v.colorHeight = r.colorRes;
        v.colorRGBA = std::move(r.rgba);
        const ReliefProjection& p = plan[k].projection;
        // The largest texel: on the far face (a reverse frustum widens toward it).
        v.texelSize = glm::length(p.toWorld({1.0 / o.depthResolution, 0.0, 1.0}) - p.toWorld({0.0, 0.0, 1.0}));
        v.maxDiscrepancy = discrepancy[k];
        if (plan[k].cube) v.inset = 1.0 / o.depthResolution;
        BakeReport::View rv;
        rv.name = plan[k].name;
        rv.resolution = o.depthResolution;
        rv.colorResolution = r.colorRes;
        rv.texelSize = v.texelSize;
        rv.maxDiscrepancy = v.maxDiscrepancy;
        rv.coverage = coverage;
        rv.bytes = v.heights.size() * 4 + v.normals.size() * 12 + v.radius.size() + v.colorRGBA.size();
        report.views.push_back(rv);
        asset.views.push_back(std::move(v));
    }
    report.cpuSeconds = std::chrono::duration<double>(Clock::now() - precomputeStart).count();
    progress("done", 1.0);
    bool anything = false;
    for (const BakeReport::View& v : report.views) anything = anything || v.coverage > 0.0;
    if (!anything) return fail(std::string("every view is empty: nothing of the node lies inside the ") + bakeLayoutName(layout) + " layout's volume");
    return true;
}

}
