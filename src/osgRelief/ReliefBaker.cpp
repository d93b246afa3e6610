#include <osgRelief/ReliefBaker>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/ReliefImposter>
#include <osgRelief/SafetyRadius>
#include <osgRelief/Version>

#include "BakeScene.h"
#include "GlmOsg.h"
#include "Parallel.h"
#include "Quantize.h"

#include <osg/ComputeBoundsVisitor>
#include <osg/CullFace>
#include <osg/Depth>
#include <osg/Geometry>
#include <osg/LightSource>
#include <osg/Material>
#include <osg/Notify>
#include <osg/Point>
#include <osg/PolygonMode>
#include <osg/Program>
#include <osg/Texture>
#include <osg/TriangleFunctor>
#include <osg/TriangleIndexFunctor>
#include <osgViewer/Viewer>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <iomanip>
#include <limits>
#include <chrono>
#include <cmath>
#include <memory>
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
    case BakeLayout::Hull: return "hull";
    case BakeLayout::Faces: return "faces";
    }
    return "unknown";
}

bool parseBakeLayout(const std::string& name, BakeLayout& layout)
{
    for (BakeLayout l :
         {BakeLayout::Box, BakeLayout::Frustum, BakeLayout::Cube6, BakeLayout::Box6, BakeLayout::Auto, BakeLayout::Hull, BakeLayout::Faces})
        if (name == bakeLayoutName(l))
        {
            layout = l;
            return true;
        }
    return false;
}

std::string bakeOptionsKey(const BakeOptions& b)
{
    std::ostringstream k;
    k << std::setprecision(17) << "layout " << bakeLayoutName(b.layout) << " depth " << b.depthResolutionUsed() << " color " << b.colorResolution
      << " normals " << b.normals << " epsilon " << b.epsilon << " hull " << b.hullViews << " carve " << (b.carves() ? b.carveResolution : 0)
      << " methods";
    for (Method m : b.methods) k << " " << methodName(m);
    if (b.layout == BakeLayout::Frustum)
    {
        const FrustumSpec& f = b.frustum;
        k << " frustum";
        for (const glm::dvec3& v : {f.baseCentre, f.uEdge, f.vEdge, f.normal}) k << " " << v.x << " " << v.y << " " << v.z;
        k << " " << f.apexDistance << " " << f.height;
    }
    // The measure decides what auto keeps, and the byte budget too.
    k << " measure " << b.measure << " " << b.measureDiameterUsed() << " " << b.measureSupersample << " budget " << b.byteBudget;
    k << " osgRelief " << osgReliefGetVersion() << " bake " << kBakeRevision << " asset " << kReliefAssetVersion;
    return k.str();
}

std::string BakeReport::text() const
{
    std::ostringstream s;
    s << "renderer: " << renderer << "\n";
    if (!layout.empty()) s << "layout: " << layout << "\n";
    for (const View& v : views)
        s << "view " << v.name << ": " << v.resolution << "^2 heights, " << v.colorResolution << "^2 colour, texel " << v.texelSize
          << ", max discrepancy " << v.maxDiscrepancy << ", coverage " << 100.0 * v.coverage << "%, " << v.bytes << " bytes\n";
    for (const std::string& c : candidates) s << "candidate " << c << "\n";
    for (const std::string& l : leftOut) s << "left out: " << l << "\n";
    for (const std::string& c : carried) s << "carried: " << c << "\n";
    s << "time: " << gpuSeconds << " s GPU render, " << cpuSeconds << " s CPU precompute, " << measureSeconds
      << " s measuring against the mesh\n";
    if (!verdict.empty()) s << "verdict: " << verdict << "\n";
    return s.str();
}

namespace {

using Clock = std::chrono::steady_clock;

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
            out->push_back(detail::toGlm(w));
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

// The mesh's own light sources, as its active children reach them, in the mesh root's
// coordinates (position and spot direction through the transforms above each, as OSG applies
// them): the asset carries them, so that the imposter is lit as the mesh is (doc/design.md,
// "The mesh's own lights"). Where two set the same GL light the later one is kept, as the last
// one applied wins in OSG. Absolute ones (fixed to the eye) are not carried, and named.
class CollectLights : public osg::NodeVisitor
{
public:
    std::vector<ReliefLight> lights;
    std::vector<std::string> notCarried;
    CollectLights() : osg::NodeVisitor(TRAVERSE_ACTIVE_CHILDREN) {}
    void apply(osg::LightSource& ls) override
    {
        const osg::Light* l = ls.getLight();
        const std::string name = ls.getName().empty() ? std::string("a light source") : "light source '" + ls.getName() + "'";
        if (l && ls.getReferenceFrame() != osg::LightSource::RELATIVE_RF)
            notCarried.push_back(name + " (GL_LIGHT" + std::to_string(l->getLightNum()) + "): absolute reference frame, fixed to the eye");
        else if (l && l->getLightNum() >= 0 && l->getLightNum() <= 7)
        {
            const osg::Matrixd m = osg::computeLocalToWorld(getNodePath());
            const osg::Vec4d p = osg::Vec4d(l->getPosition()) * m;
            const osg::Vec3d d = osg::Matrixd::transform3x3(osg::Vec3d(l->getDirection()), m);
            ReliefLight r;
            r.number = l->getLightNum();
            const osg::Vec4 terms[3] = {l->getAmbient(), l->getDiffuse(), l->getSpecular()};
            glm::vec4* out[3] = {&r.ambient, &r.diffuse, &r.specular};
            for (int t = 0; t < 3; ++t) *out[t] = glm::vec4(terms[t].x(), terms[t].y(), terms[t].z(), terms[t].w());
            r.position = glm::dvec4(p.x(), p.y(), p.z(), p.w());
            r.direction = glm::vec3(float(d.x()), float(d.y()), float(d.z()));
            r.constantAttenuation = l->getConstantAttenuation();
            r.linearAttenuation = l->getLinearAttenuation();
            r.quadraticAttenuation = l->getQuadraticAttenuation();
            r.spotExponent = l->getSpotExponent();
            r.spotCutoff = l->getSpotCutoff();
            const std::string bad = reliefLightProblem(r);
            if (!bad.empty()) notCarried.push_back(name + ": " + bad);
            else
            {
                lights.erase(std::remove_if(lights.begin(), lights.end(), [&](const ReliefLight& o) { return o.number == r.number; }),
                             lights.end());
                lights.push_back(r);
            }
        }
        traverse(ls);
    }
};

// A pre-render FBO camera whose depth buffer receives w = h(u, v): the projection is the view's
// world-to-normalized map followed by [0,1]^3 -> [-1,1]^3, the test keeps the greatest depth.
// A pass camera's projection for a view: its world-to-normalized map followed by [0,1]^3 ->
// [-1,1]^3, and whether the map turns the winding over (window x, y against the view's own u, v
// seen from its top, w up): then gl_FrontFacing says the opposite of what the mesh's culling sees
// from that side (bake.frag, osgRelief_mirrored). A projective map's Jacobian determinant is its
// 4 x 4 determinant over w^4: the sign of the matrix's own.
void setPassProjection(osg::Camera& cam, const glm::dmat4& worldToNormalized)
{
    const glm::dmat4 toNdc = glm::translate(glm::dmat4(1.0), glm::dvec3(-1.0)) * glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
    const glm::dmat4 m = toNdc * worldToNormalized;
    cam.setProjectionMatrix(detail::toOsg(m));
    cam.getOrCreateStateSet()->getOrCreateUniform("osgRelief_mirrored", osg::Uniform::BOOL)->set(glm::determinant(m) < 0.0);
}

osg::ref_ptr<osg::Camera> passCamera(const glm::dmat4& worldToNormalized, int w, int h)
{
    osg::ref_ptr<osg::Camera> cam = new osg::Camera;
    cam->setReferenceFrame(osg::Transform::ABSOLUTE_RF);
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
    ss->setMode(GL_ALPHA_TEST, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
    setPassProjection(*cam, worldToNormalized);
    return cam;
}

struct PlannedView
{
    std::string name;
    ReliefProjection projection;
    bool cube = false; ///< one of the six cube views: a texel wider than its pyramid
    bool hull = false; ///< a depth-hull view: conservative heights, the whole object
    bool partition = false; ///< a faces view: heights the largest over each texel's own square, a surface
    /** A view of the whole object (hull, faces): its heights supersampled, with the mesh drawn as
      * lines and points too, and a surface. */
    bool wholeObject() const { return hull || partition; }
};

// The depth hull's box: the bounds grown so that every view's zero border and the texel beyond
// it hold no geometry even after the conservative dilation by a texel (2.5 texels of margin:
// delta = 2.5 (extent + 2 delta) / N), thin sides given a little thickness.
void hullBox(const osg::BoundingBox& bb, int n, glm::dvec3& lo, glm::dvec3& hi)
{
    lo = detail::toGlm(osg::Vec3d(bb._min));
    hi = detail::toGlm(osg::Vec3d(bb._max));
    const glm::dvec3 e = hi - lo;
    const double big = std::max({e.x, e.y, e.z, 1e-9});
    const double delta = 2.5 * big / std::max(1.0, double(n) - 5.0);
    for (int k = 0; k < 3; ++k)
    {
        const double d = delta + std::max(0.0, 0.5 * (1e-3 * big - e[k]));
        lo[k] -= d;
        hi[k] += d;
    }
}

// Widens a view's base by one texel each side so the zero border lies outside the object.
double paddedScale(int n) { return double(n) / double(std::max(1, n - 2)); }

std::vector<PlannedView> planViews(BakeLayout layout, const osg::BoundingBox& bb, const BakeOptions& o)
{
    std::vector<PlannedView> views;
    const glm::dvec3 lo(bb.xMin(), bb.yMin(), bb.zMin()), hi(bb.xMax(), bb.yMax(), bb.zMax());
    const glm::dvec3 c = 0.5 * (lo + hi);
    const double pad = paddedScale(o.depthResolution);
    if (layout == BakeLayout::Hull || layout == BakeLayout::Faces)
    {
        // Each view covers the whole object from one face of the grown box, looking across it;
        // w runs from the opposite face (0) to this one (1). Together they intersect to the
        // depth hull; in faces each holds only the pyramid from the centre to its face, the
        // partition (doc/design.md, "Layouts").
        glm::dvec3 blo, bhi;
        hullBox(bb, o.depthResolution, blo, bhi);
        const glm::dvec3 e = bhi - blo;
        const char* names[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
        for (int k = 0; k < 6; ++k)
        {
            const int axis = k / 2, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            const bool positive = k % 2 == 0;
            glm::dvec3 origin = blo, u(0.0), v(0.0), w(0.0);
            u[a1] = e[a1];
            v[a2] = e[a2];
            w[axis] = positive ? e[axis] : -e[axis];
            if (!positive) origin[axis] = bhi[axis];
            PlannedView pv{names[k], ReliefProjection::orthographic(origin, u, v, w)};
            pv.hull = layout == BakeLayout::Hull;
            pv.partition = layout == BakeLayout::Faces;
            views.push_back(pv);
        }
        if (layout == BakeLayout::Faces) return views;
        // Oblique views along the box's diagonals, for what the six leave filled (hollows seen
        // only at an angle, the corners of round parts). Each covers the whole grown box.
        // 10: the twelve edge diagonals and four toward the corners (a tetrahedron's) are
        // rendered and the baker keeps the family of four (about z, x or y, or the corners')
        // whose hull renders closest to the mesh; 18: the twelve edge diagonals.
        // The four corner views carve along four lines where the four about an axis carve along
        // two (a view and its opposite cut the same outline): thin parts along the axes, which
        // the axis views alone carve to a square across, are cut to their outline from every
        // corner (a model helicopter's skids and tail).
        std::vector<glm::dvec3> extra;
        if (o.hullViews >= 10)
            for (int f = 0; f < (o.hullViews == 10 ? 4 : 3); ++f)
                for (int k = 0; k < 4; ++k)
                {
                    const double a = k & 1 ? -1 : 1, b = k & 2 ? -1 : 1;
                    extra.push_back(glm::normalize(f == 0   ? glm::dvec3(a, b, 0)
                                                   : f == 1 ? glm::dvec3(0, a, b)
                                                   : f == 2 ? glm::dvec3(a, 0, b)
                                                            : glm::dvec3(a, b, a * b)));
                }
        for (const glm::dvec3& d : extra)
        {
            const glm::dvec3 up = std::fabs(d.z) > 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 0, 1);
            const glm::dvec3 du = glm::normalize(glm::cross(up, d)), dv = glm::cross(d, du);
            glm::dvec3 mn(1e300), mx(-1e300);
            for (int c = 0; c < 8; ++c)
            {
                const glm::dvec3 p(c & 1 ? bhi.x : blo.x, c & 2 ? bhi.y : blo.y, c & 4 ? bhi.z : blo.z);
                const glm::dvec3 q(glm::dot(p, du), glm::dot(p, dv), glm::dot(p, d));
                mn = glm::min(mn, q);
                mx = glm::max(mx, q);
            }
            // The same margin of texels as the axis views, across the view.
            const double mu = (mx.x - mn.x) * 2.5 / std::max(1.0, o.depthResolution - 5.0),
                         mv = (mx.y - mn.y) * 2.5 / std::max(1.0, o.depthResolution - 5.0);
            mn.x -= mu;
            mx.x += mu;
            mn.y -= mv;
            mx.y += mv;
            const glm::dvec3 origin = mn.x * du + mn.y * dv + mn.z * d;
            std::ostringstream name;
            for (int a = 0; a < 3; ++a)
                if (std::fabs(d[a]) > 1e-9) name << (d[a] > 0 ? "+" : "-") << "xyz"[a];
            PlannedView pv{name.str(), ReliefProjection::orthographic(origin, (mx.x - mn.x) * du, (mx.y - mn.y) * dv, (mx.z - mn.z) * d)};
            pv.hull = true;
            views.push_back(pv);
        }
    }
    else if (layout == BakeLayout::Box)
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
        views.push_back(
            {"frustum", ReliefProjection::reverseFrustum(f.baseCentre, f.uEdge * pad, f.vEdge * pad, f.normal, f.apexDistance, f.height)});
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
            views.push_back(
                {names[k],
                 ReliefProjection::reverseFrustum(c + d0 * n, u * (2.0 * su * d0 / s) * pad, v * (2.0 * sv * d0 / s) * pad, n, d0, s - d0),
                 true});
        }
    }
    return views;
}

struct Rendered
{
    Heightfield heights{1, 1};
    std::vector<float> surface; ///< hull views: the visible depth per texel
    std::vector<std::uint8_t> carve; ///< hull views: the largest depth in each height texel's own square
    std::vector<std::uint16_t> cover; ///< hull views with a carve: each height texel's 4 x 4 covered sub-squares
    std::vector<glm::vec3> normals;
    std::vector<std::uint8_t> rgba, vci;
    /** 8 bytes per colour texel (ReliefView::vertexNormals), or empty. */
    std::vector<std::uint8_t> vertexNormals;
    std::size_t vertexNormalTexels = 0; ///< texels of vertexNormals that name a triangle
    int colorRes = 0;
    int normalRes = 0; ///< normals and surface: 0 at the height resolution, else at this one
    int borderTexels = 0; ///< texels of the zero border that had geometry
};

// Supersampling of a hull view's height pass: 2048 samples across where that is at most 4 per
// texel. A texel's solid reaches one sample past what it holds, so the sample grid sets how much
// wider than the mesh thin parts come out: at 512^2 heights, 4 samples per texel instead of 2
// took two corpus models under 5% coverage mismatch from every side (fitnessTower 6.0 -> 4.7%,
// day_bed_frame 5.1 -> 3.3%) and raised medians by up to 1.3 dB, for about a tenth more bake time.
int hullSupersample(int n) { return std::clamp(2048 / std::max(1, n), 1, 4); }

// Supersampling of the colour pass, likewise.
int colorSupersample(int n) { return std::clamp(1024 / std::max(1, n), 1, 4); }

// Colour-pass samples (n s x n s; colour alpha 255 where covered) to texels: RGB the mean over
// the texel's samples with the uncovered ones black (premultiplied by coverage), alpha the
// covered share; the vertex colour likewise, the material index of the most samples; the normal
// the mean over the covered samples, the surface their largest depth.
void boxFilterColor(const std::uint8_t* color, const std::uint8_t* vci, const float* normals, const float* depth, int n, int s,
                    std::vector<std::uint8_t>& rgba, std::vector<std::uint8_t>& outVci, std::vector<glm::vec3>* outNormals,
                    std::vector<float>* outSurface)
{
    const int S = n * s;
    rgba.assign(std::size_t(n) * n * 4, 0);
    outVci.assign(std::size_t(n) * n * 4, 0);
    if (outNormals) outNormals->assign(std::size_t(n) * n, glm::vec3(0.0f));
    if (outSurface) outSurface->assign(std::size_t(n) * n, 0.0f);
    std::vector<int> votes(256);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
            unsigned sum[4] = {0, 0, 0, 0}, vsum[3] = {0, 0, 0}, covered = 0;
            glm::vec3 nsum(0.0f);
            float far = 0.0f;
            std::fill(votes.begin(), votes.end(), 0);
            for (int b = 0; b < s; ++b)
                for (int a = 0; a < s; ++a)
                {
                    const std::size_t sample = std::size_t(j * s + b) * S + i * s + a, q = sample * 4;
                    if (color[q + 3] == 0) continue;
                    for (int k = 0; k < 4; ++k) sum[k] += color[q + k];
                    for (int k = 0; k < 3; ++k) vsum[k] += vci[q + k];
                    ++votes[vci[q + 3]];
                    ++covered;
                    nsum += glm::vec3(normals[q], normals[q + 1], normals[q + 2]);
                    if (std::isfinite(depth[sample])) far = std::max(far, std::clamp(depth[sample], 0.0f, 1.0f));
                }
            const std::size_t t = std::size_t(j) * n + i;
            const unsigned count = unsigned(s * s);
            for (int k = 0; k < 4; ++k) rgba[4 * t + k] = std::uint8_t((sum[k] + count / 2) / count);
            for (int k = 0; k < 3; ++k) outVci[4 * t + k] = std::uint8_t((vsum[k] + count / 2) / count);
            outVci[4 * t + 3] = std::uint8_t(std::max_element(votes.begin(), votes.end()) - votes.begin());
            if (outNormals && covered) (*outNormals)[t] = nsum / float(covered);
            if (outSurface) (*outSurface)[t] = far;
        }
}

// The vertex-normal pass's samples (n s x n s; three RGBA32F targets: the vertex normals, the
// first two barycentric weights in w of the first two, 1 in w of the third where a triangle was
// drawn) to 8 bytes per texel (ReliefView::vertexNormals): the triangle that covers most of the
// texel's samples, its weights the mean over those samples (at their centroid: the texel's
// centre where it covers the whole texel); 255, 255 where no triangle covers any, or where one of
// the triangle's normals is neither of unit length nor zero (a scaled mesh without GL_NORMALIZE,
// lit in proportion): the octahedral code holds a direction only, and the imposter lights that
// texel from `normals`, which keep the length. A zero normal (OSG's OBJ reader, smoothing a model
// without normals, sums the faces' at each vertex, and faces modelled on both sides with shared
// vertices cancel: 261 of a shiny can's 389) gets its own code
// (detail::kZeroNormalCode, ReliefAsset::zeroNormalCode): fixed function lights that vertex with
// the emission and ambient terms only and mixes the dark vertex into its triangles, which the
// interpolated normal, shortened there, does not give (the can's highlights a third as wide).
// Returns how many texels name a triangle.
std::size_t reduceVertexNormals(const float* a, const float* b, const float* c, int n, int s, std::vector<std::uint8_t>& out)
{
    std::size_t named = 0;
    const int S = n * s;
    out.assign(std::size_t(n) * n * 8, 0);
    struct Group { std::size_t first; int count; double b0, b1; };
    std::vector<Group> groups;
    auto sameTriangle = [&](std::size_t p, std::size_t q) {
        for (const float* f : {a, b, c})
            for (int k = 0; k < 3; ++k)
                if (std::fabs(f[4 * p + k] - f[4 * q + k]) > 1e-4f) return false;
        return true;
    };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
            groups.clear();
            for (int y = 0; y < s; ++y)
                for (int x = 0; x < s; ++x)
                {
                    const std::size_t q = std::size_t(j * s + y) * S + i * s + x;
                    if (!(c[4 * q + 3] > 0.5f) || !(a[4 * q + 3] >= -0.5f)) continue; // nothing, or a line or point
                    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& e) { return sameTriangle(e.first, q); });
                    if (g == groups.end()) groups.push_back({q, 1, a[4 * q + 3], b[4 * q + 3]});
                    else
                    {
                        ++g->count;
                        g->b0 += a[4 * q + 3];
                        g->b1 += b[4 * q + 3];
                    }
                }
            std::uint8_t* o = &out[(std::size_t(j) * n + i) * 8];
            o[6] = o[7] = 255;
            if (groups.empty()) continue;
            const Group& g = *std::max_element(groups.begin(), groups.end(), [](const Group& x, const Group& y) { return x.count < y.count; });
            bool unit = true;
            for (const float* f : {a, b, c})
            {
                const std::size_t q = 4 * g.first;
                const float length = std::sqrt(f[q] * f[q] + f[q + 1] * f[q + 1] + f[q + 2] * f[q + 2]);
                unit = unit && (std::fabs(length - 1.0f) <= 0.03f || length == 0.0f);
            }
            if (!unit) continue;
            ++named;
            for (int v = 0; v < 3; ++v)
            {
                const float* f = v == 0 ? a : v == 1 ? b : c;
                detail::octahedralOrZero8(glm::vec3(f[4 * g.first], f[4 * g.first + 1], f[4 * g.first + 2]), o + 2 * v);
            }
            const double b0 = std::clamp(g.b0 / g.count, 0.0, 1.0), b1 = std::clamp(g.b1 / g.count, 0.0, 1.0 - b0);
            o[6] = std::uint8_t(std::lround(b0 * 255.0));
            o[7] = std::uint8_t(std::min<long>(std::lround(b1 * 255.0), 255 - o[6]));
        }
    return named;
}

// From a height pass rendered at s x s samples per texel (fill, lines and points, so that no
// part thinner than a sample is lost): per texel the largest depth over its bilinear support
// (texel centres i - 1 .. i + 1, one sample wider), so that the bilinear surface lies on or
// above every sample of geometry under it (conservative: the hull never cuts into the mesh);
// the largest depth over the texel's own square (what the view sees there, and the carve: the
// solid drawn is w <= min(bilinear, own square's), as wide as the texels a thin part lies in)
// and the normal of the sample that gives it. With the carve also the cover: which of each
// texel's 4 x 4 sub-squares overlap a sample that met anything (exact to half a sample, not
// conservative). carveStep 0: neither (r.carve and r.cover left empty).
void conservativeHeights(const float* depth, const float* normals, int n, int s, bool wantNormals, double carveStep, Rendered& r)
{
    const int S = n * s;
    const bool carve = carveStep > 0.0;
    // The samples of texel i's bilinear support, of its own square, or of its square one sample
    // wider (the carve: a sheet seen edge-on lights the sample row nearest it, which may lie in
    // the next texel when the sheet lies within half a sample of the texels' edge).
    enum Range { Support, Own, Carve };
    auto range = [&](int i, Range which, int& a0, int& a1) {
        if (which == Support)
        {
            a0 = int(std::ceil(s * i - 0.5 * s - 1.5));
            a1 = int(std::floor(s * i + 1.5 * s + 0.5));
        }
        else
        {
            a0 = s * i - (which == Carve ? 1 : 0);
            a1 = s * i + s - (which == Carve ? 0 : 1);
        }
        a0 = std::max(a0, 0);
        a1 = std::min(a1, S - 1);
    };
    // Separable maxima: along x into rows, then along y.
    std::vector<float> rowSupport(std::size_t(n) * S), rowOwn(std::size_t(n) * S), rowCarve(carve ? std::size_t(n) * S : 0);
    std::vector<int> rowOwnAt(std::size_t(n) * S);
    for (int y = 0; y < S; ++y)
        for (int i = 0; i < n; ++i)
        {
            int a0, a1, b0, b1, c0, c1;
            range(i, Support, a0, a1);
            range(i, Own, b0, b1);
            range(i, Carve, c0, c1);
            float m = 0.0f, o = 0.0f, c = 0.0f;
            int at = b0;
            for (int a = a0; a <= a1; ++a) m = std::max(m, depth[std::size_t(y) * S + a]);
            if (carve)
                for (int a = c0; a <= c1; ++a) c = std::max(c, depth[std::size_t(y) * S + a]);
            for (int a = b0; a <= b1; ++a)
                if (depth[std::size_t(y) * S + a] > o)
                {
                    o = depth[std::size_t(y) * S + a];
                    at = a;
                }
            rowSupport[std::size_t(y) * n + i] = m;
            rowOwn[std::size_t(y) * n + i] = o;
            rowOwnAt[std::size_t(y) * n + i] = at;
            if (carve) rowCarve[std::size_t(y) * n + i] = c;
        }
    r.heights = Heightfield(n, n);
    r.surface.assign(std::size_t(n) * n, 0.0f);
    r.carve.assign(carve ? std::size_t(n) * n : 0, 0);
    r.cover.assign(carve ? std::size_t(n) * n : 0, 0);
    if (carve)
    {
        // Occupancy at the samples, not dilated: the cover's edge then lies half-way between a
        // sample that met something and one that did not, within half a sample of the mesh's on
        // either side. (Dilated by a sample, conservative, it widened thin parts by a sample on
        // each side: an iron railing's worst coverage mismatch 10.5% against 2.7%.)
        // Sub-square a of a texel spans [a / 4, (a + 1) / 4) of it: samples (a s) / 4 to
        // ceil((a + 1) s / 4) - 1 of its s overlap it.
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
            {
                std::uint16_t bits = 0;
                for (int b = 0; b < 4; ++b)
                    for (int a = 0; a < 4; ++a)
                    {
                        bool any = false;
                        for (int y = j * s + (b * s) / 4; !any && y <= j * s + ((b + 1) * s + 3) / 4 - 1; ++y)
                            for (int x = i * s + (a * s) / 4; !any && x <= i * s + ((a + 1) * s + 3) / 4 - 1; ++x)
                                any = depth[std::size_t(y) * S + x] > 0.0f;
                        if (any) bits = std::uint16_t(bits | (1u << (4 * b + a)));
                    }
                r.cover[std::size_t(j) * n + i] = bits;
            }
    }
    if (wantNormals) r.normals.assign(std::size_t(n) * n, glm::vec3(0.0f));
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
            int a0, a1, b0, b1, c0, c1;
            range(j, Support, a0, a1);
            range(j, Own, b0, b1);
            range(j, Carve, c0, c1);
            float m = 0.0f, o = 0.0f, c = 0.0f;
            std::size_t best = std::size_t(-1);
            for (int y = a0; y <= a1; ++y) m = std::max(m, rowSupport[std::size_t(y) * n + i]);
            if (carve)
                for (int y = c0; y <= c1; ++y) c = std::max(c, rowCarve[std::size_t(y) * n + i]);
            for (int y = b0; y <= b1; ++y)
                if (rowOwn[std::size_t(y) * n + i] > o)
                {
                    o = rowOwn[std::size_t(y) * n + i];
                    best = std::size_t(y) * S + rowOwnAt[std::size_t(y) * n + i];
                }
            const float h = std::isfinite(m) ? std::clamp(m, 0.0f, 1.0f) : 0.0f;
            r.heights.at(i, j) = h;
            r.surface[std::size_t(j) * n + i] = std::isfinite(o) ? std::clamp(o, 0.0f, 1.0f) : 0.0f;
            // Below the height as drawn (16-bit, rounded up); the carve's samples lie in the support.
            if (carve)
                r.carve[std::size_t(j) * n + i] =
                    detail::carveCode(float(detail::depthUnorm16(h, true)) / 65535.0f, std::isfinite(c) ? std::min(c, h) : 0.0f, carveStep);
            if (wantNormals && best != std::size_t(-1) && normals[4 * best + 3] > 0.0f)
                r.normals[std::size_t(j) * n + i] = glm::vec3(normals[4 * best], normals[4 * best + 1], normals[4 * best + 2]);
            const bool border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
            if (border && h > 0.0f) ++r.borderTexels;
        }
}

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

// The partition box of the faces layout (ReliefAsset::partitionMin, partitionMax): the bounds,
// each side kept to at least a twentieth of the largest so that no pyramid is degenerate. (Each
// face put where its view sees most of the surface, a roof rather than the chimneys on it, was
// tried: it moves the bottom face into a building without a floor, whose view from below sees
// the roof's underside, and cut its ground floor away; doc/city.md.)
void partitionBox(const osg::BoundingBox& bb, glm::dvec3& lo, glm::dvec3& hi)
{
    lo = glm::dvec3(bb.xMin(), bb.yMin(), bb.zMin());
    hi = glm::dvec3(bb.xMax(), bb.yMax(), bb.zMax());
    const double big = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-9});
    for (int a = 0; a < 3; ++a)
        if (!(hi[a] - lo[a] >= 0.05 * big))
        {
            const double mid = 0.5 * (lo[a] + hi[a]);
            lo[a] = mid - 0.025 * big;
            hi[a] = mid + 0.025 * big;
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

// The bake's own measure (auto's choice, the diagonals', the verdict): one meter and the mesh's
// images shot once per bake, each candidate rendered against them (an auto hull bake measures
// five candidates; the mesh used to be drawn and the meter's viewers made for every one).
class MeshMeasure
{
public:
    MeshMeasure(HeadlessContext* ctx, osg::Node* mesh, const BakeOptions& o) : _ctx(ctx), _mesh(mesh), _o(o) {}
    /** The asset against the mesh into `report` (its fidelity, measured, and the seconds added to
      * measureSeconds). */
    bool measure(const ReliefAsset& asset, BakeReport& report, std::string& error);

private:
    HeadlessContext* _ctx;
    osg::Node* _mesh;
    const BakeOptions& _o;
    osg::ref_ptr<FidelityMeter> _meter;
    FidelityReference _reference;
};
double score(const FidelitySummary& s);

// Stage 1 of a bake: renders views of the prepared scene, heights (depth) and normals in one
// pass, colour, normals and a hull view's surface in another. One viewer and one pair of pass
// cameras serve every view of the bake (a viewer per view would make a context, and compile the
// graph, each time); views of one kind share their sizes, so only the projection changes.
class ViewRenderer
{
public:
    /** `seeThrough`: the see-through views, with the mesh's glass (its translucent blended parts)
      * and the sides it culls seen through; `keepFaintGlass`: the hull's own views where there
      * are see-through views, which keep glass under the blend threshold too. */
    ViewRenderer(HeadlessContext* context, const BakeOptions& o, const detail::BakeScene& scene, bool seeThrough = false,
                 bool keepFaintGlass = false)
        : _context(context), _o(o), _graph(scene.graph), _seeThrough(seeThrough), _keepFaintGlass(keepFaintGlass)
    {
        _program = detail::bakeProgram();
        // Blended parts below half opacity are seen through; an object all of glass keeps them.
        _blendThreshold = scene.allBlended ? 1.0f / 255.0f : 0.5f;
        // The vertex-normal pass: the triangles through a geometry stage, lines and points without.
        if (scene.triangleGraph.valid() && _o.normals && _o.colorResolution > 0)
        {
            _vertexNormals = new osg::Group;
            osg::ref_ptr<osg::Group> triangles = new osg::Group;
            triangles->getOrCreateStateSet()->setAttributeAndModes(detail::bakeVertexNormalsProgram().get(),
                                                                   osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE | osg::StateAttribute::PROTECTED);
            triangles->addChild(scene.triangleGraph.get());
            _vertexNormals->addChild(triangles.get());
            if (scene.lineGraph.valid()) _vertexNormals->addChild(scene.lineGraph.get());
        }
        // The height pass of a hull view again as lines and points: parts thinner than a sample
        // still reach the depth buffer.
        _lines = new osg::Group;
        _points = new osg::Group;
        _thinLines = new osg::Group;
        _thinPoints = new osg::Group;
        for (osg::Group* g : {_lines.get(), _thinLines.get()})
            g->getOrCreateStateSet()->setAttributeAndModes(new osg::PolygonMode(osg::PolygonMode::FRONT_AND_BACK, osg::PolygonMode::LINE),
                                                           osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
        for (osg::Group* g : {_points.get(), _thinPoints.get()})
        {
            g->getOrCreateStateSet()->setAttributeAndModes(new osg::PolygonMode(osg::PolygonMode::FRONT_AND_BACK, osg::PolygonMode::POINT),
                                                           osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
            g->getOrCreateStateSet()->setAttributeAndModes(new osg::Point(1.0f), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
        }
        _lines->addChild(_graph.get());
        _points->addChild(_graph.get());
        if (scene.lineEnds.valid()) _points->addChild(scene.lineEnds.get());
        // And the cut-outs' triangles again (scene.thinGraph), with a program that marks those
        // under two samples across (bake_thin.geom) and tests their alpha across them.
        if (scene.thinGraph.valid())
        {
            _thinProgram = detail::bakeThinProgram();
            for (osg::Group* g : {_thinLines.get(), _thinPoints.get()})
            {
                g->getOrCreateStateSet()->setAttributeAndModes(_thinProgram.get(),
                                                               osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE | osg::StateAttribute::PROTECTED);
                g->addChild(scene.thinGraph.get());
            }
        }
    }

    /** One view into `r`; `withColor` false skips the colour pass. */
    bool render(const PlannedView& view, bool withColor, Rendered& r, std::string& error)
    {
        const int n = _o.depthResolution;
        const int s = view.wholeObject() ? hullSupersample(n) : 1, S = n * s;
        // Colour at cs x cs samples per texel, box-filtered below: a texel holds the mean over
        // its area, as the mesh's pixel does when supersampled, not the colour at its centre.
        const int cs = _o.colorResolution > 0 ? colorSupersample(_o.colorResolution) : 1;
        const int cr = _o.colorResolution * cs;
        const glm::dmat4& M = view.projection.worldToNormalized();
        if ((!_passes || _passes->S != S || _passes->wholeObject != view.wholeObject()) && !setUp(view, M, S, cr, error)) return false;
        Passes& p = *_passes;
        setPassProjection(*p.heightCam, M);
        p.heightCam->getOrCreateStateSet()->getOrCreateUniform("osgRelief_samples", osg::Uniform::FLOAT_VEC2)->set(osg::Vec2(float(S), float(S)));
        if (p.colorCam.valid())
        {
            setPassProjection(*p.colorCam, M);
            p.colorCam->setNodeMask(withColor ? ~0u : 0u);
        }
        if (p.vertexCam.valid())
        {
            setPassProjection(*p.vertexCam, M);
            p.vertexCam->setNodeMask(withColor ? ~0u : 0u);
        }
        p.viewer.frame();
        osg::Image* depth = p.depth.get();
        osg::Image* normals = p.normals.get(); // null where the colour pass gives the normals
        osg::Image* color = withColor ? p.color.get() : nullptr;
        osg::Image* vci = p.vci.get();
        osg::Image* colorNormals = p.colorNormals.get();
        osg::Image* colorDepth = p.colorDepth.get();

        const float* d = reinterpret_cast<const float*>(depth->data());
        const float* nm = normals ? reinterpret_cast<const float*>(normals->data()) : nullptr;
        const bool heightNormals = _o.normals && _o.colorResolution == 0; // else from the colour pass
        if (view.hull) conservativeHeights(d, nm, n, s, heightNormals, _o.carves() ? detail::carveStep(view.projection, n) : 0.0, r);
        else
        {
            r.heights = Heightfield(n, n);
            if (heightNormals) r.normals.resize(std::size_t(n) * n);
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i)
                {
                    // The largest of the texel's own s x s samples (one where s is 1): a surface
                    // at the view's face then ends where the mesh does to half a texel, not half a
                    // texel short of it on average, as the centre sample alone leaves it.
                    std::size_t t = std::size_t(j) * S * s + std::size_t(i) * s;
                    float h = -1.0f;
                    for (int y = j * s; y < j * s + s; ++y)
                        for (int x = i * s; x < i * s + s; ++x)
                        {
                            const std::size_t q = std::size_t(y) * S + x;
                            const float dq = std::isfinite(d[q]) ? std::clamp(d[q], 0.0f, 1.0f) : 0.0f;
                            if (dq > h)
                            {
                                h = dq;
                                t = q;
                            }
                        }
                    r.heights.at(i, j) = h;
                    if (heightNormals)
                        r.normals[std::size_t(j) * n + i] =
                            nm[4 * t + 3] > 0.0f ? glm::vec3(nm[4 * t], nm[4 * t + 1], nm[4 * t + 2]) : glm::vec3(0.0f);
                    const bool border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
                    if (border && r.heights.at(i, j) > 0.0f) ++r.borderTexels;
                }
        }
        // Box, frustum and hull views: the zero border keeps side entries above the surface.
        // The cube views keep their real heights there and are clipped to their pyramid instead.
        if (!view.cube) r.heights.clearBorder();
        if (color)
        {
            // Normals (and a hull view's surface) are shading data: at the colour resolution.
            r.colorRes = _o.colorResolution;
            boxFilterColor(color->data(), vci->data(), reinterpret_cast<const float*>(colorNormals->data()),
                           reinterpret_cast<const float*>(colorDepth->data()), r.colorRes, cs, r.rgba, r.vci,
                           _o.normals ? &r.normals : nullptr, view.wholeObject() ? &r.surface : nullptr);
            r.normalRes = r.colorRes;
            if (p.vertexCam.valid())
                r.vertexNormalTexels =
                    reduceVertexNormals(reinterpret_cast<const float*>(p.vertexA->data()), reinterpret_cast<const float*>(p.vertexB->data()),
                                        reinterpret_cast<const float*>(p.vertexC->data()), r.colorRes, cs, r.vertexNormals);
        }
        return true;
    }

private:
    struct Passes
    {
        osgViewer::Viewer viewer;
        osg::ref_ptr<osg::Group> root = new osg::Group;
        osg::ref_ptr<osg::Camera> heightCam, colorCam, vertexCam;
        osg::ref_ptr<osg::Image> depth, normals, color, vci, colorNormals, colorDepth, vertexA, vertexB, vertexC;
        int S = 0, cr = 0;
        bool wholeObject = false; ///< set up for PlannedView::wholeObject views
    };

    // The viewer and pass cameras for views of S x S height samples and cr x cr colour ones.
    bool setUp(const PlannedView& view, const glm::dmat4& M, int S, int cr, std::string& error)
    {
        _passes = std::make_unique<Passes>();
        Passes& p = *_passes;
        p.S = S;
        p.cr = cr;
        // Hull and partition views draw the mesh as lines and points too: a surface seen edge-on
        // (a wall from below in a building without a floor) still gives samples.
        p.wholeObject = view.wholeObject();
        _context->setUpViewer(p.viewer, 1, 1);
        osg::ref_ptr<osg::Image> dummy = new osg::Image;
        dummy->allocateImage(1, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        p.viewer.getCamera()->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        p.viewer.getCamera()->attach(osg::Camera::COLOR_BUFFER, dummy.get());
        p.heightCam = passCamera(M, S, S);
        p.depth = new osg::Image;
        p.depth->allocateImage(S, S, 1, GL_DEPTH_COMPONENT, GL_FLOAT);
        p.depth->setInternalTextureFormat(GL_DEPTH_COMPONENT32F);
        p.heightCam->attach(osg::Camera::DEPTH_BUFFER, p.depth.get());
        if (_o.normals && _o.colorResolution == 0)
        {
            // Normals from the height pass only where there is no colour pass to give them.
            p.normals = new osg::Image;
            p.normals->allocateImage(S, S, 1, GL_RGBA, GL_FLOAT);
            p.normals->setInternalTextureFormat(GL_RGBA32F_ARB);
            p.heightCam->attach(osg::Camera::COLOR_BUFFER, p.normals.get());
        }
        else p.heightCam->attach(osg::Camera::COLOR_BUFFER, GL_RGBA8);
        p.heightCam->getOrCreateStateSet()->setAttributeAndModes(_program.get(), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
        p.heightCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_pass", 0));
        p.heightCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_blendThreshold", _blendThreshold));
        p.heightCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_seeThroughPass", _seeThrough));
        p.heightCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_keepFaintGlass", _keepFaintGlass));
        p.heightCam->addChild(_graph.get());
        if (p.wholeObject)
        {
            p.heightCam->addChild(_lines.get());
            p.heightCam->addChild(_points.get());
            if (_thinLines->getNumChildren() > 0)
            {
                p.heightCam->addChild(_thinLines.get());
                p.heightCam->addChild(_thinPoints.get());
            }
        }
        p.root->addChild(p.heightCam.get());
        if (_o.colorResolution > 0)
        {
            p.colorCam = passCamera(M, cr, cr);
            p.color = new osg::Image;
            p.color->allocateImage(cr, cr, 1, GL_RGBA, GL_UNSIGNED_BYTE);
            p.vci = new osg::Image;
            p.vci->allocateImage(cr, cr, 1, GL_RGBA, GL_UNSIGNED_BYTE);
            p.colorNormals = new osg::Image;
            p.colorNormals->allocateImage(cr, cr, 1, GL_RGBA, GL_FLOAT);
            p.colorNormals->setInternalTextureFormat(GL_RGBA32F_ARB);
            p.colorDepth = new osg::Image;
            p.colorDepth->allocateImage(cr, cr, 1, GL_DEPTH_COMPONENT, GL_FLOAT);
            p.colorDepth->setInternalTextureFormat(GL_DEPTH_COMPONENT32F);
            p.colorCam->attach(osg::Camera::COLOR_BUFFER0, p.color.get());
            p.colorCam->attach(osg::Camera::COLOR_BUFFER1, p.vci.get());
            p.colorCam->attach(osg::Camera::COLOR_BUFFER2, p.colorNormals.get());
            p.colorCam->attach(osg::Camera::DEPTH_BUFFER, p.colorDepth.get());
            p.colorCam->getOrCreateStateSet()->setAttributeAndModes(_program.get(),
                                                                    osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
            p.colorCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_pass", 1));
            p.colorCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_blendThreshold", _blendThreshold));
            p.colorCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_seeThroughPass", _seeThrough));
            p.colorCam->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_keepFaintGlass", _keepFaintGlass));
            p.colorCam->addChild(_graph.get());
            p.root->addChild(p.colorCam.get());
            if (_vertexNormals.valid())
            {
                // The vertex normals at the colour pass's samples, with the same discards.
                p.vertexCam = passCamera(M, cr, cr);
                for (osg::ref_ptr<osg::Image>* image : {&p.vertexA, &p.vertexB, &p.vertexC})
                {
                    *image = new osg::Image;
                    (*image)->allocateImage(cr, cr, 1, GL_RGBA, GL_FLOAT);
                    (*image)->setInternalTextureFormat(GL_RGBA32F_ARB);
                }
                p.vertexCam->attach(osg::Camera::COLOR_BUFFER0, p.vertexA.get());
                p.vertexCam->attach(osg::Camera::COLOR_BUFFER1, p.vertexB.get());
                p.vertexCam->attach(osg::Camera::COLOR_BUFFER2, p.vertexC.get());
                p.vertexCam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT32F);
                osg::StateSet* vs = p.vertexCam->getOrCreateStateSet();
                vs->setAttributeAndModes(_program.get(), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
                vs->addUniform(new osg::Uniform("osgRelief_pass", 2));
                vs->addUniform(new osg::Uniform("osgRelief_blendThreshold", _blendThreshold));
                vs->addUniform(new osg::Uniform("osgRelief_seeThroughPass", _seeThrough));
                vs->addUniform(new osg::Uniform("osgRelief_keepFaintGlass", _keepFaintGlass));
                p.vertexCam->addChild(_vertexNormals.get());
                p.root->addChild(p.vertexCam.get());
            }
        }
        p.viewer.setSceneData(p.root.get());
        p.viewer.realize();
        if (!p.viewer.isRealized())
        {
            error = "the headless viewer did not realize";
            return false;
        }
        return true;
    }

    HeadlessContext* _context;
    const BakeOptions& _o;
    osg::ref_ptr<osg::Node> _graph;
    bool _seeThrough = false, _keepFaintGlass = false;
    osg::ref_ptr<osg::Program> _program;
    float _blendThreshold = 0.5f;
    osg::ref_ptr<osg::Group> _lines, _points, _thinLines, _thinPoints;
    osg::ref_ptr<osg::Program> _thinProgram;
    osg::ref_ptr<osg::Group> _vertexNormals; ///< what the vertex-normal pass draws, or null
    std::unique_ptr<Passes> _passes;
};

// The inputs of one bake, shared by the layouts auto tries, and its stages.
struct BakeJob
{
    HeadlessContext* context;
    osg::Node* node;
    const BakeOptions& o;
    const std::vector<glm::dvec3>& corners;
    osg::BoundingBox bb;
    std::size_t dropped;
    std::shared_ptr<MeshMeasure> meshMeasure; // (shared: the job is const, its measure keeps the mesh's images)

    void progress(const std::string& stage, double f) const
    {
        if (o.progress) o.progress(stage, f);
    }
    bool run(BakeLayout layout, ReliefAsset& asset, BakeReport& report, std::string& error) const;

    // Stage 2: each view's largest distance from the mesh samples it holds (a hull: how far
    // inside the hull a sample lies, counted where some view sees it); notes hull cuts.
    std::vector<double> measureViews(BakeLayout layout, const std::vector<PlannedView>& plan, const std::vector<Rendered>& rendered,
                                     BakeReport& report) const;
    // Stage 3: the asset from the rendered views: each view's data, error and acceleration data;
    // `behind` (a hull's, or empty): the same views see-through, appended.
    bool buildAsset(BakeLayout layout, const std::vector<PlannedView>& plan, std::vector<Rendered> rendered, std::vector<Rendered> behind,
                    const std::vector<double>& discrepancy, const detail::BakeScene& scene, ReliefAsset& asset, BakeReport& report,
                    std::string& error) const;
    // Stages 2 and 3.
    bool assemble(BakeLayout layout, const std::vector<PlannedView>& plan, std::vector<Rendered> rendered, std::vector<Rendered> behind,
                  const detail::BakeScene& scene, ReliefAsset& asset, BakeReport& report, std::string& error) const
    {
        const std::vector<double> discrepancy = measureViews(layout, plan, rendered, report);
        return buildAsset(layout, plan, std::move(rendered), std::move(behind), discrepancy, scene, asset, report, error);
    }
    // Stage 4 (a ten-view hull): of the four families of diagonal views rendered, the one whose
    // hull renders closest to the mesh.
    bool chooseDiagonals(const std::vector<PlannedView>& plan, const std::vector<Rendered>& rendered, const std::vector<Rendered>& behind,
                         const detail::BakeScene& scene, ReliefAsset& asset, BakeReport& report, std::string& error) const;
};

bool BakeJob::run(BakeLayout layout, ReliefAsset& asset, BakeReport& report, std::string& error) const
{
    std::vector<PlannedView> plan;
    try
    {
        plan = planViews(layout, bb, o);
    }
    catch (const std::exception& e)
    {
        error = std::string("cannot place the views: ") + e.what();
        return false;
    }
    report.layout = bakeLayoutName(layout);
    const bool hull = layout == BakeLayout::Hull;

    const auto gpuStart = Clock::now();
    std::vector<Rendered> rendered(plan.size());
    detail::BakeScene scene = detail::prepareBakeScene(node, dropped > 0);
    for (const std::string& note : scene.notes) report.leftOut.push_back(note);
    if (scene.allBlended) report.leftOut.push_back("nothing: every part is blended, so faint parts are kept as surfaces");
    // A hull of a mesh with glass (translucent blended parts drawn as surfaces) or with culled
    // faces also has its see-through views: the same views rendered with the glass and the culled
    // sides seen through (doc/design.md, "Behind glass and culled sides").
    const bool glass = hull && !scene.allBlended &&
        std::any_of(scene.materials.begin(), scene.materials.end(), [](const ReliefMaterial& m) { return m.blend; });
    const bool culled = hull && scene.culledFaces;
    const bool seeThrough = glass || culled;
    std::vector<Rendered> behind(seeThrough ? plan.size() : 0);
    for (int pass = 0; pass < (seeThrough ? 2 : 1); ++pass)
    {
        ViewRenderer renderer(context, o, scene, pass == 1, glass && pass == 0);
        std::vector<Rendered>& out = pass == 0 ? rendered : behind;
        for (std::size_t k = 0; k < plan.size(); ++k)
        {
            progress(std::string("render ") + plan[k].name + (pass == 1 ? " see-through" : ""),
                     (seeThrough ? 0.25 : 0.5) * (double(pass) + double(k) / double(plan.size())));
            if (!renderer.render(plan[k], true, out[k], error)) return false;
        }
    }
    report.gpuSeconds += std::chrono::duration<double>(Clock::now() - gpuStart).count();
    // Glass and culled sides that cover nothing (parts blended at full opacity, a cut-out's; a
    // closed mesh's back faces, which no view sees; a one-sided wing with nothing behind it, which
    // the hull's own views already look through): no see-through views. They count where they
    // reveal something, a texel that holds a surface other than the hull's view's; two renders of
    // the same views differ by a few texels where thin parts are drawn as lines and points (the
    // corpus's bush: 0 to 13 of 4.7 million), so only past 1 in 10,000 texels.
    if (seeThrough)
    {
        std::size_t changed = 0, total = 0;
        for (std::size_t k = 0; k < plan.size(); ++k)
        {
            const std::vector<float>&a = rendered[k].heights.data(), &b = behind[k].heights.data();
            total += a.size();
            for (std::size_t t = 0; t < a.size() && t < b.size(); ++t) changed += b[t] > 0.0f && a[t] != b[t];
        }
        const bool differs = changed * 10000 > total;
        if (!differs)
        {
            behind.clear();
            report.leftOut.push_back("see-through views: glass and culled sides hide next to nothing (the views would reveal something in " +
                                     std::to_string(changed) + " of " + std::to_string(total) + " height texels)");
        }
        else report.carried.push_back("what glass and culled sides cover: the hull's views again with them seen through");
    }

    if (hull && o.hullViews == 10 && plan.size() == 22) return chooseDiagonals(plan, rendered, behind, scene, asset, report, error);
    return assemble(layout, plan, std::move(rendered), std::move(behind), scene, asset, report, error);
}

std::vector<double> BakeJob::measureViews(BakeLayout layout, const std::vector<PlannedView>& plan, const std::vector<Rendered>& rendered,
                                          BakeReport& report) const
{
    const bool hull = layout == BakeLayout::Hull;
    const std::vector<glm::dvec3> samples = meshSamples(corners);
    auto ownerOf = [&](const glm::dvec3& q) {
        int owner = -1;
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < plan.size(); ++k)
        {
            const glm::dvec3 nq = plan[k].projection.toNormalized(q);
            // Signed distance to the (u, v) square's boundary, negative inside; outside the
            // [0, 1] range of w it is positive too.
            double score = std::max({-nq.x, nq.x - 1.0, -nq.y, nq.y - 1.0});
            if (nq.z < 0.0) score = std::max(score, -nq.z);
            if (nq.z > 1.0) score = std::max(score, nq.z - 1.0);
            if (std::isfinite(score) && score < best)
            {
                best = score;
                owner = int(k);
            }
        }
        return owner;
    };
    // faces: the view whose pyramid holds the sample (the largest offset from the centre, in
    // half extents), as relief.frag's partitionFaceAt draws it.
    glm::dvec3 partitionLo, partitionHi;
    partitionBox(bb, partitionLo, partitionHi);
    const glm::dvec3 partitionHalf = 0.5 * (partitionHi - partitionLo), partitionCentre = 0.5 * (partitionLo + partitionHi);
    auto partitionOwner = [&](const glm::dvec3& q) {
        const glm::dvec3 d = (q - partitionCentre) / partitionHalf;
        int axis = 0;
        for (int a = 1; a < 3; ++a)
            if (std::fabs(d[a]) > std::fabs(d[axis])) axis = a;
        return int(plan.size()) == 6 ? 2 * axis + (d[axis] < 0.0 ? 1 : 0) : -1;
    };
    auto texelOf = [&](std::size_t k) {
        const ReliefProjection& p = plan[k].projection;
        return glm::length(p.toWorld({1.0 / o.depthResolution, 0.0, 1.0}) - p.toWorld({0.0, 0.0, 1.0}));
    };
    auto depthScale = [&](std::size_t k) {
        const ReliefProjection& p = plan[k].projection;
        return glm::length(p.toWorld({0.5, 0.5, 1.0}) - p.toWorld({0.5, 0.5, 0.0}));
    };

    const auto measureStart = Clock::now();
    progress("measure views", 0.55);
    std::vector<double> discrepancy(plan.size(), 0.0);
    std::vector<double> sampleGap(samples.size(), 0.0);
    std::vector<int> sampleOwner(samples.size(), -1);
    std::vector<int> sampleCut(samples.size(), -1); ///< hull: the view that cuts the sample off, if one does
    const bool overlapped = layout == BakeLayout::Cube6 || layout == BakeLayout::Box6;
    const int chunk = 4096;
    detail::parallelFor(int((samples.size() + chunk - 1) / chunk), o.threads, [&](int c) {
        for (std::size_t q = std::size_t(c) * chunk; q < std::min(samples.size(), std::size_t(c + 1) * chunk); ++q)
        {
            if (!hull)
            {
                const int k = layout == BakeLayout::Faces ? partitionOwner(samples[q]) : ownerOf(samples[q]);
                sampleOwner[q] = k;
                if (k >= 0) sampleGap[q] = distanceToRelief(samples[q], plan[k].projection, rendered[k].heights, overlapped);
                continue;
            }
            // Depth below the hull's surface along the view that holds the sample most tightly,
            // where a view sees the sample (within two texels of the surface it sees).
            double inside = std::numeric_limits<double>::infinity();
            int tightest = -1;
            bool seen = false;
            for (std::size_t k = 0; k < plan.size(); ++k)
            {
                const glm::dvec3 nq = plan[k].projection.toNormalized(samples[q]);
                const Rendered& r = rendered[k];
                double top = r.heights.sampleUV(nq.x, nq.y);
                if (o.carves() && !r.carve.empty())
                {
                    // The carve of the texel the sample lies in (the solid drawn: relief.frag's sampleH).
                    const int n = r.heights.width();
                    const int ci = std::clamp(int(std::floor(nq.x * n)), 0, n - 1), cj = std::clamp(int(std::floor(nq.y * n)), 0, n - 1);
                    const std::size_t t = std::size_t(cj) * n + ci;
                    top = std::min(top, double(detail::carveDepth(r.carve[t], detail::depthUnorm16(r.heights.data()[t], true),
                                                                 detail::carveStep(plan[k].projection, n))));
                    // The cover, to its half-sample exactness (a point beside a covered sub-square is the
                    // part the cover's edge rounds away, not a part it leaves out).
                    if (r.cover.size() == r.carve.size() && !detail::coveredAt(r.cover.data(), n, n, nq.x, nq.y, 1)) top = 0.0;
                }
                const double gap = (top - nq.z) * depthScale(k);
                if (gap < inside)
                {
                    inside = gap;
                    tightest = int(k);
                }
                const int sres = r.normalRes ? r.normalRes : o.depthResolution;
                const int i = std::clamp(int(nq.x * sres), 0, sres - 1);
                const int j = std::clamp(int(nq.y * sres), 0, sres - 1);
                seen = seen || std::fabs((r.surface[std::size_t(j) * sres + i] - nq.z) * depthScale(k)) <= 2.0 * texelOf(k);
            }
            sampleOwner[q] = seen ? tightest : -1;
            sampleGap[q] = std::fabs(inside);
            sampleCut[q] = inside < -0.5 * texelOf(std::size_t(tightest)) ? tightest : -1;
        }
    });
    for (std::size_t q = 0; q < samples.size(); ++q)
        if (sampleOwner[q] >= 0)
            discrepancy[std::size_t(sampleOwner[q])] = std::max(discrepancy[std::size_t(sampleOwner[q])], sampleGap[q]);
    if (hull)
    {
        // The hull is conservative by construction; say so if it is not.
        std::vector<std::size_t> cuts(plan.size(), 0);
        std::size_t cut = 0;
        for (int k : sampleCut)
            if (k >= 0)
            {
                ++cuts[std::size_t(k)];
                ++cut;
            }
        if (cut)
        {
            std::ostringstream t;
            t << "hull: " << cut << " of " << samples.size() << " mesh samples lie outside it by more than half a texel (cut by";
            for (std::size_t k = 0; k < plan.size(); ++k)
                if (cuts[k]) t << " " << plan[k].name << ": " << cuts[k];
            t << ")";
            report.leftOut.push_back(t.str());
            OSG_NOTICE << t.str() << std::endl;
        }
    }
    report.measureSeconds += std::chrono::duration<double>(Clock::now() - measureStart).count();
    return discrepancy;
}

bool BakeJob::buildAsset(BakeLayout layout, const std::vector<PlannedView>& plan, std::vector<Rendered> rendered,
                         std::vector<Rendered> behind, const std::vector<double>& discrepancy, const detail::BakeScene& scene, ReliefAsset& asset, BakeReport& report,
                         std::string& error) const
{
    const bool hull = layout == BakeLayout::Hull;
    const auto precomputeStart = Clock::now();
    std::size_t vertexNormalTexels = 0;
    asset = ReliefAsset();
    asset.boundsMin = {bb.xMin(), bb.yMin(), bb.zMin()};
    asset.boundsMax = {bb.xMax(), bb.yMax(), bb.zMax()};
    asset.combine = hull              ? ReliefAsset::Combine::Intersection
        : layout == BakeLayout::Faces ? ReliefAsset::Combine::Partition
                                      : ReliefAsset::Combine::Union;
    if (layout == BakeLayout::Faces) partitionBox(bb, asset.partitionMin, asset.partitionMax);
    asset.methods = o.methods;
    std::sort(asset.methods.begin(), asset.methods.end());
    asset.methods.erase(std::unique(asset.methods.begin(), asset.methods.end()), asset.methods.end());
    const bool needRadius = std::find(asset.methods.begin(), asset.methods.end(), Method::Robust) != asset.methods.end();
    const bool maxmip = std::find(asset.methods.begin(), asset.methods.end(), Method::MaxMip) != asset.methods.end();
    if (!needRadius) report.leftOut.push_back("safety radius: robust is not among the methods");
    if (maxmip) report.leftOut.push_back("max-mip pyramid: not stored, built when the asset is loaded (cheap)");
    if (!o.normals) report.leftOut.push_back("normals: not asked for (lighting off)");
    if (o.colorResolution == 0) report.leftOut.push_back("colour: not asked for");
    // Vertex colours and material indices only where they say something.
    const bool keepVci = o.colorResolution > 0 && scene.vertexColors;
    const bool keepIndex = o.colorResolution > 0 && !scene.vertexColors && scene.materials.size() > 1;
    {
        CollectLights lights;
        node->accept(lights);
        asset.lights = lights.lights;
        for (const ReliefLight& l : asset.lights)
            report.carried.push_back("the mesh's light GL_LIGHT" + std::to_string(l.number) + (l.position.w == 0.0 ? " (directional)" : " (positional)"));
        for (const std::string& n : lights.notCarried) report.leftOut.push_back(n);
    }
    if (o.colorResolution > 0)
    {
        asset.materials = scene.materials;
        if (!keepVci) report.leftOut.push_back("vertex colours: none that the pipeline uses");
        if (!keepVci && !keepIndex) report.leftOut.push_back("material indices: one material");
    }

    asset.seeThrough = hull && !behind.empty();
    for (std::size_t q = 0; q < plan.size() + (asset.seeThrough ? plan.size() : 0); ++q)
    {
        const std::size_t k = q % plan.size();
        const bool isBehind = q >= plan.size();
        Rendered& r = isBehind ? behind[k] : rendered[k];
        double covered = 0;
        for (float h : r.heights.data()) covered += h > 0.0f;
        const double coverage = covered / r.heights.size();
        if ((layout == BakeLayout::Cube6 || layout == BakeLayout::Box6 || layout == BakeLayout::Faces) && coverage == 0.0)
        {
            report.leftOut.push_back("view " + plan[k].name + ": holds nothing");
            continue;
        }
        // (In cube6 the border overlaps the neighbouring view, which holds that geometry.)
        if (r.borderTexels && (layout == BakeLayout::Box || layout == BakeLayout::Frustum || hull))
            report.leftOut.push_back("view " + plan[k].name + ": " + std::to_string(r.borderTexels) +
                                     " texels of geometry on the zero border (outside the view's padded volume)");
        progress("precompute " + plan[k].name, 0.65 + 0.25 * double(q) / std::max<std::size_t>(1, plan.size() * (asset.seeThrough ? 2 : 1)));
        ReliefView v;
        v.kind = plan[k].projection.kind();
        v.worldToNormalized = plan[k].projection.worldToNormalized();
        v.heights = r.heights;
        v.surface = std::move(r.surface);
        if (o.carves())
        {
            v.carve = std::move(r.carve);
            v.cover = std::move(r.cover);
        }
        v.normals = std::move(r.normals);
        v.normalWidth = v.normalHeight = r.normalRes;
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
        if (!r.vertexNormals.empty() && r.vertexNormals.size() == v.colorRGBA.size() * 2) v.vertexNormals = std::move(r.vertexNormals);
        vertexNormalTexels += r.vertexNormalTexels;
        if (keepVci) v.vertexColorIndex = std::move(r.vci);
        if (keepIndex)
        {
            v.materialIndex.resize(r.vci.size() / 4);
            for (std::size_t t = 0; t < v.materialIndex.size(); ++t) v.materialIndex[t] = r.vci[4 * t + 3];
        }
        const ReliefProjection& p = plan[k].projection;
        // The largest texel: on the far face (a reverse frustum widens toward it).
        v.texelSize = glm::length(p.toWorld({1.0 / o.depthResolution, 0.0, 1.0}) - p.toWorld({0.0, 0.0, 1.0}));
        v.maxDiscrepancy = discrepancy[k];
        if (plan[k].cube) v.inset = 1.0 / o.depthResolution;
        BakeReport::View rv;
        rv.name = plan[k].name + (isBehind ? " see-through" : "");
        rv.resolution = o.depthResolution;
        rv.colorResolution = r.colorRes;
        rv.texelSize = v.texelSize;
        rv.maxDiscrepancy = v.maxDiscrepancy;
        rv.coverage = coverage;
        rv.bytes = v.heights.size() * 4 + v.surface.size() * 4 + v.carve.size() + v.cover.size() * 2 + v.normals.size() * 12 + v.radius.size() + v.colorRGBA.size() +
            v.vertexColorIndex.size() + v.materialIndex.size() + v.vertexNormals.size();
        report.views.push_back(rv);
        asset.views.push_back(std::move(v));
    }
    // None named (every vertex normal scaled, as in a scaled mesh without GL_NORMALIZE): the
    // interpolated normals alone, which hold the length.
    if (vertexNormalTexels == 0)
        for (ReliefView& v : asset.views) v.vertexNormals.clear();
    asset.zeroNormalCode = true; // reduceVertexNormals codes zero normals so
    // Checked: either no triangle's vertex normals disagree, or every view keeps them.
    asset.vertexNormalsChecked = !scene.triangleGraph.valid() ||
        std::all_of(asset.views.begin(), asset.views.end(), [](const ReliefView& v) { return !v.vertexNormals.empty(); });
    report.cpuSeconds += std::chrono::duration<double>(Clock::now() - precomputeStart).count();
    bool anything = false;
    for (const BakeReport::View& v : report.views) anything = anything || v.coverage > 0.0;
    if (!anything)
    {
        error = std::string("every view is empty: nothing of the node lies inside the ") + bakeLayoutName(layout) + " layout's volume";
        return false;
    }
    return true;
}

bool BakeJob::chooseDiagonals(const std::vector<PlannedView>& plan, const std::vector<Rendered>& rendered, const std::vector<Rendered>& behind,
                              const detail::BakeScene& scene, ReliefAsset& asset, BakeReport& report, std::string& error) const
{
    // The family of four diagonal views (about z, x or y, or toward the corners) to keep with the
    // six axis views: the one whose hull renders closest to the mesh. It follows the object, not an up axis: a model
    // turned on its side gets the same views turned with it.
    const char* about[4] = {"about z", "about x", "about y", "toward the corners"};
    double bestScore = -std::numeric_limits<double>::infinity(); // (a score can be negative: PSNR less coverage)
    int best = -1;
    std::string scores;
    const BakeReport before = report; // each candidate's report from here (the best replaces `report`)
    double familiesSeconds = 0.0;     // measuring all four (the report counts them all)
    for (int f = 0; f < 4; ++f)
    {
        std::vector<PlannedView> p(plan.begin(), plan.begin() + 6);
        std::vector<Rendered> r(rendered.begin(), rendered.begin() + 6);
        std::vector<Rendered> b;
        if (!behind.empty()) b.assign(behind.begin(), behind.begin() + 6);
        for (int k = 6 + 4 * f; k < 10 + 4 * f; ++k)
        {
            p.push_back(plan[std::size_t(k)]);
            r.push_back(rendered[std::size_t(k)]);
            if (!behind.empty()) b.push_back(behind[std::size_t(k)]);
        }
        ReliefAsset candidate;
        BakeReport candidateReport = before;
        if (!assemble(BakeLayout::Hull, p, std::move(r), std::move(b), scene, candidate, candidateReport, error)) return false;
        progress(std::string("measure diagonals ") + about[f], 0.8 + 0.03 * f);
        if (!meshMeasure->measure(candidate, candidateReport, error)) return false;
        familiesSeconds += candidateReport.measureSeconds - before.measureSeconds;
        const double sc = score(candidateReport.fidelity);
        std::ostringstream t;
        t << std::fixed << std::setprecision(1) << (f ? ", " : "") << about[f] << " " << sc;
        scores += t.str();
        if (osg::isNotifyEnabled(osg::INFO))
        {
            std::ostringstream d;
            d << std::fixed << std::setprecision(2);
            for (const FidelityFigures& fig : candidateReport.fidelity.directions)
                d << " " << fig.psnr << "/" << 100.0 * fig.coverageMismatch;
            OSG_INFO << "osgRelief::ReliefBaker: diagonals " << about[f] << ", score " << sc << ", PSNR dB / coverage mismatch % by direction:" << d.str() << std::endl;
        }
        if (best < 0 || sc > bestScore)
        {
            bestScore = sc;
            best = f;
            asset = std::move(candidate);
            report = std::move(candidateReport);
        }
    }
    report.measureSeconds = before.measureSeconds + familiesSeconds;
    report.leftOut.push_back(std::string("diagonal views but those ") + about[best] +
                             ": the hull with them renders closest to the mesh (score: the mean PSNR over the 14 directions less twice the mean coverage mismatch in percent; " + scores + ")");
    return true;
}

bool MeshMeasure::measure(const ReliefAsset& asset, BakeReport& report, std::string& error)
{
    const auto start = Clock::now();
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    if (!imposter->setAsset(asset, error)) return false;
    if (!_meter)
    {
        FidelityOptions fo;
        fo.diameter = _o.measureDiameterUsed();
        fo.supersample = _o.measureSupersample;
        fo.depth = false;
        _meter = new FidelityMeter(_ctx, fo);
        _reference = _meter->shootReference(_mesh);
    }
    report.fidelity = _meter->measure(_reference, imposter.get());
    report.measured = true;
    report.measureSeconds += std::chrono::duration<double>(Clock::now() - start).count();
    return true;
}

// One number to rank candidates: the mean over directions of the PSNR (capped, so that one
// perfect direction does not outweigh the others) less twice the mean coverage mismatch in
// percent. The PSNR alone barely sees a silhouette a pixel too wide, which is what thin parts
// show: of the diagonal views, the four toward the corners cut a model helicopter's skids and
// tail to their outline from every corner (coverage mismatch 4.92 / 6.61% -> 3.21 / 4.97%, median
// / worst direction) but scored 0.1 dB under those about x by PSNR alone.
double score(const FidelitySummary& s)
{
    double sum = 0.0;
    for (const FidelityFigures& f : s.directions) sum += std::min(f.psnr, 60.0) - 2.0 * 100.0 * f.coverageMismatch;
    return s.directions.empty() ? 0.0 : sum / double(s.directions.size());
}

std::string figures(const FidelitySummary& s, const BakeOptions& o)
{
    std::ostringstream t;
    t << s.text() << " (" << s.directions.size() << " directions, " << o.measureDiameterUsed() << " px, " << o.measureSupersample << "x"
      << o.measureSupersample << " samples)";
    return t.str();
}

}

ReliefBaker::ReliefBaker(HeadlessContext* context) : _context(context) {}

int depthResolutionForSwitch(double diameterPixels)
{
    int n = 32;
    while (n < 4096 && n < 2.5 * diameterPixels) n *= 2;
    return n;
}

bool ReliefBaker::bake(osg::Node* node, const BakeOptions& options, ReliefAsset& asset, BakeReport& report, std::string& error)
{
    auto fail = [&](const std::string& what) {
        error = "osgRelief::ReliefBaker: " + what;
        OSG_WARN << error << std::endl;
        return false;
    };
    if (!_context.valid()) return fail("no GL context");
    if (!node) return fail("no node to bake");
    if (!(options.switchDiameter > 0.0 && options.switchDiameter < 1e6))
        return fail("switchDiameter " + std::to_string(options.switchDiameter) + " is out of range (0, 1e6) pixels");
    BakeOptions o = options;
    o.depthResolution = o.depthResolutionUsed();
    if (o.depthResolution < 2 || o.depthResolution > 8192)
        return fail("depthResolution " + std::to_string(o.depthResolution) + " is out of range [2, 8192]");
    if (o.colorResolution < 0 || o.colorResolution > 8192)
        return fail("colorResolution " + std::to_string(o.colorResolution) + " is out of range [0, 8192]");
    if (!(o.epsilon >= 0.0 && o.epsilon <= 1.0)) return fail("epsilon " + std::to_string(o.epsilon) + " is out of range [0, 1]");
    if (o.measureDiameter != 0 && (o.measureDiameter < 8 || o.measureDiameter > 4096))
        return fail("measureDiameter " + std::to_string(o.measureDiameter) + " is out of range [8, 4096] (or 0: the switch size)");
    if (o.measureSupersample < 1 || o.measureSupersample > 8)
        return fail("measureSupersample " + std::to_string(o.measureSupersample) + " is out of range [1, 8]");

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
        if (!ok)
        {
            ++dropped;
            continue;
        }
        corners.insert(corners.end(), collect.corners.begin() + t, collect.corners.begin() + t + 3);
    }
    if (corners.empty())
        return fail(dropped ? "all " + std::to_string(dropped) + " triangles have NaN or infinite vertices" : "the node has no triangles");
    osg::BoundingBox bb;
    for (const glm::dvec3& v : corners) bb.expandBy(detail::toOsg(v));
    const BakeJob job{_context.get(), node, o, corners, bb, dropped, std::make_shared<MeshMeasure>(_context.get(), node, o)};

    report = BakeReport();
    report.renderer = _context->description();
    auto finish = [&](BakeReport& r) {
        r.renderer = _context->description();
        if (dropped) r.leftOut.insert(r.leftOut.begin(), std::to_string(dropped) + " triangles with NaN or infinite vertices");
    };
    if (o.layout != BakeLayout::Auto)
    {
        if (!job.run(o.layout, asset, report, error)) return fail(error);
        if (o.measure && !report.measured)
        {
            job.progress("measure against the mesh", 0.9);
            if (!job.meshMeasure->measure(asset, report, error)) return fail(error);
        }
    }
    else
    {
        // Bake each candidate, render it against the mesh, keep the best within the budget.
        struct Candidate
        {
            BakeLayout layout;
            ReliefAsset asset;
            BakeReport report;
            std::size_t bytes = 0;
            double score = 0.0;
        };
        std::vector<Candidate> done;
        std::string firstError;
        for (BakeLayout l : {BakeLayout::Hull, BakeLayout::Box})
        {
            Candidate c;
            c.layout = l;
            std::string e;
            if (!job.run(l, c.asset, c.report, e))
            {
                if (firstError.empty()) firstError = std::string(bakeLayoutName(l)) + ": " + e;
                continue;
            }
            if (!c.report.measured) // (a hull choosing its diagonals has measured itself)
            {
                job.progress(std::string("measure ") + bakeLayoutName(l), 0.9);
                if (!job.meshMeasure->measure(c.asset, c.report, e)) return fail(e);
            }
            c.bytes = encodeReliefAsset(c.asset).size();
            c.score = score(c.report.fidelity);
            done.push_back(std::move(c));
        }
        if (done.empty()) return fail(firstError);
        std::size_t best = 0;
        bool anyWithin = false;
        for (std::size_t k = 0; k < done.size(); ++k)
        {
            const bool within = done[k].bytes <= o.byteBudget;
            if (within && (!anyWithin || done[k].score > done[best].score)) best = k;
            else if (!within && !anyWithin && done[k].bytes < done[best].bytes) best = k;
            anyWithin = anyWithin || within;
        }
        double gpu = 0, cpu = 0, measure = 0;
        std::vector<std::string> lines;
        for (const Candidate& c : done)
        {
            gpu += c.report.gpuSeconds;
            cpu += c.report.cpuSeconds;
            measure += c.report.measureSeconds;
            std::ostringstream t;
            t << bakeLayoutName(c.layout) << ": " << figures(c.report.fidelity, o) << ", score " << std::fixed << std::setprecision(1)
              << c.score << ", " << c.bytes << " bytes" << (c.bytes > o.byteBudget ? " (over the budget)" : "");
            lines.push_back(t.str());
        }
        asset = std::move(done[best].asset);
        report = std::move(done[best].report);
        report.gpuSeconds = gpu;
        report.cpuSeconds = cpu;
        report.measureSeconds = measure;
        report.candidates = lines;
        report.leftOut.push_back(std::string("auto kept ") + bakeLayoutName(done[best].layout) + ": the best rendered error" +
                                 (anyWithin ? " within the byte budget" : " (none within the byte budget: the smallest)"));
    }
    finish(report);
    if (report.measured)
    {
        const FidelitySummary& f = report.fidelity;
        report.poor = f.worstCoverageMismatch > 0.02 || f.worstPsnr < 25.0;
        report.verdict = (report.poor ? "POOR: " : "good: ") + figures(f, o) +
            (report.poor
                 ? "; the imposter will not look like its mesh from every side (limits: 2% coverage mismatch, 25 dB, worst direction)"
                 : "");
        if (report.poor) OSG_WARN << "osgRelief::ReliefBaker: " << report.verdict << std::endl;
        if (report.poor && o.strict) return fail("the bake is poor (strict): " + report.verdict);
    }
    job.progress("done", 1.0);
    return true;
}

}
